"""``amodal eval``: score an amodal method on a manifest split with both published protocols.

Prints the report as markdown tables and writes it as JSON with ``--out``; the report records
everything that changes a number (split, method, checkpoint sha256, visible source, crop box).

Visible masks (``--visible``): the ground truth's, a trained segmenter's or SAM's run on each
image, or a detections file (an ``.npz`` written with ``numpy.savez_compressed`` holding, for
every image key of the split, ``<key>/masks`` (K, H, W) bool or uint8 (non-zero = inside) and
either ``<key>/instance_ids`` (K,) int, the manifest instance id each mask was matched to, or
``<key>/scores`` and ``<key>/categories`` of a segmenter; ``amodal.evaluation.write_detections`` writes
one). Detections without instance ids are matched to the ground truth by the Hungarian algorithm
on visible-mask IoU: a missed instance scores IoU 0, a false detection lowers the per-image
precision; the report's ``visible`` row is the quality of the fed visible masks themselves.
"""
from __future__ import annotations

import argparse

from amodal.commands.options import add_dataset, add_depth_cut
from amodal.predictors import method_help
from amodal.runtime import package_version
from amodal.visible_sources import spec_help
from lacnet.crop_box import CROP_BOXES


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``eval`` subcommand."""
    p = subparsers.add_parser("eval", help="evaluate amodal masks (mIoU full/occ and OSD scene metrics)",
                              description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_dataset(p, help="the dataset to evaluate on: its manifest.json, or the folder that holds it")
    p.add_argument("--split", metavar="S", default=None,
                   help="evaluate this split of the dataset only (default: every image)")
    p.add_argument("--method", required=True, metavar="METHOD", help=method_help())
    p.add_argument("--visible", default="gt", metavar="SPEC", help=spec_help())
    p.add_argument("--crop-box", choices=CROP_BOXES, default="visible",
                   help="box the checkpoint crops each instance by: the visible mask's (default, "
                        "as the paper) or the ground-truth amodal box (the public code's leak); "
                        "recorded in the report")
    p.add_argument("--device", default="cpu",
                   help="torch device a checkpoint runs on, e.g. cpu or cuda (default cpu)")
    add_depth_cut(p)
    p.add_argument("--out", metavar="report.json", default=None,
                   help="also write the full report as JSON here (with every instance's IoUs under "
                        "per_instance)")
    p.add_argument("--save-predictions", metavar="DIR", default=None,
                   help="also write the predicted amodal masks as a dataset in the unified format "
                        "(same keys; visible = the masks fed to the method, amodal = its prediction) "
                        "into DIR, recorded in the report; 'amodal browse --eval' shows them beside "
                        "the ground truth")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Evaluate, print the markdown tables, write the JSON report if asked."""
    from amodal.evaluation import evaluate, render_markdown
    from amodal.evaluation.saved import evaluate_saving
    from amodal.predictors import resolve
    from amodal.visible_sources import resolve_visible
    from manifests import atomic

    predictor = resolve(args.method, crop_box=args.crop_box, device=args.device, depth_cut=args.depth_cut)
    visible = resolve_visible(args.visible, device=args.device)
    if args.save_predictions:
        report = evaluate_saving(args.manifest, predictor, args.save_predictions, visible=visible,
                                 split=args.split, name=args.method, visible_name=args.visible)
    else:
        report = evaluate(args.manifest, predictor, visible=visible, split=args.split, name=args.method,
                          visible_name=args.visible)
        report["settings"]["predictions"] = None
    report["settings"]["toolkit_version"] = package_version()
    if args.out:
        atomic.write_json(args.out, report)
    print(render_markdown(report), end="")
    return 0
