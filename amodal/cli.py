"""Entry point of the ``amodal`` command: parse, call one library function, print.

Each subcommand lives in ``amodal/commands/<name>.py`` with ``register(subparsers)``; those modules
import nothing heavy (torch, pybullet, bpy) at import time, so ``amodal --help`` starts fast.
"""
from __future__ import annotations

import argparse
import importlib
import logging
import sys
from importlib.metadata import PackageNotFoundError, version

from manifests.errors import InputError

COMMANDS = ["demo", "generate", "convert", "export", "manifest", "show", "train", "eval", "predict", "grasp"]

log = logging.getLogger("amodal")


def package_version() -> str:
    """The installed distribution's version (``0+unknown`` when run from a bare checkout)."""
    try:
        return version("amodal-grasp")
    except PackageNotFoundError:
        return "0+unknown"


def build_parser() -> argparse.ArgumentParser:
    """The full argument parser with every subcommand registered."""
    parser = argparse.ArgumentParser(
        prog="amodal",
        description="Amodal perception for robotic grasping under occlusion: generate foam scenes, "
                    "convert benchmarks, train and evaluate LAC-Net, replay grasps.")
    parser.add_argument("--version", action="version", version=f"amodal {package_version()}")
    parser.add_argument("--debug", action="store_true",
                        help="show full tracebacks and debug logging instead of one-line errors")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in COMMANDS:
        importlib.import_module(f"amodal.commands.{name}").register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run one subcommand; bad input prints ``amodal: error: ...`` and returns 2."""
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=logging.DEBUG if args.debug else logging.INFO,
                        format="%(message)s", stream=sys.stderr)
    try:
        return int(args.func(args) or 0)
    except InputError as exc:
        if args.debug:
            raise
        print(f"amodal: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("amodal: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
