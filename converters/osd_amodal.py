"""OSD-amodal (OSD-0.2-depth + the UOAIS amodal annotations) -> unified samples.

Source (``OSD-0.2-depth/``, see ``docs/SOURCES.md``)::

    image_color/<name>.png                8-bit RGB
    disparity/<name>.png                  uint16 depth in mm, 0 = missing
    annotation/<name>.png                 label map: 0 = background, v = instance v (visible)
    amodal_annotation/<name>_<v>.png      amodal mask of instance v (any channel-0 value > 0)
    occlusion_annotation/<name>_<v>.png   present only for occluded instances

Per image: key ``<name>`` (``learn6``); split ``train`` for ``learn*``, ``test`` for ``test*``;
instance ids = label values v, visible mask = (label map == v), amodal = the amodal PNG;
occluded flag = the occlusion file exists (occluded rates are derived from the masks), occlusion
mask = the occlusion file's pixels (empty for an instance without one); depth =
mm x 1e-3 metres, stored losslessly as uint16; K from ``--intrinsics`` or None.

An amodal file whose v is absent from the label map but not above its largest label is an
instance with an empty visible mask (the known ``test62_1`` quirk): kept, listed in
``meta["empty_visible"]`` and counted (``counters.empty_visible_masks``). A v above the
largest label, or a label without an amodal file, is bad input.
"""
from __future__ import annotations

import argparse
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from converters.images import read_color, read_depth, read_label_map, read_mask
from converters.job import Plan, fault_task
from converters.source_files import natural_key
from manifests.codecs import counts_to_depth
from manifests.errors import InputError
from manifests.sample import Sample

DEPTH_SCALE = 1e-3
SPLITS = (("learn", "train"), ("test", "test"))
FOLDERS = ("image_color", "disparity", "annotation")
# Hand-drawn visible and amodal masks need not nest exactly (see manifests.validate).
MAX_VISIBLE_OUTSIDE_AMODAL = 0.1


@dataclass
class OsdConfig:
    """Where the source is and the camera intrinsics ``[fx, fy, cx, cy]`` if known."""

    root: str
    intrinsics: list[float] | None = None

    def K(self) -> np.ndarray | None:
        """The 3x3 intrinsics matrix, or None when unknown."""
        if self.intrinsics is None:
            return None
        fx, fy, cx, cy = self.intrinsics
        return np.array([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]])


def _instances(folder: Path) -> tuple[dict[str, list[int]], list[dict]]:
    """``{name: sorted instance values}`` of ``<name>_<v>.png`` files, and fault tasks for bad names."""
    found: dict[str, list[int]] = {}
    faults = []
    for path in sorted(folder.glob("*.png")):
        name, _, value = path.stem.rpartition("_")
        if not name or not value.isdigit():
            faults.append(fault_task(f"{folder.name}/{path.name}",
                                     f"{path}: expected <name>_<instance>.png"))
            continue
        found.setdefault(name, []).append(int(value))
    return {k: sorted(v) for k, v in found.items()}, faults


def split_of(name: str) -> str | None:
    """Manifest split of an image name (``learn*`` -> train, ``test*`` -> test), None otherwise."""
    return next((split for prefix, split in SPLITS if name.startswith(prefix)), None)


def intrinsics_option(text: str) -> list[float]:
    """``--intrinsics FX,FY,CX,CY``: four numbers, in pixels."""
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        values = []
    if len(values) != 4:
        raise argparse.ArgumentTypeError(f"expected fx,fy,cx,cy (4 numbers), got {text!r}")
    return values


def add_options(parser: argparse.ArgumentParser) -> None:
    """``amodal convert osd-amodal``'s source and options."""
    parser.add_argument("src", help="the OSD-0.2-depth/ root (image_color/, disparity/, annotation/, "
                                    "amodal_annotation/, occlusion_annotation/)")
    parser.add_argument("--intrinsics", type=intrinsics_option, default=None, metavar="FX,FY,CX,CY",
                        help="camera intrinsics in pixels (not shipped with OSD); default: K unknown")


def plan(root: str, options: argparse.Namespace) -> Plan:
    """The conversion of the OSD-0.2-depth tree at ``root`` (options of :func:`add_options`)."""
    config = OsdConfig(root, options.intrinsics)
    return Plan("osd-amodal", convert_image, config, build_tasks(config), {
        "config": asdict(config), "rules": {"max_visible_outside_amodal": MAX_VISIBLE_OUTSIDE_AMODAL}})


def build_tasks(config: OsdConfig) -> list[dict]:
    """One task per image name found in any of the folders, in natural name order (learn, test)."""
    root = Path(config.root)
    if not (root / "image_color").is_dir():
        raise InputError(f"{root}: no image_color/ folder (is this OSD-0.2-depth/?)")
    amodal, faults = _instances(root / "amodal_annotation")
    occlusion, occ_faults = _instances(root / "occlusion_annotation")
    names = set(amodal) | {p.stem for folder in FOLDERS for p in (root / folder).glob("*.png")}
    tasks = []
    for name in sorted(names, key=natural_key):
        source = f"image_color/{name}.png"
        split = split_of(name)
        if split is None:
            tasks.append(fault_task(source, f"{root / source}: name is neither learn* nor test*"))
        else:
            tasks.append({"split": split, "source": source, "name": name, "amodal": amodal.get(name, []),
                          "occlusion": occlusion.get(name, [])})
    return tasks + faults + occ_faults


def convert_image(config: OsdConfig, task: dict) -> Sample:
    """One OSD image and its amodal / occlusion files -> Sample (see the module docstring)."""
    root, name = Path(config.root), task["name"]
    rgb = read_color(root / task["source"])
    shape = rgb.shape[:2]
    counts = read_depth(root / "disparity" / f"{name}.png", shape)
    label_path = root / "annotation" / f"{name}.png"
    labels = read_label_map(label_path, shape)
    values = task["amodal"]
    pixels = np.bincount(labels.ravel())  # pixels per label value
    present = np.flatnonzero(pixels[1:]) + 1
    unlabelled = np.setdiff1d(present, values)
    if len(unlabelled):
        raise InputError(f"{label_path}: instance {unlabelled[0]} has no amodal mask "
                         f"(missing amodal_annotation/{name}_{unlabelled[0]}.png)")
    for v in task["occlusion"]:
        if v not in values:
            raise InputError(f"{root / 'occlusion_annotation' / f'{name}_{v}.png'}: names instance {v}, "
                             f"which has no amodal mask")
    top = int(present.max(initial=0))
    amodal = np.zeros((len(values),) + shape, dtype=bool)
    for k, v in enumerate(values):
        path = root / "amodal_annotation" / f"{name}_{v}.png"
        if not 0 < v <= top:
            raise InputError(f"{path}: names instance {v}, absent from the label map {label_path} "
                             f"(labels 1..{top})")
        amodal[k] = read_mask(path, shape)
    occlusion = np.zeros_like(amodal)
    for v in task["occlusion"]:
        occlusion[list(values).index(v)] = read_mask(root / "occlusion_annotation" / f"{name}_{v}.png", shape)
    visible = labels[None] == np.asarray(values, dtype=labels.dtype)[:, None, None]
    visible_areas = pixels[values]
    empty = [v for v, area in zip(values, visible_areas) if area == 0]
    meta = {"source": task["source"], "intrinsics": "unknown" if config.intrinsics is None else "given",
            "counters": {"empty_visible_masks": len(empty)}}
    if empty:
        meta["empty_visible"] = empty
    return Sample(rgb=rgb, depth=counts_to_depth(counts, DEPTH_SCALE), depth_scale=DEPTH_SCALE,
                  visible_masks=visible, amodal_masks=amodal, K=config.K(), instance_ids=values,
                  occluded=[v in task["occlusion"] for v in values], visible_areas=visible_areas,
                  meta=meta, key=name, occlusion_masks=occlusion)
