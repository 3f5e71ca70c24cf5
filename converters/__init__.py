"""Converters of public amodal datasets to the unified format, and the export back to UOAIS-Sim.

Each source module (``uoais_sim``, ``osd_amodal``, ``bop``, ``rgbd_folder``) lists its images as JSON-able *tasks*
(``build_tasks``) and turns one task into one :class:`manifests.Sample` (``convert_image``);
:func:`make_job` wraps the two into a :class:`manifests.jobs.Job`, so writing, workers, resume and
``--on-error`` are those of the shared runner. A task is a dict with ``split`` and ``source`` (the
colour image path relative to the source root); a source file that cannot be read at listing time
(a truncated JSON) becomes a *fault task* ``{"source", "fault"}`` so that ``--on-error skip``
records it under ``skipped`` like any other bad input, while ``fail`` stops before any work.
"""
from __future__ import annotations

import functools
import json
import re
from pathlib import Path
from typing import Any, Callable

from manifests import jobs
from manifests.errors import ConfigError, InputError
from manifests.sample import Sample

Convert = Callable[[Any, dict], Sample]
__all__ = ["Convert", "make_job", "fault_task", "describe", "produce"]


def fault_task(source: str, reason: str) -> dict:
    """A task standing for an input that could not even be listed (``reason`` is one line)."""
    return {"source": source, "fault": reason}


def describe(task: dict) -> str:
    """What a task reads, for the ``skipped`` list: the source-relative path of its input."""
    return task["source"]


def produce(convert: Convert, config: Any, task: dict) -> list[tuple[Sample, str]]:
    """The job's ``produce``: one task -> ``[(sample, split)]``; a fault task raises its fault."""
    if "fault" in task:
        raise InputError(task["fault"])
    return [(convert(config, task), task["split"])]


def make_job(out_dir: str | Path, *, name: str, producer: dict, tasks: list[dict], convert: Convert,
             config: Any, shard_size: int, on_error: str = "fail") -> jobs.Job:
    """The shared job for ``tasks``; with ``on_error="fail"`` a fault task raises here, before any work."""
    if on_error == "fail":
        for task in tasks:
            if "fault" in task:
                raise InputError(task["fault"])
    if shard_size < 1:
        raise ConfigError("shard_size", shard_size, "need >= 1")
    return jobs.Job(out_dir=Path(out_dir), name=name, producer=producer, tasks=tasks,
                    produce=functools.partial(produce, convert, config), shard_size=shard_size,
                    on_error=on_error, describe=describe, unit="image")


def key_part(text: str) -> str:
    """``text`` made safe for an image key (characters outside ``[A-Za-z0-9_.-]`` become ``-``)."""
    return re.sub(r"[^A-Za-z0-9_.\-]", "-", text)


def read_json(path: Path) -> Any:
    """Parsed JSON of ``path``; InputError naming the file when missing, truncated or malformed."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(f"{path}: missing file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot read ({exc})") from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        ends_early = exc.pos >= len(text.rstrip()) or exc.msg.startswith("Unterminated string")
        what = "truncated JSON" if ends_early else "malformed JSON"
        raise InputError(f"{path}: {what} ({exc.msg} at line {exc.lineno} column {exc.colno})") from None


def natural_key(text: str) -> list:
    """Sort key that orders embedded numbers numerically (``learn2`` before ``learn10``)."""
    return [int(part) if part.isdigit() else part for part in re.split(r"(\d+)", text)]
