"""A folder of real RGB-D frames with visible instance labels -> unified samples (docs/REAL_FRAMES.md).

Source (``SRC/``)::

    <key>_rgb.png      8-bit colour (PNG or JPEG, ``<key>_rgb.jpg``), 3 channels
    <key>_depth.png    uint16, 1 channel, metres = value x depth_scale, 0 = invalid
    <key>_label.png    uint8 or uint16, 1 channel: 0 = background, v >= 1 = the visible pixels of object v
    FRAMES.json        {"<key>": {"K": [fx, fy, cx, cy] or 9 numbers of the 3x3 matrix row by row,
                                  "depth_scale": metres per count, ...}, ...}

The JSON is ``--json FILE`` or else the folder's only ``*.json``; every key of it and every
``<key>_rgb.*`` of the folder is a frame (a frame missing from either side is bad input). Other
fields of a JSON entry are kept in ``meta["frame_info"]``.

Per frame: key ``<key>``; split ``test``; instance ids = the label values present, visible mask
= (label == v); category ``object``; depth stored losslessly as uint16 with its scale. The
amodal masks of a real frame are unknown: **amodal = visible**, and ``meta["amodal"] =
"unknown"`` says so (occluded rates are then 0 and no instance is marked occluded; those are
placeholders, not measurements). ``meta`` also holds ``source`` (the colour file's name) and
``depth_scale``. ``amodal occlude`` turns such a dataset into one with known hidden parts.
"""
from __future__ import annotations

import argparse
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from converters.images import read_color, read_depth, read_label_map
from converters.job import Plan, fault_task
from converters.source_files import key_part, natural_key, read_json
from manifests.codecs import counts_to_depth
from manifests.errors import InputError
from manifests.sample import Sample

SPLIT = "test"
RGB_SUFFIXES = (".png", ".jpg", ".jpeg")
AMODAL_UNKNOWN = "unknown"  # meta["amodal"]: the amodal masks are copies of the visible ones


@dataclass
class RgbdFolderConfig:
    """Where the frames are and the JSON of their intrinsics (a path, relative to ``root`` unless absolute;
    None: the folder's only ``*.json``)."""

    root: str
    frames_json: str | None = None

    def json_path(self) -> Path:
        """The JSON of per-frame K and depth_scale; InputError when there is none or more than one to choose."""
        root = Path(self.root)
        if self.frames_json is not None:
            return Path(self.frames_json) if Path(self.frames_json).is_absolute() else root / self.frames_json
        found = sorted(root.glob("*.json"))
        if len(found) != 1:
            what = "no *.json" if not found else f"{len(found)} JSON files ({', '.join(p.name for p in found)})"
            raise InputError(f"{root}: {what}; name the JSON of per-frame K and depth_scale with --json")
        return found[0]


def add_options(parser: argparse.ArgumentParser) -> None:
    """``amodal convert rgbd-folder``'s source and options."""
    parser.add_argument("src", help="the folder of frames")
    parser.add_argument("--json", default=None, metavar="FILE",
                        help="the JSON of per-frame K and depth_scale (default: the folder's only *.json)")


def plan(root: str, options: argparse.Namespace) -> Plan:
    """The conversion of the folder of frames at ``root`` (options of :func:`add_options`)."""
    config = RgbdFolderConfig(root, options.json and str(Path(options.json).resolve()))
    return Plan("rgbd-folder", convert_image, config, build_tasks(config), {"config": asdict(config)})


def intrinsics(entry: object, where: str) -> tuple[np.ndarray, float]:
    """(K (3, 3) float64, depth_scale) of one JSON entry; InputError naming ``where`` when malformed."""
    if not isinstance(entry, dict):
        raise InputError(f"{where}: expected an object with K and depth_scale, got {type(entry).__name__}")
    try:
        values = np.asarray(entry["K"], dtype=np.float64).reshape(-1)
        scale = float(entry["depth_scale"])
    except KeyError as exc:
        raise InputError(f"{where}: no {exc.args[0]!r}") from None
    except (TypeError, ValueError):
        raise InputError(f"{where}: K and depth_scale must be numbers") from None
    if values.size == 4:
        fx, fy, cx, cy = values
        K = np.array([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]])
    elif values.size == 9:
        K = values.reshape(3, 3)
    else:
        raise InputError(f"{where}: K must hold 4 numbers (fx, fy, cx, cy) or 9 (3x3), got {values.size}")
    if not (np.isfinite(K).all() and K[0, 0] > 0 and K[1, 1] > 0):
        raise InputError(f"{where}: K needs finite values and fx, fy > 0, got {values.tolist()}")
    if not (np.isfinite(scale) and scale > 0):
        raise InputError(f"{where}: depth_scale must be > 0 (metres per count), got {entry['depth_scale']!r}")
    return K, scale


def _colour_files(root: Path) -> dict[str, Path]:
    """``{key: colour file}`` of the folder's ``<key>_rgb.<png|jpg|jpeg>``."""
    return {p.name[:-len("_rgb" + p.suffix)]: p for p in sorted(root.iterdir())
            if p.suffix.lower() in RGB_SUFFIXES and p.stem.endswith("_rgb") and len(p.stem) > len("_rgb")}


def build_tasks(config: RgbdFolderConfig) -> list[dict]:
    """One task per frame, in natural key order, its K and depth_scale checked; an unreadable JSON
    or a frame on one side only (files or JSON) is a fault task."""
    root = Path(config.root)
    if not root.is_dir():
        raise InputError(f"{root}: no such folder")
    json_path = config.json_path()
    colours = _colour_files(root)
    try:
        table = read_json(json_path)
        if not isinstance(table, dict):
            raise InputError(f"{json_path}: expected an object of frame keys, got {type(table).__name__}")
    except InputError as exc:
        return [fault_task(json_path.name, str(exc))]
    tasks = []
    for key in sorted(set(table) | set(colours), key=natural_key):
        source = colours[key].name if key in colours else f"{key}_rgb.png"
        if key not in colours:
            tasks.append(fault_task(source, f"{root / source}: missing file (frame {key!r} of {json_path})"))
        elif key not in table:
            tasks.append(fault_task(source, f"{json_path}: no entry for frame {key!r} ({colours[key]})"))
        else:
            try:
                K, scale = intrinsics(table[key], f"{json_path}: frame {key!r}")
            except InputError as exc:
                tasks.append(fault_task(source, str(exc)))
                continue
            info = {k: v for k, v in table[key].items() if k not in ("K", "depth_scale")}
            tasks.append({"split": SPLIT, "source": source, "key": key, "K": K.tolist(), "depth_scale": scale,
                          "info": info})
    return tasks


def convert_image(config: RgbdFolderConfig, task: dict) -> Sample:
    """One frame's colour, depth and label PNGs -> Sample with amodal = visible (module docstring)."""
    root, key = Path(config.root), task["key"]
    rgb = read_color(root / task["source"])
    shape = rgb.shape[:2]
    counts = read_depth(root / f"{key}_depth.png", shape)
    labels = read_label_map(root / f"{key}_label.png", shape)
    pixels = np.bincount(labels.ravel())
    values = np.flatnonzero(pixels[1:]) + 1
    visible = labels[None] == values.astype(labels.dtype)[:, None, None]
    meta = {"source": task["source"], "amodal": AMODAL_UNKNOWN, "depth_scale": task["depth_scale"]}
    if task["info"]:
        meta["frame_info"] = task["info"]
    return Sample(rgb=rgb, depth=counts_to_depth(counts, task["depth_scale"]), depth_scale=task["depth_scale"],
                  visible_masks=visible, amodal_masks=visible.copy(), K=np.asarray(task["K"]),
                  instance_ids=values, visible_areas=pixels[values], amodal_areas=pixels[values],
                  meta=meta, key=key_part(key))
