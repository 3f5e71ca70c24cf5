"""The paper's Table I / II ablations at laptop scale, and the options beyond the paper: LAC-Net
variants, same data, same budget.

Variants: RGB-D with per-stage linear fusion (the paper's model), RGB only, depth only, RGB-D fused
once by a 1x1 conv after the backbones, RGB-D as one 6-channel backbone; then the paper's model
with one option beyond the paper turned on (``lacnet.presets.Schedule``): the visible mask at every
decoder scale, bilinear logits, union with the fed visible mask, BCE + Dice, hidden pixels weighted
3, averaging with the mirror image; ``cpu-small`` as shipped (all six options on, hidden pixels
weighted 2) and ``cpu-small`` with the hidden pixels weighted 1 or 3 instead. Each is trained with
the ``cpu-small`` schedule, the paper's options otherwise, for ``--steps`` steps on the demo's
training scenes and evaluated on its held-out scenes (ground-truth visible masks). The union with
the visible mask and the mirror-image average act at prediction only, so their rows evaluate the
paper model's checkpoint with the option instead of training again, and ``cpu-small-no-flip``
evaluates the ``cpu-small`` checkpoint without the average.
With ``--seeds N`` the demo's data and the initialisation are drawn N times (seeds 0, 10, 20, ...:
the scenes of ``amodal demo --seed S``, seen instances in training, seen and unseen held out) and
the table prints mean +- sample standard deviation of mIoU full / occ over them. The demo's own
budget is ``--steps 600``.

    python -m benchmarks.ablation --out ablation [--steps 300] [--seeds 1] [--variants a,b]
"""
from __future__ import annotations

import argparse
import json
from dataclasses import replace
from pathlib import Path

import numpy as np

from amodal.demo.plan import FULL
from amodal.demo.stages import scene_data
from amodal.evaluation import evaluate
from amodal.evaluation.predictor import made_by
from lacnet.predict import load_predictor
from lacnet.presets import CPU_SMALL, PAPER_OPTIONS
from lacnet.train import TrainConfig, train
from lacnet.training import logged_steps
from manifests import atomic

CPU_SMALL_OPTIONS = {name: getattr(CPU_SMALL, name) for name in PAPER_OPTIONS}
VARIANTS = {"rgbd-linear": {}, "rgb": {"modality": "rgb"}, "depth": {"modality": "depth"},
            "rgbd-conv1x1": {"fusion": "conv1x1"}, "rgbd-concat6": {"fusion": "concat6"},
            "mask-scales": {"mask_scales": True}, "bilinear": {"upsample": "bilinear"},
            "union-visible": {"union_visible": True}, "flip-average": {"flip_average": True},
            "bce+dice": {"loss": "bce+dice"},
            "hidden-weight-3": {"hidden_weight": 3.0}, "cpu-small": CPU_SMALL_OPTIONS,
            "cpu-small-no-flip": CPU_SMALL_OPTIONS | {"flip_average": False},
            "cpu-small+hidden-weight-1": CPU_SMALL_OPTIONS | {"hidden_weight": 1.0},
            "cpu-small+hidden-weight-3": CPU_SMALL_OPTIONS | {"hidden_weight": 3.0}}
# variant -> the trained variant it evaluates
PREDICTION_ONLY = {"union-visible": "rgbd-linear", "flip-average": "rgbd-linear",
                   "cpu-small-no-flip": "cpu-small"}


def trained(out: Path, name: str, seed: int, steps: int, train_m: Path) -> Path:
    """The checkpoint of variant ``name`` trained on ``train_m`` (resumes a killed run)."""
    run = out / "runs" / f"seed{seed}" / name
    config = TrainConfig.from_preset("cpu-small", manifest=str(train_m), out=str(run), steps=steps,
                                     size=FULL.size, batch_size=FULL.batch_size, seed=seed,
                                     **PAPER_OPTIONS | VARIANTS[name])
    if logged_steps(run / "metrics.jsonl", steps) >= steps:
        return run / "checkpoint.pt"
    return train(replace(config, checkpoint_every=steps), resume=(run / "checkpoint.pt").exists())


def run_variant(out: Path, name: str, seed: int, steps: int, train_m: Path, heldout_m: Path) -> dict:
    """Train (or reuse) and evaluate one variant on the demo data of ``seed``; its instance scores.
    A saved report is reused only when it records the same checkpoint and prediction options."""
    report_path = out / f"eval/seed{seed}/{name}.json"
    checkpoint = trained(out, PREDICTION_ONLY.get(name, name), seed, steps, train_m)
    predictor = load_predictor(checkpoint, union_visible=VARIANTS[name].get("union_visible"),
                               flip_average=VARIANTS[name].get("flip_average"))
    if report_path.exists() and made_by(report := json.loads(report_path.read_text()), predictor):
        return report["instance"]
    report = evaluate(heldout_m, predictor, name=f"{checkpoint} ({name})")
    atomic.write_json(report_path, report)
    return report["instance"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", required=True, help="work folder (datasets, runs, reports); reruns resume")
    parser.add_argument("--steps", type=int, default=300, help="training steps per variant (default 300)")
    parser.add_argument("--seeds", type=int, default=1, help="data + initialisation draws (default 1)")
    parser.add_argument("--variants", default=",".join(VARIANTS),
                        help=f"comma-separated variants (default all: {', '.join(VARIANTS)})")
    args = parser.parse_args()
    names = args.variants.split(",")
    unknown = [n for n in names if n not in VARIANTS]
    if unknown:
        parser.error(f"unknown variants {', '.join(unknown)}; expected some of {', '.join(VARIANTS)}")
    seeds = [10 * k for k in range(args.seeds)]
    data = {seed: scene_data(Path(args.out) / f"data/seed{seed}", FULL, seed=seed) for seed in seeds}
    rows = {name: [run_variant(Path(args.out), name, seed, args.steps, *data[seed]) for seed in seeds]
            for name in names}
    width = max(len(name) for name in ["variant", *names]) + 2
    print(f"{'variant':<{width}}{'mIoU full':>14}{'mIoU occ':>14}   ({args.steps} steps each, cpu-small schedule, "
          f"seeds {', '.join(map(str, seeds))})")
    for name, runs in rows.items():
        cells = []
        for key in ("miou_full", "miou_occ"):
            values = np.array([r[key] for r in runs])
            cells.append(f"{values.mean():.1f} +- {values.std(ddof=1):.1f}" if len(values) > 1 else f"{values[0]:.1f}")
        print(f"{name:<{width}}{cells[0]:>14}{cells[1]:>14}")


if __name__ == "__main__":
    main()
