"""``amodal manifest info|validate|merge``: inspect, check and join datasets."""
from __future__ import annotations

import argparse
import json

from amodal.commands.options import add_dataset
from manifests.manifest import manifest_path, summary


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``manifest`` and its three actions."""
    parser = sub.add_parser("manifest", help="inspect, validate and merge datasets",
                            description="Inspect, validate and merge datasets in the unified format.")
    actions = parser.add_subparsers(dest="action", metavar="ACTION", required=True)
    info = actions.add_parser("info", help="counts, splits, image sizes, occlusion histogram",
                              description="Print a dataset's counts, splits, image sizes and "
                                          "occlusion histogram (from its manifest alone).")
    add_dataset(info)
    info.add_argument("--json", action="store_true", help="print the summary as JSON")
    info.set_defaults(func=run_info)
    val = actions.add_parser("validate", help="check the manifest's schema, checksums, layout, dtypes and masks",
                             description="Check manifest.json against its JSON Schema "
                                         "(manifests/manifest.schema.json; its faults alone are listed, by "
                                         "JSON path, when there are any), then every shard's sha256, every "
                                         "dataset's shape and dtype, that masks decode and that amodal masks "
                                         "contain visible ones. Exit 1 and list each fault (shard and "
                                         "image) if any.")
    add_dataset(val)
    val.set_defaults(func=run_validate)
    mrg = actions.add_parser("merge", help="join datasets or the slices of a sharded job",
                             description="Join datasets into one. Slices of one job "
                                         "(generate --shard I/N) merge into exactly what one "
                                         "machine would have written.")
    mrg.add_argument("inputs", nargs="+", metavar="DATASET", help="the datasets to join (manifest.json or folder each)")
    mrg.add_argument("--out", required=True, help="output folder (must not hold a dataset)")
    mrg.set_defaults(func=run_merge)


def run_info(args: argparse.Namespace) -> int:
    """Print the dataset's summary (``manifests.manifest.summary``), as text or JSON."""
    s = summary(args.manifest)
    if args.json:
        print(json.dumps(s, indent=1))
        return 0
    print(f"{s['name']}  ({s['manifest']}, made by {s['producer']})")
    print(f"  images {s['images']}, instances {s['instances']} ({s['occluded_instances']} occluded), "
          f"{s['shards']} shards, {s['bytes'] / 1e6:.1f} MB")
    print("  splits: " + (", ".join(f"{k} {v}" for k, v in s["splits"].items()) or "none"))
    print("  image sizes: " + ", ".join(f"{k} ({v})" for k, v in s["image_sizes"].items()))
    if len(s["categories"]) > 1:
        print("  classes: " + ", ".join(f"{k} {v}" for k, v in sorted(s["categories"].items())))
    total = max(1, s["instances"])
    print("  occluded rate:  " + "  ".join(f"{b} % {n} ({100 * n / total:.0f}%)"
                                         for b, n in s["occlusion_histogram"].items()))
    if s["skipped"]:
        print(f"  skipped inputs: {s['skipped']} (see 'skipped' in the manifest)")
    for name, value in s["counters"].items():
        print(f"  {name}: {value}")
    return 0


def run_validate(args: argparse.Namespace) -> int:
    from manifests.validate import validate
    faults = validate(args.manifest)
    for fault in faults:
        print(f"FAULT {fault}")
    path = manifest_path(args.manifest)
    print(f"{path}: {'valid' if not faults else f'{len(faults)} faults'}")
    return 1 if faults else 0


def run_merge(args: argparse.Namespace) -> int:
    from manifests.merge import merge
    out = merge(args.inputs, args.out)
    print(f"merged {len(args.inputs)} datasets into {out}")
    return 0
