"""Which box an instance is cropped about: the visible mask's (the paper, our default) or the
ground-truth amodal box (what the public UOAIS-Sim/OSD loaders do, which leaks the answer).

Torch-free, so the CLI and the evaluation can name the choices without importing the model.
"""
from __future__ import annotations

from manifests.errors import InputError

CROP_BOXES = ("visible", "amodal")


def check_crop_box(crop_box: str) -> str:
    """``crop_box`` itself, or InputError naming the choices."""
    if crop_box not in CROP_BOXES:
        raise InputError(f"crop box {crop_box!r}: expected one of {', '.join(CROP_BOXES)}")
    return crop_box
