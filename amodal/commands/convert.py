"""``amodal convert FORMAT SRC --out DIR``: a source dataset -> the unified format, FORMAT one of the
registered converters (``converters.CONVERTERS``: uoais-sim, osd-amodal, bop, rgbd-folder and any a
plug-in adds), run by ``converters.convert``.

Conversion runs as a sharded job (``manifests.jobs``): ``--workers N`` gives identical output for
any N, a killed run resumes when the same command is run again, and ``--on-error skip`` records
bad inputs under the manifest's ``skipped``.
"""
from __future__ import annotations

import argparse

from amodal.commands.options import SHARD_HELP, add_workers, job_slice, written
from converters import CONVERTERS, Converter, convert


def _common(parser: argparse.ArgumentParser, entry: Converter) -> None:
    parser.add_argument("--out", required=True, help="output folder (manifest.json and shards/); "
                                                     "rerun the same command on it to resume")
    add_workers(parser)
    parser.add_argument("--on-error", choices=("fail", "skip"), default="fail",
                        help="on a bad input: fail = stop with one line naming the file and fault "
                             "(exit 2, no manifest written; default); skip = leave that image out and "
                             "list it with the reason under 'skipped' in the manifest")
    parser.add_argument("--limit", type=int, default=None,
                        help="convert only the first N images (in source order), for quick tries")
    parser.add_argument("--shard-size", type=int, default=entry.shard_size,
                        help=f"images per output shard (default {entry.shard_size}); a resumed run keeps "
                             "finished shards")
    parser.add_argument("--shard", type=job_slice, default=None, metavar="I/N|slurm",
                        help=SHARD_HELP)


def register(sub: argparse._SubParsersAction) -> None:
    """Add ``convert`` and one format per registered converter."""
    parser = sub.add_parser("convert", help="convert UOAIS-Sim, OSD-amodal, BOP or real frames to the unified format",
                            description="Convert a public amodal dataset to the unified format "
                                        "(manifest.json + HDF5 shards), in parallel and resumably.")
    formats = parser.add_subparsers(dest="source_format", metavar="FORMAT", required=True)
    for name, entry in CONVERTERS.items():
        fmt = formats.add_parser(name, help=entry.help, description=entry.description)
        entry.add_options(fmt)
        _common(fmt, entry)
        fmt.set_defaults(func=run, source=name)


def run(args: argparse.Namespace) -> int:
    """Convert, then say what was written, the converter's counters and how many inputs were skipped."""
    from amodal.runtime import package_version
    from manifests.manifest import read_manifest

    options = {dest: getattr(args, dest) for dest in CONVERTERS.get(args.source).option_defaults()}
    path = convert(args.source, args.src, args.out, options, workers=args.workers, on_error=args.on_error,
                   limit=args.limit, shard_size=args.shard_size, slice_=args.shard, version=package_version())
    print(written(str(path)))
    manifest = read_manifest(path)
    for counter, value in sorted(manifest["stats"].get("counters", {}).items()):
        if value:
            print(f"  {counter}: {value}")
    skipped = manifest.get("skipped", [])
    if skipped:
        print(f"skipped {len(skipped)} inputs, listed with the reasons under 'skipped' in the manifest")
    return 0
