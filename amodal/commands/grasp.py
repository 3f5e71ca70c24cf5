"""``amodal grasp points|replay``: grasp points from masks, and top grasps replayed with a Kinova
Gen2 arm in PyBullet on the rebuilt scenes of generated images (the paper's Good / Poor / Fail).

Both feed the predictor the masks of a visible source (``--visible``: the ground truth's, a
segmenter's or a detections file's) and print a per-class markdown table, then the same table as
one line of JSON; ``--out`` writes the full report (settings and every point or trial) as JSON.
``replay --target "blue bowl"`` (or ``--target each``) grasps the object a text names, looked up
among the detections, and also counts grasps of the wrong object.
"""
from __future__ import annotations

import argparse
import json
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from amodal.evaluation import Predictor

TARGET_HELP = ("grasp the object this text names in each image, '[colour] category' (e.g. 'blue bowl'; "
               "colour: {colours}; spaces for underscores in the category), looked up among the visible "
               "source's detections by category and the colour of their pixels; or 'each': every object "
               "of an image whose colour and category no other one has, in turn. Adds the outcome 'Wrong "
               "object' (another object held); the default scene kind is then multi")


def _common(p: argparse.ArgumentParser) -> None:
    from amodal.commands.options import add_dataset, add_depth_cut, on_off, spelled
    from amodal.grasp.points import METHODS
    from amodal.predictors import GRASP_FLIP_AVERAGE, method_help
    from amodal.visible_sources import spec_help
    add_dataset(p)
    p.add_argument("--split", metavar="S", default=None, help="use this split only (default: every image)")
    p.add_argument("--masks", required=True, metavar="METHOD",
                   help=f"masks the grasp point is the centre of, fed the visible masks: {method_help()}")
    p.add_argument("--point", choices=METHODS, default="centroid",
                   help="grasp pixel: the mask's centroid (the paper, default) or its innermost pixel "
                        "(farthest from its edge; stays on curved objects such as bananas)")
    p.add_argument("--visible", default="gt", metavar="SPEC", help=spec_help())
    p.add_argument("--device", default="cpu", help="torch device a checkpoint runs on (default cpu)")
    p.add_argument("--flip-average", type=on_off, metavar="{on,off}", default=GRASP_FLIP_AVERAGE,
                   help="a checkpoint's masks averaged with those of each crop's mirror image (default "
                        f"{spelled(GRASP_FLIP_AVERAGE)} whatever the checkpoint says: on the demo's raw-frame chain "
                        "the average cost Good grasps); recorded in the report")
    add_depth_cut(p)


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``grasp`` and its two actions."""
    from datagen.colour_names import NAMES
    parser = sub.add_parser("grasp", help="grasp points from masks; Kinova grasp replay in PyBullet",
                            description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    actions = parser.add_subparsers(dest="action", metavar="ACTION", required=True)
    points = actions.add_parser(
        "points", help="grasp point of every instance and its Region A/B on the true full mask",
        description="Compute the grasp point of every instance of any manifest (also converted real "
                    "data): pixel, gripper angle, 3-D point from depth and K (camera frame; world frame "
                    "for generated images), and where it falls on the ground-truth full mask cut in "
                    "three equal-area parts along its principal axis: Region A (middle third), B "
                    "(outer thirds) or outside.")
    _common(points)
    points.add_argument("--out", metavar="points.json", default=None, help="write the points and the table as JSON")
    points.set_defaults(func=run_points)
    rep = actions.add_parser(
        "replay", help="replay top grasps with a Kinova arm on the rebuilt scenes (Good/Poor/Fail)",
        description="Rebuild each generated image's scene from its provenance, put a Kinova Gen2 "
                    "j2n6s300 arm beside it and replay one top grasp per instance at the grasp point "
                    "of the chosen masks: descend, close, lift 10 cm, hold, the foam near the grasp "
                    "taking part in the physics (--foam-physics). Good: held with the gripper "
                    "centre in Region A of the true full mask; Poor: held, Region B; Fail: not held "
                    "(with the reason). Needs images made by 'amodal generate'.")
    _common(rep)
    rep.add_argument("--trials", type=int, default=None, metavar="N",
                     help="replay the first N trials (image instances) in manifest order (default: all)")
    rep.add_argument("--scene", choices=("single", "multi", "any"), default=None,
                     help="images of scenes with one object (default, as the paper; multi with --target), "
                          "several, or any")
    rep.add_argument("--target", default=None, metavar="TEXT", help=TARGET_HELP.format(colours=", ".join(NAMES)))
    rep.add_argument("--min-occluded", type=float, default=0.0, metavar="R",
                     help="replay only instances with an occluded rate of at least R, 0..1 (default 0: all)")
    rep.add_argument("--objects", default=None, metavar="DIR",
                     help="the folder of user meshes the images were generated with (default: the one "
                          "recorded in the manifest)")
    rep.add_argument("--foam-physics", choices=("off", "local"), default="local",
                     help="local (default): the foam near the grasp takes part in the physics: its top-layer "
                          "spheres within 10 cm of the grasp point or the object become rigid bodies as the hand "
                          "comes near (the hand pushes them aside and into the heap), and the heap below resists "
                          "the hand and weighs on the buried object; off: the hand and the object pass through "
                          "the foam; recorded in the report")
    rep.add_argument("--foam-store", metavar="DIR", default=None,
                     help="keep each scene's regenerated foam in this folder and take it from there when the "
                          "scene is rebuilt again, by this replay or a later one (the same spheres, so the same "
                          "figures; about a third of a trial's time saved; default: a temporary folder for this "
                          "replay alone)")
    rep.add_argument("--out", metavar="report.json", default=None, help="write the report as JSON")
    rep.add_argument("--gui-video", metavar="FILE", default=None,
                     help="also record every trial from an oblique view into this video (.mp4, or .avi "
                          "for Motion-JPEG), foam drawn; slower")
    rep.set_defaults(func=run_replay)


def _masks(args: argparse.Namespace) -> Predictor:
    """The predictor of ``--masks`` on ``--device``, averaged with the mirror image as
    ``--flip-average`` says and cut by depth as ``--depth-cut`` says."""
    from amodal.predictors import resolve
    return resolve(args.masks, option="--masks", device=args.device, flip_average=args.flip_average,
                   depth_cut=args.depth_cut)


def _print(report: dict, text: str, out: str | None) -> None:
    from manifests import atomic
    if out:
        atomic.write_json(out, report)
    print(text, end="")
    print(json.dumps({"masks": report["settings"]["masks"], "table": report["table"]}))


def run_points(args: argparse.Namespace) -> int:
    """Compute and print the grasp points' region table."""
    from amodal.grasp.point_survey import render_markdown, survey
    from amodal.visible_sources import opened_visible
    predictor = _masks(args)
    with opened_visible(args.visible, device=args.device) as source:
        report = survey(args.manifest, predictor, split=args.split, method=args.point, name=args.masks,
                        visible=source, visible_name=args.visible)
    _print(report, render_markdown(report), args.out)
    return 0


def run_replay(args: argparse.Namespace) -> int:
    """Replay the trials and print the Good / Poor / Fail table."""
    from amodal.grasp.runner import ReplayConfig, render_markdown, replay
    from amodal.grasp.video import Recorder
    from amodal.visible_sources import opened_visible
    from manifests.errors import InputError
    if args.trials is not None and args.trials < 1:
        raise InputError(f"--trials {args.trials}: need >= 1")
    scene = args.scene or ("single" if args.target is None else "multi")
    config = ReplayConfig(trials=args.trials, scene=scene, min_occluded=args.min_occluded, method=args.point,
                          target=args.target, objects_dir=args.objects, foam_visuals=args.gui_video is not None,
                          foam_physics=args.foam_physics, foam_store=args.foam_store)
    predictor = _masks(args)
    recorder = Recorder(args.gui_video, config.grasp.time_step) if args.gui_video else None
    with opened_visible(args.visible, device=args.device) as source:
        report = replay(args.manifest, predictor, config, split=args.split, name=args.masks, recorder=recorder,
                        visible=source, visible_name=args.visible)
    if recorder is not None:
        recorder.write()
    _print(report, render_markdown(report), args.out)
    return 0
