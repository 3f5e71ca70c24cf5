"""``amodal occlude DATASET --out DIR``: real frames with visible labels -> an amodal dataset, by
pasting objects of a frame over others (``converters.occlusion_paste``, docs/REAL_FRAMES.md)."""
from __future__ import annotations

import argparse

from amodal.commands.options import add_dataset, add_workers, value_range
from converters import SHARD_SIZE


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``occlude``."""
    parser = sub.add_parser(
        "occlude", help="make known occlusions in real frames by pasting objects over others",
        description="For each object of each frame (the target) and each version, copy another object of the "
                    "same frame (its visible RGB and depth pixels), shift it to cover a share of the target and "
                    "put it a few cm in front. The target's amodal mask is its mask before the paste, its visible "
                    "mask that minus the pasted pixels; the copy is a new instance (amodal = visible). One sample "
                    "per version; what was pasted where goes into each sample's meta (occlusion_paste).")
    add_dataset(parser, help="the frames (e.g. from 'amodal convert rgbd-folder'): manifest.json or its folder")
    parser.add_argument("--out", required=True, help="output folder of the occluded dataset; rerun the same "
                                                     "command on it to resume")
    parser.add_argument("--cover", type=value_range(float), default=(0.2, 0.5), metavar="LO:HI",
                        help="share of the target's visible area the copy covers, drawn uniformly (default 0.2:0.5)")
    parser.add_argument("--per-object", type=int, default=1, metavar="N",
                        help="occluded versions per object (default 1)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the draws (default 0); the same seed gives "
                                                            "the same dataset")
    parser.add_argument("--gap", type=float, default=0.02, metavar="M",
                        help="metres the copy's farthest point lies in front of the nearest point it covers "
                             "(default 0.02)")
    add_workers(parser)
    parser.add_argument("--shard-size", type=int, default=SHARD_SIZE,
                        help=f"source frames per output shard (default {SHARD_SIZE})")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Write the occluded dataset and say how many versions were made of how many asked for."""
    from pathlib import Path

    from amodal.runtime import package_version
    from converters.occlusion_paste import OccludeConfig, make_job, wanted_versions
    from manifests import jobs
    from manifests.manifest import read_manifest

    config = OccludeConfig(str(Path(args.manifest).resolve()), cover=args.cover, per_object=args.per_object,
                           seed=args.seed, gap=args.gap)
    job = make_job(args.out, config, producer={"tool": "amodal occlude", "version": package_version()},
                   shard_size=args.shard_size)
    path = jobs.run(job, workers=args.workers)
    stats = read_manifest(path)["stats"]
    print(f"wrote {path}: {stats.get('num_images', 0)} occluded versions of {wanted_versions(config)} asked for, "
          f"{stats.get('num_instances', 0)} instances")
    return 0
