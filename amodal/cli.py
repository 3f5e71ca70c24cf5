"""Entry point of the ``amodal`` command: parse the arguments and run the chosen subcommand, which
turns its options into library calls (names into predictors and visible sources with
``amodal.predictors`` and ``amodal.visible_sources``) and prints what they return; bad input
(``manifests.errors.InputError``) becomes one line on stderr and exit status 2.

Each subcommand lives in ``amodal/commands/<name>.py`` with ``register(subparsers)``; those modules
import nothing heavy (torch, pybullet, bpy) at import time, so ``amodal --help`` starts fast.
"""
from __future__ import annotations

import argparse
import importlib
import logging
import os
import sys

from amodal.commands.options import settle_dataset
from amodal.extras import missing_extra
from amodal.runtime import package_version, set_up_process
from manifests.errors import ConfigError, InputError

COMMANDS = ["demo", "generate", "convert", "occlude", "export", "manifest", "show", "train", "segment", "eval",
            "predict", "grasp", "browse"]

log = logging.getLogger("amodal")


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


def chosen(parser: argparse.ArgumentParser, args: argparse.Namespace) -> argparse.ArgumentParser:
    """The parser of the subcommand ``args`` ran (``amodal grasp replay``'s, say)."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return chosen(action.choices[getattr(args, action.dest)], args)
    return parser


def option_for(parser: argparse.ArgumentParser, args: argparse.Namespace, dest: str) -> str | None:
    """The option string of the chosen subcommand that fills ``dest`` (``--objects-per-scene``)."""
    return next((action.option_strings[0] for action in chosen(parser, args)._actions
                 if action.dest == dest and action.option_strings), None)


def error_line(exc: InputError, parser: argparse.ArgumentParser, args: argparse.Namespace) -> str:
    """The one-line message of ``exc``, led by the option it is about when there is one."""
    option = option_for(parser, args, exc.field) if isinstance(exc, ConfigError) else None
    return f"amodal: error: {option + ': ' if option else ''}{exc}"


def main(argv: list[str] | None = None) -> int:
    """Run one subcommand; bad input prints ``amodal: error: ...`` and returns 2."""
    parser = build_parser()
    args = parser.parse_args(argv)
    set_up_process(logging.DEBUG if args.debug else logging.INFO)
    try:
        settle_dataset(args, chosen(parser, args).prog)
        code = int(args.func(args) or 0)
        sys.stdout.flush()  # here, so that a closed pipe is caught below and not at exit
        return code
    except InputError as exc:
        if args.debug:
            raise
        print(error_line(exc, parser, args), file=sys.stderr)
        return 2
    except ModuleNotFoundError as exc:
        message = missing_extra(exc, chosen(parser, args).prog)
        if message is None or args.debug:
            raise
        print(f"amodal: error: {message}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("amodal: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # the reader of our output (``| head``) has gone: stop quietly, as a shell tool does; stdout
        # is pointed at /dev/null so that the interpreter's last flush does not fail again
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


if __name__ == "__main__":
    sys.exit(main())
