"""The real-frames section of the demo report and of ``python -m benchmarks.real_frames``: the
tables of :func:`amodal.demo.real_frames.panel_report`, with the panel's size and how its labels
were made beside them."""
from __future__ import annotations

from amodal.demo.real_frames import GROUPS
from amodal.demo.report_tables import EVAL_NAMES, pct
from amodal.evaluation.baselines import table_order


def segmenter_table(segmenter: dict) -> str:
    """One row per frame and one for the panel: labels, detections, hits, recall, precision, F@.75."""
    lines = ["| frame | labels | detections | hits (IoU >= 0.5) | recall | precision | F@.75 |",
             "|---|---|---|---|---|---|---|"]
    for r in [*segmenter["frames"], {**segmenter["panel"], "key": "**panel**"}]:
        lines.append(f"| {r['key']} | {r['labels']} | {r['detections']} | {r['hits']} | {pct(r['recall'])} | "
                     f"{pct(r['precision'])} | {pct(r['f75'])} |")
    return "\n".join(lines) + "\n"


def amodal_table(amodal: dict) -> str:
    """One row per method of the report (the baselines, then LAC-Net): instances, occluded
    instances, mIoU full and occ."""
    lines = ["| method | instances | occluded | mIoU full | mIoU occ |", "|---|---|---|---|---|"]
    for name in table_order(amodal):
        s = amodal[name]
        lines.append(f"| {EVAL_NAMES.get(name, name)} | {s['instances']} | {s['occluded_instances']} | "
                     f"{pct(s['miou_full'])} | {pct(s['miou_occ'])} |")
    return "\n".join(lines) + "\n"


GROUP_HEADS = dict(zip(GROUPS, ("covered by the paste", "not covered, outline free",
                                "not covered, partly hidden in the frame")))


def group_table(amodal: dict) -> str:
    """mIoU full of each method on each instance group of ``by_group`` (counts in the header);
    empty when the report has no groups."""
    first = next(iter(amodal.values()), {}).get("by_group")
    if not first:
        return ""
    lines = ["| method | " + " | ".join(f"{GROUP_HEADS[g]} ({s['instances']})" for g, s in first.items()) + " |",
             "|---|" + "---|" * len(first)]
    for name in table_order(amodal):
        scores = " | ".join(pct(amodal[name]["by_group"][g]["miou_full"]) for g in first)
        lines.append(f"| {EVAL_NAMES.get(name, name)} | {scores} |")
    return "\n".join(lines) + "\n"


def real_section(report: dict) -> list[str]:
    """The markdown lines of the real-frames section of ``report`` (``panel_report``'s)."""
    st, occ = report["settings"], report["settings"]["occlusion"]
    versions = st["occluded"]
    return ["## Real frames", "",
            f"Panel `{st['panel']}`: {st['frames']} RGB-D frames, {st['objects']} labelled objects, far "
            "too few to claim a figure from. How its labels were made (its README.md):", "",
            *(f"> {line}" for line in st["labels"].splitlines()), "",
            "The segmenter's visible masks against the labels (Hungarian on visible IoU):", "",
            segmenter_table(report["segmenter"]),
            f"Amodal completion on {versions['images']} occluded versions of the frames (objects of a frame pasted "
            f"over others, {occ['cover'][0]:g} to {occ['cover'][1]:g} of each target covered, {occ['per_object']} "
            f"per object, seed {occ['seed']}; {versions['instances']} instances). An object's amodal mask is "
            "its visible mask before the paste, so only the pasted occlusion is scored (objects the paste left "
            "alone count in mIoU full with amodal = visible); ground-truth visible masks fed:", "",
            amodal_table(report["amodal"]),
            *(["mIoU full by instance group: an object the paste left alone whose outline meets something at "
               "least the paste's gap nearer on a tenth or more of it is one the frame already shows partly hidden, "
               "and its visible mask, taken as its amodal mask, may be too small:", "", groups]
              if (groups := group_table(report["amodal"])) else [])]
