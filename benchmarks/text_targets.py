"""The raw-frame chain's text-target grasps on EVERY held-out target of finished demo runs (the
demo replays only the first 60): the chain (segmenter -> LAC-Net -> amodal centre) against the
visible centre of the same detections, per seed and pooled over the seeds, with the exact sign
test on Good vs not counting one pair per target object of a scene (its views averaged), over
all targets and over the targets the detections named correctly that are at least a quarter
hidden (where the two points can differ).

    python -m benchmarks.text_targets demo-0 demo-10 demo-20

Each argument is the ``--out`` folder of a finished ``amodal demo --seed S``. Its two replays
(``--target each`` on the held-out scenes, the demo's own segmenter detections and LAC-Net;
about 8 minutes for a demo's ~470 targets on two cores, two replays at a time) are written to
``grasp/all-targets-chain.json`` and ``grasp/all-targets-detected-visible.json`` in the folder
and reused while they record the same LAC-Net checkpoint and prediction options.
"""
from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

import numpy as np

from amodal.demo.chain import CHAIN, DETECTED_VISIBLE, detected_jobs
from amodal.demo.job import JOB_NAME, lacnet_depth_cut
from amodal.demo.replays import replay_jobs
from amodal.demo.report_chain import names_target
from amodal.evaluation.compare import paired, scenes_of, unit_sign_test
from amodal.grasp import ReplayConfig
from benchmarks.demo_seeds import report, seeded
from manifests.errors import InputError

SOURCES = (CHAIN, DETECTED_VISIBLE)
HIDDEN = 0.25  # occluded rate from which a target counts as hidden


def replays(folder: Path) -> dict[str, list[dict]]:
    """``{source: trials}`` of the chain and the visible centre on every held-out target of the
    demo folder ``folder`` (module docstring), each trial's key prefixed with the run's seed."""
    segmenter, found = folder / "segment/checkpoint.pt", folder / "segment/heldout-detections.npz"
    seed = report(folder, "run", "config.json")["seed"]
    for path in (folder / "run/checkpoint.pt", found):
        if not path.is_file():
            raise InputError(f"{path}: missing; is {folder} a finished `amodal demo --out` folder?")
    jobs = detected_jobs(ReplayConfig(target="each", scene="multi"), lacnet=folder / "run/checkpoint.pt",
                         segmenter=segmenter, found=found, depth_cut=lacnet_depth_cut(report(folder, JOB_NAME)))
    reports = replay_jobs(folder / "grasp", folder / "data/heldout",
                          {f"all-targets-{source}": job for source, job in jobs.items()})
    return {source: [{**t, "key": (seed, t["key"])} for t in reports[f"all-targets-{source}"]["trials"]]
            for source in SOURCES}


def hidden_and_named(trials: list[dict]) -> list[dict]:
    """The trials whose target is at least ``HIDDEN`` occluded and which the detections named."""
    return [t for t in trials if t["occluded_rate"] >= HIDDEN and names_target(t)]


def comparison(chain: list[dict], visible: list[dict], scenes: dict) -> str:
    """``trials, Good chain / visible, objects where each is ahead and the sign test's p`` of paired
    trials, one pair per target object of a scene (``scenes``: row key -> scene)."""
    pairs = paired(chain, visible, "outcome")
    a, b = pairs.a == "Good", pairs.b == "Good"
    wins, losses, p, _ = unit_sign_test(a, b, pairs.units(scenes, per_object=True))
    return f"{len(pairs)} | {int(np.sum(a))} / {int(np.sum(b))} | {wins} / {losses} | {p:.2g}"


def table(runs: list[tuple[str, dict[str, list[dict]]]], scenes: dict | None = None) -> str:
    """The markdown table: one row per run and one pooled, for all targets and the hidden ones
    (``scenes``: row key -> scene of every run; each image its own scene when None)."""
    scenes = scenes or {}
    rows = ["| run | trials | Good: chain / visible centre | objects chain / visible ahead | sign test p | "
            f"named, >= {HIDDEN:.0%} hidden: trials | Good | objects chain / visible ahead | p |",
            "|" + "---|" * 9]
    pooled = {s: [t for _, r in runs for t in r[s]] for s in SOURCES}
    for name, r in [*runs, ("pooled", pooled)]:
        hidden = [hidden_and_named(r[s]) for s in SOURCES]
        rows.append(f"| {name} | {comparison(r[CHAIN], r[DETECTED_VISIBLE], scenes)} | {comparison(*hidden, scenes)} |")
    return "\n".join(rows)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path, help="finished `amodal demo --out` folders, one per seed")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    try:
        runs = [(str(folder), replays(folder)) for folder in args.runs]
        scenes = {}
        for folder in args.runs:
            scenes |= seeded(report(folder, "run", "config.json")["seed"], scenes_of(folder / "data/heldout"))
    except InputError as exc:
        print(f"text_targets: error: {exc}", file=sys.stderr)
        return 2
    print("Text-target grasps on every held-out target: segmenter -> LAC-Net amodal centre (chain) vs "
          "segmenter -> visible centre")
    print()
    print(table(runs, scenes))
    return 0


if __name__ == "__main__":
    sys.exit(main())
