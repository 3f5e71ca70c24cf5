"""``amodal convert uoais-sim|osd-amodal|bop|rgbd-folder SRC --out DIR``: public datasets -> the unified format.

Conversion runs as a sharded job (``manifests.jobs``): ``--workers N`` gives identical output for
any N, a killed run resumes when the same command is run again, and ``--on-error skip`` records
bad inputs under the manifest's ``skipped``.
"""
from __future__ import annotations

import argparse
from dataclasses import asdict
from pathlib import Path
from typing import Callable

from amodal.commands.options import SHARD_HELP, job_slice
from manifests.errors import InputError

SHARD_SIZE = 32  # small enough that a few hundred images keep 2+ workers busy to the end


def _intrinsics(text: str) -> list[float]:
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        values = []
    if len(values) != 4:
        raise argparse.ArgumentTypeError(f"expected fx,fy,cx,cy (4 numbers), got {text!r}")
    return values


def _common(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", required=True, help="output folder (manifest.json and shards/); "
                                                     "rerun the same command on it to resume")
    parser.add_argument("--workers", type=int, default=1,
                        help="parallel worker processes (default 1); the output is identical for any N")
    parser.add_argument("--on-error", choices=("fail", "skip"), default="fail",
                        help="on a bad input: fail = stop with one line naming the file and fault "
                             "(exit 2, no manifest written; default); skip = leave that image out and "
                             "list it with the reason under 'skipped' in the manifest")
    parser.add_argument("--limit", type=int, default=None,
                        help="convert only the first N images (in source order), for quick tries")
    parser.add_argument("--shard-size", type=int, default=SHARD_SIZE,
                        help=f"images per output shard (default {SHARD_SIZE}); a resumed run keeps "
                             "finished shards")
    parser.add_argument("--shard", type=job_slice, default=None, metavar="I/N|slurm",
                        help=SHARD_HELP)


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``convert`` and its four source formats."""
    parser = sub.add_parser("convert", help="convert UOAIS-Sim, OSD-amodal, BOP or real frames to the unified format",
                            description="Convert a public amodal dataset to the unified format "
                                        "(manifest.json + HDF5 shards), in parallel and resumably.")
    formats = parser.add_subparsers(dest="source_format", metavar="FORMAT", required=True)
    uoais = formats.add_parser("uoais-sim", help="UOAIS-Sim (COCO JSON + colour/depth PNGs)",
                               description="Convert UOAIS-Sim: splits become manifest splits, the scene "
                                           "type (bin/tabletop) goes into each sample's meta, the source's "
                                           "boxes and occluded rates are kept and checked against the masks "
                                           "(disagreements counted in the manifest stats). Also reads the "
                                           "trees written by 'amodal export uoais-coco'.")
    uoais.add_argument("src", help="the UOAIS-Sim/ root (holds annotations/, train/, val/)")
    uoais.add_argument("--split", default="all",
                       help="train, val (any split with annotations/coco_anns_uoais_sim_<split>.json) "
                            "or all (default)")
    uoais.add_argument("--depth-scale", type=float, default=1e-4,
                       help="metres per depth count (default 1e-4: 0.1 mm, inferred for UOAIS-Sim); "
                            "use the value given to 'amodal export uoais-coco' for its trees")
    _common(uoais)
    uoais.set_defaults(func=run, source="uoais-sim")
    osd = formats.add_parser("osd-amodal", help="OSD-0.2-depth with the UOAIS amodal annotations",
                             description="Convert OSD-amodal: learn* -> split train, test* -> split test; "
                                         "an instance is occluded when its occlusion file exists; depth "
                                         "mm -> metres, 0 stays invalid.")
    osd.add_argument("src", help="the OSD-0.2-depth/ root (image_color/, disparity/, annotation/, "
                                 "amodal_annotation/, occlusion_annotation/)")
    osd.add_argument("--intrinsics", type=_intrinsics, default=None, metavar="FX,FY,CX,CY",
                     help="camera intrinsics in pixels (not shipped with OSD); default: K unknown")
    _common(osd)
    osd.set_defaults(func=run, source="osd-amodal")
    bop = formats.add_parser("bop", help="a BOP-layout dataset (bop_toolkit, BlenderProc write_bop)",
                             description="Convert one split of a BOP-layout dataset: mask = amodal, "
                                         "mask_visib = visible, cam_K = K, depth by depth_scale; object "
                                         "ids and poses go into each sample's meta.")
    bop.add_argument("src", help="the dataset root (holds <split>/<scene_id>/)")
    bop.add_argument("--split", required=True, help="split folder to convert, e.g. test or train_pbr")
    bop.add_argument("--scenes", type=int, nargs="+", default=None, metavar="ID",
                     help="scene ids to convert (default: every scene of the split)")
    _common(bop)
    bop.set_defaults(func=run, source="bop")
    folder = formats.add_parser("rgbd-folder", help="real RGB-D frames with visible labels (<key>_rgb/depth/label.png)",
                                description="Convert a folder of real frames: <key>_rgb.png, <key>_depth.png (uint16), "
                                            "<key>_label.png (0 = background, v = object v) and a JSON of per-frame K "
                                            "and depth_scale (docs/REAL_FRAMES.md). Split test. The amodal masks are "
                                            "unknown: they are written equal to the visible masks, with "
                                            "meta amodal = 'unknown'; 'amodal occlude' makes known hidden parts.")
    folder.add_argument("src", help="the folder of frames")
    folder.add_argument("--json", default=None, metavar="FILE",
                        help="the JSON of per-frame K and depth_scale (default: the folder's only *.json)")
    _common(folder)
    folder.set_defaults(func=run, source="rgbd-folder")


def plan(args: argparse.Namespace) -> tuple[str, Callable, object, list[dict], dict]:
    """``(name, convert function, config, tasks, producer fields)`` for the chosen source format."""
    from converters import bop, osd_amodal, rgbd_folder, uoais_sim

    root = str(Path(args.src).resolve())
    if not Path(root).is_dir():
        raise InputError(f"{args.src}: no such source folder")
    if args.source == "uoais-sim":
        config = uoais_sim.UoaisSimConfig(root, args.depth_scale)
        tasks = uoais_sim.build_tasks(config, args.split)
        return "uoais-sim", uoais_sim.convert_image, config, tasks, {"config": {**asdict(config), "split": args.split}}
    if args.source == "osd-amodal":
        config = osd_amodal.OsdConfig(root, args.intrinsics)
        return "osd-amodal", osd_amodal.convert_image, config, osd_amodal.build_tasks(config), {
            "config": asdict(config), "rules": {"max_visible_outside_amodal": osd_amodal.MAX_VISIBLE_OUTSIDE_AMODAL}}
    if args.source == "rgbd-folder":
        config = rgbd_folder.RgbdFolderConfig(root, args.json and str(Path(args.json).resolve()))
        tasks = rgbd_folder.build_tasks(config)
        return "rgbd-folder", rgbd_folder.convert_image, config, tasks, {"config": asdict(config)}
    config = bop.BopConfig(root, args.split)
    tasks = bop.build_tasks(config, args.scenes)
    return f"bop-{args.split}", bop.convert_image, config, tasks, {"config": {**asdict(config), "scenes": args.scenes}}


def run(args: argparse.Namespace) -> int:
    from amodal.runtime import package_version
    from converters import make_job
    from manifests import jobs
    from manifests.manifest import read_manifest

    if args.workers < 1:
        raise InputError(f"--workers must be >= 1, got {args.workers}")
    name, convert, config, tasks, fields = plan(args)
    if args.limit is not None:
        tasks = tasks[:max(0, args.limit)]
    fields["config"]["limit"] = args.limit
    producer = {"tool": f"amodal convert {args.source}", "version": package_version(), "seed": None, **fields}
    job = make_job(args.out, name=name, producer=producer, tasks=tasks, convert=convert, config=config,
                   on_error=args.on_error, shard_size=args.shard_size)
    path = jobs.run(job, workers=args.workers, slice_=args.shard)
    manifest = read_manifest(path)
    stats = manifest["stats"]
    splits = ", ".join(f"{k} {len(v)}" for k, v in manifest["splits"].items()) or "none"
    print(f"wrote {path}: {stats.get('num_images', 0)} images ({splits}), "
          f"{stats.get('num_instances', 0)} instances")
    for counter, value in sorted(stats.get("counters", {}).items()):
        if value:
            print(f"  {counter}: {value}")
    skipped = manifest.get("skipped", [])
    if skipped:
        print(f"skipped {len(skipped)} inputs, listed with the reasons under 'skipped' in the manifest")
    return 0
