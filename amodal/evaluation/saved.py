"""Keep what a predictor answered: its amodal masks written as a dataset in the unified format.

Each image becomes a sample with the same key, colour, depth, K, instance ids and classes as the
evaluated one; its visible masks are the masks fed to the predictor and its amodal masks are the
prediction, so ``amodal browse --eval`` can show predicted and ground-truth amodal masks side by
side. A prediction need not contain its visible mask, so the dataset's producer allows any
visible pixel outside the amodal mask (``rules.max_visible_outside_amodal = 1``).
"""
from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np

import manifests
from amodal.evaluation.detections import VISIBLE_GT, VisibleSource
from amodal.evaluation.predictor import Predictor, predict_masks, predictor_name, predictor_record
from amodal.evaluation.runner import evaluate
from manifests.errors import InputError

PRODUCER_TOOL = "amodal eval --save-predictions"


class SavingPredictor:
    """Wraps ``predictor``: answers as it does and adds every answer to ``writer`` (see module)."""

    def __init__(self, predictor: Predictor, writer: manifests.Writer, splits: dict[str, str]):
        self.predictor = predictor
        self.writer = writer
        self.splits = splits
        self.__name__ = predictor_name(predictor)
        self.record = predictor_record(predictor)

    def __call__(self, sample: manifests.Sample, visible_masks: np.ndarray, /) -> np.ndarray:
        amodal = predict_masks(self.predictor, sample, visible_masks)
        self.writer.add(manifests.Sample(rgb=sample.rgb, depth=sample.depth, K=sample.K,
                                         visible_masks=visible_masks, amodal_masks=amodal,
                                         instance_ids=sample.instance_ids, categories=sample.categories,
                                         key=sample.key, meta={"predicted_by": self.__name__}),
                        split=self.splits.get(sample.key))
        return amodal


@contextmanager
def saving_predictions(predictor: Predictor, out_dir: str | Path, dataset: manifests.Dataset,
                       method: str) -> Iterator[SavingPredictor]:
    """``predictor`` wrapped to write its answers on ``dataset`` into ``out_dir`` (refused when that
    folder already holds a dataset); the manifest is written when the block ends without error."""
    out_dir = Path(out_dir)
    if (out_dir / "manifest.json").exists():
        raise InputError(f"{out_dir}: already holds a dataset; choose another predictions folder")
    producer = {"tool": PRODUCER_TOOL, "method": method, "source": str(dataset.path),
                "rules": {"max_visible_outside_amodal": 1.0}}
    splits = {key: split for split, keys in dataset.manifest["splits"].items() for key in keys}
    with manifests.Writer(out_dir, name=f"{dataset.manifest.get('name')}-predictions", producer=producer) as writer:
        yield SavingPredictor(predictor, writer, splits)


def evaluate_saving(dataset: manifests.Dataset | str | Path, predictor: Predictor, out_dir: str | Path, *,
                    visible: str | Path | VisibleSource = VISIBLE_GT, split: str | None = None, name: str | None = None,
                    visible_name: str | None = None) -> dict:
    """:func:`amodal.evaluation.evaluate` that also writes the predictions into ``out_dir`` (module
    docstring) and records that folder as the report's ``settings["predictions"]``."""
    name = name or predictor_name(predictor)
    with manifests.opened(dataset, split) as ds, saving_predictions(predictor, out_dir, ds, name) as saver:
        report = evaluate(ds, saver, visible=visible, name=name, visible_name=visible_name)
    report["settings"]["predictions"] = str(out_dir)
    return report
