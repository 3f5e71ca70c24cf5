"""Grasp points of every instance of any manifest, and the Region A / B of each against the
ground-truth full mask (``amodal grasp points``): no scene, robot or provenance needed.

The predictor is fed the visible masks of a visible source (:mod:`amodal.evaluation.detections`; the
ground truth's by default); each ground-truth instance takes the amodal mask of the detection
matched to it (:func:`completed`), and an instance no detection is matched to has no point
(``error`` "not detected").

One record per instance: ``pixel`` (u, v) of the grasp point, ``closing_angle`` (rad, image
plane, from +u towards +v) of the gripper across the mask's minor axis, ``region`` (A, B or
outside) of the pixel on the ground-truth amodal mask, and when the image has K and a valid
depth near the pixel: ``depth`` (m), ``point_camera`` (3,) m (OpenCV camera frame); with the
camera pose of a generated image also ``point_world`` (3,) m, ``yaw`` (rad) and ``width`` (m)
of the top grasp. ``error`` says why a part is missing (empty mask, no valid depth, no K).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import manifests
from amodal.code_record import code_record
from amodal.evaluation.detections import (
    VISIBLE_GT,
    Detections,
    DetectionsFile,
    VisibleSource,
    aligned,
    detected_sample,
    ground_truth,
    match,
)
from amodal.evaluation.predictor import Predictor, predict_masks, predictor_name, predictor_record
from amodal.grasp.points import GraspPointError, back_project, grasp_pixel, principal_axes, robust_depth, top_grasp
from amodal.grasp.regions import REGIONS, split_regions
from amodal.grasp.table import count_by_class, markdown
from manifests.progress import progress
from manifests.shard import sha256_file

NO_POINT = "none"
SURVEY_REGIONS = REGIONS + (NO_POINT,)
NOT_DETECTED = "not detected"


@dataclass
class Completed:
    """One image as a visible source saw it: its ``detections``, ``matched`` (K,) the
    ground-truth row each detection is matched to (-1: none), ``rows`` (N,) the detection matched
    to each ground-truth instance (-1: missed), ``amodal`` (K, H, W) the predictor's mask of each
    detection."""

    detections: Detections
    matched: np.ndarray
    rows: np.ndarray
    amodal: np.ndarray


def completed(sample: manifests.Sample, source: VisibleSource, predictor: Predictor) -> Completed:
    """``source``'s detections of ``sample``, matched to its instances and completed by
    ``predictor`` (called as with :func:`amodal.evaluation.detections.detected_sample`)."""
    detections = source(sample)
    matched = match(detections, sample)
    amodal = predict_masks(predictor, detected_sample(sample, detections, matched), detections.masks)
    return Completed(detections, matched, aligned(matched, len(sample)), amodal)


def source_settings(source: VisibleSource, name: str | None) -> dict:
    """What a report records of a visible source: its name, a detections file's sha256 and what
    it records of itself."""
    is_file = isinstance(source, DetectionsFile)
    if name is None and is_file:
        name = str(source.path)
    default = VISIBLE_GT if source is ground_truth else getattr(source, "__name__", type(source).__name__)
    return {"visible": name or default, "visible_sha256": sha256_file(Path(source.path)) if is_file else None,
            "visible_source": predictor_record(source)}


def visible_words(settings: dict) -> str:
    """A report title's words on its visible source: none for the ground truth's masks."""
    name = settings.get("visible", VISIBLE_GT)
    return "" if name == VISIBLE_GT else f" (fed the visible masks of {name})"


def point_record(sample: manifests.Sample, k: int, mask: np.ndarray | None, method: str) -> dict:
    """The grasp point of ``mask`` for instance ``k`` of ``sample`` (module docstring); None:
    no detection was matched to it."""
    record = {"key": sample.key, "instance_id": int(sample.instance_ids[k]), "category": sample.categories[k],
              "occluded_rate": float(sample.occluded_rate[k]), "region": NO_POINT, "error": None}
    if mask is None:
        return record | {"error": NOT_DETECTED}
    try:
        pixel = grasp_pixel(mask, method)
        axes = principal_axes(mask)
        record.update(pixel=[float(pixel[0]), float(pixel[1])],
                      closing_angle=float(math.atan2(axes.minor[1], axes.minor[0])))
        record["region"] = split_regions(sample.amodal_masks[k]).classify(pixel)
        if sample.K is None:
            raise GraspPointError("no camera intrinsics: no 3-D point")
        pose = (sample.meta.get("camera") or {}).get("world_from_camera")
        if pose is None:
            z = robust_depth(sample.depth, pixel)
            record.update(depth=z, point_camera=back_project(pixel, z, sample.K).tolist())
        else:
            grasp = top_grasp(mask, sample.depth, sample.K, np.asarray(pose), method=method)
            record.update(depth=grasp.depth, point_camera=grasp.point_camera.tolist(),
                          point_world=grasp.point_world.tolist(), yaw=grasp.yaw, width=grasp.width)
    except GraspPointError as exc:
        record["error"] = str(exc)
    return record


def survey(dataset: manifests.Dataset | str | Path, predictor: Predictor, *, split: str | None = None,
           method: str = "centroid", name: str | None = None, visible: VisibleSource = ground_truth,
           visible_name: str | None = None) -> dict:
    """Grasp points of the masks ``predictor`` gives for every instance of ``dataset`` (a Dataset,
    or a manifest path read at ``split``), fed the masks of ``visible`` (reported as
    ``visible_name``); the report (settings, with the ``code`` it ran on (:mod:`amodal.code_record`),
    per-class region table, points)."""
    records = []
    with manifests.opened(dataset, split) as ds:
        for i in progress(range(len(ds)), total=len(ds), desc="grasp points", unit="image"):
            sample = ds[i]
            seen = completed(sample, visible, predictor)
            records += [point_record(sample, k, None if d < 0 else seen.amodal[d], method)
                        for k, d in enumerate(seen.rows)]
    settings = {"manifest": str(ds.path), "split": ds.split, "point": method, "images": len(ds),
                "instances": len(records), "masks": name or predictor_name(predictor), "checkpoint": None,
                "checkpoint_sha256": None, **predictor_record(predictor), **source_settings(visible, visible_name),
                "code": code_record()}
    return {"settings": settings, "table": count_by_class(records, "region", SURVEY_REGIONS), "points": records}


def render_markdown(report: dict) -> str:
    """Where the grasp points fall on the ground-truth full masks, per class, as markdown."""
    st = report["settings"]
    title = (f"## Grasp points: {st['masks']} masks{visible_words(st)}, {st['point']} points, {st['instances']} "
             f"instances of {st['images']} images (split {st['split'] or 'all'}); region on the ground-truth "
             f"full mask")
    return f"{title}\n\n{markdown(report['table'], SURVEY_REGIONS, unit='instances')}"
