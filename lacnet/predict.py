"""Amodal masks for given visible masks with a trained LAC-Net, pasted back at full image size.

``load_predictor(path)`` returns a predictor (the protocol of :mod:`amodal.evaluation.predictor`):
``(sample, visible) -> amodal`` with ``sample`` a ``manifests.Sample`` (its ``rgb`` (H,W,3)
uint8 and ``depth`` (H,W) float32 metres are used), ``visible`` (N,H,W) bool, one mask per
instance to complete; the result is (N,H,W) bool, the amodal probability > 0.5 of each crop
resized back onto its window. An instance whose visible mask is empty has nothing to complete
and gets an empty amodal mask.

``complete_frame`` does the same for one visible mask of a raw frame (``amodal predict``).
"""
from __future__ import annotations

import logging
import os
from pathlib import Path

import cv2
import numpy as np
import torch

import manifests
from lacnet import checkpoint
from lacnet.crop_box import check_crop_box
from lacnet.data import crop_window, normalise_depth, normalise_rgb, paste_back, resize_mask
from lacnet.model import LACNet
from manifests import atomic, draw
from manifests.errors import InputError
from manifests.sample import mask_boxes
from manifests.shard import sha256_file

log = logging.getLogger(__name__)


class CheckpointPredictor:
    """Batched crop -> model -> paste-back for one image's instances (see the module docstring).

    ``crop_box="amodal"`` crops about the sample's ground-truth amodal boxes (a published
    protocol that leaks the answer); then ``visible`` row k must be instance k of ``sample``.
    ``union_visible`` adds each given visible mask to its amodal mask (an option beyond the
    paper, taken from the checkpoint); ``flip_average`` averages each crop's amodal probability
    with its mirror image's (``lacnet.presets.Schedule``). ``record`` is what reports store of it
    (filled in by :func:`load_predictor`). A call runs the model in eval mode and leaves it in the mode it found.
    """

    def __init__(self, model: LACNet, *, size: int, crop_box: str = "visible",
                 device: str | torch.device = "cpu", batch_size: int = 16, union_visible: bool = False,
                 flip_average: bool = False, record: dict | None = None) -> None:
        check_crop_box(crop_box)
        self.model, self.size, self.crop_box = model, size, crop_box
        self.device, self.batch_size, self.union_visible = torch.device(device), batch_size, union_visible
        self.flip_average = flip_average
        self.record = {"crop_box": crop_box, "device": str(device), "union_visible": union_visible,
                       "flip_average": flip_average, **(record or {})}

    def boxes(self, sample: manifests.Sample, visible: np.ndarray) -> np.ndarray:
        """(N, 4) crop boxes: of the given visible masks, or the sample's amodal boxes."""
        if self.crop_box == "visible":
            return mask_boxes(visible)
        if len(sample.amodal_boxes) != len(visible):
            raise InputError(f"image {sample.key}: {len(visible)} visible masks but "
                             f"{len(sample.amodal_boxes)} instances to take amodal boxes from")
        return sample.amodal_boxes

    @torch.inference_mode()
    def __call__(self, sample: manifests.Sample, visible: np.ndarray) -> np.ndarray:
        visible = np.asarray(visible, dtype=bool)
        if visible.ndim != 3 or visible.shape[1:] != (sample.height, sample.width):
            raise InputError(f"image {sample.key}: visible masks have shape {visible.shape}, "
                             f"expected (N, {sample.height}, {sample.width})")
        out = np.zeros_like(visible)
        todo = np.flatnonzero(visible.any(axis=(1, 2)))
        windows = [crop_window(box, sample.height, sample.width)
                   for box in self.boxes(sample, visible)]
        was_training = self.model.training
        self.model.eval()
        try:
            self._complete(sample, visible, todo, windows, out)
        finally:
            self.model.train(was_training)
        return out | visible if self.union_visible else out

    def _complete(self, sample: manifests.Sample, visible: np.ndarray, todo: np.ndarray,
                  windows: list, out: np.ndarray) -> None:
        """Fill ``out[k]`` for each instance row of ``todo``, a batch at a time."""
        for start in range(0, len(todo), self.batch_size):
            rows = todo[start:start + self.batch_size]
            rgb = np.stack([normalise_rgb(sample.rgb, windows[k], self.size) for k in rows])
            depth = np.stack([normalise_depth(sample.depth, windows[k], self.size) for k in rows])
            fed = np.stack([resize_mask(visible[k], windows[k], self.size)[None] for k in rows])
            inputs = [torch.from_numpy(a).to(self.device, torch.float32)
                      for a in (rgb, depth, fed.astype(np.float32))]
            probs = self.probabilities(inputs)
            if self.flip_average:
                probs = (probs + self.probabilities([x.flip(-1) for x in inputs]).flip(-1)) / 2
            for k, prob in zip(rows, probs.cpu().numpy()):
                out[k] = paste_back(prob, windows[k], sample.height, sample.width)

    def probabilities(self, inputs: list[torch.Tensor]) -> torch.Tensor:
        """(B, S, S) amodal probabilities of a batch of (rgb, depth, fed visible mask) crops."""
        logits = self.model(*(x.contiguous(memory_format=torch.channels_last) for x in inputs))["amodal"]
        return torch.sigmoid(logits.float())[:, 0]


def load_predictor(path: str | os.PathLike, *, crop_box: str = "visible", device: str = "cpu",
                   union_visible: bool | None = None, flip_average: bool | None = None) -> CheckpointPredictor:
    """A :class:`CheckpointPredictor` for the checkpoint at ``path``, uniting with the visible mask
    and averaging with the mirror image as its training config says unless ``union_visible`` /
    ``flip_average`` is given; InputError naming the file when unusable
    (:func:`lacnet.checkpoint.load_model`)."""
    model, payload = checkpoint.load_model(path)
    config = payload["config"]
    model.to(device=device, memory_format=torch.channels_last)
    log.debug("%s: %s/%s/%s at %d px, step %d", path, config["modality"], config["fusion"],
              config["backbone"], config["size"], payload["step"])
    record = {"checkpoint": str(path), "checkpoint_sha256": sha256_file(path)}
    chosen = checkpoint.options(config)
    return CheckpointPredictor(model, size=int(config["size"]), crop_box=crop_box, device=device,
                               union_visible=bool(chosen["union_visible"] if union_visible is None else union_visible),
                               flip_average=bool(chosen["flip_average"] if flip_average is None else flip_average),
                               record=record)


def complete_frame(checkpoint_path: str | os.PathLike, frame: manifests.Sample, visible: np.ndarray,
                   out: str | os.PathLike, *, device: str = "cpu") -> tuple[Path, Path]:
    """Complete one (H, W) visible mask of an RGB-D ``frame`` (``manifests.frame.read_frame``)
    with a checkpoint; writes ``out`` (uint8 0/255 amodal mask) and ``<out stem>_overlay.png``
    (RGB with the visible part and the predicted hidden part tinted). Returns both paths."""
    sample = manifests.Sample(rgb=frame.rgb, depth=frame.depth, K=frame.K, visible_masks=visible[None],
                              amodal_masks=visible[None], key=frame.key)
    amodal = load_predictor(checkpoint_path, device=device)(sample, visible[None])[0]
    out_path = Path(out)
    overlay_path = out_path.with_name(f"{out_path.stem}_overlay.png")
    ok, png = cv2.imencode(".png", amodal.astype(np.uint8) * 255)
    if not ok:
        raise InputError(f"{out_path}: PNG encoding failed")
    atomic.write_bytes(out_path, png.tobytes())
    draw.write_png(overlay_path, draw.overlay(sample.rgb, np.stack([visible, amodal & ~visible]),
                                              ["visible", "hidden"]))
    return out_path, overlay_path
