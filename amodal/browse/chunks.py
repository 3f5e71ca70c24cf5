"""One chunk of a site: the pictures and pages of a run of consecutive images, and its record.

A chunk is a task of ``manifests.jobs.map_tasks`` (a JSON-able dict, so any worker process can
draw it). Its record, ``build/chunk-NNNNN.json``, holds the index rows of its images and the
chunk's *identity*: a digest of everything its files are made from (the shards' sha256, the
results laid over its images, its neighbours, the code of this package that draws it). A chunk
whose record has the same identity and whose files are all there is kept as it is on the next
build, so a rebuild redraws only what changed, and a killed build goes on where it stopped.
"""
from __future__ import annotations

import contextlib
import hashlib
import json
import sys
from functools import lru_cache
from pathlib import Path

import numpy as np

import manifests
from amodal.browse import describe, pages, pictures
from manifests import atomic, draw
from manifests.draw import depth_range, palette
from manifests.errors import InputError
from manifests.jobs import json_text

BUILD_DIR = "build"


def record_path(site: Path, index: int) -> Path:
    """Where chunk ``index`` keeps its record."""
    return site / BUILD_DIR / f"chunk-{index:05d}.json"


def files_of(key: str) -> list[str]:
    """The files a chunk writes for image ``key``, relative to the site."""
    return [f"thumbs/{key}.jpg", f"img/{key}-rgb.jpg", f"img/{key}-depth.jpg", f"pages/{key}.html"]


@lru_cache(maxsize=1)
def code_digest() -> str:
    """sha256 of the modules that draw a chunk: new code redraws every chunk."""
    modules = (sys.modules[__name__], describe, draw, pages, pictures)
    return hashlib.sha256(b"".join(Path(m.__file__).read_bytes() for m in modules)).hexdigest()


def identity(task: dict) -> str:
    """The digest of what chunk ``task`` is made from (module docstring); paths do not count."""
    made_of = {k: v for k, v in task.items() if k not in ("dataset", "predictions", "site", "identity")}
    return hashlib.sha256(json_text({"code": code_digest(), **made_of}).encode()).hexdigest()


def read_record(site: Path, index: int) -> dict:
    """The record of chunk ``index``: ``identity`` and the index ``rows`` of its images."""
    return json.loads(record_path(site, index).read_text())


def is_current(task: dict) -> bool:
    """Whether chunk ``task`` was drawn from the same inputs and all its files are still there."""
    site = Path(task["site"])
    try:
        record = read_record(site, task["index"])
    except (OSError, ValueError):
        return False
    return record.get("identity") == task["identity"] and \
        all((site / f).is_file() for key in task["keys"] for f in files_of(key))


def _ious(task: dict, key: str) -> dict[int, tuple]:
    """(iou_full, iou_occ) by instance id of image ``key`` (none without an evaluation)."""
    return {int(i): tuple(v) for i, v in task["ious"].get(key, {}).items()}


def _predicted(task: dict, predictions: manifests.Dataset | None, sample: manifests.Sample) -> list | None:
    """Run lengths of the saved predicted amodal masks of ``sample``, if there are any."""
    if predictions is None or sample.key not in task["prediction_shards"]:
        return None
    predicted = predictions.get(sample.key)
    if not np.array_equal(predicted.instance_ids, sample.instance_ids):
        raise InputError(f"{predictions.path}: image {sample.key!r} has instances "
                         f"{predicted.instance_ids.tolist()}, the dataset {sample.instance_ids.tolist()}")
    return pictures.mask_runs(predicted.amodal_masks)


def _page_data(task: dict, sample: manifests.Sample, predicted: list | None,
               neighbours: tuple[str | None, str | None], span: tuple[float, float] | None) -> dict:
    """What the image page of ``sample`` shows (its script draws it): ``predicted``, the run
    lengths of its predicted amodal masks; ``span``, its depth range."""
    key = sample.key
    table = describe.instance_table(sample, _ious(task, key))
    visible, amodal = pictures.mask_runs(sample.visible_masks), pictures.mask_runs(sample.amodal_masks)
    for k, (row, colour) in enumerate(zip(table, palette(len(sample)))):
        row.update(paint="#" + "".join(f"{int(c):02x}" for c in colour), visible=visible[k], amodal=amodal[k],
                   predicted=None if predicted is None else predicted[k])
    return {"key": key, "split": task["splits"].get(key), "title": task["title"], "method": task["method"],
            "grasp_masks": task["grasp_masks"], "prev": neighbours[0], "next": neighbours[1],
            "width": sample.width, "height": sample.height, "depth_range": span,
            "invalid_depth": round(float(np.mean(sample.depth <= 0)), 4),
            "rgb": f"../img/{key}-rgb.jpg", "depth": f"../img/{key}-depth.jpg",
            "instances": table, "trials": task["trials"].get(key, []),
            "provenance": describe.provenance(sample), "meta": sample.meta}


def _draw(task: dict, sample: manifests.Sample, predictions: manifests.Dataset | None,
          neighbours: tuple[str | None, str | None]) -> dict:
    """Write the pictures and the page of one image; returns its index row."""
    site, key = Path(task["site"]), sample.key
    thumb = pictures.thumbnail(sample)
    thumb_file, rgb_file, depth_file, page_file = (site / f for f in files_of(key))
    atomic.write_bytes(thumb_file, pictures.jpeg(thumb, pictures.THUMB_QUALITY))
    atomic.write_bytes(rgb_file, pictures.jpeg(sample.rgb))
    span = depth_range(sample.depth)
    atomic.write_bytes(depth_file, pictures.jpeg(pictures.depth_picture(sample.depth, span)))
    data = _page_data(task, sample, _predicted(task, predictions, sample), neighbours, span)
    atomic.write_bytes(page_file, pages.image_page(task["title"], data).encode())
    origin = describe.source(sample, task["producer_tool"])
    return describe.index_row(sample, task["splits"].get(key), origin, _ious(task, key),
                              task["trials"].get(key, []), (thumb.shape[1], thumb.shape[0]))


def render_chunk(task: dict) -> None:
    """Draw every image of chunk ``task``, then write its record (the chunk is then finished)."""
    keys = [task["before"], *task["keys"], task["after"]]
    with contextlib.ExitStack() as stack:
        ds = stack.enter_context(manifests.opened(task["dataset"]))
        predictions = stack.enter_context(manifests.opened(task["predictions"])) if task["predictions"] else None
        rows = [_draw(task, ds.get(key), predictions, (keys[i], keys[i + 2]))
                for i, key in enumerate(task["keys"])]
    atomic.write_json(record_path(Path(task["site"]), task["index"]),
                      {"identity": task["identity"], "rows": rows})
