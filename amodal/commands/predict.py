"""``amodal predict``: complete the visible mask of one object in one RGB-D frame with a trained
checkpoint, the visible mask given as a file or found by a segmenter and named by a text target."""
from __future__ import annotations

import argparse

from amodal.visible_sources import spec_help


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``predict``."""
    parser = sub.add_parser(
        "predict", help="predict the amodal mask of one object in one RGB-D frame",
        description="Find the object's visible mask (a mask file, or a segmenter's detection named by "
                    "--target), crop about it, run LAC-Net, paste the amodal mask back. Writes OUT (uint8 "
                    "PNG, 255 inside) and OUT's stem + '_overlay.png' (the RGB image with the visible part "
                    "and the predicted hidden part tinted).")
    parser.add_argument("--checkpoint", required=True, help="RUN/checkpoint.pt from amodal train")
    parser.add_argument("--rgb", required=True, help="colour image (8-bit PNG/JPEG)")
    parser.add_argument("--depth", required=True,
                        help="depth image, single channel (16-bit PNG), 0 = invalid")
    parser.add_argument("--visible", required=True, metavar="MASK|SPEC",
                        help="a visible-mask image of the object, same size (channel 0 > 0 is inside), or "
                             "where to find it: " + spec_help(ground_truth=False)
                             + " (a file written for this frame by 'amodal segment predict --rgb')")
    parser.add_argument("--target", default=None, metavar="TEXT",
                        help="which detection to complete: '[colour] category' such as 'blue bowl' (a basic "
                             "colour term and a class of the segmenter); needed when the source finds more than "
                             "one object")
    parser.add_argument("--depth-scale", type=float, default=1e-3,
                        help="metres per depth count (default 0.001: millimetres)")
    parser.add_argument("--device", default="cpu", help="torch device (default: cpu)")
    parser.add_argument("--out", required=True, help="output amodal mask PNG")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Complete the object (``amodal.frame_prediction.predict_frame``) and say what was completed."""
    from amodal.frame_prediction import predict_frame
    done = predict_frame(args.checkpoint, args.rgb, args.depth, args.visible, args.out, target=args.target,
                         depth_scale=args.depth_scale, device=args.device)
    print(f"completed {done.what}: wrote {done.mask} and {done.overlay}")
    return 0
