"""``amodal export``: any dataset -> a layout other tools read.

- ``amodal export coco DATASET --out DIR``: standard COCO instance JSON (visible masks as
  ``segmentation``, amodal masks alongside) and colour PNGs, for detectors and pycocotools'
  ``COCOeval``. See ``converters.coco_export``.
- ``amodal export uoais-coco DATASET --out DIR``: a UOAIS-Sim-style tree. Converting it back
  (``amodal convert uoais-sim DIR --depth-scale S``) gives bit-identical RGB and masks, and depth
  within the PNG quantisation (at most S / 2 off; exact for uint16 source depth at scale S). See
  ``converters.uoais_export``.
"""
from __future__ import annotations

import argparse

from amodal.commands.options import add_dataset


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``export`` and its formats."""
    parser = sub.add_parser("export", help="export a dataset for other tools (standard COCO, UOAIS-Sim layout)",
                            description="Export a dataset in the unified format to another layout.")
    formats = parser.add_subparsers(dest="target_format", metavar="FORMAT", required=True)
    register_coco(formats)
    coco = formats.add_parser(
        "uoais-coco", help="UOAIS-Sim-style tree: COCO JSON with RLE masks + colour and depth PNGs",
        description="Write annotations/coco_anns_uoais_sim_<split>.json and <split>/<scene>/{color,depth}/"
                    "<id>.png, as UOAIS-Sim, so UOAIS-Net, C2F-Seg and LAC-Net train on the data "
                    "unchanged. Converting it back with 'amodal convert uoais-sim DIR --depth-scale S' "
                    "gives bit-identical RGB and masks; depth is quantised to uint16 counts of S metres "
                    "(at most S/2 off, exact when the source depth was uint16 at scale S).")
    add_dataset(coco)
    coco.add_argument("--out", required=True, help="output folder of the UOAIS-Sim-style tree")
    coco.add_argument("--depth-scale", type=float, default=1e-4,
                      help="metres per depth count in the depth PNGs (default 1e-4 = 0.1 mm, as "
                           "UOAIS-Sim; covers 0..6.55 m)")
    coco.set_defaults(func=run)


def register_coco(formats: argparse._SubParsersAction) -> None:
    """Add ``export coco``."""
    coco = formats.add_parser(
        "coco", help="standard COCO instance JSON (visible masks, amodal ones alongside) + colour PNGs",
        description="Write annotations/instances_<split>.json and images/<split>/<key>.png (one JSON per "
                    "split; images in no split go to 'unsplit', a dataset without splits is 'all'). "
                    "'segmentation' is the visible mask as compressed RLE, 'area' its pixel count, 'bbox' "
                    "its pycocotools box; amodal_segmentation, amodal_area, amodal_bbox, occluded_mask, "
                    "occluded_rate and instance_id carry the amodal annotation. Fully hidden instances "
                    "are kept with iscrowd 1 and ignore 1, so COCOeval ignores them. Image ids are unique "
                    "over all split files, so detector results on any of them can be fed back with "
                    "--visible coco:RESULTS.json,gt=DIR (amodal eval, grasp, predict).")
    add_dataset(coco, help="manifest.json of the dataset, or the folder that holds it")
    coco.add_argument("--out", required=True, metavar="DIR",
                      help="output folder: annotations/ and images/ are written into it (files already "
                           "there under the same names are replaced)")
    coco.set_defaults(func=run_coco)


def wrote(out: str, images: dict[str, int]) -> str:
    """``wrote OUT: N images (train 3, val 1)``: how an export's line starts (``images`` per split)."""
    splits = ", ".join(f"{k} {v}" for k, v in images.items()) or "none"
    return f"wrote {out}: {sum(images.values())} images ({splits})"


def run_coco(args: argparse.Namespace) -> int:
    """Export the dataset as COCO and say what was written."""
    from converters.coco_export import export

    done = export(args.manifest, args.out)
    print(f"{wrote(args.out, done.images)}, {done.instances} instances, {len(done.categories)} categories")
    return 0


def run(args: argparse.Namespace) -> int:
    """Export the dataset in the UOAIS-Sim layout and say what was written."""
    from converters.uoais_export import export

    print(wrote(args.out, export(args.manifest, args.out, depth_scale=args.depth_scale)))
    return 0
