"""Write docs/RESULTS.md from the report JSONs of finished demo folders: the one source of the
results the README and the docs quote.

    python -m benchmarks.results demo-0 demo-10 demo-20 demo-811 demo-823 demo-839 [--out docs/RESULTS.md]

The folders split into the seeds that chose options of the recipe and the confirmation seeds
(``benchmarks.demo_seeds.groups``); for each group the page has the held-out table with the
verdicts of the one-sided paired t-test over seeds and the scene-bootstrap interval, the grasp
sign tests, the novel-class set where ``python -m benchmarks.unseen_classes`` has made it
(``DEMO/eval/novel-*.json``), the raw-frame chain and each stage's minutes. It reads reports
only (nothing is computed again) and writes the page atomically.
"""
from __future__ import annotations

import argparse
from pathlib import Path

from amodal.demo.chain import CHAIN, DETECTED_VISIBLE, TRUTH
from benchmarks.demo_seeds import FROZEN_RECIPE, grasp_tests, groups, read_run, report, table, verdicts
from benchmarks.unseen_classes import NOVEL_CLASSES, novel_run
from manifests import atomic

ROOT = Path(__file__).resolve().parents[1]


def command(folders: list[Path]) -> str:
    return "python -m benchmarks.results " + " ".join(folder.name for folder in folders)


def raw_frames(folders: dict[int, Path]) -> str:
    """Per seed: the segmenter's visible masks (F@.75, overlap F), LAC-Net fed ground-truth vs
    detected visible masks, and the text-target Good grasps of the chain, the visible centre of the
    same detections and the ground truth."""
    rows = ["| seed | segmenter F@.75 / overlap F | LAC-Net full / occ, GT visible | LAC-Net full / occ, detected "
            "| text targets | Good: chain / visible centre / GT |", "|---|---|---|---|---|---|"]
    for seed, folder in folders.items():
        gt, found = (report(folder, "eval", name) for name in ("lacnet.json", "detected-lacnet.json"))
        good = {s: report(folder, "grasp", f"target-{s}.json") for s in (CHAIN, DETECTED_VISIBLE, TRUTH)}
        v = found["scene"]["visible"]
        rows.append(f"| {seed} | {v['f75']:.1f} / {v['overlap_f']:.1f} | {gt['instance']['miou_full']:.1f} / "
                    f"{gt['instance']['miou_occ']:.1f} | {found['instance']['miou_full']:.1f} / "
                    f"{found['instance']['miou_occ']:.1f} | {len(good[CHAIN]['trials'])} | "
                    + " / ".join(str(good[s]["table"]["total"]["Good"]) for s in (CHAIN, DETECTED_VISIBLE, TRUTH))
                    + " |")
    return "\n".join(rows)


def minutes(folders: dict[int, Path]) -> str:
    """Per seed: the minutes of each demo stage (``stages.json``) and their sum."""
    stages = {seed: report(folder, "stages.json") for seed, folder in folders.items()}
    names = sorted({name for s in stages.values() for name in s})
    rows = ["| seed | " + " | ".join(f"stage {n.strip('[]')}" for n in names) + " | all |",
            "|" + "---|" * (len(names) + 2)]
    for seed, s in stages.items():
        rows.append(f"| {seed} | " + " | ".join(f"{s.get(n, 0.0):.1f}" for n in names) + f" | {sum(s.values()):.1f} |")
    return "\n".join(rows)


def novel(folders: dict[int, Path]) -> list[str]:
    """The novel-class section of a group: its table and verdicts, or how to make it."""
    made = {seed: folder for seed, folder in folders.items() if (folder / "eval/novel-lacnet.json").is_file()}
    if not made:
        return ["Not measured for these seeds: `python -m benchmarks.unseen_classes " +
                " ".join(f.name for f in folders.values()) + "` makes it.", ""]
    runs = [novel_run(folder) for folder in made.values()]
    lines = [f"Classes no training scene has ({', '.join(NOVEL_CLASSES)}), `python -m benchmarks.unseen_classes "
             + " ".join(f.name for f in made.values()) + "`:", "", table(runs), ""]
    return lines + (verdicts(runs) if len(runs) > 1 else []) + [""]


def group_section(heading: str, runs: list[dict], folders: dict[int, Path]) -> list[str]:
    """The page's section of one group of seeds."""
    mine = {r["seed"]: folders[r["seed"]] for r in runs}
    tests = (verdicts(runs) + grasp_tests(runs)) if len(runs) > 1 else ["(one seed: no test over seeds)"]
    return [f"## {heading}", "",
            "Held-out scenes (unseen instances of the 14 training classes among them), ground-truth visible "
            "masks: mIoU full / occ, and Good grasps of the single-object foam scenes:", "", table(runs), "",
            *tests, "", "### Object classes no training scene has", "", *novel(mine),
            "### From raw frames", "", raw_frames(mine), "", "### Minutes per stage", "", minutes(mine), ""]


def page(folders: list[Path]) -> str:
    """The whole of docs/RESULTS.md for the demo ``folders``."""
    runs = [read_run(folder) for folder in folders]
    by_seed = {r["seed"]: folder for r, folder in zip(runs, folders)}
    lines = ["# Results", "",
             f"Written by `{command(folders)}` from the report JSONs of those `amodal demo --out DEMO --seed S` "
             "folders; run it again to update this page (edits by hand are overwritten). How the recipe was "
             "chosen, and what other recipes measured, is in [EXPERIMENTS.md](EXPERIMENTS.md); times per "
             "step and per image in [PERFORMANCE.md](PERFORMANCE.md).", "",
             f"The recipe confirmed here is `{FROZEN_RECIPE}` (`amodal.demo.job.recipe_hash`: the `cpu-small` "
             "presets of LAC-Net and of the segmenter, the demo's plan and its prediction options; every demo "
             "report names its recipe). A claim **holds** when the one-sided paired t-test over the seeds' "
             "leads gives p < 0.05; intervals resample scenes (every view and instance of a generated scene "
             "together); grasp sign tests count one pair per object of a scene.", ""]
    for heading, group in groups(runs):
        lines += group_section(heading, group, by_seed)
    return "\n".join(lines).rstrip() + "\n"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path, help="finished `amodal demo --out` folders")
    parser.add_argument("--out", type=Path, default=ROOT / "docs/RESULTS.md",
                        help="page to write (default docs/RESULTS.md)")
    args = parser.parse_args(argv)
    atomic.write_bytes(args.out, page(args.runs).encode())
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
