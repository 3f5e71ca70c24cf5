"""What a site is built from, read and checked before anything is drawn: the dataset, an
evaluation report (``amodal eval --out``) with its saved predictions (``--save-predictions``),
and a grasp-replay report (``amodal grasp replay --out``). Each fault is one InputError that
names the file."""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import manifests
from manifests.errors import InputError
from manifests.manifest import manifest_path
from manifests.shard import sha256_file

INSTANCE_FIELDS = ("key", "instance_id", "category", "occluded_rate", "iou_full", "iou_occ")


@dataclass
class Results:
    """Results laid over the images: the evaluated instances (``INSTANCE_FIELDS``), their IoUs by
    image key and instance id, the grasp trials by image key."""

    instances: list[dict] = field(default_factory=list)
    ious: dict[str, dict[int, tuple[float | None, float | None]]] = field(default_factory=dict)
    method: str | None = None
    predictions: Path | None = None
    trials: dict[str, list[dict]] = field(default_factory=dict)
    grasp_masks: str | None = None


def open_dataset(path: str | Path) -> manifests.Dataset:
    """The dataset at ``path``, refused when a shard its manifest lists is not there."""
    ds = manifests.load(path)
    for entry in ds.manifest["shards"]:
        shard = ds.root / entry["path"]
        if not shard.is_file():
            raise InputError(f"{shard}: missing shard (listed in {ds.path})")
    return ds


def _read_json(path: str | Path, what: str) -> dict:
    try:
        report = json.loads(Path(path).read_text())
    except FileNotFoundError:
        raise InputError(f"{path}: no such {what}") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: not valid JSON ({exc})") from None
    if not isinstance(report, dict):
        raise InputError(f"{path}: not {what}")
    return report


def _predictions(report_path: Path, given: str | Path | None, recorded: str | None) -> Path | None:
    """The predictions manifest: the one given, else the one the report records (as written, or
    beside the report), else None."""
    if given is not None:
        return manifest_path(given)
    if not recorded:
        return None
    for candidate in (Path(recorded), report_path.parent / recorded):
        if manifest_path(candidate).is_file():
            return manifest_path(candidate)
    raise InputError(f"{report_path}: its predictions {recorded} are not there; give --predictions DIR")


def read_eval(path: str | Path, ds: manifests.Dataset, predictions: str | Path | None,
              results: Results) -> None:
    """Add an evaluation report's per-instance IoUs (and its predictions) to ``results``, after
    checking that it evaluated ``ds`` (same manifest sha256)."""
    path = Path(path)
    report = _read_json(path, "evaluation report")
    settings = report.get("settings")
    if not isinstance(settings, dict) or "manifest_sha256" not in settings:
        raise InputError(f"{path}: not an evaluation report of 'amodal eval' (no settings.manifest_sha256)")
    if settings["manifest_sha256"] != sha256_file(ds.path):
        raise InputError(f"{path}: evaluates another dataset ({settings.get('manifest')}, "
                         f"{settings.get('dataset')!r}), not {ds.path}")
    if not isinstance(report.get("per_instance"), list):
        raise InputError(f"{path}: has no per_instance results; run 'amodal eval --out' again to record them")
    try:
        results.instances = [{f: row[f] for f in INSTANCE_FIELDS} for row in report["per_instance"]]
    except (KeyError, TypeError):
        raise InputError(f"{path}: per_instance rows lack {', '.join(INSTANCE_FIELDS)}") from None
    known = set(ds.keys)
    stranger = next((r["key"] for r in results.instances if r["key"] not in known), None)
    if stranger is not None:
        raise InputError(f"{path}: instance of image {stranger!r}, which is not in {ds.path}")
    for row in results.instances:
        results.ious.setdefault(row["key"], {})[int(row["instance_id"])] = (row["iou_full"], row["iou_occ"])
    results.method = settings.get("method")
    results.predictions = _predictions(path, predictions, settings.get("predictions"))
    if results.predictions is not None:
        with manifests.opened(results.predictions) as pred:
            stranger = next((k for k in pred.keys if k not in known), None)
        if stranger is not None:
            raise InputError(f"{results.predictions}: image {stranger!r} is not in {ds.path}")


def read_grasp(path: str | Path, ds: manifests.Dataset, results: Results) -> None:
    """Add a grasp-replay report's trials to ``results``, after checking that every trial's image
    is in ``ds``."""
    report = _read_json(path, "grasp replay report")
    trials = report.get("trials")
    if not isinstance(trials, list) or not all(isinstance(t, dict) and "key" in t and "instance_id" in t
                                                for t in trials):
        raise InputError(f"{path}: not a grasp replay report of 'amodal grasp replay' (no trials)")
    known = set(ds.keys)
    stranger = next((t["key"] for t in trials if t["key"] not in known), None)
    if stranger is not None:
        raise InputError(f"{path}: trial image {stranger!r} is not in {ds.path} (a replay of another dataset?)")
    for t in trials:
        results.trials.setdefault(t["key"], []).append(
            {k: t.get(k) for k in ("instance_id", "pixel", "region", "aimed_region", "outcome", "reason")})
    results.grasp_masks = (report.get("settings") or {}).get("masks")
