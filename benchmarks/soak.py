"""Memory over growing work: each stage's peak resident memory at several sizes, and the MB that
each further unit of work adds.

    python -m benchmarks.soak [--stages generate-foam,...] [--sizes 50,200,800]
                              [--blender-sizes 10,40,160] [--train-steps 25,100,400] [--quick]

Every run is a fresh ``python -m amodal ...`` process with one worker, so the stage runs in that
process; its peak is the kernel's maximum resident set size of it (``wait4``'s ``ru_maxrss``,
what ``/usr/bin/time -v`` prints). That figure also counts the launching process's size at the
fork, so this script imports nothing large and makes its fixtures in child processes too. Runs
get one thread each (``OMP_NUM_THREADS=1``): the figures are memory, not speed, and PyTorch's
threads slow to a crawl on a busy machine. A stage whose memory is flat adds about 0 MB per
unit from one size to the next; a leak shows as the same slope at every size. Stages, by unit:

- ``generate-foam``, ``generate-nofoam``: ``amodal generate`` scenes (PyBullet renderer, one
  view of ``--width`` x ``--height``, 3-8 objects, foam 1-5 cm or none);
- ``generate-blender``: the same foam scenes through ``--renderer blender`` (4 paths per pixel);
- ``convert``: UOAIS-Sim images (640x480 fixture, 20 instances) through ``amodal convert``;
- ``train``: ``amodal train`` steps (``cpu-small`` at 64 px, batch 4) on the smallest foam set;
- ``eval``: images of the foam sets scored by ``amodal eval --method convex-hull``;
- ``grasp``: ``amodal grasp replay --masks gt-amodal`` trials on single-object foam scenes.

What a stage reads (fixtures, scenes to evaluate or grasp) is made first and not counted.
``--quick`` runs every stage at sizes 3 and 9 (a smoke run; its slopes are warm-up).
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
AMODAL = [sys.executable, "-m", "amodal"]
STAGES = ("generate-foam", "generate-nofoam", "generate-blender", "convert", "train", "eval", "grasp")
CONVERT_SIZE = (640, 480)
CONVERT_INSTANCES = 20
GRASP_SPARE = 1.1  # single-object scenes per trial asked for: a few objects show too few pixels
WRITE_UOAIS = ("import sys; from pathlib import Path; from amodal.testing import source_trees; "
               "source_trees.write_uoais_sim(Path(sys.argv[1]), {'train': int(sys.argv[2])}, "
               f"{CONVERT_SIZE}, {CONVERT_INSTANCES})")


@dataclass
class Stage:
    """One stage: its unit of work, sizes, and ``command(size)`` (which may make its inputs first)."""

    name: str
    unit: str
    sizes: list[int]
    command: Callable[[int], list[str]]


def measure(command: list[str], log: Path) -> tuple[float, float]:
    """(peak resident MB, wall seconds) of ``command`` run to its end from the repository root;
    what it prints goes to ``log``."""
    start = time.perf_counter()
    with open(log, "w") as out:
        proc = subprocess.Popen(command, stdout=out, stderr=subprocess.STDOUT, cwd=ROOT,
                                env=dict(os.environ, OMP_NUM_THREADS="1"))
        _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode != 0:
        raise SystemExit(f"failed ({proc.returncode}): {' '.join(command)}\n{log.read_text()[-2000:]}")
    return usage.ru_maxrss / 1024, time.perf_counter() - start


def ensure(manifest: Path, command: list[str], log: Path) -> Path:
    """``manifest``, made (unmeasured) by ``command`` when missing."""
    if not manifest.exists():
        measure(command, log)
    return manifest


def stages(tmp: Path, args: argparse.Namespace) -> dict[str, Stage]:
    """Every stage, with its data in the scratch folder ``tmp``."""
    image = ["--views", "1", "--width", str(args.width), "--height", str(args.height), "--val-fraction", "0"]

    def generate(name: str, n: int, *extra: str) -> list[str]:
        return [*AMODAL, "generate", "--out", str(tmp / f"{name}-{n}"), "--scenes", str(n), *image,
                "--objects-per-scene", "3:8", "--workers", "1", *extra]

    def foam_set(n: int) -> Path:
        return ensure(tmp / f"generate-foam-{n}" / "manifest.json", generate("generate-foam", n, "--foam-depth", "1:5"),
                      tmp / f"prepare-foam-{n}.log")

    def convert(n: int) -> list[str]:
        root = tmp / "UOAIS-Sim"
        if not root.exists():
            measure([sys.executable, "-c", WRITE_UOAIS, str(root), str(max(args.sizes))], tmp / "prepare-uoais.log")
        return [*AMODAL, "convert", "uoais-sim", str(root), "--split", "train", "--limit", str(n),
                "--out", str(tmp / f"convert-{n}"), "--workers", "1"]

    def train(n: int) -> list[str]:
        return [*AMODAL, "train", str(foam_set(args.sizes[0])), "--preset", "cpu-small",
                "--size", "64", "--batch-size", "4", "--steps", str(n), "--workers", "0", "--device", "cpu",
                "--checkpoint-every", str(n), "--out", str(tmp / f"train-{n}")]

    def grasp(n: int) -> list[str]:
        scenes = str(int(max(args.sizes) * GRASP_SPARE) + 1)
        manifest = ensure(tmp / "grasp-scenes" / "manifest.json",
                          [*AMODAL, "generate", "--out", str(tmp / "grasp-scenes"), "--scenes", scenes, *image,
                           "--objects-per-scene", "1:1", "--foam-cover", "0.3:0.7", "--foam-depth", "1:3"],
                          tmp / "prepare-grasp.log")
        return [*AMODAL, "grasp", "replay", str(manifest), "--masks", "gt-amodal",
                "--trials", str(n), "--out", str(tmp / f"grasp-{n}.json")]

    return {s.name: s for s in [
        Stage("generate-foam", "scene", args.sizes, lambda n: generate("generate-foam", n, "--foam-depth", "1:5")),
        Stage("generate-nofoam", "scene", args.sizes, lambda n: generate("generate-nofoam", n, "--foam-depth", "0:0")),
        Stage("generate-blender", "scene", args.blender_sizes,
              lambda n: generate("generate-blender", n, "--foam-depth", "1:5", "--renderer", "blender",
                                 "--samples", "4")),
        Stage("convert", "image", args.sizes, convert),
        Stage("train", "step", args.train_steps, train),
        Stage("eval", "image", args.sizes,
              lambda n: [*AMODAL, "eval", str(foam_set(n)), "--method", "convex-hull",
                         "--out", str(tmp / f"eval-{n}.json")]),
        Stage("grasp", "trial", args.sizes, grasp)]}


def soak(stage: Stage, tmp: Path) -> None:
    """Run ``stage`` at each of its sizes; print each peak and the MB per unit since the size before."""
    peaks: list[float] = []
    for k, n in enumerate(stage.sizes):
        peak, wall = measure(stage.command(n), tmp / f"{stage.name}-{n}.log")
        prev = stage.sizes[k - 1]
        growth = f"   {(peak - peaks[-1]) / (n - prev):+7.3f} MB/{stage.unit} since {prev}" if peaks else ""
        print(f"{stage.name:16s} {n:5d} {stage.unit + 's':6s} peak {peak:7.1f} MB {wall:7.1f} s{growth}", flush=True)
        peaks.append(peak)
    if len(peaks) > 2:
        first, last = stage.sizes[0], stage.sizes[-1]
        print(f"{'':16s} after the first {first} {stage.unit}s: {(peaks[-1] - peaks[0]) / (last - first):+.3f} "
              f"MB/{stage.unit}", flush=True)


def sizes(text: str) -> list[int]:
    """``50,200,800`` -> [50, 200, 800] (increasing, >= 1)."""
    values = [int(v) for v in text.split(",")]
    if values != sorted(set(values)) or values[0] < 1:
        raise argparse.ArgumentTypeError(f"need increasing sizes >= 1, got {text!r}")
    return values


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--stages", default=",".join(STAGES), help=f"comma-separated, of {', '.join(STAGES)}")
    parser.add_argument("--sizes", type=sizes, default=[50, 200, 800],
                        help="scenes, images or trials per run (default 50,200,800)")
    parser.add_argument("--blender-sizes", type=sizes, default=[10, 40, 160],
                        help="scenes per Blender run (default 10,40,160)")
    parser.add_argument("--train-steps", type=sizes, default=[25, 100, 400],
                        help="steps per training run (default 25,100,400)")
    parser.add_argument("--width", type=int, default=160, help="generated image width (default 160)")
    parser.add_argument("--height", type=int, default=120, help="generated image height (default 120)")
    parser.add_argument("--quick", action="store_true", help="every stage at sizes 3,9 (a smoke run)")
    parser.add_argument("--keep", default=None, metavar="DIR", help="scratch folder to keep (default: a temporary one)")
    args = parser.parse_args()
    if args.quick:
        args.sizes = args.blender_sizes = args.train_steps = [3, 9]
    chosen = args.stages.split(",")
    unknown = sorted(set(chosen) - set(STAGES))
    if unknown:
        parser.error(f"unknown stages {', '.join(unknown)} (known: {', '.join(STAGES)})")
    print(f"python {sys.version.split()[0]}, {os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.1f}; "
          f"generated images {args.width}x{args.height}, one view; one worker, one thread", flush=True)
    with tempfile.TemporaryDirectory() as scratch:
        tmp = Path(args.keep or scratch)
        tmp.mkdir(parents=True, exist_ok=True)
        table = stages(tmp, args)
        for name in chosen:
            soak(table[name], tmp)


if __name__ == "__main__":
    main()
