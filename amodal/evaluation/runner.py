"""Evaluate a predictor on a manifest split with both published protocols (docs/METRICS.md).

The predictor (:mod:`amodal.evaluation.predictor`) is called once per image with the visible masks of a
visible source (:mod:`amodal.evaluation.detections`): the ground truth's (row k = instance k), a
detections file's or a segmenter's, and returns their amodal masks. Detections are matched to the
ground-truth instances (Hungarian on visible IoU): a missed instance scores IoU 0 in the
per-instance protocol, a false detection counts against precision in the per-image one.

Report (a JSON-ready dict; every score in percent, ``null`` where nothing was there to average):

- ``settings``: manifest (path, sha256, dataset name), split, method name, what the predictor
  records of itself (checkpoint and its sha256, crop box, device; ``null`` for a baseline),
  visible source (and the file's sha256, or what the segmenter records of itself), image/instance
  counts, ``invisible_gt`` (the ground-truth hidden parts: the source's own occlusion masks where
  it has them, as OSD-amodal, else amodal minus visible) and ``invisible_from`` (how predicted
  hidden parts are made), ``code`` (the code the evaluation ran on: :mod:`amodal.code_record`);
  ``detections``: detected masks, matched, missed instances, false detections;
- ``instance``: mIoU full / occ over all instances (C2F-Seg / LAC-Net); ``by_occlusion``: the
  same per ground-truth occluded-rate bucket (0-25, 25-50, 50-75, 75-100 %); ``by_class``: per
  category name; ``by_pool``: per object-instance pool, ``seen`` and ``unseen`` (instances the
  generator drew from meshes held out of training scenes), only where both occur, else null;
- ``scene``: mean over images of the UOAIS-Net scene metrics (overlap / boundary P, R, F, F@.75,
  mIoU) for ``amodal`` masks, ``invisible`` masks and the ``visible`` input itself, and
  ``occlusion``: the dataset-level occlusion classification (P, R, F, ACC);
- ``per_instance``: one row per instance, by image then instance id (image ``key``,
  ``instance_id``, ``category``, ``occluded_rate`` as a fraction, ``iou_full`` and ``iou_occ`` in
  percent, ``iou_occ`` ``null`` when no part of the instance is hidden, ``pool``), for tools that show
  single instances (``amodal browse``).
"""
from __future__ import annotations

import logging
import math
from collections.abc import Iterator
from pathlib import Path

import numpy as np

import manifests
from amodal.code_record import code_record
from amodal.evaluation import mask_stack, metrics
from amodal.evaluation.detections import (
    VISIBLE_GT,
    DetectionsFile,
    VisibleSource,
    aligned,
    detected_sample,
    ground_truth,
    match,
)
from amodal.evaluation.predictor import Predictor, predict_masks, predictor_name, predictor_record
from converters.rgbd_folder import AMODAL_UNKNOWN
from manifests.errors import InputError
from manifests.manifest import bucket_index, bucket_names
from manifests.progress import progress
from manifests.shard import sha256_file

log = logging.getLogger(__name__)

OWN_OCCLUSION = "the source's occlusion masks"
DERIVED_OCCLUSION = "amodal minus visible"
# predictors return amodal masks only, so a model's own visible output (LAC-Net has a visible head)
# does not reach the evaluation: every method's hidden part is taken against the fed visible mask
INVISIBLE_FROM = "amodal minus the fed visible mask"
SCENE_KEYS = ("overlap_p", "overlap_r", "overlap_f", "boundary_p", "boundary_r", "boundary_f",
              "f75", "miou")


def scene_scores(pred: mask_stack.Stack, gt: mask_stack.Stack) -> tuple[dict, list]:
    """match_prf plus the scene mIoU of one image, and the assignment."""
    scores = metrics.match_prf(pred, gt)
    assignment = scores.pop("assignment")
    return {**scores, "miou": metrics.scene_miou(pred, gt, assignment)}, assignment


def score_image(sample: manifests.Sample, visible_in: np.ndarray, amodal: np.ndarray,
                matched: np.ndarray) -> dict:
    """Every metric of one image: per-instance IoUs and the scene-protocol scores of the K fed
    visible masks and their K predicted amodal masks, ``matched`` giving each one's ground-truth
    row (-1: a false detection).

    The scene protocol leaves out empty masks (no instance) on both sides.
    """
    where = f"image {sample.key!r}"
    gt = mask_stack.Stack(f"{where}: ground-truth amodal masks", sample.amodal_masks)
    pred = mask_stack.Stack(f"{where}: predicted amodal masks", amodal, gt.shape)
    fed = mask_stack.Stack(f"{where}: visible input", visible_in, gt.shape)
    gt_visible = mask_stack.Stack(f"{where}: ground-truth visible masks", sample.visible_masks, gt.shape)
    rows = aligned(matched, len(gt))
    hit = rows >= 0
    pred_rows, fed_rows = (np.zeros(gt.masks.shape, dtype=bool) for _ in range(2))
    pred_rows[hit], fed_rows[hit] = pred.masks[rows[hit]], fed.masks[rows[hit]]
    instance = metrics.instance_miou(pred_rows, gt, fed_rows)
    keep_p, keep_g = pred.areas > 0, gt.areas > 0
    pred, gt, gt_cls = pred.take(keep_p), gt.take(keep_g), sample.occluded[keep_g]
    amodal_scores, assignment = scene_scores(pred, gt)
    pred_occ, pred_cls = metrics.predicted_occlusion(pred, fed.take(keep_p))
    hidden = gt.masks & ~gt_visible.masks[keep_g] if sample.occlusion_masks is None \
        else sample.occlusion_masks[keep_g]
    gt_occ = mask_stack.Stack(f"{where}: ground-truth occluded parts", hidden,
                              bounds=None if sample.occlusion_masks is not None else gt.extents)
    counts = {"detected": len(fed), "matched": int(hit.sum()), "missed": int((~hit).sum()),
              "false": int((matched < 0).sum())}
    return {"instance": instance, "amodal": amodal_scores, "source_occlusion": sample.occlusion_masks is not None,
            "invisible": metrics.invisible_prf(pred_occ, pred_cls, gt_occ, gt_cls, assignment),
            "visible": scene_scores(fed.take(fed.areas > 0), gt_visible.take(gt_visible.areas > 0))[0],
            "occlusion": metrics.occlusion_counts(pred_cls, gt_cls, assignment), "detections": counts}


def percent(value: float) -> float | None:
    """A fraction as percent; None for NaN (nothing to average)."""
    return None if math.isnan(value) else float(100.0 * value)


def instance_summary(iou_full: np.ndarray, iou_occ: np.ndarray, has_occ: np.ndarray) -> dict:
    """mIoU full / occ (percent) of a set of instances, with their counts."""
    return {"instances": len(iou_full), "occluded_instances": int(has_occ.sum()),
            "miou_full": percent(iou_full.mean()) if len(iou_full) else None,
            "miou_occ": percent(iou_occ[has_occ].mean()) if has_occ.any() else None}


def instance_pools(sample: manifests.Sample) -> list[str | None]:
    """Each instance's object-instance pool (``seen`` / ``unseen``) as its generator recorded it
    (``instance_pool`` of the scene object), None where it is not recorded."""
    objects = sample.meta.get("scene", {}).get("objects", [])
    index = sample.meta.get("instance_objects", [])
    return [objects[int(index[k])].get("instance_pool") if k < len(index) and int(index[k]) < len(objects)
            else None for k in range(len(sample))]


def instance_rows(sample: manifests.Sample, instance: dict) -> list[dict]:
    """The ``per_instance`` rows of one image from its :func:`metrics.instance_miou` arrays, by
    instance id (so the order the instances are stored in changes nothing)."""
    rows = [{"key": sample.key, "instance_id": int(i), "category": c, "occluded_rate": float(r),
             "iou_full": percent(full), "iou_occ": percent(occ) if has else None, "pool": pool}
            for i, c, r, full, occ, has, pool in zip(sample.instance_ids, sample.categories, sample.occluded_rate,
                                                     instance["iou_full"], instance["iou_occ"], instance["has_occ"],
                                                     instance_pools(sample))]
    return sorted(rows, key=lambda row: row["instance_id"])


def run_images(ds: manifests.Dataset, predictor: Predictor,
               source: VisibleSource) -> Iterator[tuple[manifests.Sample, dict]]:
    """Yield (sample, its scores) for each image: the source's detections matched to the
    ground truth, fed to the predictor."""
    for index in progress(range(len(ds)), total=len(ds), desc="eval", unit="img"):
        sample = ds[index]
        if sample.meta.get("amodal") == AMODAL_UNKNOWN:
            raise InputError(f"{ds.path}: image {sample.key} has no amodal ground truth (meta amodal = "
                             f"{AMODAL_UNKNOWN!r}); 'amodal occlude' makes a dataset whose hidden parts are known")
        detections = source(sample)
        matched = match(detections, sample)
        amodal = predict_masks(predictor, detected_sample(sample, detections, matched), detections.masks)
        yield sample, score_image(sample, detections.masks, amodal, matched)


def pooled(per_image: list[dict], key: str, dtype: type) -> np.ndarray:
    """One per-instance array of :func:`metrics.instance_miou` concatenated over all images."""
    return np.concatenate([s["instance"][key] for s in per_image] + [np.zeros(0, dtype=dtype)])


def breakdown(groups: np.ndarray, names: list[str], iou_full: np.ndarray, iou_occ: np.ndarray,
              has_occ: np.ndarray) -> dict:
    """:func:`instance_summary` of the instances of each group name (``groups``: one per instance)."""
    return {name: instance_summary(iou_full[groups == name], iou_occ[groups == name],
                                   has_occ[groups == name]) for name in names}


def summarise(per_image: list[dict], rates: np.ndarray, categories: list[str], pools: list[str | None]) -> dict:
    """Dataset-level report sections from the per-image scores, instance rates, categories and
    object-instance pools (``by_pool`` only where seen and unseen instances both occur)."""
    ious = pooled(per_image, "iou_full", float), pooled(per_image, "iou_occ", float), \
        pooled(per_image, "has_occ", bool)
    buckets = np.asarray(bucket_names())[bucket_index(rates)]
    counts = {k: sum(s["occlusion"][k] for s in per_image)
              for k in ("correct", "assigned", "predictions", "ground_truth")}
    scene = {part: {k: percent(float(np.mean([s[part][k] for s in per_image]))) if per_image else None
                    for k in SCENE_KEYS}
             for part in ("amodal", "invisible", "visible")}
    scene["occlusion"] = {**{k: percent(v) for k, v in metrics.occlusion_classification(counts).items()},
                          **counts}
    return {"instance": instance_summary(*ious),
            "by_occlusion": breakdown(buckets, bucket_names(), *ious),
            "by_class": breakdown(np.asarray(categories, dtype=object), sorted(set(categories)), *ious),
            "by_pool": breakdown(np.asarray(pools, dtype=object), ["seen", "unseen"], *ious)
            if {"seen", "unseen"} <= set(pools) else None,
            "scene": scene}


def invisible_gt(per_image: list[dict]) -> str:
    """Which ground-truth hidden parts the invisible scores used: the source's own annotated
    occlusion masks (OSD-amodal), amodal minus visible, or a mix of both over the images."""
    own = {s["source_occlusion"] for s in per_image}
    return {frozenset({True}): OWN_OCCLUSION, frozenset({False}): DERIVED_OCCLUSION}.get(
        frozenset(own), "mixed" if own else DERIVED_OCCLUSION)


def open_source(visible: str | Path | VisibleSource) -> tuple[VisibleSource, str, DetectionsFile | None]:
    """The visible source ``visible`` names ("gt", a detections file, or a source itself), its
    name for the report, and the file to close afterwards (None when not opened here)."""
    if isinstance(visible, DetectionsFile):
        return visible, str(visible.path), visible
    if callable(visible):
        return visible, getattr(visible, "__name__", type(visible).__name__), None
    if str(visible) == VISIBLE_GT:
        return ground_truth, VISIBLE_GT, None
    file = DetectionsFile(visible)
    return file, str(visible), file


def evaluate(dataset: manifests.Dataset | str | Path, predictor: Predictor, *,
             visible: str | Path | VisibleSource = VISIBLE_GT, split: str | None = None,
             name: str | None = None, visible_name: str | None = None) -> dict:
    """Evaluate ``predictor`` on ``dataset`` (a Dataset, or a manifest path read at ``split``),
    fed the visible masks of ``visible``: ``"gt"`` (the ground truth's), a detections file, or a
    visible source (:mod:`amodal.evaluation.detections`, reported as ``visible_name``); returns the report
    (module docstring), naming the method ``name`` (default: the predictor's own name)."""
    source, source_name, opened_file = open_source(visible)
    per_image, rates, categories, rows, pools = [], [np.zeros(0)], [], [], []
    try:
        with manifests.opened(dataset, split) as ds:
            for sample, scores in run_images(ds, predictor, source):
                per_image.append(scores)
                rows.extend(instance_rows(sample, scores["instance"]))
                rates.append(sample.occluded_rate)
                categories.extend(sample.categories)
                pools.extend(instance_pools(sample))
    finally:
        if opened_file is not None:
            opened_file.close()
    detections = {k: sum(s["detections"][k] for s in per_image) for k in ("detected", "matched", "missed", "false")}
    settings = {
        "manifest": str(ds.path), "manifest_sha256": sha256_file(ds.path),
        "dataset": ds.manifest.get("name"), "split": ds.split, "method": name or predictor_name(predictor),
        "checkpoint": None, "checkpoint_sha256": None, "crop_box": None, "device": None,
        **predictor_record(predictor), "visible": visible_name or source_name,
        "visible_sha256": None if opened_file is None else sha256_file(opened_file.path),
        "visible_source": predictor_record(source), "invisible_gt": invisible_gt(per_image),
        "invisible_from": INVISIBLE_FROM,
        "images": len(per_image), "instances": len(categories), "code": code_record(),
    }
    log.info("evaluated %d images, %d instances", len(per_image), len(categories))
    return {"settings": settings, "detections": detections,
            **summarise(per_image, np.concatenate(rates), categories, pools), "per_instance": rows}
