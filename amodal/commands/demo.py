"""``amodal demo``: the whole toolkit on a laptop: generate, train, evaluate, grasp, report."""
from __future__ import annotations

import argparse

from amodal.commands.options import positive_int, value_range
from amodal.demo.plan import FULL_CHAIN, segmenter_steps


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``demo``."""
    parser = sub.add_parser(
        "demo", help="run the whole pipeline end to end and write DIR/report.md",
        description="Generate foam scenes, train LAC-Net (cpu-small preset), evaluate it against the "
                    "baselines (the visible mask, its convex hull, the hull cut by depth) on held-out scenes, "
                    "replay grasps with the baselines', LAC-Net's and the ground truth's amodal grasp points, "
                    "and write DIR/report.md "
                    "with tables and figures. About 23 minutes on 2 AVX2-only CPU cores, less with AMX "
                    "(--quick: about 1); after the first minute of training the log estimates the time "
                    "left. DIR holds one demo job "
                    "(DIR/demo.json: seed, plan, presets, version): run the same command again to continue "
                    "an interrupted demo; another job into DIR is refused.")
    parser.add_argument("--out", required=True, help="output folder (datasets, run, reports, figures)")
    parser.add_argument("--quick", action="store_true",
                        help="tiny sizes everywhere (a smoke test of every stage, numbers meaningless)")
    parser.add_argument("--seed", type=int, default=0,
                        help="seed of the generated scenes (training scenes SEED, held-out SEED+1, grasp "
                             "scenes SEED+2) and of LAC-Net's initialisation and data order (default 0)")
    parser.add_argument("--real", default=None, metavar="PANEL",
                        help="also score the demo's segmenter and LAC-Net on a folder of real RGB-D frames with "
                             "visible labels (the layout of 'amodal convert rgbd-folder'; docs/REAL_FRAMES.md): "
                             "a 'Real frames' section in the report, DIR/eval/real-frames.json")
    parser.add_argument("--segmenter-steps", type=positive_int, default=None, metavar="N",
                        help=f"train the visible-instance segmenter N steps instead of the demo's "
                             f"{segmenter_steps(FULL_CHAIN)} (--quick: 2); recorded in the job. It trains beside "
                             "LAC-Net and ends about when LAC-Net does: fewer steps save no time, each step past "
                             "them adds about 0.4 s on 2 AVX2-only cores. It is far from converged: trained "
                             "4120 steps it found 11 and 10 of the 26 objects of real frames where 2060 found 8 "
                             "and 7 (docs/REAL_FRAMES.md)")
    parser.add_argument("--object-size", type=value_range(float), default=None, metavar="LO:HI",
                        help="multiply every generated object's dimensions by a factor drawn uniformly in LO:HI "
                             "(amodal generate --object-size; default 1:1, the classes' own size ranges); "
                             "recorded in the job. Real packaging is often larger than those ranges; what 1:1.5 did to "
                             "the demo's figures on real and generated frames: docs/EXPERIMENTS.md")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from amodal.extras import require
    require("torch", "torchvision", "pybullet", "matplotlib")
    from amodal.demo import run_demo
    report = run_demo(args.out, quick=args.quick, seed=args.seed, real=args.real,
                      segmenter_steps=args.segmenter_steps, object_size=args.object_size)
    print(f"wrote {report}")
    return 0
