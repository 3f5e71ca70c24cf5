"""``report.md`` of the demo: the evaluation and grasp tables, the paper's claims checked against
them, and figures (sample overlays, the loss curve, the Good / Poor / Fail bars).

Figures are drawn with matplotlib's Agg backend (no display) into ``figures/``.
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from amodal.demo.report_tables import EVAL_NAMES, GRASP_NAMES, pct, plan_table, run_table
from amodal.evaluation.baselines import DEPTH_TOLERANCE_M, GROUND_TRUTH
from amodal.evaluation.compare import bootstrap_difference, paired, scenes_of, unit_sign_test
from manifests import atomic

if TYPE_CHECKING:
    from amodal.evaluation import Predictor


def eval_table(evals: dict[str, dict]) -> str:
    """One row per method: both protocols' headline numbers (percent)."""
    lines = ["| method | mIoU full | mIoU occ | amodal overlap F | amodal boundary F | amodal F@.75 | "
             "invisible overlap F |", "|---|---|---|---|---|---|---|"]
    for name, r in evals.items():
        inst, amodal, invisible = r["instance"], r["scene"]["amodal"], r["scene"]["invisible"]
        lines.append(f"| {EVAL_NAMES.get(name, name)} | {pct(inst['miou_full'])} | {pct(inst['miou_occ'])} | "
                     f"{pct(amodal['overlap_f'])} | {pct(amodal['boundary_f'])} | {pct(amodal['f75'])} | "
                     f"{pct(invisible['overlap_f'])} |")
    return "\n".join(lines) + "\n"


def pool_table(evals: dict[str, dict]) -> str:
    """mIoU full / occ of each method on seen and unseen object instances ('' when the held-out
    scenes do not have both)."""
    if any(r.get("by_pool") is None for r in evals.values()):
        return ""
    lines = ["| method | seen: instances | seen: mIoU full | seen: mIoU occ | unseen: instances | "
             "unseen: mIoU full | unseen: mIoU occ |", "|---|---|---|---|---|---|---|"]
    for name, r in evals.items():
        cells = [f"{p['instances']} | {pct(p['miou_full'])} | {pct(p['miou_occ'])}"
                 for p in (r["by_pool"]["seen"], r["by_pool"]["unseen"])]
        lines.append(f"| {EVAL_NAMES.get(name, name)} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def grasp_table(grasps: dict[str, dict]) -> str:
    """One row per grasp-point source: Good / Poor / Fail totals."""
    lines = ["| grasp points | Good | Poor | Fail | trials |", "|---|---|---|---|---|"]
    for name, r in grasps.items():
        t = r["table"]["total"]
        lines.append(f"| {GRASP_NAMES.get(name, name)} | {t['Good']} | {t['Poor']} | {t['Fail']} | "
                     f"{sum(t.values())} |")
    return "\n".join(lines) + "\n"


def _verdict(ahead: bool, shown: bool, why_not: str) -> str:
    """A claim's verdict: 'does not hold' when LAC-Net is not ahead, 'holds' when it is and the
    test shows it, else 'not shown (why_not)'."""
    if not ahead:
        return "does not hold"
    return "holds" if shown else f"not shown ({why_not})"


def claims(evals: dict[str, dict], grasps: dict[str, dict], heldout_scenes: dict[str, str] | None = None,
           grasp_scenes: dict[str, str] | None = None) -> list[str]:
    """The paper's claims at this scale, each against the strongest baseline on its metric, with
    the numbers that decide it: a paired bootstrap 95 % interval of the mIoU difference resampling
    the held-out scenes (image key -> scene, :func:`amodal.evaluation.compare.scenes_of`; each
    image its own scene when None), and a sign test over the objects of the grasp scenes (each
    object's outcome averaged over its views)."""
    lac = evals["lacnet"]
    baselines = [name for name in evals if name != "lacnet"]
    out = []
    for key, field, label in (("miou_occ", "iou_occ", "mIoU occ"), ("miou_full", "iou_full", "mIoU full")):
        best = max(baselines, key=lambda n: -1.0 if evals[n]["instance"][key] is None else evals[n]["instance"][key])
        a, b = lac["instance"][key], evals[best]["instance"][key]
        ahead = a is not None and b is not None and a > b
        interval, detail = None, ""
        if "per_instance" in lac and "per_instance" in evals[best]:
            pairs = paired(lac["per_instance"], evals[best]["per_instance"], field)
            if len(pairs):
                units = pairs.units(heldout_scenes)
                interval = bootstrap_difference(pairs.a.astype(float), pairs.b.astype(float), units=units)
                detail = (f"; difference {a - b:+.1f}, 95 % interval {interval[0]:+.1f} to {interval[1]:+.1f} "
                          f"resampling {len(set(units))} scenes ({len(pairs)} instances)")
        out.append(f"- LAC-Net beats the strongest baseline on {label} ({EVAL_NAMES.get(best, best)}): "
                   f"**{_verdict(ahead, interval is None or interval[0] > 0, 'the interval reaches 0')}** "
                   f"({pct(a)} vs {pct(b)}{detail})")
    good = {k: r["table"]["total"]["Good"] for k, r in grasps.items()}
    for base in (name for name in grasps if name not in ("lacnet", GROUND_TRUTH)):
        pairs = paired(grasps["lacnet"]["trials"], grasps[base]["trials"], "outcome")
        wins, losses, p, objects = unit_sign_test(pairs.a == "Good", pairs.b == "Good",
                                                  pairs.units(grasp_scenes, per_object=True))
        verdict = _verdict(good["lacnet"] > good[base], p < 0.05, "p >= 0.05")
        named = GRASP_NAMES.get(base, base)
        out.append(f"- LAC-Net grasp points get more Good grasps than {named} points: **{verdict}** "
                   f"({good['lacnet']} vs {good[base]} Good of {len(pairs)} trials; per object of a scene, its "
                   f"views averaged, LAC-Net ahead on {wins} of {objects} objects, {named} on {losses}, sign test "
                   f"p = {p:.3g}; ground-truth amodal points {good[GROUND_TRUTH]})")
    return out


def _pyplot():
    """matplotlib.pyplot on the Agg backend (no display needed)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def loss_figure(metrics_log: Path, path: Path) -> None:
    """Training loss (BCE amodal + visible) against step, with validation mIoU when logged."""
    plt = _pyplot()
    records = [json.loads(line) for line in metrics_log.read_text().splitlines() if line.strip()]
    steps = [r["step"] for r in records if "loss" in r]
    fig, ax = plt.subplots(figsize=(6, 3.2), dpi=110)
    ax.plot(steps, [r["loss"] for r in records if "loss" in r], label="train loss", color="tab:blue")
    ax.plot(steps, [r["loss_amodal"] for r in records if "loss" in r], label="amodal BCE",
            color="tab:blue", alpha=0.4)
    ax.set_xlabel("step")
    ax.set_ylabel("loss")
    val = [(r["step"], r["val"]) for r in records if "val" in r]
    if val:
        ax2 = ax.twinx()
        ax2.plot([s for s, _ in val], [v["miou_occ"] or 0 for _, v in val], "o-", color="tab:red",
                 label="held-out mIoU occ")
        ax2.set_ylabel("mIoU occ (%)", color="tab:red")
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    _save(fig, path)


def grasp_figure(grasps: dict[str, dict], path: Path) -> None:
    """Stacked Good / Poor / Fail bars per grasp-point source."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(5.5, 3.2), dpi=110)
    names = list(grasps)
    bottom = np.zeros(len(names))
    for outcome, colour in (("Good", "tab:green"), ("Poor", "tab:orange"), ("Fail", "tab:red")):
        counts = np.array([grasps[n]["table"]["total"][outcome] for n in names])
        ax.bar([GRASP_NAMES.get(n, n).replace(" centre", "\ncentre") for n in names], counts,
               bottom=bottom, color=colour, label=outcome)
        bottom += counts
    ax.set_ylabel("trials")
    ax.legend(fontsize=8)
    fig.tight_layout()
    _save(fig, path)


def _save(fig, path: Path) -> None:
    with atomic.atomic_path(path) as tmp:
        fig.savefig(tmp, format="png")
    _pyplot().close(fig)


def overlay_figure(heldout: Path, predictor: Predictor, path: Path, count: int = 3) -> None:
    """Rows of RGB | visible | predicted amodal (``predictor``'s) | GT amodal for the most
    occluded held-out images."""
    import manifests
    from manifests.draw import overlay, titled, write_png
    ds = manifests.load(heldout)
    samples = [ds[i] for i in range(len(ds))]
    samples.sort(key=lambda s: -float(s.occluded_rate.mean()) if len(s) else 0.0)
    rows = []
    for s in samples[:count]:
        ids = [str(k) for k in s.instance_ids]
        pred = predictor(s, s.visible_masks)
        rows.append(np.concatenate([titled(s.rgb, f"RGB {s.key}"),
                                    titled(overlay(s.rgb, s.visible_masks, ids), "visible (input)"),
                                    titled(overlay(s.rgb, pred, ids), "LAC-Net amodal"),
                                    titled(overlay(s.rgb, s.amodal_masks, ids), "ground-truth amodal")], axis=1))
    write_png(path, np.concatenate(rows, axis=0))


def write_report(out: Path, *, plan, quick: bool, seed: int, minutes: dict[str, float], heldout: Path,
                 checkpoint: Path, evals: dict[str, dict], grasps: dict[str, dict], chain: dict | None = None,
                 browser: Path | None = None, real: dict | None = None) -> Path:
    """Write ``report.md``, its figures and ``report.html`` under ``out``, linking ``browser``
    (the index of the held-out scenes' site) and the raw-frame ``chain``'s section
    (:func:`amodal.demo.chain.run_chain`) and the ``real`` frames' section
    (:func:`amodal.demo.real_frames.panel_report`) when given; returns the markdown report's path. The
    Settings section shows the ``plan``, the ``seed``, the recipe and the code of the folder's job
    record, this host and the ``minutes`` of each stage."""
    from amodal.demo.job import host_settings, lacnet_depth_cut, lacnet_predictor, read_job, recipe_hash
    from amodal.demo.plan import ChainPlan, segmenter_steps
    from amodal.demo.report_chain import chain_section
    from amodal.demo.report_html import write_html
    from amodal.demo.report_real import real_section
    from amodal.evaluation import render_markdown as eval_markdown
    from amodal.grasp.runner import render_markdown as grasp_markdown
    job = read_job(out)
    figures = out / "figures"
    overlay_figure(heldout, lacnet_predictor(job, checkpoint), figures / "samples.png")
    loss_figure(checkpoint.parent / "metrics.jsonl", figures / "loss.png")
    grasp_figure(grasps, figures / "grasps.png")
    pools = pool_table(evals)
    heldout_scenes = scenes_of(heldout)
    steps = segmenter_steps(ChainPlan(**job["chain_plan"]))
    lines = [f"# amodal demo{' (--quick)' if quick else ''}", "",
             "## Settings", "", plan_table(plan, {"segmenter training steps": str(steps)}),
             run_table(seed, recipe_hash(job), job.get("code"), host_settings(), minutes),
             "## Held-out evaluation (ground-truth visible masks)", "",
             *([f"LAC-Net's masks are cut by depth wherever this demo uses them: each loses the pixels whose "
                f"depth lies more than {DEPTH_TOLERANCE_M * 100:.0f} cm behind the object's nearest visible "
                "pixel (the depth-cut hulls' rule at another tolerance).", ""] if lacnet_depth_cut(job) else []),
             eval_table(evals),
             *(["Seen and unseen object instances of the training classes (unseen: meshes no training scene has; "
               "shapes no training scene has: python -m benchmarks.unseen_classes):", "", pools]
               if pools else []),
             "## Grasp replay (single-object foam scenes)", "", grasp_table(grasps),
             "## The paper's claims at this scale", "",
             *claims(evals, grasps, heldout_scenes, scenes_of(out / "data/grasp")), "",
             *(chain_section(evals, chain, heldout_scenes) if chain is not None else []),
             *(real_section(real) if real is not None else []),
             "## Figures", "", "![samples](figures/samples.png)", "", "![loss](figures/loss.png)", "",
             "![grasps](figures/grasps.png)", ""]
    if browser is not None:
        link = browser.relative_to(out).as_posix()
        lines += ["## Browse the held-out scenes", "",
                  f"[{link}]({link}): every held-out image with LAC-Net's predicted amodal masks beside the "
                  "ground truth, each instance's IoU (worst first), depth and provenance.", ""]
    lines += ["## Full reports", ""]
    lines += [eval_markdown(r) for r in evals.values()]
    lines += [grasp_markdown(r) for r in grasps.values()]
    if chain is not None:
        lines += [eval_markdown(r) for r in chain["detected"].values()]
        lines += [grasp_markdown(r) for r in chain["targets"].values()]
    path = out / "report.md"
    atomic.write_bytes(path, "\n".join(lines).encode())
    write_html(path)
    return path
