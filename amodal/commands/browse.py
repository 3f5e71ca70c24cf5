"""``amodal browse DATASET --out SITE``: a static site to look at a dataset and its results.

The site opens from the file system in any web browser (no server, nothing loaded from outside):
``SITE/index.html`` lists the images as thumbnails, paged, with filters (split, class, how hidden
an instance is, number of instances, single- or multi-object scene, source, grasp outcome) and
sort orders (most hidden first, worst IoU first, ...); each image has a page with colour, depth
(colour-mapped, invalid pixels striped), each instance's visible / amodal / hidden part switched
on and off, the instance table and the scene's provenance.

``--eval`` adds each instance's IoU (and a list of all instances, worst first); with the
predictions saved by ``amodal eval --save-predictions DIR`` the predicted amodal masks are shown
beside the ground truth. ``--grasp`` adds each grasp trial (pixel, region, outcome).
Rebuilding into the same SITE redraws only the images whose inputs changed.
"""
from __future__ import annotations

import argparse

from amodal.commands.options import add_dataset, add_workers


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``browse``."""
    p = sub.add_parser("browse", help="build a static web site to browse a dataset and its results",
                       description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_dataset(p)
    p.add_argument("--out", required=True, metavar="SITE",
                   help="output folder of the site (new, or a site built before: brought up to date)")
    p.add_argument("--eval", metavar="report.json", default=None,
                   help="an 'amodal eval --out' report of DATASET: per-instance IoUs, worst first")
    p.add_argument("--predictions", metavar="DIR", default=None,
                   help="the predictions saved with 'amodal eval --save-predictions DIR' (default: the "
                        "folder the --eval report records, if any)")
    p.add_argument("--grasp", metavar="replay.json", default=None,
                   help="an 'amodal grasp replay --out' report on DATASET: grasp pixel, region and "
                        "outcome (Good / Poor / Fail) of each trial")
    p.add_argument("--title", default=None, help="title of the site (default: the dataset's name)")
    add_workers(p, help="parallel worker processes drawing the pictures (default 1); the site is identical "
                        "for any number")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Build the site and say where it is."""
    from amodal.browse import SiteConfig, build_site
    built = build_site(SiteConfig(dataset=args.manifest, out=args.out, eval_report=args.eval,
                                  predictions=args.predictions, grasp_report=args.grasp, title=args.title,
                                  workers=args.workers))
    print(f"wrote {built.index}: {built.images} images (drew {built.drawn} of {built.chunks} chunks), "
          f"{built.bytes / 1e6:.1f} MB")
    return 0
