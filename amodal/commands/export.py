"""``amodal export uoais-coco MANIFEST --out DIR``: any dataset -> a UOAIS-Sim-style tree.

Converting the tree back (``amodal convert uoais-sim DIR --depth-scale S``) gives bit-identical
RGB and masks, and depth within the PNG quantisation (at most S / 2 off; exact for uint16 source
depth at scale S). See ``converters.uoais_coco``.
"""
from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``export`` and its formats."""
    parser = sub.add_parser("export", help="export a dataset for other tools (UOAIS-Sim COCO layout)",
                            description="Export a dataset in the unified format to another layout.")
    formats = parser.add_subparsers(dest="target_format", metavar="FORMAT", required=True)
    coco = formats.add_parser(
        "uoais-coco", help="UOAIS-Sim-style tree: COCO JSON with RLE masks + colour and depth PNGs",
        description="Write annotations/coco_anns_uoais_sim_<split>.json and <split>/<scene>/{color,depth}/"
                    "<id>.png, as UOAIS-Sim, so UOAIS-Net, C2F-Seg and LAC-Net train on the data "
                    "unchanged. Converting it back with 'amodal convert uoais-sim DIR --depth-scale S' "
                    "gives bit-identical RGB and masks; depth is quantised to uint16 counts of S metres "
                    "(at most S/2 off, exact when the source depth was uint16 at scale S).")
    coco.add_argument("manifest", help="manifest.json of the dataset, or the folder that holds it")
    coco.add_argument("--out", required=True, help="output folder of the UOAIS-Sim-style tree")
    coco.add_argument("--depth-scale", type=float, default=1e-4,
                      help="metres per depth count in the depth PNGs (default 1e-4 = 0.1 mm, as "
                           "UOAIS-Sim; covers 0..6.55 m)")
    coco.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from converters.uoais_coco import export

    counts = export(args.manifest, args.out, depth_scale=args.depth_scale)
    splits = ", ".join(f"{k} {v}" for k, v in counts.items()) or "none"
    print(f"wrote {args.out}: {sum(counts.values())} images ({splits})")
    return 0
