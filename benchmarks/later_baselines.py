"""Baselines registered after a demo folder was made, scored on that folder's own data.

    python -m benchmarks.later_baselines demo-0 demo-1 ...

For each finished ``amodal demo`` folder, every honest baseline
(``amodal.evaluation.baselines.honest_baselines``) without a report there gets the reports the
demo makes of a baseline, from the same data: its held-out evaluation (``eval/<name>.json``), its
grasp replay on the single-object foam scenes (``grasp/<name>.json``) and, where
``benchmarks.unseen_classes`` made the novel-shape set, its evaluation there
(``eval/novel-<name>.json``). Reports already there are kept (reused while they record the same
inputs), so that nothing the demo wrote changes; each new report records the code that made it,
which the results page names (``python -m benchmarks.results``). The real panel's report is left
as it is: ``python -m benchmarks.real_frames DEMO PANEL --out FILE`` scores every baseline there.
"""
from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

from amodal.demo.replays import GraspJob, replay_jobs
from amodal.demo.stages import baseline_evals
from amodal.evaluation.baselines import honest_baselines
from benchmarks.unseen_classes import NOVEL_DATA, score_novel
from manifests.errors import InputError

REPORTS = ("eval/*.json", "grasp/*.json")


def add_baselines(folder: Path) -> list[str]:
    """Make the missing baseline reports of the demo ``folder`` (module docstring); returns the
    reports written, relative to it."""
    if not (folder / "report.md").is_file():
        raise InputError(f"{folder}: no report.md; is it a finished `amodal demo --out` folder?")
    before = {p for pattern in REPORTS for p in folder.glob(pattern)}
    baseline_evals(folder, folder / "data/heldout")
    replay_jobs(folder / "grasp", folder / "data/grasp", {name: GraspJob(name) for name in honest_baselines()})
    if (folder / NOVEL_DATA).is_dir():
        score_novel(folder)
    return sorted(str(p.relative_to(folder)) for pattern in REPORTS for p in folder.glob(pattern) if p not in before)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path, help="finished `amodal demo --out` folders")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    try:
        for folder in args.runs:
            written = add_baselines(folder)
            print(f"{folder}: " + (", ".join(written) if written else "every baseline already has its reports"))
    except InputError as exc:
        print(f"later_baselines: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
