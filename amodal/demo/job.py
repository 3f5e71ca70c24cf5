"""What a demo folder is: the one job it holds, and the minutes each of its stages took.

``<out>/demo.json`` records the job (seed, plan, quick or not, package version, the ``cpu-small``
presets of LAC-Net and of the segmenter, the prediction options, the generator's defaults (every
``datagen.config.GenerateConfig`` field the plan does not set comes from them), and under ``code`` the code it
runs on, :func:`amodal.code_record.code_record`); a demo run into a folder that records another job
is an input error naming the folder and the fields that differ, and a run of the same job on the
same code resumes (a cut-off demo is run again whole when the code changed). The *recipe* is the
job less its seed and code: the record's fields that decide how models are made and used;
:func:`recipe_hash` names it, so that results of different seeds can be told to come from the
same recipe (or not).
``<out>/stages.json`` holds ``{stage heading: minutes}``, the minutes spent in each stage summed
over every run of the job, so that a resumed demo's report still shows what each stage cost.
"""
from __future__ import annotations

import hashlib
import inspect
import json
import logging
import os
import threading
import time
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path
from typing import TYPE_CHECKING, Any

from amodal.code_record import code_record
from manifests import atomic
from manifests.errors import InputError

if TYPE_CHECKING:
    from amodal.evaluation import Predictor

log = logging.getLogger(__name__)

JOB_NAME = "demo.json"
STAGES_NAME = "stages.json"


RECIPE_FIELDS = ("quick", "plan", "chain_plan", "version", "lacnet_preset", "segmenter_preset", "prediction")
# Recipe fields recorded since a later version: part of the recipe when a record has them, so that the
# hash of a record made before them stays what it was.
LATER_RECIPE_FIELDS = ("generator",)


# The demo's LAC-Net masks are cut by depth (``amodal.evaluation.baselines.DepthCut``) wherever the
# demo uses them: its evaluation, its grasps, the raw-frames chain and the real panel; why:
# docs/EXPERIMENTS.md, "Recipe v4".
LACNET_DEPTH_CUT = True


def prediction_options() -> dict:
    """How the demo's models predict: the crop box of LAC-Net's evaluation, the mirror-image
    average of grasp points, the segmenter's score threshold (each the default of the function
    that applies it) and whether LAC-Net's masks are cut by depth (:data:`LACNET_DEPTH_CUT`)."""
    from amodal.predictors import GRASP_FLIP_AVERAGE, resolve
    from amodal.segment.presets import SCORE_THRESHOLD
    return {"crop_box": inspect.signature(resolve).parameters["crop_box"].default,
            "grasp_flip_average": GRASP_FLIP_AVERAGE, "segmenter_score_threshold": SCORE_THRESHOLD,
            "lacnet_depth_cut": LACNET_DEPTH_CUT}


def lacnet_depth_cut(job: dict) -> bool:
    """Whether the job record ``job`` has LAC-Net's masks cut by depth (a record made before the
    option: not)."""
    return bool(job.get("prediction", {}).get("lacnet_depth_cut", False))


def lacnet_predictor(job: dict, checkpoint: Path, **options: Any) -> Predictor:
    """The demo's LAC-Net ``checkpoint`` as the job record ``job`` has it predict, with
    ``amodal.predictors.resolve``'s other ``options`` (``device``, ``flip_average``)."""
    from amodal.predictors import resolve
    return resolve(str(checkpoint), depth_cut=lacnet_depth_cut(job), **options)


def read_job(out: Path) -> dict:
    """The job record of the demo folder ``out``; InputError naming the file when it is missing
    or unreadable."""
    path = Path(out) / JOB_NAME
    try:
        return json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise InputError(f"{path}: no readable demo record ({exc}); is {out} an 'amodal demo' folder?") from None


def job_record(*, seed: int, quick: bool, plan: Any, chain_plan: Any, version: str) -> dict:
    """The identity of a demo job: everything that changes what it writes, and the code it runs on."""
    from amodal.segment.presets import get_preset as segmenter_preset
    from datagen.config import GenerateConfig
    from lacnet.presets import get_preset as lacnet_preset
    return {"seed": seed, "quick": quick, "plan": asdict(plan), "chain_plan": asdict(chain_plan),
            "version": version, "lacnet_preset": asdict(lacnet_preset("cpu-small")),
            "segmenter_preset": asdict(segmenter_preset("cpu-small")), "prediction": prediction_options(),
            "generator": asdict(GenerateConfig()), "code": code_record()}


def recipe_hash(record: dict) -> str:
    """The first 12 hex digits of the sha256 of a job record's recipe fields (canonical JSON)."""
    recipe = {key: record.get(key) for key in RECIPE_FIELDS} | {
        key: record[key] for key in LATER_RECIPE_FIELDS if key in record}
    return hashlib.sha256(json.dumps(recipe, sort_keys=True).encode()).hexdigest()[:12]


def differences(old: dict, new: dict) -> list[str]:
    """``"field: old -> new"`` for each top-level field of two job records that differs (the
    fields of a nested record named one level down)."""
    lines = []
    for key in sorted(set(old) | set(new)):
        a, b = old.get(key), new.get(key)
        if a == b:
            continue
        if isinstance(a, dict) and isinstance(b, dict):
            lines += [f"{key}.{k}: {a.get(k)!r} -> {b.get(k)!r}" for k in sorted(set(a) | set(b))
                      if a.get(k) != b.get(k)]
        else:
            lines.append(f"{key}: {a!r} -> {b!r}")
    return lines


def claim(out: Path, record: dict) -> None:
    """Make ``out`` the folder of the job ``record``: write ``demo.json`` into a new or empty
    folder, accept one that records the same job on the same code, refuse any other (InputError;
    a folder begun on other code, or on code not recorded, is refused too: its stages' results
    would mix two versions of the code)."""
    path = out / JOB_NAME
    # JSON round trip: tuples in the record compare equal to the lists read back
    record = json.loads(json.dumps(record))
    if path.exists():
        try:
            old = json.loads(path.read_text())
        except (OSError, json.JSONDecodeError) as exc:
            raise InputError(f"{path}: unreadable demo record ({exc}); use another --out") from None
        changed = differences(old, record)
        if changed:
            began = "on other code" if "code" in old else "before demos recorded their code"
            todo = ("use another --out or delete that folder" if old.get("code") == record.get("code") else
                    f"it was begun {began}, and a demo is never resumed on changed code: run it again whole, "
                    "into another --out or after deleting that folder")
            raise InputError(f"{out}: holds a different demo job ({'; '.join(changed)}); {todo}")
        return
    if out.exists() and not out.is_dir():
        raise InputError(f"{out}: not a folder")
    if out.exists() and any(out.iterdir()):
        raise InputError(f"{out}: holds files but no demo record ({JOB_NAME}); use an empty or new --out")
    atomic.write_json(path, record)


class StageClock:
    """Logs each stage's heading and, when the next one starts, how long the last one took; adds
    each stage's minutes to ``<out>/stages.json``."""

    def __init__(self, out: Path) -> None:
        self.path = out / STAGES_NAME
        self.minutes: dict[str, float] = json.loads(self.path.read_text()) if self.path.exists() else {}
        self.name: str | None = None
        self.start = self.began = time.monotonic()

    def stage(self, heading: str, *args: Any) -> None:
        """End the running stage (logging its minutes) and start the one ``heading`` names."""
        self.done()
        self.name, self.start = heading.split("]")[0] + "]", time.monotonic()
        log.info(heading, *args)

    def done(self) -> None:
        """Log the running stage's minutes, and the total after the last one; record them."""
        if self.name is None:
            return
        took = (time.monotonic() - self.start) / 60
        log.info("%s took %.1f min (%.1f min so far)", self.name, took, (time.monotonic() - self.began) / 60)
        self.minutes[self.name] = round(self.minutes.get(self.name, 0.0) + took, 2)
        atomic.write_json(self.path, self.minutes)
        self.name = None


def watch_training(metrics: Path, *, steps: int, batch_size: int, rest: Callable[[float], float],
                   after_s: float = 60.0, poll_s: float = 5.0) -> threading.Event:
    """Log, once training has run ``after_s`` seconds, the minutes the whole demo has left: the
    training's from its logged rate (``metrics``, a ``metrics.jsonl``) and the later stages'
    ``rest(samples_per_s)``. Returns the event that stops the watch (set it when training ends)."""
    stop = threading.Event()

    def watch() -> None:
        if stop.wait(after_s):
            return
        while not stop.is_set():
            record = last_rate(metrics)
            if record is not None:
                step, rate = record
                left, later = (steps - step) * batch_size / rate / 60, rest(rate)
                log.info("about %.0f min left in the whole demo (training %.0f, later stages %.0f; "
                         "from %.1f crops/s)", left + later, left, later, rate)
                return
            stop.wait(poll_s)

    threading.Thread(target=watch, name="demo-eta", daemon=True).start()
    return stop


def last_rate(metrics: Path) -> tuple[int, float] | None:
    """(the last step, the mean samples/s so far) of the training records in ``metrics``; None
    before the first. The mean, not the last record's rate: a step's rate moves by half between
    records."""
    if not metrics.exists():
        return None
    steps, rates = [], []
    for line in metrics.read_text().splitlines():
        try:
            record = json.loads(line)
        except json.JSONDecodeError:
            continue
        if record.get("samples_per_s"):
            steps.append(int(record["step"]))
            rates.append(float(record["samples_per_s"]))
    return (steps[-1], sum(rates) / len(rates)) if rates else None


def host_settings() -> dict:
    """What the host's CPU gives training: its instruction set as torch sees it, oneDNN's limit
    (``ONEDNN_MAX_CPU_ISA``), the mixed precision LAC-Net's training uses there, torch's version."""
    import torch

    from lacnet.training import amp_settings
    dtype = amp_settings(torch.device("cpu"), True)[0]
    return {"cpu_isa": torch.backends.cpu.get_cpu_capability(),
            "onednn_max_cpu_isa": os.environ.get("ONEDNN_MAX_CPU_ISA") or "-",
            "amp": str(dtype).removeprefix("torch.") if dtype is not None else "off (float32)",
            "torch": torch.__version__, "threads": torch.get_num_threads()}
