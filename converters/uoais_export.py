"""Export any manifest as a UOAIS-Sim-style tree, so UOAIS-Net, C2F-Seg and LAC-Net train on it unchanged.

Tree written under ``out``::

    annotations/coco_anns_uoais_sim_<split>.json   COCO-style, as UOAIS-Sim (see docs/SOURCES.md)
    <split>/<scene>/color/<id>.png                 8-bit RGB
    <split>/<scene>/depth/<id>.png                 uint16 counts = round(metres / depth_scale)

One JSON per manifest split (images in no split go to split ``unsplit``, grouped as the standard
COCO export groups them, ``converters.coco_export``, which also encodes the PNGs); ``<scene>`` is
``meta["scene_type"]`` when the sample has one (bin / tabletop for UOAIS-Sim data), else ``scene``.
As in UOAIS-Sim, image ids start at 0 and annotation ids at 1, and ``images`` holds one entry
per annotation, in annotation order (images without instances follow, one entry each); the class
is ``object`` (id 1) with the manifest's class kept as ``source_category``. ``segmentation`` is
the amodal mask, ``visible_mask`` the visible one and ``occluded_mask`` amodal minus visible, as
compressed RLE; ``occluded_rate`` and both boxes are the manifest's.

Round trip: ``amodal convert uoais-sim OUT --depth-scale S`` (S as used here, default 1e-4 m)
gives back bit-identical RGB and masks, the same boxes and occluded rates, and depth within the
PNG quantisation: at most S / 2 off (0.05 mm at the default), and bit-identical when the
manifest's depth was uint16 at scale S (UOAIS-Sim data). Depth beyond 65535 counts is an error.
"""
from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

from converters.coco_export import colour_bgr, dataset_splits, png_bytes
from converters.source_files import key_part
from converters.uoais_sim import DEFAULT_DEPTH_SCALE, annotation_file
from manifests import atomic
from manifests.codecs import encode_coco_rle
from manifests.dataset import load
from manifests.errors import ConfigError, InputError
from manifests.progress import progress
from manifests.sample import Sample

log = logging.getLogger(__name__)

DEFAULT_SCENE = "scene"
CATEGORY = {"id": 1, "name": "object", "supercategory": "object"}


def depth_png(sample: Sample, scale: float) -> np.ndarray:
    """(H, W) uint16 counts of the sample's depth at ``scale`` metres per count."""
    counts = np.rint(sample.depth.astype(np.float64) / scale)
    if not np.isfinite(counts).all() or counts.min(initial=0) < 0 or counts.max(initial=0) > 65535:
        raise InputError(f"image {sample.key}: depth {float(np.nanmax(sample.depth)):.4g} m does not fit "
                         f"uint16 at {scale:g} m per count (or is negative / not finite); "
                         f"use a larger --depth-scale")
    return counts.astype(np.uint16)


def export_image(out: Path, split: str, image_id: int, sample: Sample, depth_scale: float,
                 first_ann_id: int) -> tuple[dict, list[dict]]:
    """Write one sample's colour and depth PNGs; returns its ``images`` entry and annotations."""
    scene = key_part(str(sample.meta.get("scene_type", DEFAULT_SCENE)))
    entry = {"id": image_id, "file_name": f"{scene}/color/{image_id}.png",
             "depth_file_name": f"{scene}/depth/{image_id}.png", "width": sample.width,
             "height": sample.height, "source_key": sample.key}
    atomic.write_bytes(out / split / entry["file_name"], png_bytes(colour_bgr(sample)))
    atomic.write_bytes(out / split / entry["depth_file_name"], png_bytes(depth_png(sample, depth_scale)))
    amodal, visible = sample.amodal_masks, sample.visible_masks
    rles = zip(encode_coco_rle(amodal), encode_coco_rle(visible), encode_coco_rle(amodal & ~visible))
    anns = [{"id": first_ann_id + k, "image_id": image_id, "category_id": CATEGORY["id"],
             "source_category": sample.categories[k], "segmentation": seg, "visible_mask": vis,
             "occluded_mask": occ, "occluded_rate": float(sample.occluded_rate[k]),
             "bbox": sample.amodal_boxes[k].tolist(), "visible_bbox": sample.visible_boxes[k].tolist(),
             "area": int(sample.amodal_areas[k]), "iscrowd": 0}
            for k, (seg, vis, occ) in enumerate(rles)]
    return entry, anns


def export(manifest: str | Path, out: str | Path, *, depth_scale: float = DEFAULT_DEPTH_SCALE,
           show_progress: bool | None = None) -> dict[str, int]:
    """Write the UOAIS-Sim-style tree of ``manifest`` under ``out``; returns images per split."""
    if not depth_scale > 0:
        raise ConfigError("depth_scale", depth_scale, "need > 0")
    out = Path(out)
    ds = load(manifest)
    groups = dataset_splits(ds)
    bar = progress(None, total=sum(len(keys) for _, keys in groups), desc="export uoais-coco",
                   unit="image", enabled=show_progress)
    try:
        for split, keys in groups:
            folder = key_part(split)
            per_ann, empty, anns = [], [], []
            for image_id, key in enumerate(keys):
                entry, image_anns = export_image(out, folder, image_id, ds.get(key), depth_scale, len(anns) + 1)
                per_ann.extend([entry] * len(image_anns))
                if not image_anns:
                    empty.append(entry)
                anns.extend(image_anns)
                bar.update(1)
            coco = {"info": {"description": f"{ds.manifest['name']} exported by amodal export uoais-coco",
                             "depth_scale_m": depth_scale},
                    "licenses": [], "categories": [CATEGORY], "images": per_ann + empty, "annotations": anns}
            atomic.write_json(out / annotation_file(folder), coco)
            log.info("%s: %d images, %d instances", split, len(keys), len(anns))
    finally:
        bar.close()
        ds.close()
    return {split: len(keys) for split, keys in groups}
