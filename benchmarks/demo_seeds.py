"""The demo over several seeds: each seed's figures read from its finished demo folder, the seeds
split into the group that chose the recipe and the confirmation group, and the rule that decides
LAC-Net's claims in a group.

Reading (:func:`read_run`): one finished ``amodal demo --out`` folder's reports (``demo.json``,
``eval/*.json``, ``grasp/*.json``) and the scene maps of its held-out and grasp datasets; nothing
is computed again. The baselines of a run are the honest baselines
(``amodal.evaluation.baselines.honest_baselines``) with a held-out report in the folder; every
folder has ``visible`` and ``convex-hull`` (``REQUIRED``), and a baseline registered after a folder
was made gets its reports there from ``python -m benchmarks.later_baselines``: a report made by
other code than the run's is named in the run's ``later``, and the runs of one group must have the
same baselines. ``lacnet`` names LAC-Net's two reports, ``eval/NAME.json`` and
``grasp/NAME.json`` (default the demo's own ``lacnet``): another checkpoint on the same scenes, e.g.

    amodal eval demo-0/data/heldout --method other.pt --out demo-0/eval/other.json
    amodal grasp replay demo-0/data/grasp --masks other.pt --out demo-0/grasp/other.json

Groups (:class:`GroupSplit`, data the results page records): the seeds whose results chose options
of the recipe (``choice_seeds``) and the confirmation seeds (every other seed). Every run is of the
one recipe the page is of (``recipe``: ``amodal.demo.job.recipe_hash`` of its job record), and a
group pools runs of one code only: one ``source_digest`` of ``demo.json``'s ``code`` record, or every
run without one ("code not recorded"), unless ``allow_mixed_code``.

The rule (:func:`decide`): each claim of a group -- LAC-Net's mIoU full and mIoU occ against the
baseline better by mean over the group's seeds (on the held-out scenes, and on the novel-shape set
of ``benchmarks.unseen_classes`` where it was made), and its Good grasps against the centre of
each baseline the runs replayed grasps of -- is decided by the one-sided paired t-test over the
seeds of the per-seed leads (mIoU: percentage points; Good grasps: the seed's Good count less the
baseline's on the same trials), n - 1 degrees of freedom, with Holm's correction over the family of
the claims the group decides; a claim is supported at Holm-adjusted p < ``ALPHA``. A confirmation
group decides nothing with fewer than ``MIN_SEEDS`` seeds; the choice group decides nothing at all:
its seeds chose the recipe, its p-values are figures. Supporting figures, which decide nothing: the
95 % bootstrap interval of the mIoU lead over the pooled seeds resampling scenes (a scene: every
view and instance of one generated scene of one seed), and the exact sign test of Good grasps over
the objects of the pooled grasp scenes, one pair per object, its views averaged
(``amodal.evaluation.compare``).

Formats (JSON-ready; ``docs/results.json`` holds one group record per group):

- run figures (:func:`run_figures`): ``{"seed": int, "folder": name, "recipe": 12 hex, "code":
  code record | None, "miou": {method: {metric: percent}}, "good": {source: Good count},
  "trials": [trial count of each source], "later": {method: source digest} (absent when every
  report is of the run's own code)}``;
- claim: ``{"id": "heldout/miou_full" | "heldout/miou_occ" | "grasp/<baseline>" (one per grasp
  baseline, e.g. "grasp/convex-hull") | "novel/miou_full" | "novel/miou_occ", "against": baseline
  method, "seeds": [int], "leads": [per-seed lead], "lead": their mean, "lacnet": mean, "baseline":
  mean, "t": float | None (None with a p: no spread over the seeds), "p": one-sided p | None (one
  seed), "p_holm": Holm-adjusted p | None (not in the family), "decision": SUPPORTED |
  NOT_SUPPORTED | NOT_DECIDED | CHOSE, "support": {"interval": [lo, hi], "scenes": int,
  "instances": int} (mIoU) | {"pairs": int, "good": [LAC-Net, baseline], "wins": int, "losses":
  int, "objects": int, "p": two-sided sign-test p} (grasps)}``;
- group record (:func:`group_record`): ``{"kind": CHOICE | CONFIRMATION, "seeds": [int], "code":
  {"digests": [source digest | None], "mixed": bool}, "runs": [run figures], "means": {method:
  {metric: [mean, sd]}}, "good_means": {source: [mean, sd]} | None (no grasp replays), "novel":
  {"seeds": [int], "runs": [run figures], "means": ...} | None, "claims": [claim], "family": [claim id]}``.
"""
from __future__ import annotations

import json
import math
import statistics
from dataclasses import dataclass
from pathlib import Path

from amodal.demo.job import JOB_NAME, recipe_hash
from amodal.evaluation.baselines import CONVEX_HULL, GROUND_TRUTH, VISIBLE, honest_baselines, table_order, title
from amodal.evaluation.compare import bootstrap_difference, holm, paired, paired_t_test, scenes_of, unit_sign_test
from manifests.errors import InputError

LACNET = "lacnet"
REQUIRED = (VISIBLE, CONVEX_HULL)  # the baselines every demo folder has reports of
METRICS = ("miou_full", "miou_occ")
FIELDS = {"miou_full": "iou_full", "miou_occ": "iou_occ"}
CODE_FIELDS = ("commit", "dirty", "source_digest", "torch", "numpy", "python")
CHOICE, CONFIRMATION = "choice", "confirmation"
HELDOUT, GRASP, NOVEL = "heldout", "grasp", "novel"
ALPHA = 0.05  # a claim is supported at Holm-adjusted p below this
MIN_SEEDS = 5  # a confirmation group decides nothing with fewer seeds
SUPPORTED, NOT_SUPPORTED, NOT_DECIDED, CHOSE = "supported", "not supported", "not decided", "chose the recipe"


@dataclass
class GroupSplit:
    """How the runs form groups: the seeds that chose the recipe (the rest confirm it), the recipe
    every run must be of (None: the one recipe the runs share), and whether one group may pool
    runs of different code."""

    choice_seeds: tuple[int, ...]
    recipe: str | None = None
    allow_mixed_code: bool = False


def report(folder: Path, *parts: str) -> dict:
    """The JSON file ``folder/parts...`` of a demo folder; InputError naming it when it is missing."""
    path = folder.joinpath(*parts)
    if not path.is_file():
        raise InputError(f"{path}: missing; is {folder} a finished `amodal demo --out` folder?")
    return json.loads(path.read_text())


def code_of(folder: Path, job: dict) -> dict | None:
    """The code record of a demo folder's job record (``amodal.code_record``); None for a folder
    made before the demo recorded it."""
    code = job.get("code")
    if code is None:
        return None
    if not isinstance(code, dict) or not str(code.get("source_digest")).startswith("sha256:"):
        raise InputError(f"{folder / JOB_NAME}: its code record has no sha256 source_digest")
    return {field: code.get(field) for field in CODE_FIELDS}


def method_title(name: str) -> str:
    """A method's short name in tables: ``LAC-Net``, ``GT`` or the baseline's title."""
    return {LACNET: "LAC-Net", GROUND_TRUTH: "GT"}.get(name) or title(name)


def baselines_of(folder: Path, part: str, prefix: str = "") -> list[str]:
    """The honest baselines with a report ``folder/part/<prefix><name>.json``, ``REQUIRED`` always
    (a missing one is then named by :func:`report`)."""
    return [b for b in honest_baselines() if b in REQUIRED or (folder / part / f"{prefix}{b}.json").is_file()]


def later_code(reports: dict[str, dict], code: dict | None) -> dict[str, str]:
    """``{method: source digest}`` of the reports made by other code than the run's ``code``
    record (none when the run has no record)."""
    if code is None:
        return {}
    digests = {m: (r.get("settings", {}).get("code") or {}).get("source_digest") for m, r in reports.items()}
    return {m: d for m, d in digests.items() if d and d != code["source_digest"]}


def read_run(folder: Path, lacnet: str = LACNET) -> dict:
    """``{"seed", "folder", "recipe", "code", "miou": {method: {metric: value}}, "good": {source:
    count}, "trials": [n, ...], "instances": {method: per-instance rows}, "rows": {source: trials},
    "heldout_scenes", "grasp_scenes"}`` (and ``"later"`` where some report is of other code) of one
    finished demo folder, LAC-Net's reports named ``lacnet``; row keys and scenes are ``(seed, ...)``
    so that runs pool."""
    job = report(folder, JOB_NAME)
    seed, code = job["seed"], code_of(folder, job)
    files = {m: f"{lacnet if m == LACNET else m}.json" for m in (*honest_baselines(), LACNET, GROUND_TRUTH)}
    methods = [*baselines_of(folder, "eval"), LACNET]
    evals = {method: report(folder, "eval", files[method]) for method in methods}
    good, trials, rows, replays = {}, set(), {}, {}
    for source in (*baselines_of(folder, "grasp"), LACNET, GROUND_TRUTH):
        replays[source] = replay = report(folder, "grasp", files[source])
        good[source] = replay["table"]["total"]["Good"]
        trials.add(len(replay["trials"]))
        rows[source] = [{**t, "key": (seed, t["key"])} for t in replay["trials"]]
    later = later_code({**evals, **{m: r for m, r in replays.items() if m != LACNET}}, code)
    return {"seed": seed, "folder": folder.name, "recipe": recipe_hash(job), "code": code,
            "miou": {m: {k: evals[m]["instance"][k] for k in METRICS} for m in methods}, "good": good,
            "trials": sorted(trials), "rows": rows, **({"later": later} if later else {}),
            "instances": {m: [{**r, "key": (seed, r["key"])} for r in evals[m]["per_instance"]] for m in methods},
            "heldout_scenes": seeded(seed, scenes_of(folder / "data/heldout")),
            "grasp_scenes": seeded(seed, scenes_of(folder / "data/grasp"))}


def same_methods(runs: list[dict]) -> None:
    """InputError unless every run has reports of the same methods and grasp sources."""
    kinds = {(tuple(sorted(r["miou"])), tuple(sorted(r["good"]))) for r in runs}
    if len(kinds) > 1:
        raise InputError("the runs have reports of different baselines (" + "; ".join(
            f"{r['folder']}: {', '.join(table_order(r['miou']))}, grasps {', '.join(table_order(r['good']))}"
            for r in runs) + "); add the missing ones with python -m benchmarks.later_baselines FOLDERS")


def seeded(seed: int, scenes: dict[str, str]) -> dict[tuple, tuple]:
    """A scene map keyed and valued by ``(seed, ...)``, as the pooled rows are."""
    return {(seed, key): (seed, scene) for key, scene in scenes.items()}


def mean_sd(values: list[float | None]) -> list[float | None]:
    """``[mean, sample standard deviation]`` of the values given (sd 0 for a single value; None for
    a metric with no instance, e.g. mIoU occ of a set with nothing occluded)."""
    given = [v for v in values if v is not None]
    if not given:
        return [None, None]
    return [statistics.fmean(given), statistics.stdev(given) if len(given) > 1 else 0.0]


def figure(value: float | None) -> str:
    """A figure of a table, to one decimal; ``-`` where there is none."""
    return "-" if value is None else f"{value:.1f}"


def split_groups(runs: list[dict], split: GroupSplit) -> tuple[str, list[tuple[str, list[dict]]]]:
    """``(recipe, [(CHOICE | CONFIRMATION, runs by seed)])``: the runs' one recipe and their groups
    (those with runs); InputError for two runs of one seed or a run of another recipe."""
    seeds = [r["seed"] for r in runs]
    twice = sorted({s for s in seeds if seeds.count(s) > 1})
    if twice:
        raise InputError(f"seed(s) {', '.join(map(str, twice))}: more than one demo folder")
    recipes = sorted({r["recipe"] for r in runs})
    recipe = split.recipe or recipes[0]
    other = [r for r in runs if r["recipe"] != recipe]
    if other:
        named = "" if split.recipe else "; name the recipe the page is of with --recipe"
        raise InputError(", ".join(f"{r['folder']} (seed {r['seed']}) is of recipe {r['recipe']}" for r in other)
                         + f", not {recipe}{named}")
    runs = sorted(runs, key=lambda r: r["seed"])
    groups = ((CHOICE, [r for r in runs if r["seed"] in split.choice_seeds]),
              (CONFIRMATION, [r for r in runs if r["seed"] not in split.choice_seeds]))
    return recipe, [(kind, group) for kind, group in groups if group]


def code_check(kind: str, runs: list[dict], allow_mixed_code: bool) -> dict:
    """``{"digests": the runs' source digests (None: not recorded), "mixed": more than one}``;
    InputError for a mix unless ``allow_mixed_code``."""
    digests = sorted({(r["code"] or {}).get("source_digest") for r in runs}, key=lambda d: (d is not None, d or ""))
    if len(digests) > 1 and not allow_mixed_code:
        raise InputError(f"the {kind} seeds' runs are of different code ("
                         + ", ".join(f"{r['folder']}: {(r['code'] or {}).get('source_digest', 'code not recorded')}"
                                     for r in runs)
                         + "); rerun them on one code, or pool them anyway with --allow-mixed-code")
    return {"digests": digests, "mixed": len(digests) > 1}


def claim(cid: str, runs: list[dict], leads: list[float], lacnet: float, baseline: float, against: str,
          support: dict) -> dict:
    """A claim record (module docstring) before :func:`decide`: the t-test over the per-seed leads."""
    t, p = paired_t_test(leads) if len(leads) > 1 else (None, None)
    return {"id": cid, "against": against, "seeds": [r["seed"] for r in runs], "leads": leads,
            "lead": statistics.fmean(leads), "lacnet": lacnet, "baseline": baseline,
            "t": t if t is not None and math.isfinite(t) else None, "p": p, "support": support}


def miou_claims(runs: list[dict], where: str) -> list[dict]:
    """LAC-Net's mIoU full and occ claims over ``runs`` (``where``: HELDOUT or NOVEL), each against
    the baseline better by mean over the runs, with the pooled lead's scene-bootstrap interval; no
    claim on a metric some run has no figure for (mIoU occ of a set with nothing occluded)."""
    scenes = {k: v for r in runs for k, v in r["heldout_scenes"].items()}
    claims = []
    for metric in METRICS:
        methods = table_order(runs[0]["miou"])
        if any(r["miou"][m][metric] is None for r in runs for m in methods):
            continue
        means = {m: statistics.fmean(r["miou"][m][metric] for r in runs) for m in methods}
        best = max((m for m in methods if m != LACNET), key=means.get)
        pairs = paired([row for r in runs for row in r["instances"][LACNET]],
                       [row for r in runs for row in r["instances"][best]], FIELDS[metric])
        units = pairs.units(scenes)
        lo, hi = bootstrap_difference(pairs.a.astype(float), pairs.b.astype(float), units=units)
        claims.append(claim(f"{where}/{metric}", runs, [r["miou"]["lacnet"][metric] - r["miou"][best][metric]
                                                        for r in runs], means["lacnet"], means[best], best,
                            {"interval": [lo, hi], "scenes": len(set(units)), "instances": len(pairs)}))
    return claims


def grasp_claims(runs: list[dict]) -> list[dict]:
    """LAC-Net's Good grasps against each grasp baseline: the per-seed differences in Good counts,
    with the sign test over the objects of the pooled grasp scenes, each object's views averaged."""
    scenes = {k: v for r in runs for k, v in r["grasp_scenes"].items()}
    claims = []
    for other in sorted(set(runs[0]["good"]) - {LACNET, GROUND_TRUTH}):
        pairs = paired([t for r in runs for t in r["rows"]["lacnet"]],
                       [t for r in runs for t in r["rows"][other]], "outcome")
        a, b = pairs.a == "Good", pairs.b == "Good"
        wins, losses, p, objects = unit_sign_test(a, b, pairs.units(scenes, per_object=True))
        claims.append(claim(f"{GRASP}/{other}", runs, [r["good"]["lacnet"] - r["good"][other] for r in runs],
                            statistics.fmean(r["good"]["lacnet"] for r in runs),
                            statistics.fmean(r["good"][other] for r in runs), other,
                            {"pairs": len(pairs), "good": [int(a.sum()), int(b.sum())], "wins": wins,
                             "losses": losses, "objects": objects, "p": p}))
    return claims


def decide(claims: list[dict], kind: str) -> list[str]:
    """The rule (module docstring) on the claims of one group: sets each claim's ``p_holm`` and
    ``decision``; returns the ids of the family Holm's correction ran over."""
    family = [c for c in claims if c["p"] is not None and (kind == CHOICE or len(c["seeds"]) >= MIN_SEEDS)]
    adjusted = dict(zip((c["id"] for c in family), holm([c["p"] for c in family])))
    for c in claims:
        c["p_holm"] = adjusted.get(c["id"])
        if kind == CHOICE:
            c["decision"] = CHOSE
        elif c["p_holm"] is None:
            c["decision"] = NOT_DECIDED
        else:
            c["decision"] = SUPPORTED if c["p_holm"] < ALPHA else NOT_SUPPORTED
    return [c["id"] for c in family]


def run_figures(run: dict) -> dict:
    """The figures of one run that the results page shows (module docstring)."""
    return {key: run[key] for key in ("seed", "folder", "recipe", "code", "miou", "good", "trials", "later")
            if key in run}


def set_figures(runs: list[dict]) -> dict:
    """``{"seeds", "runs": [run figures], "means": {method: {metric: [mean, sd]}}}`` of a set of runs."""
    return {"seeds": [r["seed"] for r in runs], "runs": [run_figures(r) for r in runs],
            "means": {m: {k: mean_sd([r["miou"][m][k] for r in runs]) for k in METRICS}
                      for m in table_order(runs[0]["miou"])}}


def group_record(kind: str, runs: list[dict], novel: list[dict], *, allow_mixed_code: bool = False) -> dict:
    """The record of one group (module docstring): its runs' figures, its claims decided by the
    rule; ``novel``: the novel-shape runs of its seeds that have them (``benchmarks.unseen_classes``)."""
    code = code_check(kind, runs, allow_mixed_code)
    same_methods(runs)
    same_methods(novel)
    grasps = all(r["good"] for r in runs)
    claims = miou_claims(runs, HELDOUT) + (grasp_claims(runs) if grasps else []) + (
        miou_claims(novel, NOVEL) if novel else [])
    family = decide(claims, kind)
    return {"kind": kind, **set_figures(runs), "code": code,
            "good_means": {s: mean_sd([r["good"][s] for r in runs]) for s in table_order(runs[0]["good"])}
            if grasps else None,
            "novel": set_figures(novel) if novel else None, "claims": claims, "family": family}


def table(figures: dict) -> str:
    """The markdown table of a set's runs (``set_figures``, or a group record) with a mean +- sd
    row: the recipe and code columns where the runs record them, Good grasps where given."""
    runs, grasps = figures["runs"], figures.get("good_means")
    methods, sources = table_order(figures["means"]), table_order(grasps or ())
    provenance = "recipe" in runs[0]
    head = ("| seed | " + ("recipe | code | " if provenance else "")
            + " | ".join(f"{method_title(m)} full / occ" for m in methods)
            + (" | Good: " + " / ".join(map(method_title, sources)) if grasps else "") + " |")
    rows = [head, "|" + "---|" * (len(methods) + 1 + 2 * provenance + bool(grasps))]
    for r in runs:
        cells = [f"{figure(r['miou'][m]['miou_full'])} / {figure(r['miou'][m]['miou_occ'])}" for m in methods]
        if grasps:
            cells.append(" / ".join(str(r["good"][s]) for s in sources))
        rows.append(f"| {r['seed']} | " + (f"{r['recipe']} | {code_cell(r['code'])} | " if provenance else "")
                    + " | ".join(cells) + " |")
    cells = []
    for m in methods:
        (f, fs), (o, os_) = (figures["means"][m][k] for k in METRICS)
        cells.append(f"{figure(f)} +- {figure(fs)} / {figure(o)} +- {figure(os_)}")
    if grasps:
        cells.append(" / ".join(f"{grasps[s][0]:.1f}" for s in sources))
    rows.append("| mean +- sd | " + ("| | " if provenance else "") + " | ".join(cells) + " |")
    return "\n".join(rows)


def code_cell(code: dict | None) -> str:
    """A code record in a table cell: the source digest's first 12 hex digits and the commit's
    (``+ changes`` for a dirty checkout), or ``code not recorded``."""
    if code is None:
        return "code not recorded"
    commit = (code["commit"] or "")[:12] or "no git checkout"
    return f"source {code['source_digest'].removeprefix('sha256:')[:12]}, {commit}" + (
        " + changes" if code["dirty"] else "")
