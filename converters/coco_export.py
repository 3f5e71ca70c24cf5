"""Export any dataset as standard COCO instance segmentation, with the amodal masks alongside.

The tree written under ``out``, which COCO readers (pycocotools' ``COCO`` and ``COCOeval``,
detectron2's ``register_coco_instances``, mmdetection's ``CocoDataset``) take as it is::

    annotations/instances_<split>.json   one COCO instance JSON per split
    images/<split>/<key>.png             8-bit colour image of each sample (image root of the split)

Splits: one file per manifest split; keys in no split go to split ``unsplit``, and a dataset
without any split is written as the one split ``all``. Depth and intrinsics are not exported
(``amodal export uoais-coco`` writes depth).

JSON (``info``, ``licenses``, ``images``, ``categories``, ``annotations``):

- ``images``: one entry per image: ``id``, ``file_name`` (``<key>.png``, relative to
  ``images/<split>/``), ``width``, ``height`` and ``source_key`` (the dataset's image key).
  Image ids run from 1 over the whole export, split after split, so they are unique across all
  the split files (the results of a detector on any of them name their image unambiguously).
- ``categories``: one per class name of the whole dataset (the samples' ``categories``; a
  dataset without instances gets the one class ``object``), in name order, ids from 1, the same
  in every split file, so a detector trained on one split scores on another.
- ``annotations``: one per instance, ids from 1 over the whole export:

  ``segmentation``          the VISIBLE mask, compressed COCO RLE (``counts`` a str, ``size`` [H, W])
  ``area``                  visible pixel count
  ``bbox``                  ``pycocotools.mask.toBbox`` of ``segmentation``: float ``[x, y, w, h]``
                            in pixels, ``w`` = pixel columns covered (x_max - x_min + 1)
  ``iscrowd``               0; 1 (with ``ignore`` 1) for an instance with nothing visible, see below
  ``amodal_segmentation``   the amodal (full-extent) mask, compressed RLE
  ``amodal_area``, ``amodal_bbox``   as ``area`` and ``bbox``, of the amodal mask
  ``occluded_mask``         amodal and not visible, compressed RLE
  ``occluded_rate``         the dataset's occluded rate, |amodal & ~visible| / |amodal| (0..1)
  ``instance_id``           the dataset's instance id (unique within an image)

Instances with an empty visible mask (fully hidden) are kept, for their amodal masks, with
``area`` 0, ``bbox`` ``[0, 0, 0, 0]``, ``iscrowd`` 1 and ``ignore`` 1: ``COCOeval`` never asks a
detector to find a crowd annotation (it takes ``iscrowd`` as its ignore flag), detectron2 leaves
crowd annotations out of training targets and mmdetection skips ``ignore`` ones.

What differs from the UOAIS-Sim layout (``converters.uoais_export``): there ``segmentation`` is the
amodal mask and the visible one is ``visible_mask``, boxes are ``w = x_max - x_min``, there is one
class ``object``, image ids restart at 0 per split and ``images`` repeats an image once per
annotation; here every field means what standard COCO means by it, and the amodal ones are extra.
That export builds on this module's pieces: the images grouped by split (:func:`dataset_splits`,
``unsplit`` for keys in no split) and the colour PNGs (:func:`colour_bgr`, :func:`png_bytes`).
"""
from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from pycocotools import mask as mask_utils

from converters.source_files import key_part
from manifests import atomic
from manifests.codecs import encode_coco_rle
from manifests.dataset import Dataset, load
from manifests.errors import InputError
from manifests.progress import progress
from manifests.sample import Sample

log = logging.getLogger(__name__)

UNSPLIT = "unsplit"
NO_SPLITS = "all"
DEFAULT_CATEGORY = "object"


@dataclass
class Exported:
    """What :func:`export` wrote: images per split, instances in all, the class names."""

    images: dict[str, int]
    instances: int
    categories: list[str]


def dataset_splits(ds: Dataset) -> list[tuple[str, list[str]]]:
    """``(split, keys)`` per manifest split, then the keys in no split under ``unsplit``."""
    groups = [(name, list(keys)) for name, keys in ds.manifest["splits"].items()]
    listed = {key for _, keys in groups for key in keys}
    rest = [key for key in ds.keys if key not in listed]
    return groups + ([(UNSPLIT, rest)] if rest else [])


def colour_bgr(sample: Sample) -> np.ndarray:
    """The sample's colour image in OpenCV's channel order, for writing."""
    return np.ascontiguousarray(sample.rgb[:, :, ::-1])


def png_bytes(image: np.ndarray) -> bytes:
    """``image`` (OpenCV channel order) encoded as PNG; InputError when it cannot be."""
    ok, buf = cv2.imencode(".png", image)
    if not ok:
        raise InputError(f"cannot encode a {image.shape} {image.dtype} image as PNG")
    return buf.tobytes()


def annotation_file(split: str) -> str:
    """The JSON of ``split``, relative to the export folder."""
    return f"annotations/instances_{split}.json"


def image_folder(split: str) -> str:
    """The image root of ``split`` (what ``file_name`` is relative to), relative to the export folder."""
    return f"images/{split}"


def split_groups(ds: Dataset) -> list[tuple[str, list[str]]]:
    """``(folder name, keys)`` per split (module docstring); InputError if two names clash."""
    groups = dataset_splits(ds)
    if not ds.manifest["splits"] and groups:
        groups = [(NO_SPLITS, groups[0][1])]
    named = [(key_part(name), keys) for name, keys in groups]
    folders = [name for name, _ in named]
    clash = sorted({name for name in folders if folders.count(name) > 1})
    if clash:
        raise InputError(f"{ds.path}: splits {', '.join(name for name, _ in groups)} give the file name(s) "
                         f"{', '.join(clash)} twice (images in no split are written as {UNSPLIT!r})")
    return named


def instance_annotations(sample: Sample, image_id: int, first_id: int) -> list[dict]:
    """The sample's annotations (module docstring), ``category_id`` still to fill in from ``category``."""
    if not len(sample):
        return []
    visible, amodal = encode_coco_rle(sample.visible_masks), encode_coco_rle(sample.amodal_masks)
    occluded = encode_coco_rle(sample.amodal_masks & ~sample.visible_masks)
    areas, boxes = mask_utils.area(visible), mask_utils.toBbox(visible)
    amodal_areas, amodal_boxes = mask_utils.area(amodal), mask_utils.toBbox(amodal)
    anns = []
    for k in range(len(sample)):
        hidden = int(areas[k]) == 0
        ann = {"id": first_id + k, "image_id": image_id, "category": sample.categories[k],
               "segmentation": visible[k], "area": int(areas[k]), "bbox": boxes[k].tolist(),
               "iscrowd": int(hidden), "amodal_segmentation": amodal[k],
               "amodal_area": int(amodal_areas[k]), "amodal_bbox": amodal_boxes[k].tolist(),
               "occluded_mask": occluded[k], "occluded_rate": float(sample.occluded_rate[k]),
               "instance_id": int(sample.instance_ids[k])}
        if hidden:
            ann["ignore"] = 1
        anns.append(ann)
    return anns


def image_entry(sample: Sample, image_id: int) -> dict:
    """The ``images`` entry of a sample."""
    return {"id": image_id, "file_name": f"{sample.key}.png", "width": sample.width, "height": sample.height,
            "source_key": sample.key}


def category_table(anns: list[dict]) -> list[dict]:
    """The ``categories`` of the export: every class name in ``anns`` in name order, ids from 1."""
    names = sorted({ann["category"] for ann in anns}) or [DEFAULT_CATEGORY]
    return [{"id": i, "name": name, "supercategory": DEFAULT_CATEGORY} for i, name in enumerate(names, start=1)]


def name_categories(anns: list[dict], categories: list[dict]) -> list[dict]:
    """``anns`` with each ``category`` name replaced by its ``category_id``."""
    ids = {c["name"]: c["id"] for c in categories}
    return [{**{k: v for k, v in ann.items() if k != "category"}, "category_id": ids[ann["category"]]}
            for ann in anns]


def export(manifest: str | Path, out: str | Path, *, show_progress: bool | None = None) -> Exported:
    """Write the COCO tree of ``manifest`` (module docstring) under ``out``."""
    out = Path(out)
    ds = load(manifest)
    tables: list[tuple[str, list[dict], list[dict]]] = []
    try:
        groups = split_groups(ds)
        bar = progress(None, total=sum(len(keys) for _, keys in groups), desc="export coco", unit="image",
                       enabled=show_progress)
        try:
            image_id, ann_id = 1, 1
            for split, keys in groups:
                images, anns = [], []
                for key in keys:
                    sample = ds.get(key)
                    atomic.write_bytes(out / image_folder(split) / f"{sample.key}.png", png_bytes(colour_bgr(sample)))
                    images.append(image_entry(sample, image_id))
                    anns.extend(instance_annotations(sample, image_id, ann_id))
                    image_id, ann_id = image_id + 1, ann_id + len(sample)
                    bar.update(1)
                tables.append((split, images, anns))
        finally:
            bar.close()
    finally:
        ds.close()
    categories = category_table([ann for _, _, anns in tables for ann in anns])
    for split, images, anns in tables:
        coco = {"info": {"description": f"{ds.manifest['name']} exported by amodal export coco"},
                "licenses": [], "images": images, "categories": categories,
                "annotations": name_categories(anns, categories)}
        atomic.write_json(out / annotation_file(split), coco)
        log.info("%s: %d images, %d instances", split, len(images), len(anns))
    return Exported({split: len(images) for split, images, _ in tables},
                    sum(len(anns) for _, _, anns in tables), [c["name"] for c in categories])
