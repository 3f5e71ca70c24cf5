"""A saved JSON report (an evaluation's or a grasp replay's) reused only while it records the same
predictor and was made from the same inputs: the sha256 of the manifest and of a detections file
fed as visible masks, as the reports' ``settings`` record them."""
from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

from amodal.evaluation.predictor import Predictor, made_by
from manifests import atomic
from manifests.manifest import manifest_path
from manifests.shard import sha256_file


def made_from(manifest: str | Path, visible: str | Path | None = None) -> dict:
    """The settings a report made on ``manifest`` (a manifest.json or its folder; fed the
    detections file ``visible``, if any) records of its inputs: their sha256."""
    inputs = {"manifest_sha256": sha256_file(manifest_path(manifest))}
    if visible is not None:
        inputs["visible_sha256"] = sha256_file(Path(visible))
    return inputs


def current(path: Path, predictor: Predictor, inputs: dict) -> dict | None:
    """The report at ``path`` when it exists, records ``predictor`` (the same checkpoint and
    prediction options) and was made from ``inputs`` (:func:`made_from`), so a retrained or
    relabelled checkpoint, a regenerated manifest or new detections make it stale; None otherwise."""
    if not path.exists():
        return None
    report = json.loads(path.read_text())
    settings = report.get("settings", {})
    fresh = made_by(report, predictor) and all(settings.get(k) == v for k, v in inputs.items())
    return report if fresh else None


def cached(path: Path, predictor: Predictor, inputs: dict, compute: Callable[[Predictor], dict]) -> dict:
    """The JSON report of ``predictor`` at ``path``: ``compute(predictor)``, written atomically,
    when absent or stale (:func:`current`)."""
    report = current(path, predictor, inputs)
    if report is None:
        report = compute(predictor)
        atomic.write_json(path, report)
    return report
