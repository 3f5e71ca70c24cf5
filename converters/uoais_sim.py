"""UOAIS-Sim (COCO-style JSON with RLE masks, colour and uint16 depth PNGs) -> unified samples.

Source (``UOAIS-Sim/``, see ``docs/SOURCES.md``)::

    annotations/coco_anns_uoais_sim_<split>.json     images[] (one entry per annotation, ids
                                                     from 0), annotations[] (ids from 1)
    <split>/<scene>/color/<k>.png, depth/<k>.png     paths read from file_name / depth_file_name

Per image: key ``<split>_<scene>_<stem>`` (e.g. ``train_bin_12``); manifest split = ``<split>``;
amodal masks = ``segmentation``, visible = ``visible_mask`` (compressed RLE, size [H, W]);
``occluded_rate``, ``bbox`` (amodal) and ``visible_bbox`` kept exactly as given; depth = uint16
count x ``depth_scale`` metres (default 1e-4, stored losslessly as uint16), 0 = invalid; K unknown
(None). ``meta``: ``source`` (colour path relative to the root), ``scene_type`` (bin/tabletop),
``image_id``, ``annotation_ids``, and ``counters``: how many instances' decoded masks disagree
with the given boxes, area or occluded rate (rate tolerance ``RATE_TOLERANCE``), with the
disagreeing annotation ids under ``meta["disagreements"]``. Nothing is corrected.
"""
from __future__ import annotations

import argparse
from dataclasses import asdict, dataclass
from pathlib import Path, PurePosixPath

import numpy as np
from pycocotools import mask as mask_utils

from converters.images import read_color, read_depth
from converters.job import Plan, fault_task
from converters.source_files import key_part, read_json
from manifests.codecs import coco_rle, counts_to_depth, decode_coco_rles
from manifests.errors import InputError
from manifests.sample import Sample

ANNOTATIONS = "annotations"
ANNOTATION_PREFIX = "coco_anns_uoais_sim_"
DEFAULT_DEPTH_SCALE = 1e-4
RATE_TOLERANCE = 1e-3
IMAGE_KEYS = ("id", "file_name", "depth_file_name", "width", "height")
ANN_KEYS = ("id", "category_id", "segmentation", "visible_mask", "occluded_rate", "bbox",
            "visible_bbox", "area")


@dataclass
class UoaisSimConfig:
    """Where the source is and how its depth counts map to metres."""

    root: str
    depth_scale: float = DEFAULT_DEPTH_SCALE


def annotation_file(split: str) -> str:
    """Path of a split's annotation JSON relative to the root."""
    return f"{ANNOTATIONS}/{ANNOTATION_PREFIX}{split}.json"


def add_options(parser: argparse.ArgumentParser) -> None:
    """``amodal convert uoais-sim``'s source and options."""
    parser.add_argument("src", help="the UOAIS-Sim/ root (holds annotations/, train/, val/)")
    parser.add_argument("--split", default="all",
                        help="train, val (any split with annotations/coco_anns_uoais_sim_<split>.json) "
                             "or all (default)")
    parser.add_argument("--depth-scale", type=float, default=DEFAULT_DEPTH_SCALE,
                        help="metres per depth count (default 1e-4: 0.1 mm, inferred for UOAIS-Sim); "
                             "use the value given to 'amodal export uoais-coco' for its trees")


def plan(root: str, options: argparse.Namespace) -> Plan:
    """The conversion of the UOAIS-Sim tree at ``root`` (options of :func:`add_options`)."""
    config = UoaisSimConfig(root, options.depth_scale)
    tasks = build_tasks(config, options.split)
    return Plan("uoais-sim", convert_image, config, tasks, {"config": {**asdict(config), "split": options.split}})


def find_splits(root: Path, split: str) -> list[str]:
    """``[split]``, or for ``"all"`` every split that has an annotation file, sorted."""
    if split != "all":
        return [split]
    names = sorted(p.stem[len(ANNOTATION_PREFIX):] for p in (root / ANNOTATIONS).glob(f"{ANNOTATION_PREFIX}*.json"))
    if not names:
        raise InputError(f"{root / ANNOTATIONS}: no {ANNOTATION_PREFIX}<split>.json files (is this UOAIS-Sim/?)")
    return names


def build_tasks(config: UoaisSimConfig, split: str = "all") -> list[dict]:
    """One task per distinct image of the chosen split(s), in split then image-id order."""
    root = Path(config.root)
    tasks = [t for name in find_splits(root, split) for t in split_tasks(root, name)]
    seen: dict[str, str] = {}
    for i, task in enumerate(tasks):
        if "key" in task:
            if task["key"] in seen:
                tasks[i] = fault_task(task["source"], f"{task['source']}: same image key {task['key']!r} "
                                                      f"as {seen[task['key']]}")
            else:
                seen[task["key"]] = task["source"]
    return tasks


def split_tasks(root: Path, split: str) -> list[dict]:
    """Tasks of one split: its JSON read once, images deduplicated by id, annotations grouped."""
    rel = annotation_file(split)
    try:
        data = read_json(root / rel)
        images, anns, names = _tables(root / rel, data)
    except InputError as exc:
        return [fault_task(rel, str(exc))]
    tasks: dict[int, dict] = {}
    for entry in images:
        image = {k: entry[k] for k in IMAGE_KEYS}
        source = f"{split}/{image['file_name']}"
        old = tasks.get(image["id"])
        if old is None:
            tasks[image["id"]] = {"split": split, "source": source, "key": image_key(split, image["file_name"]),
                                  "image": image, "anns": []}
        elif "fault" not in old and old["image"] != image:
            tasks[image["id"]] = fault_task(source, f"{root / rel}: image id {image['id']} is listed twice "
                                                    f"with different entries")
    orphans = []
    for ann in anns:
        task = tasks.get(ann.get("image_id"))
        if task is None:
            orphans.append(fault_task(f"{rel}: annotation {ann.get('id')}",
                                      f"{root / rel}: annotation {ann.get('id')} names image id "
                                      f"{ann.get('image_id')}, absent from images"))
        elif "fault" not in task:
            task["anns"].append({**{k: ann[k] for k in ANN_KEYS if k in ann},
                                 "category": names.get(ann.get("category_id"))})
    return [tasks[i] for i in sorted(tasks)] + orphans


def _tables(path: Path, data: object) -> tuple[list, list, dict]:
    if not isinstance(data, dict) or not all(isinstance(data.get(k), list) for k in ("images", "annotations")):
        raise InputError(f"{path}: not a COCO annotation file (needs 'images' and 'annotations' lists)")
    try:
        names = {c["id"]: str(c["name"]) for c in data.get("categories", [])}
        for entry in data["images"]:
            missing = [k for k in IMAGE_KEYS if k not in entry]
            if missing:
                raise InputError(f"{path}: an images entry lacks {', '.join(missing)}")
    except (TypeError, KeyError) as exc:
        raise InputError(f"{path}: malformed categories or images entry ({exc})") from None
    if not all(isinstance(a, dict) for a in data["annotations"]):
        raise InputError(f"{path}: annotations must be objects")
    return data["images"], data["annotations"], names


def image_key(split: str, file_name: str) -> str:
    """``<split>_<scene>_<stem>`` from a ``file_name`` such as ``bin/color/12.png``."""
    path = PurePosixPath(file_name)
    return key_part(f"{split}_{path.parts[0]}_{path.stem}" if len(path.parts) > 1 else f"{split}_{path.stem}")


def _numbers(ann: dict, name: str, n: int, where: str) -> np.ndarray:
    try:
        arr = np.asarray(ann[name], dtype=np.float64).reshape(-1)
    except KeyError:
        raise InputError(f"{where}: lacks {name!r}") from None
    except (TypeError, ValueError):
        raise InputError(f"{where}: {name} is not numeric") from None
    if arr.shape != (n,):
        raise InputError(f"{where}: {name} must hold {n} numbers, got {arr.size}")
    return arr


def convert_image(config: UoaisSimConfig, task: dict) -> Sample:
    """One UOAIS-Sim image and its annotations -> Sample (see the module docstring)."""
    root = Path(config.root)
    image, anns, split = task["image"], task["anns"], task["split"]
    h, w = int(image["height"]), int(image["width"])
    rgb = read_color(root / split / image["file_name"], (h, w))
    counts = read_depth(root / split / image["depth_file_name"], (h, w))
    ann_path = root / annotation_file(split)
    n = len(anns)
    rles: dict[str, list] = {"amodal": [], "visible": []}
    wheres: dict[str, list] = {"amodal": [], "visible": []}
    given = {"amodal_bbox": np.zeros((n, 4)), "visible_bbox": np.zeros((n, 4)), "occluded_rate": np.zeros(n),
             "area": np.zeros(n)}
    for k, ann in enumerate(anns):
        where = f"{ann_path}: annotation {ann.get('id')}"
        if ann["category"] is None:
            raise InputError(f"{where}: category_id {ann.get('category_id')} is not in categories")
        for name, field in (("amodal", "segmentation"), ("visible", "visible_mask")):
            if field not in ann:
                raise InputError(f"{where}: lacks {field!r}")
            wheres[name].append(f"{where} {field}")
            rles[name].append(coco_rle(ann[field], h, w, wheres[name][-1]))
        given["amodal_bbox"][k] = _numbers(ann, "bbox", 4, where)
        given["visible_bbox"][k] = _numbers(ann, "visible_bbox", 4, where)
        given["occluded_rate"][k] = _numbers(ann, "occluded_rate", 1, where)[0]
        given["area"][k] = _numbers(ann, "area", 1, where)[0]
    masks = decode_coco_rles(rles["amodal"] + rles["visible"], h, w, wheres["amodal"] + wheres["visible"])
    ann_ids = [ann.get("id") for ann in anns]
    decoded = rle_stats(rles["amodal"], rles["visible"])
    counters, disagreements = _disagreements(given, decoded, ann_ids)
    meta = {"source": task["source"], "scene_type": PurePosixPath(image["file_name"]).parts[0],
            "image_id": image["id"], "annotation_ids": ann_ids, "counters": counters}
    if disagreements:
        meta["disagreements"] = disagreements
    return Sample(rgb=rgb, depth=counts_to_depth(counts, config.depth_scale), depth_scale=config.depth_scale,
                  visible_masks=masks[n:], amodal_masks=masks[:n],
                  categories=[a["category"] for a in anns], occluded_rate=given["occluded_rate"],
                  visible_boxes=given["visible_bbox"], amodal_boxes=given["amodal_bbox"],
                  visible_areas=decoded["visible_area"], amodal_areas=decoded["amodal_area"], meta=meta,
                  key=task["key"])


def rle_stats(amodal: list[dict], visible: list[dict]) -> dict[str, np.ndarray]:
    """Areas, boxes and occluded rates of the masks, computed on their RLE (no full-image passes).

    Same definitions as ``manifests.sample``: boxes ``[x, y, x_max - x_min, y_max - y_min]`` (zeros
    when empty), rate = |amodal & ~visible| / |amodal| (0 when the amodal mask is empty).
    """
    if not amodal:
        return {"amodal_area": np.zeros(0, np.int64), "visible_area": np.zeros(0, np.int64),
                "amodal_bbox": np.zeros((0, 4)), "visible_bbox": np.zeros((0, 4)), "occluded_rate": np.zeros(0)}
    area = {"amodal": mask_utils.area(amodal).astype(np.int64), "visible": mask_utils.area(visible).astype(np.int64)}
    both = np.array([mask_utils.area(mask_utils.merge([a, v], intersect=True)) for a, v in zip(amodal, visible)])
    stats = {"amodal_area": area["amodal"], "visible_area": area["visible"],
             "occluded_rate": np.where(area["amodal"] > 0, (area["amodal"] - both) / np.maximum(area["amodal"], 1),
                                       0.0)}
    for name, rles in (("amodal", amodal), ("visible", visible)):
        boxes = mask_utils.toBbox(rles).astype(np.float64)
        boxes[area[name] > 0, 2:] -= 1  # pycocotools counts pixels: w = x_max - x_min + 1
        stats[f"{name}_bbox"] = boxes
    return stats


def _disagreements(given: dict, decoded: dict, ids: list) -> tuple[dict, dict]:
    """Per check, the count (counters) and annotation ids (disagreements) where masks and source differ."""
    bad = {
        "amodal_bbox": np.any(given["amodal_bbox"] != decoded["amodal_bbox"], axis=1),
        "visible_bbox": np.any(given["visible_bbox"] != decoded["visible_bbox"], axis=1),
        "area": given["area"] != decoded["amodal_area"],
        "occluded_rate": np.abs(given["occluded_rate"] - decoded["occluded_rate"]) > RATE_TOLERANCE,
    }
    counters = {f"{name}_disagreements": int(flags.sum()) for name, flags in bad.items()}
    listed = {name: [ids[k] for k in np.flatnonzero(flags)] for name, flags in bad.items() if flags.any()}
    return counters, listed
