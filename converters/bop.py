"""BOP-layout datasets (bop_toolkit's benchmarks, BlenderProc's ``write_bop``) -> unified samples.

Source (``SRC/<split>/<scene_id:06d>/``, see ``docs/SOURCES.md``)::

    rgb/<im_id:06d>.png|.jpg                  colour
    depth/<im_id:06d>.png                     uint16, depth_mm = value * depth_scale
    mask/<im_id:06d>_<gt_idx:06d>.png         amodal mask of the gt_idx-th object (0/255)
    mask_visib/<im_id:06d>_<gt_idx:06d>.png   visible mask
    scene_camera.json  scene_gt.json  scene_gt_info.json   keyed by str(im_id), lists by gt_idx

Per image: key ``<split>_<scene:06d>_<im:06d>``; split = ``<split>``; instance id = gt_idx + 1;
category ``obj_<obj_id:06d>``; K = ``cam_K``; depth in metres = value x depth_scale x 1e-3,
stored losslessly as uint16. ``meta``: ``source``, ``scene_id``, ``im_id``, ``obj_ids``,
``cam_R_m2c`` (9 per object), ``cam_t_m2c`` (3 per object, mm), the camera pose when given,
and ``counters`` of disagreements between the masks and scene_gt_info (pixel counts,
``bbox_visib``). ``mask_visib`` comes from a depth test with a tolerance (15 mm in bop_toolkit
and BlenderProc), so thin occluders may count as visible: the tolerance is recorded in the
producer config (``MASK_VISIB_NOTE``), not trusted as exact.
"""
from __future__ import annotations

import argparse
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from converters.images import read_color, read_depth, read_mask
from converters.job import Plan, fault_task
from converters.source_files import read_json
from manifests.codecs import counts_to_depth
from manifests.errors import InputError
from manifests.sample import Sample, mask_areas, mask_boxes

SCENE_FILES = ("scene_camera", "scene_gt", "scene_gt_info")
RGB_SUFFIXES = (".png", ".jpg", ".jpeg")
MASK_VISIB_TOLERANCE_MM = 15
MASK_VISIB_NOTE = (f"mask_visib is the source's depth test with a {MASK_VISIB_TOLERANCE_MM} mm tolerance "
                   "(bop_toolkit, BlenderProc write_bop): thin occluders such as foam may count as visible")


@dataclass
class BopConfig:
    """Where the dataset is and which split folder to read."""

    root: str
    split: str
    mask_visib_tolerance_mm: float = MASK_VISIB_TOLERANCE_MM
    mask_visib_note: str = MASK_VISIB_NOTE


def add_options(parser: argparse.ArgumentParser) -> None:
    """``amodal convert bop``'s source and options."""
    parser.add_argument("src", help="the dataset root (holds <split>/<scene_id>/)")
    parser.add_argument("--split", required=True, help="split folder to convert, e.g. test or train_pbr")
    parser.add_argument("--scenes", type=int, nargs="+", default=None, metavar="ID",
                        help="scene ids to convert (default: every scene of the split)")


def plan(root: str, options: argparse.Namespace) -> Plan:
    """The conversion of one split of the BOP dataset at ``root`` (options of :func:`add_options`)."""
    config = BopConfig(root, options.split)
    tasks = build_tasks(config, options.scenes)
    return Plan(f"bop-{options.split}", convert_image, config, tasks,
                {"config": {**asdict(config), "scenes": options.scenes}})


def scene_dirs(config: BopConfig, scenes: list[int] | None) -> list[Path]:
    """The chosen scene folders of the split (all when ``scenes`` is None), in id order."""
    split_dir = Path(config.root) / config.split
    if not split_dir.is_dir():
        raise InputError(f"{split_dir}: no such split folder")
    found = {int(p.name): p for p in split_dir.iterdir() if p.is_dir() and p.name.isdigit()}
    if scenes is None:
        return [found[i] for i in sorted(found)]
    missing = [i for i in scenes if i not in found]
    if missing:
        raise InputError(f"{split_dir}: no scene folder {missing[0]:06d}")
    return [found[i] for i in sorted(set(scenes))]


def build_tasks(config: BopConfig, scenes: list[int] | None = None) -> list[dict]:
    """One task per colour image of the chosen scenes, carrying its entries of the scene JSONs."""
    tasks = []
    for scene_dir in scene_dirs(config, scenes):
        tasks.extend(scene_tasks(config, scene_dir))
    return tasks


def scene_tasks(config: BopConfig, scene_dir: Path) -> list[dict]:
    """Tasks of one scene: its three JSONs read once; if one is unreadable, every image is a fault."""
    scene = int(scene_dir.name)
    rgbs = sorted(p for p in (scene_dir / "rgb").glob("*") if p.suffix.lower() in RGB_SUFFIXES)
    rel = f"{config.split}/{scene_dir.name}"
    try:
        tables = {name: read_json(scene_dir / f"{name}.json") for name in SCENE_FILES}
    except InputError as exc:
        return [fault_task(f"{rel}/rgb/{p.name}", str(exc)) for p in rgbs] or [fault_task(rel, str(exc))]
    tasks = []
    for path in rgbs:
        source = f"{rel}/rgb/{path.name}"
        if not path.stem.isdigit():
            tasks.append(fault_task(source, f"{path}: image name is not an image id"))
            continue
        im_id = int(path.stem)
        entries = {name: table.get(str(im_id)) if isinstance(table, dict) else None
                   for name, table in tables.items()}
        absent = [name for name, entry in entries.items() if entry is None]
        if absent:
            tasks.append(fault_task(source, f"{scene_dir / absent[0]}.json: no entry for image {im_id}"))
            continue
        tasks.append({"split": config.split, "source": source, "scene_id": scene, "im_id": im_id,
                      "camera": entries["scene_camera"], "gt": entries["scene_gt"],
                      "gt_info": entries["scene_gt_info"]})
    return tasks


def _field(entry: dict, name: str, size: int, where: str) -> np.ndarray:
    try:
        arr = np.asarray(entry[name], dtype=np.float64).reshape(-1)
    except (KeyError, TypeError, ValueError):
        raise InputError(f"{where}: missing or non-numeric {name!r}") from None
    if arr.size != size:
        raise InputError(f"{where}: {name} must hold {size} numbers, got {arr.size}")
    return arr


def convert_image(config: BopConfig, task: dict) -> Sample:
    """One BOP image, its masks and scene-JSON entries -> Sample (see the module docstring)."""
    scene_dir = Path(config.root) / config.split / f"{task['scene_id']:06d}"
    im, gt, info = task["im_id"], task["gt"], task["gt_info"]
    if not isinstance(gt, list) or not isinstance(info, list):
        raise InputError(f"{scene_dir}: scene_gt.json / scene_gt_info.json of image {im} are not lists")
    if len(gt) != len(info):
        raise InputError(f"{scene_dir}/scene_gt_info.json: image {im} lists {len(info)} objects, "
                         f"scene_gt.json {len(gt)}")
    cam_where = f"{scene_dir}/scene_camera.json: image {im}"
    K = _field(task["camera"], "cam_K", 9, cam_where).reshape(3, 3)
    scale = float(_field(task["camera"], "depth_scale", 1, cam_where)[0]) * 1e-3
    rgb = read_color(Path(config.root) / task["source"])
    shape = rgb.shape[:2]
    counts = read_depth(scene_dir / "depth" / f"{im:06d}.png", shape)
    amodal = np.zeros((len(gt),) + shape, dtype=bool)
    visible = np.zeros_like(amodal)
    poses = {"cam_R_m2c": [], "cam_t_m2c": []}
    obj_ids = []
    for k, obj in enumerate(gt):
        where = f"{scene_dir}/scene_gt.json: image {im} object {k}"
        obj_ids.append(int(_field(obj, "obj_id", 1, where)[0]))
        poses["cam_R_m2c"].append(_field(obj, "cam_R_m2c", 9, where).tolist())
        poses["cam_t_m2c"].append(_field(obj, "cam_t_m2c", 3, where).tolist())
        amodal[k] = read_mask(scene_dir / "mask" / f"{im:06d}_{k:06d}.png", shape)
        visible[k] = read_mask(scene_dir / "mask_visib" / f"{im:06d}_{k:06d}.png", shape)
    areas = {"visible": mask_areas(visible), "amodal": mask_areas(amodal)}
    meta = {"source": task["source"], "scene_id": task["scene_id"], "im_id": im, "obj_ids": obj_ids, **poses,
            "counters": _disagreements(info, visible, areas, f"{scene_dir}/scene_gt_info.json: image {im}")}
    for name in ("cam_R_w2c", "cam_t_w2c"):
        if name in task["camera"]:
            meta[name] = task["camera"][name]
    return Sample(rgb=rgb, depth=counts_to_depth(counts, scale), depth_scale=scale, K=K,
                  visible_masks=visible, amodal_masks=amodal, categories=[f"obj_{i:06d}" for i in obj_ids],
                  visible_areas=areas["visible"], amodal_areas=areas["amodal"], meta=meta,
                  key=f"{config.split}_{task['scene_id']:06d}_{im:06d}")


def _disagreements(info: list, visible: np.ndarray, areas: dict, where: str) -> dict:
    """Counts of objects whose masks differ from scene_gt_info's pixel counts or visible box."""
    n = len(info)
    px_all = np.array([_field(e, "px_count_all", 1, f"{where} object {k}")[0] for k, e in enumerate(info)])
    px_visib = np.array([_field(e, "px_count_visib", 1, f"{where} object {k}")[0] for k, e in enumerate(info)])
    box_visib = np.array([_field(e, "bbox_visib", 4, f"{where} object {k}") for k, e in enumerate(info)]).reshape(n, 4)
    shown = areas["visible"] > 0  # bop_toolkit writes bbox_visib [-1, -1, -1, -1] for unseen objects
    return {
        "px_count_all_disagreements": int((px_all != areas["amodal"]).sum()),
        "px_count_visib_disagreements": int((px_visib != areas["visible"]).sum()),
        "bbox_visib_disagreements": int(np.any(box_visib[shown] != mask_boxes(visible[shown]), axis=1).sum()),
    }
