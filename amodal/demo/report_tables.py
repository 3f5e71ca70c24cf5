"""The demo report's table pieces that its sections share: the names of the methods and grasp
sources, percentages, and the Settings tables."""
from __future__ import annotations

from dataclasses import fields

from amodal.evaluation.baselines import CONVEX_HULL, GROUND_TRUTH, HULL_TOLERANCES_M, TITLES, VISIBLE, title

GRASP_NAMES = {VISIBLE: "visible-mask centre", CONVEX_HULL: "convex-hull centre",
               **{name: f"{title(name)} centre" for name in HULL_TOLERANCES_M}, "lacnet": "LAC-Net amodal centre",
               GROUND_TRUTH: "ground-truth amodal centre"}
EVAL_NAMES = {**{name: f"{title(name)} (baseline)" for name in TITLES}, "lacnet": "LAC-Net (cpu-small)"}


PLAN_LABELS = {"train_scenes": "training scenes", "heldout_scenes": "held-out scenes", "views": "views per scene",
               "width": "image width (px)", "height": "image height (px)", "objects": "objects per scene",
               "foam_depth": "mean foam depth (m)", "steps": "training steps", "size": "crop size (px)",
               "grasp_scenes": "grasp scenes (one object each)", "val_images": "validation images",
               "object_size": "object size factor"}


def plan_table(plan, extra: dict[str, str] | None = None) -> str:
    """The demo's settings (a dataclass, ``amodal.demo.plan.DemoPlan``) and the ``extra`` rows
    (label -> value) as a two-column table."""
    lines = ["| setting | value |", "|---|---|"]
    for f in fields(plan):
        value = getattr(plan, f.name)
        text = " to ".join(map(str, value)) if isinstance(value, tuple) else str(value)
        lines.append(f"| {PLAN_LABELS.get(f.name, f.name.replace('_', ' '))} | {text} |")
    lines += [f"| {label} | {value} |" for label, value in (extra or {}).items()]
    return "\n".join(lines) + "\n"


def run_table(seed: int, recipe: str, code: dict | None, host: dict, minutes: dict[str, float]) -> str:
    """The run's seed, recipe hash (``amodal.demo.job.recipe_hash``), the code its job record
    names (:func:`code_rows`), host (``amodal.demo.job.host_settings``) and minutes per stage, as a
    two-column table."""
    lines = ["| run | value |", "|---|---|", f"| seed | {seed} |", f"| recipe | {recipe} |",
             *(f"| {label} | {value} |" for label, value in code_rows(code)),
             *(f"| {key.replace('_', ' ')} | {value} |" for key, value in host.items()),
             *(f"| minutes, stage {stage.strip('[]')} | {value:.1f} |" for stage, value in minutes.items()),
             f"| minutes, all stages | {sum(minutes.values()):.1f} |"]
    return "\n".join(lines) + "\n"


def code_rows(code: dict | None) -> list[tuple[str, str]]:
    """(label, value) rows of a code record (``amodal.code_record``): the commit (``+ uncommitted
    changes`` when the checkout was dirty), the source digest's first 12 hex digits and numpy's
    version; one ``code not recorded`` row for a record made before there was one (None)."""
    if code is None:
        return [("code", "code not recorded")]
    commit = code["commit"] or "not a git checkout"
    return [("code commit", commit + (" + uncommitted changes" if code["dirty"] else "")),
            ("source digest", code["source_digest"].removeprefix("sha256:")[:12]), ("numpy", code["numpy"])]


def pct(value: float | None) -> str:
    """A percentage as the report's tables print it (one decimal; '-' when there is none)."""
    return "-" if value is None else f"{value:.1f}"
