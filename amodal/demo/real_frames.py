"""The demo's models on real frames: its segmenter on a panel of real RGB-D frames with rough
visible labels, and its LAC-Net against the honest baselines (the visible mask, its convex hull, the
hull cut by depth) on the panel's occluded versions (``amodal occlude``). ``python -m
benchmarks.real_frames`` and ``amodal demo --real PANEL`` both report :func:`panel_report`
(docs/REAL_FRAMES.md).

The panel is a folder as ``amodal convert rgbd-folder`` reads it; the demo folder holds the
checkpoints ``run/checkpoint.pt`` (LAC-Net) and ``segment/checkpoint.pt`` (the segmenter).
Written under ``work``: ``panel/`` (the converted frames) and ``occluded/`` (their occluded
versions, :data:`OCCLUSION`); a rerun on the same folder reuses both. In a demo folder (``amodal
demo --real``) that folder is ``real/`` and the report is :data:`REPORT`, both remade when the
panel or a checkpoint changed.

Report (a JSON-ready dict, scores in percent, ``null`` where there was nothing to score):

- ``settings``: ``panel`` (path) and ``panel_sha256`` (:func:`panel_digest`), ``frames``,
  ``objects`` (labelled), ``labels`` (how the labels were made, as the panel's README.md says),
  ``segmenter`` and ``lacnet`` (checkpoint paths and sha256), ``iou_threshold``, ``occlusion`` (the paste
  settings), ``occluded`` (its images and instances) and ``code`` (the code the report ran on:
  :mod:`amodal.code_record`);
- ``segmenter``: ``frames``, one row per frame (``key``, ``labels``, ``detections``, ``hits``,
  ``recall``, ``precision``: Hungarian on visible IoU, a hit at IoU >= 0.5, and ``f75``, the
  project's F@.75 of ``amodal.evaluation.metrics.match_prf``), and ``panel``: the counts summed,
  recall and precision of the sums, F@.75 the mean over frames (as the segmenter's validation,
  ``amodal.segment.evaluate.visible_scores``);
- ``amodal``: ``{method: {instances, occluded_instances, miou_full, miou_occ, by_group}}`` for each
  honest baseline (``amodal.evaluation.baselines.honest_baselines``) and ``lacnet``, in that order, the
  per-instance protocol of ``amodal.evaluation.evaluate`` fed the ground-truth visible masks of the
  occluded versions; ``by_group``: the same four figures for the instances of each of
  :data:`GROUPS`, ``null`` when the occluded versions do not record ``hidden_in_frame``.
"""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np

import manifests
from amodal.code_record import code_record, files_digest
from amodal.evaluation.baselines import honest_baselines
from amodal.evaluation.detections import VisibleSource
from amodal.evaluation.metrics import match_prf
from amodal.evaluation.predictor import Predictor
from amodal.evaluation.visible_recall import IOU_THRESHOLD, counts_scores, recall_precision
from manifests.errors import InputError
from manifests.shard import sha256_file

LACNET_CHECKPOINT = "run/checkpoint.pt"
SEGMENTER_CHECKPOINT = "segment/checkpoint.pt"
OCCLUSION = {"cover": (0.2, 0.5), "per_object": 2, "seed": 0}  # the occluded versions the report scores
COUNTS = ("labels", "detections", "hits")
LABELS_HEADING = "How the labels were made"
REPORT = "eval/real-frames.json"  # where a demo folder keeps its report
# by_group's instances: those with a hidden part (on converted real frames: what the paste covered);
# those without whose outline meets nothing nearer in the frame; those without that the frame already
# shows partly hidden (converters.occlusion_paste.hidden_in_frame), whose amodal = visible may be too small
GROUPS = ("covered", "free", "hidden_in_frame")


def in_percent(scores: dict) -> dict:
    """The counts of :func:`recall_precision`'s ``scores`` with recall and precision in percent."""
    return {**{k: scores[k] for k in COUNTS},
            **{k: None if scores[k] is None else 100.0 * scores[k] for k in ("recall", "precision")}}


def segmenter_scores(source: VisibleSource, dataset: manifests.Dataset) -> dict:
    """``{"frames": rows, "panel": totals}`` of ``source``'s detections on every frame (module docstring)."""
    rows = []
    for i in range(len(dataset)):
        sample = dataset[i]
        found = source(sample).masks
        rows.append({"key": sample.key, **in_percent(recall_precision(found, sample.visible_masks)),
                     "f75": 100.0 * match_prf(found, sample.visible_masks)["f75"]})
    panel = {**in_percent(counts_scores({k: sum(r[k] for r in rows) for k in COUNTS})),
             "f75": float(np.mean([r["f75"] for r in rows])) if rows else None}
    return {"frames": rows, "panel": panel}


def hidden_ids(dataset: manifests.Dataset) -> dict[str, set[int]] | None:
    """Each occluded version's ``hidden_in_frame`` instance ids by key; None when a version does
    not record them."""
    found = {}
    for i in range(len(dataset)):
        sample = dataset[i]
        ids = (sample.meta or {}).get("occlusion_paste", {}).get("hidden_in_frame")
        if ids is None:
            return None
        found[sample.key] = {int(v) for v in ids}
    return found


def group_scores(rows: list[dict], hidden: dict[str, set[int]] | None) -> dict | None:
    """The per-instance summary of each of :data:`GROUPS` from ``evaluate``'s ``per_instance`` rows."""
    from amodal.evaluation.runner import breakdown
    if hidden is None:
        return None
    has_occ = np.array([r["iou_occ"] is not None for r in rows], dtype=bool)
    groups = np.array([GROUPS[0] if has else GROUPS[2] if r["instance_id"] in hidden[r["key"]] else GROUPS[1]
                       for r, has in zip(rows, has_occ)])
    fraction = [np.array([(r[k] or 0.0) / 100.0 for r in rows]) for k in ("iou_full", "iou_occ")]
    return breakdown(groups, list(GROUPS), *fraction, has_occ)


def amodal_scores(dataset: manifests.Dataset, predictors: dict[str, Predictor]) -> dict:
    """Each predictor's per-instance summary (``amodal.evaluation.evaluate``'s ``instance``) on
    ``dataset``, with its ``by_group``."""
    from amodal.evaluation import evaluate
    hidden, out = hidden_ids(dataset), {}
    for name, predictor in predictors.items():
        report = evaluate(dataset, predictor, name=name)
        out[name] = {**report["instance"], "by_group": group_scores(report["per_instance"], hidden)}
    return out


def labels_note(panel: Path) -> str:
    """The paragraph of the panel's README.md that starts with "How the labels were made" (its
    lines as written); a note saying it is missing otherwise."""
    readme = Path(panel) / "README.md"
    text = readme.read_text(encoding="utf-8") if readme.is_file() else ""
    for paragraph in re.split(r"\n\s*\n", text):
        if paragraph.strip().startswith(LABELS_HEADING):
            return paragraph.strip()
    return f"not stated (no paragraph '{LABELS_HEADING}' in {readme})"


def checkpoint_of(demo: Path, relative: str) -> Path:
    """The demo folder's checkpoint at ``relative``; InputError naming it when absent."""
    path = Path(demo) / relative
    if not path.is_file():
        raise InputError(f"{path}: no such checkpoint (is {demo} a finished 'amodal demo' folder?)")
    return path


def prepare(panel: Path, work: Path) -> tuple[Path, Path]:
    """The panel converted into ``work/panel`` and its occluded versions into ``work/occluded``
    (each reused when already there); their manifests."""
    from amodal.runtime import package_version
    from converters import convert, occlusion_paste
    from manifests import jobs
    converted = convert("rgbd-folder", panel, work / "panel", version=package_version(), show_progress=False)
    occlude = occlusion_paste.OccludeConfig(str(converted), **OCCLUSION)
    occluded = jobs.run(occlusion_paste.make_job(work / "occluded", occlude, producer={
        "tool": "amodal occlude", "version": package_version()}), show_progress=False)
    return converted, occluded


def check_panel(panel: Path) -> None:
    """InputError, before any work, when ``panel`` is no folder of frames or its JSON or frame list
    is bad (the image files themselves are read later)."""
    from converters import rgbd_folder
    tasks = rgbd_folder.build_tasks(rgbd_folder.RgbdFolderConfig(str(panel)))
    fault = next((t["fault"] for t in tasks if "fault" in t), None)
    if fault is not None:
        raise InputError(fault)


def demo_panel_report(demo: Path, panel: Path) -> dict:
    """:func:`panel_report` of a demo folder, its frames rebuilt in ``demo/real`` (seconds for a
    panel of a few frames), also written to ``demo/eval/real-frames.json``; the report there is
    reused when it records the same panel and checkpoints."""
    import json
    import shutil

    from manifests import atomic
    saved = demo / REPORT
    if saved.is_file():
        report = json.loads(saved.read_text())
        made = report.get("settings", {})
        if made.get("panel_sha256") == panel_digest(panel) and all(
                made.get(f"{name}_sha256") == sha256_file(checkpoint_of(demo, relative))
                for name, relative in (("segmenter", SEGMENTER_CHECKPOINT), ("lacnet", LACNET_CHECKPOINT))):
            return report
    shutil.rmtree(demo / "real", ignore_errors=True)
    report = panel_report(demo, panel, demo / "real")
    atomic.write_json(saved, report)
    return report


def panel_digest(panel: Path) -> str:
    """sha256 over the names and contents of the panel folder's files: a report made from the
    same frames, labels and intrinsics records the same digest."""
    return files_digest(Path(panel), sorted(p.name for p in Path(panel).iterdir() if p.is_file()))


def panel_report(demo: str | Path, panel: str | Path, work: str | Path, *, device: str = "cpu") -> dict:
    """The demo folder's segmenter and LAC-Net on the panel (module docstring), run on ``device``."""
    from amodal.demo.job import lacnet_depth_cut, lacnet_predictor, read_job
    from amodal.evaluation import BASELINES
    from amodal.segment.predict import load_segmenter
    demo, panel, work = Path(demo), Path(panel), Path(work)
    job = read_job(demo)
    segmenter_path = checkpoint_of(demo, SEGMENTER_CHECKPOINT)
    lacnet_path = checkpoint_of(demo, LACNET_CHECKPOINT)
    converted, occluded = prepare(panel, work)
    with manifests.opened(converted) as frames, manifests.opened(occluded) as versions:
        segmenter = segmenter_scores(load_segmenter(segmenter_path, device=device), frames)
        amodal = amodal_scores(versions, {**{name: BASELINES[name] for name in honest_baselines()},
                                          "lacnet": lacnet_predictor(job, lacnet_path, device=device)})
        stats = versions.manifest["stats"]
        settings = {"panel": str(panel), "panel_sha256": panel_digest(panel), "frames": len(frames),
                    "objects": segmenter["panel"]["labels"],
                    "labels": labels_note(panel),
                    "segmenter": str(segmenter_path), "segmenter_sha256": sha256_file(segmenter_path),
                    "lacnet": str(lacnet_path), "lacnet_sha256": sha256_file(lacnet_path),
                    "lacnet_depth_cut": lacnet_depth_cut(job),
                    "iou_threshold": IOU_THRESHOLD, "occlusion": {**OCCLUSION, "cover": list(OCCLUSION["cover"])},
                    "occluded": {"images": len(versions), "instances": stats.get("num_instances", 0)},
                    "code": code_record()}
    return {"settings": settings, "segmenter": segmenter, "amodal": amodal}
