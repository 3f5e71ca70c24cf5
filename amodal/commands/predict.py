"""``amodal predict``: complete one visible mask of one RGB-D frame with a trained checkpoint."""
from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``predict``."""
    parser = sub.add_parser(
        "predict", help="predict the amodal mask of one object in one RGB-D frame",
        description="Crop about the visible mask, run LAC-Net, paste the amodal mask back. "
                    "Writes OUT (uint8 PNG, 255 inside) and OUT's stem + '_overlay.png' "
                    "(the RGB image with the visible part and the predicted hidden part tinted).")
    parser.add_argument("--checkpoint", required=True, help="RUN/checkpoint.pt from amodal train")
    parser.add_argument("--rgb", required=True, help="colour image (8-bit PNG/JPEG)")
    parser.add_argument("--depth", required=True,
                        help="depth image, single channel (16-bit PNG), 0 = invalid")
    parser.add_argument("--visible", required=True,
                        help="visible mask of the object, same size (channel 0 > 0 is inside)")
    parser.add_argument("--depth-scale", type=float, default=1e-3,
                        help="metres per depth count (default 0.001: millimetres)")
    parser.add_argument("--device", default="cpu", help="torch device (default: cpu)")
    parser.add_argument("--out", required=True, help="output amodal mask PNG")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from lacnet.predict import predict_files
    mask_path, overlay_path = predict_files(
        args.checkpoint, args.rgb, args.depth, args.visible, args.out,
        depth_scale=args.depth_scale, device=args.device)
    print(f"wrote {mask_path} and {overlay_path}")
    return 0
