"""Inputs of a site, all made by the real tools on tiny data: generated foam scenes (with their
provenance), an evaluation report with its saved predictions, and a grasp replay report."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from amodal.cli import main
from amodal.evaluation import BASELINES
from amodal.grasp.runner import ReplayConfig, replay
from manifests import atomic

GENERATE = ["--scenes", "3", "--views", "2", "--width", "160", "--height", "120", "--objects-per-scene", "1:3",
            "--foam-depth", "1:3", "--shard-scenes", "1", "--val-fraction", "0.5"]


@dataclass
class Inputs:
    """Paths of one site's inputs."""

    dataset: Path
    report: Path
    predictions: Path
    grasp: Path


def make_inputs(root: Path, cache_dir: Path) -> Inputs:
    """Generate the scenes under ``root`` and evaluate and replay them (meshes cached in ``cache_dir``)."""
    dataset, report, predictions, grasp = root / "scenes", root / "eval.json", root / "predicted", root / "grasp.json"
    assert main(["generate", "--out", str(dataset), "--cache", str(cache_dir), *GENERATE]) == 0
    assert main(["eval", str(dataset), "--method", "convex-hull", "--out", str(report),
                 "--save-predictions", str(predictions)]) == 0
    trials = replay(dataset, BASELINES["convex-hull"], ReplayConfig(trials=3, scene="any", cache_dir=str(cache_dir)),
                    name="convex-hull")
    atomic.write_json(grasp, trials)
    return Inputs(dataset, report, predictions, grasp)
