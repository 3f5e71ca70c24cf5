"""The demo over several seeds: held-out mIoU full / occ of the two baselines and LAC-Net, and the
Good grasps of every grasp-point source, per seed and as mean +- standard deviation.

    python -m benchmarks.demo_seeds demo-0 demo-1 demo-2 [--lacnet lacnet]

Each argument is the ``--out`` folder of one ``amodal demo --seed S`` run (finished); the script
only reads their ``eval/*.json`` and ``grasp/*.json`` reports and prints a markdown table.
``--lacnet NAME`` reads LAC-Net's two reports from ``eval/NAME.json`` and ``grasp/NAME.json``
instead of the demo's own ``lacnet.json``: another checkpoint on the same scenes, e.g.

    amodal eval demo-0/data/heldout --method other.pt --out demo-0/eval/other.json
    amodal grasp replay demo-0/data/grasp --masks other.pt --out demo-0/grasp/other.json

A claim "LAC-Net beats the better baseline on a metric" (the better by mean over the seeds) is
judged by a named test: the one-sided paired t-test over seeds of the per-seed leads (n - 1
degrees of freedom), **holds** at p < 0.05. Beside it, the 95 % bootstrap interval of the lead
over the pooled seeds, resampling scenes (a scene = all views and instances of one generated
scene of one seed: ``amodal.evaluation.compare``). Grasp sources are compared over the trials of
every seed pooled, one pair per object of a scene (its views averaged), with the exact sign test.
Seeds are reported in two groups: those that chose options of the recipe (``CHOICE_SEEDS``) and
the confirmation seeds (any other), each run with the recipe hash its folder records
(``amodal.demo.job.recipe_hash``): only runs of the frozen recipe (``FROZEN_RECIPE``) confirm it.
"""
from __future__ import annotations

import argparse
import json
import statistics
from pathlib import Path

from amodal.demo.job import JOB_NAME, recipe_hash
from amodal.evaluation.compare import bootstrap_difference, paired, paired_t_test, scenes_of, unit_sign_test

METHODS = {"visible": "visible", "convex-hull": "convex hull", "lacnet": "LAC-Net"}
BASELINES = ("visible", "convex-hull")
GRASPS = {"visible": "visible", "convex-hull": "hull", "lacnet": "LAC-Net", "gt-amodal": "GT"}
METRICS = ("miou_full", "miou_occ")
FIELDS = {"miou_full": "iou_full", "miou_occ": "iou_occ"}
CHOICE_SEEDS = (0, 10, 20, 30, 40, 50)  # seeds whose results chose options of the demo's recipe
FROZEN_RECIPE = "23178bf28035"  # the recipe confirmed on fresh seeds (recipe_hash of its job record)


def report(folder: Path, *parts: str) -> dict:
    """The JSON file ``folder/parts...`` of a demo folder; exits naming it when it is missing."""
    path = folder.joinpath(*parts)
    if not path.is_file():
        raise SystemExit(f"{path}: missing; is {folder} a finished `amodal demo --out` folder?")
    return json.loads(path.read_text())


def read_run(folder: Path, lacnet: str = "lacnet") -> dict:
    """``{"seed", "recipe", "miou": {method: {metric: value}}, "good": {source: count}, "trials":
    [n, ...], "instances": {method: per-instance rows}, "rows": {source: trials}, "heldout_scenes",
    "grasp_scenes"}`` of one finished demo folder, LAC-Net's reports named ``lacnet``; row keys and
    scenes are ``(seed, ...)`` so that runs pool."""
    files = {method: f"{lacnet if method == 'lacnet' else method}.json" for method in (*METHODS, *GRASPS)}
    evals = {method: report(folder, "eval", files[method]) for method in METHODS}
    miou = {method: {m: evals[method]["instance"][m] for m in METRICS} for method in METHODS}
    seed = report(folder, "run", "config.json")["seed"]
    good, trials, rows = {}, set(), {}
    for source in GRASPS:
        replay = report(folder, "grasp", files[source])
        good[source] = replay["table"]["total"]["Good"]
        trials.add(len(replay["trials"]))
        rows[source] = [{**t, "key": (seed, t["key"])} for t in replay["trials"]]
    instances = {m: [{**r, "key": (seed, r["key"])} for r in evals[m]["per_instance"]] for m in METHODS}
    return {"seed": seed, "recipe": recipe_hash(report(folder, JOB_NAME)), "miou": miou, "good": good,
            "trials": sorted(trials), "rows": rows, "instances": instances,
            "heldout_scenes": seeded(seed, scenes_of(folder / "data/heldout")),
            "grasp_scenes": seeded(seed, scenes_of(folder / "data/grasp"))}


def seeded(seed: int, scenes: dict[str, str]) -> dict[tuple, tuple]:
    """A scene map keyed and valued by ``(seed, ...)``, as the pooled rows are."""
    return {(seed, key): (seed, scene) for key, scene in scenes.items()}


def mean_sd(values: list[float]) -> tuple[float, float]:
    """Mean and sample standard deviation (0 for a single value)."""
    return statistics.fmean(values), statistics.stdev(values) if len(values) > 1 else 0.0


def verdicts(runs: list[dict]) -> list[str]:
    """One line per metric: LAC-Net's per-seed leads over the better baseline, the one-sided paired
    t-test over seeds that decides the claim, and the scene-bootstrap interval of the pooled lead."""
    lines = []
    scenes = {k: v for r in runs for k, v in r["heldout_scenes"].items()}
    for metric in METRICS:
        stats = {m: mean_sd([r["miou"][m][metric] for r in runs]) for m in METHODS}
        best = max(BASELINES, key=lambda m: stats[m][0])
        leads = [r["miou"]["lacnet"][metric] - r["miou"][best][metric] for r in runs]
        t, p = paired_t_test(leads)
        pairs = paired([row for r in runs for row in r["instances"]["lacnet"]],
                       [row for r in runs for row in r["instances"][best]], FIELDS[metric])
        units = pairs.units(scenes)
        lo, hi = bootstrap_difference(pairs.a.astype(float), pairs.b.astype(float), units=units)
        lines.append(f"- {metric}: LAC-Net {stats['lacnet'][0]:.1f} +- {stats['lacnet'][1]:.1f} vs {METHODS[best]} "
                     f"{stats[best][0]:.1f} +- {stats[best][1]:.1f}: mean lead {statistics.fmean(leads):+.1f} (per "
                     f"seed {', '.join(f'{d:+.1f}' for d in leads)}); one-sided paired t-test over {len(runs)} seeds "
                     f"t = {t:.2f}, p = {p:.3f}: **{'holds' if p < 0.05 else 'not shown'}**; pooled lead 95 % "
                     f"interval {lo:+.1f} to {hi:+.1f} resampling {len(set(units))} scenes")
    return lines


def grasp_tests(runs: list[dict]) -> list[str]:
    """LAC-Net's grasp points against each simple source over the pooled trials: sign test over
    the objects of the grasp scenes, each object's outcome averaged over its views."""
    lines = []
    scenes = {k: v for r in runs for k, v in r["grasp_scenes"].items()}
    for other in BASELINES:
        pairs = paired([t for r in runs for t in r["rows"]["lacnet"]],
                       [t for r in runs for t in r["rows"][other]], "outcome")
        a, b = pairs.a == "Good", pairs.b == "Good"
        wins, losses, p, objects = unit_sign_test(a, b, pairs.units(scenes, per_object=True))
        lines.append(f"- Good grasps, LAC-Net vs {METHODS[other]} centre over {len(pairs)} paired trials: "
                     f"{int(a.sum())} vs {int(b.sum())}; per object of a scene ({objects}), LAC-Net ahead on "
                     f"{wins}, {METHODS[other]} on {losses}, sign test p = {p:.3g}: "
                     f"**{'holds' if p < 0.05 and wins > losses else 'not shown'}**")
    return lines


def groups(runs: list[dict]) -> list[tuple[str, list[dict]]]:
    """The runs split into the seeds that chose options and the confirmation seeds (the frozen
    recipe's only), each group with its heading."""
    choice = [r for r in runs if r["seed"] in CHOICE_SEEDS]
    confirm = [r for r in runs if r["seed"] not in CHOICE_SEEDS]
    other = sorted({r["recipe"] for r in confirm} - {FROZEN_RECIPE})
    if other:
        raise SystemExit(f"runs of recipe(s) {', '.join(other)} are not confirmation runs of the frozen "
                         f"recipe {FROZEN_RECIPE}")
    return [(heading, group) for heading, group in
            ((f"Seeds that chose options ({', '.join(str(r['seed']) for r in choice)})", choice),
             (f"Confirmation seeds, recipe {FROZEN_RECIPE} ({', '.join(str(r['seed']) for r in confirm)})", confirm))
            if group]


def table(runs: list[dict]) -> str:
    """The markdown table of the runs with a mean +- sd row; the Good grasps column only when the
    runs have grasp replays."""
    grasps = all(r["good"] for r in runs)
    head = ("| seed | recipe | " + " | ".join(f"{name} full / occ" for name in METHODS.values())
            + (" | Good: " + " / ".join(GRASPS.values()) if grasps else "") + " |")
    rows = [head, "|" + "---|" * (len(METHODS) + 2 + grasps)]
    for r in runs:
        cells = [f"{r['miou'][m]['miou_full']:.1f} / {r['miou'][m]['miou_occ']:.1f}" for m in METHODS]
        if grasps:
            cells.append(" / ".join(str(r["good"][s]) for s in GRASPS))
        rows.append(f"| {r['seed']} | {r['recipe']} | " + " | ".join(cells) + " |")
    cells = []
    for m in METHODS:
        (f, fs), (o, os_) = (mean_sd([r["miou"][m][k] for r in runs]) for k in METRICS)
        cells.append(f"{f:.1f} +- {fs:.1f} / {o:.1f} +- {os_:.1f}")
    if grasps:
        cells.append(" / ".join(f"{mean_sd([r['good'][s] for r in runs])[0]:.1f}" for s in GRASPS))
    rows.append("| mean +- sd | | " + " | ".join(cells) + " |")
    return "\n".join(rows)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", type=Path, help="finished `amodal demo --out` folders, one per seed")
    parser.add_argument("--lacnet", default="lacnet", metavar="NAME",
                        help="LAC-Net's reports are eval/NAME.json and grasp/NAME.json of each folder "
                             "(default: lacnet, the demo's own)")
    args = parser.parse_args()
    runs = [read_run(folder, args.lacnet) for folder in args.runs]
    trials = sorted({n for r in runs for n in r["trials"]})
    print(f"{len(runs)} demo runs; held-out mIoU full / occ (percent), Good grasps of {', '.join(map(str, trials))}")
    for heading, group in groups(runs):
        print(f"\n### {heading}\n")
        print(table(group))
        print()
        print("\n".join(verdicts(group) + grasp_tests(group)) if len(group) > 1 else
              "(one seed: no test over seeds)")

if __name__ == "__main__":
    main()
