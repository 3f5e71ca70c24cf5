"""Argument types shared by several subcommands."""
from __future__ import annotations

import argparse
import logging
import os
from collections.abc import Callable, Mapping

from lacnet.image_augment import BLOB_AXES, EDGE_BAND, EDGE_STEP, WARP_CELL, ImageAugment
from manifests.errors import InputError

log = logging.getLogger(__name__)

SLURM = "slurm"
SHARD_HELP = ("make only the I-th of N disjoint slices of the job (cluster jobs; 0 <= I < N), "
              "or 'slurm': the task's index and count in an 'sbatch --array' job (SLURM_ARRAY_TASK_ID, "
              "SLURM_ARRAY_TASK_COUNT); join the slices with 'amodal manifest merge' (docs/cluster.md)")


def slurm_slice(env: Mapping[str, str]) -> tuple[int, int]:
    """The slice ``(I, N)`` of this task of a Slurm job array, from its environment ``env``:
    I = ``SLURM_ARRAY_TASK_ID``, N = ``SLURM_ARRAY_TASK_COUNT``.

    The array must be numbered 0..N-1 with no gaps (``--array=0-15``; a ``%`` limit is fine), so
    a task's index is its slice; anything else (``--array=1-16``, ``0-30:2``, or ``--array=3`` to
    redo one task, whose count would be 1) is refused: redo one task with ``--shard I/N``.
    """
    missing = [v for v in ("SLURM_ARRAY_TASK_ID", "SLURM_ARRAY_TASK_COUNT") if v not in env]
    if missing:
        raise argparse.ArgumentTypeError(
            f"slurm: {' and '.join(missing)} not set; run it as a task of an 'sbatch --array' job, "
            f"or give I/N")
    try:
        task, count = int(env["SLURM_ARRAY_TASK_ID"]), int(env["SLURM_ARRAY_TASK_COUNT"])
        first = int(env.get("SLURM_ARRAY_TASK_MIN", "0"))
        last = int(env.get("SLURM_ARRAY_TASK_MAX", str(count - 1)))
    except ValueError:
        raise argparse.ArgumentTypeError("slurm: the SLURM_ARRAY_TASK_* variables are not integers") from None
    if (first, last) != (0, count - 1):
        raise argparse.ArgumentTypeError(
            f"slurm: the array's {count} tasks are numbered {first}-{last}, not 0-{count - 1}; submit "
            f"it as --array=0-{count - 1} (to redo one task, give --shard I/N)")
    return task, count


def job_slice(text: str) -> tuple[int, int]:
    """``--shard I/N``: the I-th of N disjoint slices of a job (0-based); ``--shard slurm``: this
    task's slice of a Slurm job array (:func:`slurm_slice`)."""
    if text == SLURM:
        return slurm_slice(os.environ)
    try:
        i, n = (int(v) for v in text.split("/"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected I/N (e.g. 0/4) or slurm, got {text!r}") from None
    return i, n


def value_range(kind: type) -> Callable[[str], tuple]:
    """An argparse type reading ``LO:HI`` as two ``kind`` values; HI below LO is refused."""
    def parse(text: str) -> tuple:
        try:
            lo, hi = (kind(v) for v in text.split(":"))
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected LO:HI (e.g. 1:15), got {text!r}") from None
        if lo > hi:
            raise argparse.ArgumentTypeError(f"{text}: LO must not exceed HI (give the low end first)")
        return lo, hi
    return parse


def positive_int(text: str) -> int:
    """An argparse type for a count that must be at least 1 (``--workers``)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {value}")
    return value


def add_workers(parser: argparse.ArgumentParser, *, help: str = "parallel worker processes (default 1); "
                "the output is identical for any N") -> None:
    """The one ``--workers N`` option of the parallel jobs (generate, convert, occlude, browse)."""
    parser.add_argument("--workers", type=positive_int, default=1, metavar="N", help=help)


def written(path: str, *, images: str = "images") -> str:
    """The line a dataset-writing command ends with: ``wrote PATH: N images (train 3, val 1), M
    instances, K occluded``, from the manifest's stats (``images`` names what an image is)."""
    from manifests.manifest import read_manifest

    manifest = read_manifest(path)
    stats = manifest["stats"]
    splits = ", ".join(f"{k} {len(v)}" for k, v in manifest["splits"].items()) or "none"
    return (f"wrote {path}: {stats.get('num_images', 0)} {images} ({splits}), {stats.get('num_instances', 0)} "
            f"instances, {stats.get('num_occluded', 0)} occluded")


def on_off(text: str) -> bool:
    """An ``on|off`` option's value as a bool."""
    if text not in ("on", "off"):
        raise argparse.ArgumentTypeError(f"expected on or off, got {text!r}")
    return text == "on"


def spelled(value: bool) -> str:
    """How an ``on|off`` option's bool value is written on the command line."""
    return "on" if value else "off"


def add_depth_cut(parser: argparse.ArgumentParser) -> None:
    """``--depth-cut {on,off}`` (``args.depth_cut``): a checkpoint's masks cut by depth."""
    parser.add_argument("--depth-cut", type=on_off, metavar="{on,off}", default=False,
                        help="a checkpoint's amodal masks less each pixel beyond the visible mask whose depth "
                             "shows something more than 2 cm behind the object's nearest visible pixel (the rule "
                             "of the convex-hull-depth baselines, which cut at 1 and 0.5 cm; default off); "
                             "recorded in the report")


DATASET_HELP = "the dataset: its manifest.json, or the folder that holds it"


def add_dataset(parser: argparse.ArgumentParser, *, help: str = DATASET_HELP, required: bool = True) -> None:
    """The one way every subcommand names a dataset: a first positional ``DATASET`` (``args.manifest``).

    ``--manifest DATASET``, the spelling of earlier releases, still works with a deprecation line
    (:func:`settle_dataset`); it is hidden from ``--help``.
    """
    parser.add_argument("manifest", nargs="?", metavar="DATASET", help=help + (" (required)" if required else ""))
    parser.add_argument("--manifest", dest="manifest_option", metavar="DATASET", help=argparse.SUPPRESS)
    parser.set_defaults(dataset_required=required)


def settle_dataset(args: argparse.Namespace, command: str) -> None:
    """Fill ``args.manifest`` from a deprecated ``--manifest``; InputError when the dataset is given
    twice, or not at all where ``command`` needs one."""
    if not hasattr(args, "manifest_option"):
        return
    if args.manifest_option is not None:
        if args.manifest is not None:
            raise InputError(f"{command}: the dataset given twice ({args.manifest} and --manifest "
                             f"{args.manifest_option}); give it once, as the first argument")
        log.warning("%s: --manifest is deprecated; give the dataset as the first argument: %s %s ...",
                    command, command, args.manifest_option)
        args.manifest = args.manifest_option
    if args.manifest is None and args.dataset_required:
        raise InputError(f"{command} needs a dataset: {command} DATASET ... (its manifest.json or folder)")


def add_image_augment(group: argparse._ArgumentGroup, *, small: ImageAugment, off: str) -> None:
    """The photometric training augmentation options, one per ``lacnet.image_augment.ImageAugment``
    field (dest = the field); ``small`` is the cpu-small preset (its values are the defaults shown),
    ``off`` names the preset that has them all off."""
    helps = {
        "brightness": "multiply RGB by a factor drawn in 1 +- B",
        "contrast": "scale RGB about its mean grey by a factor drawn in 1 +- C",
        "saturation": "scale each pixel's colour about its grey by a factor drawn in 1 +- S",
        "hue": "turn the hue by up to H of a full turn (0..0.5)",
        "blur": "Gaussian blur, sigma drawn in 0..BLUR pixels",
        "rgb_noise": "Gaussian pixel noise, sigma drawn in 0..N 8-bit levels",
        "depth_noise": "depth noise growing with distance, sigma a (z / 1 m)^2 with a drawn in MM/4..MM millimetres "
                       "(a Kinect-type sensor: 1-4 mm at 1 m)",
        "depth_warp": f"add a smooth random depth field (a node every {WARP_CELL} px) of sigma MM millimetres",
        "depth_holes": f"zero the depth in random ellipses ({BLOB_AXES[0]:g}-{BLOB_AXES[1]:g} px semi-axes) "
                       "covering up to this fraction of the image (0..1); the models inpaint them as they do a "
                       "real sensor's holes",
        "edge_holes": f"zero the depth on the far side of depth steps (over {EDGE_STEP * 100:g} cm, within {EDGE_BAND} "
                      "px) in stretches drawn with this probability (0..1): a real sensor's edge shadows",
        "grey": "drop the colour (each pixel to its grey) with this probability (0..1)",
    }
    metavars = {"depth_noise": "MM", "depth_warp": "MM", "rgb_noise": "N", "blur": "BLUR", "grey": "P"}
    for name, text in helps.items():
        group.add_argument(f"--{name.replace('_', '-')}", type=float, default=None,
                           metavar=metavars.get(name, name[0].upper()),
                           help=f"training only: {text}; 0 = off (default: the preset's, cpu-small "
                                f"{getattr(small, name):g}, {off} 0)")
