"""The raw-frame chain's part of the demo report: the segmenter's visible-mask quality, amodal
scores with ground-truth vs detected visible masks (the paper's Table III comparison), and the
text-target grasp table, how often the detections named the target, and its paired test."""
from __future__ import annotations

from amodal.demo.chain import CHAIN, DETECTED_VISIBLE, TRUTH
from amodal.demo.report_tables import EVAL_NAMES, pct
from amodal.evaluation.compare import paired, unit_sign_test

TARGET_NAMES = {CHAIN: "segmenter -> LAC-Net amodal centre", DETECTED_VISIBLE: "segmenter -> visible centre",
                TRUTH: "ground truth (visible masks, amodal centre)"}
TARGET_OUTCOMES = ("Good", "Poor", "Fail", "Wrong object")


def visible_quality(report: dict) -> str:
    """The fed (detected) visible masks scored against the ground truth's, one table row."""
    v, d = report["scene"]["visible"], report["detections"]
    return ("| overlap P | overlap R | overlap F | boundary F | F@.75 | detections | matched | missed | false |\n"
            "|---|---|---|---|---|---|---|---|---|\n"
            f"| {pct(v['overlap_p'])} | {pct(v['overlap_r'])} | {pct(v['overlap_f'])} | {pct(v['boundary_f'])} | "
            f"{pct(v['f75'])} | {d['detected']} | {d['matched']} | {d['missed']} | {d['false']} |\n")


def table_iii(gt_evals: dict[str, dict], detected: dict[str, dict]) -> str:
    """mIoU and amodal F@.75 of each method fed ground-truth vs detected visible masks."""
    lines = ["| method | visible masks | mIoU full | mIoU occ | amodal overlap F | amodal F@.75 |",
             "|---|---|---|---|---|---|"]
    for name in detected:
        for label, r in (("ground truth", gt_evals[name]), ("segmenter", detected[name])):
            inst, amodal = r["instance"], r["scene"]["amodal"]
            lines.append(f"| {EVAL_NAMES.get(name, name)} | {label} | {pct(inst['miou_full'])} | "
                         f"{pct(inst['miou_occ'])} | {pct(amodal['overlap_f'])} | {pct(amodal['f75'])} |")
    return "\n".join(lines) + "\n"


def target_table(targets: dict[str, dict]) -> str:
    """Good / Poor / Fail / Wrong object totals of each text-target grasp source."""
    lines = ["| grasp points | " + " | ".join(TARGET_OUTCOMES) + " | trials |", "|---" * 6 + "|"]
    for name, r in targets.items():
        t = r["table"]["total"]
        lines.append(f"| {TARGET_NAMES.get(name, name)} | " + " | ".join(str(t[o]) for o in TARGET_OUTCOMES)
                     + f" | {sum(t.values())} |")
    return "\n".join(lines) + "\n"


def names_target(trial: dict) -> bool:
    """Whether the detections chose the target's own object in a text-target trial."""
    return trial.get("detection") is not None and trial["detection_instance_id"] == trial["instance_id"]


def target_choices(report: dict) -> str:
    """How often the detections named the right object, another one or none (the chain and the
    visible centre share the detections, so the same counts hold for both)."""
    trials = report["trials"]
    chosen = [t for t in trials if t.get("detection") is not None]
    right = sum(names_target(t) for t in chosen)
    return (f"The detections name the target's own object in {right} of {len(trials)} trials, another object in "
            f"{len(chosen) - right}, none in {len(trials) - len(chosen)} (target not found or ambiguous); a "
            f"segmenter's detections are chosen by class probability (docs/METRICS.md).\n")


def chain_claims(gt_evals: dict[str, dict], detected: dict[str, dict], targets: dict[str, dict],
                 scenes: dict[str, str] | None = None) -> list[str]:
    """Table III's trend and the chain-vs-visible-centre grasp claim, each with its numbers; the
    grasp test counts one pair per target object of a held-out scene (``scenes``: image key ->
    scene), its outcome averaged over the views that name it."""
    out = []
    for key, label in (("miou_full", "mIoU full"), ("miou_occ", "mIoU occ")):
        gt, found = gt_evals["lacnet"]["instance"][key], detected["lacnet"]["instance"][key]
        holds = gt is not None and found is not None and gt > found
        out.append(f"- Ground-truth visible masks give LAC-Net a higher {label} than detected ones (Table III's "
                   f"trend): **{'holds' if holds else 'does not hold'}** ({pct(gt)} vs {pct(found)})")
    chain, base = targets[CHAIN], targets[DETECTED_VISIBLE]
    pairs = paired(chain["trials"], base["trials"], "outcome")
    wins, losses, p, objects = unit_sign_test(pairs.a == "Good", pairs.b == "Good",
                                              pairs.units(scenes, per_object=True))
    good = {k: r["table"]["total"]["Good"] for k, r in targets.items()}
    ahead = good[CHAIN] > good[DETECTED_VISIBLE]
    verdict = "does not hold" if not ahead else ("holds" if p < 0.05 else "not shown (p >= 0.05)")
    out.append(f"- From raw frames, LAC-Net's amodal centre gets more Good grasps of the named target than the "
               f"visible centre of the same detections: **{verdict}** ({good[CHAIN]} vs {good[DETECTED_VISIBLE]} "
               f"Good of {len(pairs)} trials; per target object of a scene, its views averaged, the chain ahead "
               f"on {wins} of {objects}, the visible centre on {losses}, sign test p = {p:.3g}; ground truth "
               f"{good[TRUTH]})")
    return out


def chain_section(gt_evals: dict[str, dict], chain: dict, scenes: dict[str, str] | None = None) -> list[str]:
    """The report lines of the raw-frame chain (``scenes``: the held-out set's image key -> scene)."""
    detected, targets = chain["detected"], chain["targets"]
    return ["## From raw frames: segmenter -> LAC-Net -> grasp", "",
            "Visible masks found by the segmenter on the held-out scenes, scored against the ground truth's "
            "(per-image protocol):", "", visible_quality(detected["lacnet"]),
            "Amodal scores fed ground-truth vs detected visible masks (missed instances score 0):", "",
            table_iii(gt_evals, detected),
            "Text-target grasps (`--target each`: every uniquely nameable object of each held-out scene):", "",
            target_table(targets), target_choices(targets[CHAIN]),
            *chain_claims(gt_evals, detected, targets, scenes), ""]
