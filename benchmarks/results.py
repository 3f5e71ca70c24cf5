"""docs/RESULTS.md and the README's claims table from finished demo folders, through one record.

Two steps, so that every figure the page and the README show has one source, ``docs/results.json``.

    python -m benchmarks.results --choice-seeds 0,1 demo-0 demo-1 demo-2 ... [--recipe HASH]
    python -m benchmarks.results --render-only

Collect (:func:`collect`): the demo folders' report JSONs -> the results record, written to
``--json`` (default docs/results.json). The folders split into the seeds that chose options of the
recipe (``--choice-seeds``) and the confirmation seeds (``benchmarks.demo_seeds.GroupSplit``); every
run must be of one recipe (``--recipe``, default the one the runs share), and a group pools runs of
one code record's source digest only (or of none recorded) unless ``--allow-mixed-code``, which the
page then states for that group. Render (:func:`render`): the record -> the page (``--out``,
default docs/RESULTS.md) and the README's block between the lines ``RESULTS_BEGIN`` and
``RESULTS_END`` (``--readme``); rendering reads the record only, never a demo folder, and the same
record renders the same text. By default both steps run; ``--render-only`` renders ``--json``
alone; ``--print`` collects and prints the page, writing no file (a look at other folders or, with
``--lacnet NAME``, another checkpoint's reports of the same scenes). ``--note SEED:TEXT`` records a fact
about one run that its reports do not hold (that it was cut off and run again whole, that its minutes
include a pause), printed under its group. Pages are written atomically.

Record: ``{"format": FORMAT, "format_version": 1, "command": the collecting command, "recipe": 12 hex,
"choice_seeds": [int], "lacnet": NAME, "allow_mixed_code": bool, "rule": {"test", "correction",
"alpha", "min_seeds"}, "notes": {seed: [text]} (absent when none), "groups": [group record]}``, a
group record as ``benchmarks.demo_seeds`` makes it, its ``novel`` (where measured) with ``"census"``
(``benchmarks.unseen_classes.pooled_census``) and each run's figures with ``"raw"`` (:func:`raw_figures`),
``"real"`` (:func:`real_figures`) and ``"minutes"`` (``{"stages": {stage: minutes} of DEMO/stages.json,
"all": their sum}``).
"""
from __future__ import annotations

import argparse
import json
import shlex
import sys
from pathlib import Path

from amodal.demo.chain import CHAIN, DETECTED_VISIBLE, TRUTH
from amodal.demo.job import STAGES_NAME
from amodal.evaluation.baselines import table_order
from benchmarks.demo_seeds import (
    ALPHA,
    CHOICE,
    CHOSE,
    GRASP,
    HELDOUT,
    MIN_SEEDS,
    NOT_DECIDED,
    NOVEL,
    GroupSplit,
    group_record,
    method_title,
    read_run,
    report,
    split_groups,
    table,
)
from benchmarks.unseen_classes import NOVEL_KINDS, NOVEL_SET, by_class, census_line, novel_run, pooled_census
from manifests import atomic
from manifests.errors import InputError, check_format

ROOT = Path(__file__).resolve().parents[1]
FORMAT = "amodal-demo-results"
RESULTS_BEGIN, RESULTS_END = "<!-- results:begin -->", "<!-- results:end -->"
REAL_BEGIN, REAL_END = "<!-- real-frames:begin -->", "<!-- real-frames:end -->"
TARGET_SOURCES = (CHAIN, DETECTED_VISIBLE, TRUTH)
MIOU_CLAIMS = {"heldout/miou_full": "held-out mIoU full vs the better baseline",
               "heldout/miou_occ": "held-out mIoU occ vs the better baseline",
               "novel/miou_full": f"mIoU full on the {NOVEL_SET} vs the better baseline",
               "novel/miou_occ": f"mIoU occ on the {NOVEL_SET} vs the better baseline"}
SECTIONS = (HELDOUT, GRASP, NOVEL)  # the order of the claims in a table


def grasp_name(baseline: str) -> str:
    """A grasp baseline's points in words: ``convex hull centre``."""
    return f"{method_title(baseline)} centre"


def claim_label(cid: str) -> str:
    """A claim id in words: ``held-out mIoU full vs the better baseline``, ``Good grasps vs the
    visible centre``."""
    section, _, against = cid.partition("/")
    return f"Good grasps vs the {grasp_name(against)}" if section == GRASP else MIOU_CLAIMS[cid]


def claim_ids(groups: list[dict]) -> list[str]:
    """The ids of the groups' claims, once each: held-out, grasps, novel set, each as first seen."""
    ids = list(dict.fromkeys(c["id"] for g in groups for c in g["claims"]))
    return sorted(ids, key=lambda cid: SECTIONS.index(cid.partition("/")[0]))


def raw_figures(folder: Path) -> dict:
    """The raw-frame chain of a demo folder: ``{"segmenter": {"f75", "overlap_f"}, "lacnet_gt" and
    "lacnet_detected": {"miou_full", "miou_occ"} (LAC-Net fed ground-truth / detected visible masks),
    "targets": text-target trials, "good": {source: Good count}}`` (sources ``TARGET_SOURCES``)."""
    gt, found = (report(folder, "eval", name) for name in ("lacnet.json", "detected-lacnet.json"))
    targets = {s: report(folder, "grasp", f"target-{s}.json") for s in TARGET_SOURCES}
    visible = found["scene"]["visible"]
    return {"segmenter": {"f75": visible["f75"], "overlap_f": visible["overlap_f"]},
            "lacnet_gt": {k: gt["instance"][k] for k in ("miou_full", "miou_occ")},
            "lacnet_detected": {k: found["instance"][k] for k in ("miou_full", "miou_occ")},
            "targets": len(targets[CHAIN]["trials"]),
            "good": {s: targets[s]["table"]["total"]["Good"] for s in targets}}


REAL_FRAMES = "eval/real-frames.json"  # amodal demo --real PANEL (or benchmarks.real_frames) writes it


def real_figures(folder: Path) -> dict | None:
    """The real-frames report of a demo folder (``REAL_FRAMES``; None where the demo ran without
    ``--real``): ``{"panel": {"frames", "objects", "labels" (how they were made, one sentence),
    "sha256", "occluded_images", "occluded_instances", "occluded"}, "segmenter": {"hits", "labels",
    "detections", "recall", "precision", "f75"}, "amodal": {method: {"miou_full", "miou_occ"}}}``."""
    if not (folder / REAL_FRAMES).is_file():
        return None
    real = report(folder, REAL_FRAMES)
    settings, amodal = real["settings"], real["amodal"]
    labels = " ".join(settings["labels"].split()).split(". ")[0].rstrip(".") + "."
    return {"panel": {"frames": settings["frames"], "objects": settings["objects"], "labels": labels,
                      "sha256": settings["panel_sha256"], "occluded_images": settings["occluded"]["images"],
                      "occluded_instances": settings["occluded"]["instances"],
                      "occluded": amodal["lacnet"]["occluded_instances"]},
            "segmenter": {k: real["segmenter"]["panel"][k]
                          for k in ("hits", "labels", "detections", "recall", "precision", "f75")},
            "amodal": {m: {k: amodal[m][k] for k in ("miou_full", "miou_occ")} for m in amodal}}


def collect(folders: list[Path], split: GroupSplit, *, lacnet: str = "lacnet",
            notes: list[tuple[int, str]] = ()) -> dict:
    """The results record (module docstring) of the demo ``folders``, as JSON reads it back; ``notes``:
    (seed, text) pairs, each about one of the runs (InputError for a seed none of them has)."""
    runs = [read_run(folder, lacnet) for folder in folders]
    by_seed = {r["seed"]: folder for r, folder in zip(runs, folders)}
    strays = sorted({seed for seed, _ in notes} - set(by_seed))
    if strays:
        raise InputError(f"--note for seed(s) {', '.join(map(str, strays))}: no such run among the folders")
    recipe, groups = split_groups(runs, split)
    records = []
    for kind, group in groups:
        made = [by_seed[r["seed"]] for r in group]
        novel = [novel_run(folder) for folder in made if (folder / "eval/novel-lacnet.json").is_file()]
        record = group_record(kind, group, novel, allow_mixed_code=split.allow_mixed_code)
        if novel:
            record["novel"]["census"] = pooled_census(novel)
        for figures in record["runs"]:
            folder = by_seed[figures["seed"]]
            stages = report(folder, STAGES_NAME)
            figures["raw"], figures["minutes"] = raw_figures(folder), {"stages": stages, "all": sum(stages.values())}
            figures["real"] = real_figures(folder)
        records.append(record)
    record = {"format": FORMAT, "format_version": 1, "command": command(folders, split, lacnet, notes),
              "recipe": recipe,
              "choice_seeds": sorted(split.choice_seeds), "lacnet": lacnet, "allow_mixed_code": split.allow_mixed_code,
              "rule": {"test": "one-sided paired t-test over seeds (the sign test's 0.5^n where every seed's "
                                "lead is the same)", "correction": "holm", "alpha": ALPHA,
                       "min_seeds": MIN_SEEDS}, "groups": records}
    for seed, text in notes:
        record.setdefault("notes", {}).setdefault(str(seed), []).append(text)
    return json.loads(json.dumps(record, allow_nan=False, sort_keys=True))  # as the file reads back


def read_record(path: Path) -> dict:
    """A results record written by :func:`collect` (InputError for a missing or foreign file)."""
    if not path.is_file():
        raise InputError(f"{path}: missing; collect it from demo folders: python -m benchmarks.results FOLDERS")
    record = json.loads(path.read_text())
    check_format(record, path, name=FORMAT, version=1, what="a results record")
    return record


def pv(p: float) -> str:
    """A p-value in three decimals, or one significant digit below 0.001 (0: every seed the same lead)."""
    return f"{p:.3f}" if p >= 0.001 else f"{p:.1g}" if p > 0 else "0"


def verdict(claim: dict, rule: dict) -> str:
    """The decision of one claim in words, with what it rests on."""
    n = len(claim["seeds"])
    if claim["p"] is None:
        return "one seed: no test over seeds"
    if claim["decision"] == CHOSE:
        return f"these seeds chose the recipe, no confirmation (p = {pv(claim['p'])}, Holm-adjusted " \
               f"{pv(claim['p_holm'])}, over {n} seeds)"
    if claim["decision"] == NOT_DECIDED:
        return f"not decided: {n} seeds, the rule needs {rule['min_seeds']}"
    return f"{claim['decision']} (Holm-adjusted p = {pv(claim['p_holm'])} over {n} seeds)"


def seed_test(claim: dict) -> str:
    """The per-seed leads and the t-test over them, in words."""
    n, leads = len(claim["seeds"]), claim["leads"]
    text = f"per seed {', '.join(f'{d:+.1f}' for d in leads)} (mean {claim['lead']:+.1f})"
    if claim["p"] is None:
        return text
    if claim["t"] is None:
        return f"{text}; the same lead on every seed, no t-test: the sign test over {n} seeds, p = {pv(claim['p'])}"
    return f"{text}; one-sided paired t-test over {n} seeds t = {claim['t']:.2f}, p = {pv(claim['p'])}"


def claim_line(claim: dict, rule: dict) -> str:
    """One claim of a group: its figures, its verdict and its supporting figures."""
    s, against = claim["support"], claim["against"]
    if claim["id"].startswith(GRASP):
        name = grasp_name(against)
        head = (f"LAC-Net {claim['lacnet']:.1f} vs {name} {claim['baseline']:.1f} Good per seed, "
                f"difference {seed_test(claim)}")
        support = (f"{s['good'][0]} vs {s['good'][1]} Good of {s['pairs']} paired trials; per object of a scene "
                   f"({s['objects']}), LAC-Net ahead on {s['wins']}, {name} on {s['losses']}, "
                   f"sign test p = {s['p']:.3g}")
    else:
        head = (f"LAC-Net {claim['lacnet']:.1f} vs {method_title(against)} {claim['baseline']:.1f}, "
                f"lead {seed_test(claim)}")
        lo, hi = s["interval"]
        support = (f"pooled lead 95 % interval {lo:+.1f} to {hi:+.1f} resampling {s['scenes']} scenes "
                   f"({s['instances']} instances)")
    return (f"- {claim_label(claim['id'])}: {head}: **{verdict(claim, rule)}**. Supporting figure, deciding nothing: "
            f"{support}")


def family_line(group: dict) -> str:
    """Which claims Holm's correction of the group ran over."""
    if not group["family"]:
        return "No claim is decided over these seeds, so Holm's correction has no family here."
    names = "; ".join(map(claim_label, group["family"]))
    return f"Holm's family of these seeds ({len(group['family'])} claims): {names}."


def code_line(group: dict) -> str:
    """The code the group's runs ran on, and whether runs of different code were pooled."""
    digests = [d.removeprefix("sha256:")[:12] if d else "code not recorded" for d in group["code"]["digests"]]
    if group["code"]["mixed"]:
        return (f"Code: **runs of different code pooled** (`--allow-mixed-code`): {', '.join(digests)}; these "
                "figures are not those of one code.")
    if digests == ["code not recorded"]:
        return "Code: not recorded for these runs (made before the demo recorded it)."
    return f"Code: every run of source digest {digests[0]} (per run in the table)."


def later_lines(group: dict) -> list[str]:
    """The reports of the group's runs made afterwards by other code (``benchmarks.later_baselines``:
    a baseline registered after the runs, scored on their own scenes), a paragraph; none when none."""
    later = {}
    for r in group["runs"]:
        for method, digest in r.get("later", {}).items():
            later.setdefault((method, digest.removeprefix("sha256:")[:12]), []).append(str(r["seed"]))
    if not later:
        return []
    return ["Reports made after the runs, by other code, from the runs' own scenes and checkpoints: " + "; ".join(
        f"{method_title(m)} of seeds {', '.join(seeds)} (source digest {d})" for (m, d), seeds in later.items())
        + ".", ""]


def heading(group: dict) -> str:
    """A group's heading: which seeds, and what they are for."""
    seeds = ", ".join(str(s) for s in group["seeds"])
    return f"Seeds that chose the recipe ({seeds})" if group["kind"] == CHOICE else f"Confirmation seeds ({seeds})"


def census_table(counts: dict) -> str:
    """The novel-shape set's census: per class its meshes, objects and scenes, and the set's scenes."""
    rows = ["| class | meshes | objects | scenes holding one |", "|---|---|---|---|"]
    rows += [f"| {c} | {e['meshes']} | {e['objects']} | {e['scenes']} |" for c, e in by_class(counts)]
    return "\n".join(rows + [f"| the set | | {counts['objects']} | {counts['scenes']} |"])


def novel_section(group: dict, rule: dict) -> list[str]:
    """The novel-shape subsection of a group: its census, table and claims, or how to make it."""
    folders = {r["seed"]: r["folder"] for r in group["runs"]}
    novel = group["novel"]
    if novel is None:
        return ["Not measured for these seeds: `python -m benchmarks.unseen_classes "
                + " ".join(folders.values()) + "` makes it.", ""]
    return [f"{NOVEL_KINDS}: none of the 14 classes the demo trains on (`datagen.shapes.CLASSES`; PyBullet's mug "
            f"is left out, mug and cup being training classes), made by `python -m "
            f"benchmarks.unseen_classes {' '.join(folders[s] for s in novel['seeds'])}`: "
            f"{census_line(novel['census'])}.", "", census_table(novel["census"]), "", table(novel), "",
            *(claim_line(c, rule) for c in group["claims"] if c["id"].startswith(NOVEL)), ""]


def raw_table(runs: list[dict]) -> str:
    """Per seed: the segmenter's visible masks (F@.75, overlap F), LAC-Net fed ground-truth vs
    detected visible masks, and the text-target Good grasps of the chain, the visible centre of the
    same detections and the ground truth."""
    rows = ["| seed | segmenter F@.75 / overlap F | LAC-Net full / occ, GT visible | LAC-Net full / occ, detected "
            "| text targets | Good: chain / visible centre / GT |", "|---|---|---|---|---|---|"]
    for r in runs:
        raw = r["raw"]
        gt, found = raw["lacnet_gt"], raw["lacnet_detected"]
        rows.append(f"| {r['seed']} | {raw['segmenter']['f75']:.1f} / {raw['segmenter']['overlap_f']:.1f} | "
                    f"{gt['miou_full']:.1f} / {gt['miou_occ']:.1f} | {found['miou_full']:.1f} / "
                    f"{found['miou_occ']:.1f} | {raw['targets']} | "
                    + " / ".join(str(raw["good"][s]) for s in TARGET_SOURCES) + " |")
    return "\n".join(rows)


SEGMENTER_HEAD = "segmenter hits / labels (recall) | hits / detections (precision) | F@.75"


def segmenter_cells(real: dict) -> str:
    """The cells of ``SEGMENTER_HEAD`` for one run's real-frames figures (:func:`real_figures`)."""
    seg = real["segmenter"]
    return (f"{seg['hits']} / {seg['labels']} ({seg['recall']:.1f} %) | {seg['hits']} / {seg['detections']} "
            f"({seg['precision']:.1f} %) | {seg['f75']:.1f}")


def real_section(runs: list[dict]) -> list[str]:
    """The real-frames subsection of a group: the panel, and per seed the segmenter on it and
    LAC-Net against every baseline on its occluded versions; figures that decide no claim."""
    measured = [r for r in runs if r.get("real")]
    if not measured:
        return ["Not measured for these seeds (`amodal demo --real PANEL`, or `python -m benchmarks.real_frames "
                "DEMO PANEL` on a finished folder, makes it).", ""]
    panels = {json.dumps(r["real"]["panel"], sort_keys=True) for r in measured}
    panel = measured[0]["real"]["panel"]
    methods = table_order(m for m in measured[0]["real"]["amodal"] if all(m in r["real"]["amodal"] for r in measured))
    lines = [f"The panel: {panel['frames']} real RGB-D frames, {panel['objects']} labelled objects"
             + ("" if len(panels) == 1 else " (the seeds' panels differ: see results.json)")
             + f"; its occluded versions (`amodal occlude`): {panel['occluded_images']} images, "
             f"{panel['occluded_instances']} instances of which {panel['occluded']} covered. {panel['labels']} "
             "The segmenter is matched to the labels at visible IoU >= 0.5; LAC-Net is fed the labels as visible "
             "masks. These figures decide no claim: a panel this size is for looking at.", "",
             f"| seed | {SEGMENTER_HEAD} | " + " | ".join(f"{method_title(m)} full / occ" for m in methods) + " |",
             "|---|---|---|---|" + "---|" * len(methods)]
    for r in measured:
        amodal = r["real"]["amodal"]
        lines.append(f"| {r['seed']} | {segmenter_cells(r['real'])} | "
                     + " | ".join(f"{amodal[m]['miou_full']:.1f} / {amodal[m]['miou_occ']:.1f}" for m in methods)
                     + " |")
    return lines + [""]


def minutes_table(runs: list[dict]) -> str:
    """Per seed: the minutes of each demo stage and their sum."""
    names = sorted({name for r in runs for name in r["minutes"]["stages"]})
    rows = ["| seed | " + " | ".join(f"stage {n.strip('[]')}" for n in names) + " | all |",
            "|" + "---|" * (len(names) + 2)]
    for r in runs:
        m = r["minutes"]
        rows.append(f"| {r['seed']} | " + " | ".join(f"{m['stages'].get(n, 0.0):.1f}" for n in names)
                    + f" | {m['all']:.1f} |")
    return "\n".join(rows)


def notes_lines(group: dict, notes: dict) -> list[str]:
    """The notes on the runs of ``group`` (a list under a heading), none when it has none."""
    lines = [f"- seed {r['seed']}: {text}" for r in group["runs"] for text in notes.get(str(r["seed"]), [])]
    return ["### Notes on the runs", "", *lines, ""] if lines else []


def group_section(group: dict, rule: dict, notes: dict) -> list[str]:
    """The page's section of one group of seeds."""
    claims = [claim_line(c, rule) for c in group["claims"] if not c["id"].startswith(NOVEL)]
    return [f"## {heading(group)}", "", code_line(group), "", *later_lines(group),
            "Held-out scenes (unseen instances of the 14 training classes among them), ground-truth visible "
            "masks: mIoU full / occ, and Good grasps of the single-object foam scenes:", "", table(group), "",
            *claims, "", family_line(group), "", f"### The {NOVEL_SET}", "", *novel_section(group, rule),
            "### From raw frames", "", raw_table(group["runs"]), "", "### On real frames", "",
            *real_section(group["runs"]), "### Minutes per stage", "",
            minutes_table(group["runs"]), "", *notes_lines(group, notes)]


def rule_text(record: dict) -> str:
    """The rule every claim is decided by, as the page states it."""
    rule, choice = record["rule"], ", ".join(map(str, record["choice_seeds"])) or "none"
    return (f"Every claim is decided by one rule: the {rule['test']} of LAC-Net's per-seed leads (mIoU: its lead "
            "over the baseline better by mean over the group's seeds, in points; Good grasps: its Good count less "
            "the baseline's on the same trials), with Holm's correction over the claims of one group of seeds "
            "(the family, named under each group: the held-out mIoU full and occ, the Good grasps against each "
            f"baseline's centre, and the mIoU full and occ on the {NOVEL_SET} where measured); a claim is "
            f"**supported** at Holm-adjusted p < {rule['alpha']}. A confirmation group "
            f"needs at least {rule['min_seeds']} seeds to decide anything. The seeds that chose the recipe "
            f"({choice}) get the same figures and p-values, but they chose it and cannot confirm it. Supporting "
            "figures, which decide nothing: the 95 % bootstrap interval of the pooled mIoU lead resampling scenes "
            "(every view and instance of a generated scene together), and the exact sign test of Good grasps over "
            "the objects of the pooled grasp scenes (one pair per object, its views averaged).")


def page(record: dict) -> str:
    """The whole of docs/RESULTS.md for a results record."""
    lines = ["# Results", "",
             f"Written by `{record['command']}` from the report JSONs of those `amodal demo --out DEMO --seed S` "
             "folders through [results.json](results.json), which holds every figure of this page and of the "
             "README's claims table: `python -m benchmarks.results --render-only` writes both from it (edits by "
             "hand are overwritten). How the recipe was chosen, and what other recipes measured, is in "
             "[EXPERIMENTS.md](EXPERIMENTS.md); times per step and per image in [PERFORMANCE.md](PERFORMANCE.md).",
             "", "## The rule", "",
             f"The runs are of recipe `{record['recipe']}` (`amodal.demo.job.recipe_hash`: the `cpu-small` presets "
             "of LAC-Net and of the segmenter, the demo's plan and its prediction options; every demo report names "
             "its recipe)" + (f", LAC-Net's reports `eval/{record['lacnet']}.json` and `grasp/{record['lacnet']}.json`"
                              if record["lacnet"] != "lacnet" else "") + ". " + rule_text(record), ""]
    for group in record["groups"]:
        lines += group_section(group, record["rule"], record.get("notes", {}))
    return "\n".join(lines).rstrip() + "\n"


def readme_block(record: dict) -> str:
    """The README's claims table with the rule it is decided by (the lines between the markers)."""
    groups, rule = record["groups"], record["rule"]
    trials = sorted({n for g in groups for r in g["runs"] for n in r["trials"]})
    head = "| claim | " + " | ".join(heading(g)[0].lower() + heading(g)[1:]
                                     + (" (runs of different code pooled)" if g["code"]["mixed"] else "")
                                     for g in groups) + " |"
    rows = [f"LAC-Net against the better simple method on each metric, recipe `{record['recipe']}`: held-out "
            f"mIoU full / occ, Good grasps per seed (of {' or '.join(map(str, trials)) or 'no'} trials), and mIoU on "
            f"the {NOVEL_SET}. A claim is decided by the {rule['test']} of LAC-Net's per-seed leads, with Holm's "
            f"correction over the claims of one group, and supported at Holm-adjusted p < {rule['alpha']}; a "
            f"confirmation group decides nothing below {rule['min_seeds']} seeds, and the seeds that chose the "
            "recipe cannot confirm it ([the rule, the supporting figures and every table](docs/RESULTS.md)).",
            "", head, "|---|" + "---|" * len(groups)]
    for cid in claim_ids(groups):
        cells = []
        for g in groups:
            c = next((c for c in g["claims"] if c["id"] == cid), None)
            if c is None:
                cells.append("not measured")
                continue
            against = grasp_name(c["against"]) if cid.startswith(GRASP) else method_title(c["against"])
            cells.append(f"{c['lacnet']:.1f} vs {against} {c['baseline']:.1f}, "
                         f"{c['lead']:+.1f}: **{verdict(c, rule)}**")
        rows.append(f"| {claim_label(cid)} | " + " | ".join(cells) + " |")
    return "\n".join(rows + [""])


def with_block(text: str, block: str, path: Path, markers: tuple[str, str] = (RESULTS_BEGIN, RESULTS_END)) -> str:
    """``text`` with the lines between its one ``markers[0]`` and one ``markers[1]`` line replaced by ``block``."""
    first, last = markers
    lines = text.split("\n")
    if lines.count(first) != 1 or lines.count(last) != 1 or lines.index(first) > lines.index(last):
        raise InputError(f"{path}: needs one line {first} and, below it, one line {last}")
    begin, end = lines.index(first), lines.index(last)
    return "\n".join(lines[:begin + 1] + block.split("\n") + lines[end:])


def real_block(record: dict) -> str:
    """The README's real-frames table: every seed of the record measured on a real panel (the
    lines between ``REAL_BEGIN`` and ``REAL_END``)."""
    runs = [(g, r) for g in record["groups"] for r in g["runs"] if r.get("real")]
    if not runs:
        return "No seed of the results page was scored on real frames.\n"
    panel = runs[0][1]["real"]["panel"]
    rows = [f"On a panel of {panel['frames']} real frames ({panel['objects']} labelled objects; "
            f"{panel['occluded_images']} occluded versions, {panel['occluded_instances']} instances of which "
            f"{panel['occluded']} covered; far too few to claim a figure from), recipe `{record['recipe']}`, with "
            "nothing but the demo's own training (no real frame, no pretrained weights):", "",
            f"| seed | {SEGMENTER_HEAD} | LAC-Net mIoU full / occ | visible mask full | convex hull occ |",
            "|---|---|---|---|---|---|---|"]
    for group, r in runs:
        amodal = r["real"]["amodal"]
        kind = "chose the recipe" if group["kind"] == CHOICE else "confirmation"
        rows.append(f"| {r['seed']} ({kind}) | {segmenter_cells(r['real'])} | "
                    f"{amodal['lacnet']['miou_full']:.1f} / {amodal['lacnet']['miou_occ']:.1f} | "
                    f"{amodal['visible']['miou_full']:.1f} | {amodal['convex-hull']['miou_occ']:.1f} |")
    return "\n".join(rows + [""])


def readme_text(record: dict, text: str, readme: Path) -> str:
    """``text`` (the README at ``readme``) with its claims block, and its real-frames block where it
    has the markers, rendered from ``record``."""
    text = with_block(text, readme_block(record), readme)
    if REAL_BEGIN in text.split("\n"):
        text = with_block(text, real_block(record), readme, (REAL_BEGIN, REAL_END))
    return text


def render(record: dict, out: Path, readme: Path) -> None:
    """Write the page of ``record`` to ``out`` and its tables into ``readme``'s blocks."""
    text = readme_text(record, readme.read_text(), readme)
    atomic.write_bytes(out, page(record).encode())
    atomic.write_bytes(readme, text.encode())


def seed_list(text: str) -> tuple[int, ...]:
    """``"0,1"`` -> ``(0, 1)``; ``""`` -> ``()`` (argparse type of ``--choice-seeds``)."""
    try:
        return tuple(int(s) for s in text.split(",") if s.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: need seeds separated by commas, e.g. 0,1") from None


def note_arg(text: str) -> tuple[int, str]:
    """``"1237:text"`` -> ``(1237, "text")`` (argparse type of ``--note``)."""
    seed, sep, note = text.partition(":")
    try:
        if not sep or not note.strip():
            raise ValueError
        return int(seed), note.strip()
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: need SEED:TEXT, e.g. '1237:run again whole'") from None


def command(folders: list[Path], split: GroupSplit, lacnet: str, notes: list[tuple[int, str]] = ()) -> str:
    """The collecting command as the page names it: its options (notes quoted for a POSIX shell) and the
    folders' names."""
    seeds = ",".join(map(str, split.choice_seeds)) or "''"
    options = [f"--choice-seeds {seeds}"] + [f"--recipe {split.recipe}"] * bool(split.recipe)
    options += ["--allow-mixed-code"] * split.allow_mixed_code + [f"--lacnet {lacnet}"] * (lacnet != "lacnet")
    options += [f"--note {shlex.quote(f'{seed}:{text}')}" for seed, text in notes]
    return " ".join(["python -m benchmarks.results", *options, *(folder.name for folder in folders)])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="*", type=Path, help="finished `amodal demo --out` folders, one per seed")
    parser.add_argument("--choice-seeds", type=seed_list, metavar="S,S,...",
                        help="the seeds whose results chose options of the recipe, comma-separated ('' for none); "
                             "every other seed is a confirmation seed (needed unless --render-only)")
    parser.add_argument("--recipe", metavar="HASH",
                        help="the recipe every run must be of (default: the one they share)")
    parser.add_argument("--allow-mixed-code", action="store_true",
                        help="pool runs of different code (source digests, or recorded and not) in one group; "
                             "the page says so for that group")
    parser.add_argument("--lacnet", default="lacnet", metavar="NAME",
                        help="LAC-Net's reports are eval/NAME.json and grasp/NAME.json of each folder "
                             "(default: lacnet, the demo's own)")
    parser.add_argument("--note", type=note_arg, action="append", default=[], metavar="SEED:TEXT",
                        help="a fact about the run of SEED that its reports do not hold (that it was cut off and "
                             "run again whole, that its minutes include a pause); printed under its group; repeatable")
    parser.add_argument("--json", type=Path, default=ROOT / "docs/results.json",
                        help="the results record (default docs/results.json)")
    parser.add_argument("--out", type=Path, default=ROOT / "docs/RESULTS.md",
                        help="page to write (default docs/RESULTS.md)")
    parser.add_argument("--readme", type=Path, default=ROOT / "README.md",
                        help=f"file whose {RESULTS_BEGIN} ... {RESULTS_END} block gets the claims table "
                             "(default README.md)")
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--render-only", action="store_true", help="render --json alone; reads no demo folder")
    mode.add_argument("--print", action="store_true", help="collect and print the page; writes no file")
    args = parser.parse_args(argv)
    if args.render_only and (args.runs or args.choice_seeds is not None or args.note):
        parser.error("--render-only reads no demo folder: give neither folders, --choice-seeds nor --note")
    if not args.render_only and (not args.runs or args.choice_seeds is None):
        parser.error("give the demo folders and --choice-seeds (the seeds that chose the recipe; '' for none)")
    try:
        if args.render_only:
            record = read_record(args.json)
        else:
            split = GroupSplit(args.choice_seeds, args.recipe, args.allow_mixed_code)
            record = collect(args.runs, split, lacnet=args.lacnet, notes=args.note)
        if args.print:
            print(page(record), end="")
            return 0
        if not args.render_only:
            atomic.write_json(args.json, record)
            print(f"wrote {args.json}")
        render(record, args.out, args.readme)
    except InputError as exc:
        print(f"results: error: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {args.out} and the claims table of {args.readme}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
