"""Small source trees of UOAIS-Sim, OSD-amodal and BOP, laid out as docs/SOURCES.md describes.

Fixtures: they stand in for the released datasets in tests and benchmarks (generated ellipse scenes).
Quirks reproduced: COCO RLE made with pycocotools, uint16 PNG depth (0.1 mm, mm, BOP depth_scale),
``images`` entries duplicated once per annotation, image ids from 0 and annotation ids from 1,
no zero padding in UOAIS-Sim names, 0/1 and 0/255 and 3-channel mask PNGs (one with only the red
channel set), an instance with an empty visible mask (OSD's ``test62_1``), occlusion files only
for occluded instances, missing depth pixels, and the BOP scene_camera / scene_gt /
scene_gt_info JSON with ``bbox_visib = [-1, -1, -1, -1]`` for an unseen object.
Each writer returns the ground truth per expected image key, for a caller to compare against.
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from manifests.codecs import encode_coco_rle


@dataclass
class Truth:
    """What one written image holds: colour, depth counts and their scale (m), masks, object ids."""

    rgb: np.ndarray
    counts: np.ndarray
    scale: float
    amodal: np.ndarray
    visible: np.ndarray
    ids: list[int] | None = None

    @property
    def depth(self) -> np.ndarray:
        """Depth in metres as the converters compute it."""
        return (self.counts.astype(np.float64) * self.scale).astype(np.float32)


def scene(rng: np.random.Generator, h: int, w: int, n: int, hide_first: bool = False) -> tuple:
    """Layered ellipses, back to front: (rgb uint8, depth metres float64, amodal, visible (N,H,W) bool).

    With ``hide_first`` the farthest object lies wholly behind the next one (empty visible mask).
    """
    yy, xx = np.mgrid[0:h, 0:w]
    rgb = np.empty((h, w, 3), dtype=np.float64)
    for c in range(3):
        rgb[..., c] = 90 + 60 * np.sin(xx / w * (2 + c) + c) + 40 * yy / h
    depth = 0.9 + 0.2 * yy / h
    amodal = np.zeros((n, h, w), dtype=bool)
    scale = min(h, w)
    for k in range(n):
        canvas = np.zeros((h, w), dtype=np.uint8)
        if hide_first and k == 1:
            cy, cx = h // 2, w // 2
            axes = (max(4, scale // 3), max(4, scale // 4))
        elif hide_first and k == 0:
            cy, cx = h // 2, w // 2
            axes = (max(2, scale // 10), max(2, scale // 12))
        else:
            cy, cx = int(rng.integers(0, h)), int(rng.integers(0, w))
            axes = (int(rng.integers(scale // 12 + 2, scale // 4 + 3)),
                    int(rng.integers(scale // 14 + 2, scale // 5 + 3)))
        cv2.ellipse(canvas, (cx, cy), axes, float(rng.uniform(0, 180)), 0, 360, 1, -1)
        amodal[k] = canvas > 0
        colour = rng.uniform(30, 230, size=3)
        shade = 0.8 + 0.2 * np.cos((xx - cx) / (axes[0] + 1))
        rgb[amodal[k]] = colour * shade[amodal[k], None]
        depth[amodal[k]] = 0.85 - 0.02 * k - 0.01 * shade[amodal[k]]
    visible = amodal.copy()
    for k in range(n - 1):
        visible[k] &= ~amodal[k + 1:].any(axis=0)
    rgb += rng.normal(0, 3, size=rgb.shape)
    depth[rng.random((h, w)) < 0.05] = 0
    depth[:, : max(1, w // 12)] = 0
    return np.clip(rgb, 0, 255).astype(np.uint8), depth, amodal, visible


def write_png(path: Path, image: np.ndarray) -> None:
    """Write ``image`` (RGB order when 3-channel) as a PNG, creating folders."""
    path.parent.mkdir(parents=True, exist_ok=True)
    if image.ndim == 3:
        image = np.ascontiguousarray(image[:, :, ::-1])
    if not cv2.imwrite(str(path), image):
        raise OSError(f"cannot write {path}")


def rle(mask: np.ndarray) -> dict:
    """Compressed COCO RLE of one mask, with string counts, as in the released JSON."""
    return encode_coco_rle(mask[None])[0]


def box(mask: np.ndarray) -> list[int]:
    """``[x, y, w, h]`` with ``w = x_max - x_min`` (UOAIS-Sim / bop_toolkit), zeros when empty."""
    ys, xs = np.nonzero(mask)
    if len(xs) == 0:
        return [0, 0, 0, 0]
    return [int(xs.min()), int(ys.min()), int(xs.max() - xs.min()), int(ys.max() - ys.min())]


def write_uoais_sim(root: Path, splits: dict[str, int] | None = None, size: tuple[int, int] = (64, 48),
                    instances: int = 4, seed: int = 0) -> dict[str, Truth]:
    """A UOAIS-Sim/ tree; the first train image has an instance with an empty visible mask."""
    splits = {"train": 3, "val": 2} if splits is None else splits
    rng = np.random.default_rng(seed)
    w, h = size
    truth = {}
    for split, count in splits.items():
        images, anns = [], []
        per_scene = {"bin": 0, "tabletop": 0}
        for image_id in range(count):
            scene_type = ("bin", "tabletop")[image_id % 2]
            k = per_scene[scene_type]
            per_scene[scene_type] += 1
            rgb, depth, amodal, visible = scene(rng, h, w, instances, hide_first=image_id == 0)
            counts = np.rint(depth / 1e-4).astype(np.uint16)
            entry = {"id": image_id, "file_name": f"{scene_type}/color/{k}.png",
                     "depth_file_name": f"{scene_type}/depth/{k}.png", "width": w, "height": h,
                     "license": 0, "date_captured": "", "coco_url": "", "flickr_url": ""}
            write_png(root / split / entry["file_name"], rgb)
            write_png(root / split / entry["depth_file_name"], counts)
            for a, v in zip(amodal, visible):
                occ = a & ~v
                anns.append({"id": len(anns) + 1, "image_id": image_id, "category_id": 1, "iscrowd": 0,
                             "segmentation": rle(a), "visible_mask": rle(v), "occluded_mask": rle(occ),
                             "occluded_rate": float(occ.sum() / a.sum()), "bbox": box(a),
                             "visible_bbox": box(v), "area": int(a.sum())})
                images.append(dict(entry))
            truth[f"{split}_{scene_type}_{k}"] = Truth(rgb, counts, 1e-4, amodal, visible)
        coco = {"info": {"description": "fixture"}, "licenses": [],
                "categories": [{"id": 1, "name": "object", "supercategory": "object"}],
                "images": images, "annotations": anns}
        path = root / "annotations" / f"coco_anns_uoais_sim_{split}.json"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(coco))
    return truth


def _mask_png(mask: np.ndarray, style: int) -> np.ndarray:
    """The four mask styles of OSD-amodal: 0/1, 0/255, 3-channel white, 3-channel red only."""
    m = mask.astype(np.uint8)
    if style == 0:
        return m
    if style == 1:
        return m * 255
    rgb = np.zeros(mask.shape + (3,), dtype=np.uint8)
    rgb[..., 0] = m * 255
    if style == 2:
        rgb[..., 1:] = m[..., None] * 255
    return rgb


def write_osd(root: Path, names: tuple[str, ...] = ("learn0", "learn1", "test3", "test62"),
              size: tuple[int, int] = (64, 48), instances: int = 4, seed: int = 1) -> dict[str, Truth]:
    """An OSD-0.2-depth/ tree with the amodal annotations; ``test62`` instance 1 has no visible pixel."""
    rng = np.random.default_rng(seed)
    w, h = size
    truth = {}
    for name in names:
        rgb, depth, amodal, visible = scene(rng, h, w, instances, hide_first=name == "test62")
        counts = np.rint(depth * 1000).astype(np.uint16)
        labels = np.zeros((h, w), dtype=np.uint8)
        for k, v in enumerate(visible):
            labels[v] = k + 1
        write_png(root / "image_color" / f"{name}.png", rgb)
        write_png(root / "disparity" / f"{name}.png", counts)
        write_png(root / "annotation" / f"{name}.png", labels)
        for k, (a, v) in enumerate(zip(amodal, visible)):
            write_png(root / "amodal_annotation" / f"{name}_{k + 1}.png", _mask_png(a, k % 4))
            if (a & ~v).any():
                write_png(root / "occlusion_annotation" / f"{name}_{k + 1}.png", _mask_png(a & ~v, (k + 1) % 4))
        truth[name] = Truth(rgb, counts, 1e-3, amodal, visible, list(range(1, instances + 1)))
    return truth


def write_bop(root: Path, split: str = "test", scenes: tuple[int, ...] = (1, 2), images: int = 2,
              size: tuple[int, int] = (64, 48), instances: int = 3, seed: int = 2) -> dict[str, Truth]:
    """A BOP split with mask/, mask_visib/ and the three scene JSONs; image ids step by 2."""
    rng = np.random.default_rng(seed)
    w, h = size
    truth = {}
    for scene_id in scenes:
        folder = root / split / f"{scene_id:06d}"
        camera, gt, gt_info = {}, {}, {}
        for im in range(0, 2 * images, 2):
            rgb, depth, amodal, visible = scene(rng, h, w, instances, hide_first=im == 0)
            counts = np.rint(depth * 1000 / 0.1).astype(np.uint16)
            write_png(folder / "rgb" / f"{im:06d}.png", rgb)
            write_png(folder / "depth" / f"{im:06d}.png", counts)
            obj_ids = [int(i) for i in rng.integers(1, 22, size=instances)]
            camera[str(im)] = {"cam_K": [500.0, 0.0, w / 2, 0.0, 500.0, h / 2, 0.0, 0.0, 1.0], "depth_scale": 0.1,
                               "cam_R_w2c": [1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0], "cam_t_w2c": [0.0, 0.0, 0.0]}
            gt[str(im)] = [{"obj_id": o, "cam_R_m2c": [1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0],
                            "cam_t_m2c": [10.0 * k, 0.0, 800.0]} for k, o in enumerate(obj_ids)]
            gt_info[str(im)] = []
            for k, (a, v) in enumerate(zip(amodal, visible)):
                write_png(folder / "mask" / f"{im:06d}_{k:06d}.png", a.astype(np.uint8) * 255)
                write_png(folder / "mask_visib" / f"{im:06d}_{k:06d}.png", v.astype(np.uint8) * 255)
                gt_info[str(im)].append({"bbox_obj": box(a), "bbox_visib": box(v) if v.any() else [-1, -1, -1, -1],
                                         "px_count_all": int(a.sum()), "px_count_valid": int(a.sum()),
                                         "px_count_visib": int(v.sum()), "visib_fract": float(v.sum() / a.sum())})
            truth[f"{split}_{scene_id:06d}_{im:06d}"] = Truth(rgb, counts, 0.1 * 1e-3, amodal, visible, obj_ids)
        for name, table in (("scene_camera", camera), ("scene_gt", gt), ("scene_gt_info", gt_info)):
            (folder / f"{name}.json").write_text(json.dumps(table, indent=2))
    return truth
