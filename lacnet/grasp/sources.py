"""Where the masks that grasp points are computed from come from (``--masks``).

``visible`` (the given visible masks: the paper's baseline), ``gt-amodal`` (the ground-truth full
masks: what a perfect amodal model would give), ``convex-hull`` (the visible masks' hulls), or a
LAC-Net checkpoint file. Each becomes ``(sample, visible_masks) -> masks`` (N, H, W) bool, the
predictor signature of :mod:`lacnet.baselines`, and is fed the sample's visible masks.
"""
from __future__ import annotations

from pathlib import Path

from lacnet.baselines import Predictor
from lacnet.evaluate import load_method
from manifests.errors import InputError

MASK_SOURCES = {"visible": "visible", "gt-amodal": "oracle", "convex-hull": "convex-hull"}


def mask_source(spec: str, *, device: str = "cpu") -> tuple[Predictor, dict]:
    """The predictor for ``spec`` and its record (``masks``, checkpoint path and sha256)."""
    if spec not in MASK_SOURCES and not Path(spec).is_file():
        raise InputError(f"--masks {spec!r}: expected {', '.join(MASK_SOURCES)} or an existing "
                         f"LAC-Net checkpoint file")
    predictor, record = load_method(MASK_SOURCES.get(spec, spec), crop_box="visible", device=device)
    return predictor, {"masks": spec, **record}
