"""Segment Anything (SAM) as a visible source: box prompts in, one visible mask per box out.

In: a SAM checkpoint file the user has (a ``sam_vit_b`` / ``sam_vit_l`` / ``sam_vit_h`` state
dict as published, or any other size the package's builder makes; the architecture is read from
the state dict, :func:`sam_config`), and per image a :class:`manifests.Sample` (``rgb`` (H, W, 3)
uint8 RGB) plus the detections of a *box source*, any visible source ``boxes_from(sample) ->
Detections`` (default :func:`amodal.evaluation.detections.ground_truth`; a segmenter for
``--visible sam:CKPT,boxes-from=segmenter:SEG``).

Out: :class:`amodal.evaluation.detections.Detections` with ``masks`` (K, H, W) bool, SAM's mask for the
box of each of the box source's K masks, in the same order, and the box source's
``categories``, ``scores``, ``instance_ids`` and class probabilities (so
:func:`amodal.evaluation.detections.match` pairs SAM's masks with the instances the boxes came from).
A box-source mask that is empty gives an empty mask (there is no box to prompt with); an image
without boxes gives (0, H, W).

Boxes: each box-source mask becomes ``[x_min, y_min, x_max, y_max]`` in frame pixels, the column
and row indexes of its extreme pixels (``x_max = x + w`` of the manifests' ``[x, y, w, h]``
boxes; SAM's own ``batched_mask_to_box`` convention). SAM sees the image resized so that its long
side is 1024 px, and the boxes scaled by the same factors per axis
(``SamPredictor.transform.apply_boxes_torch``); its masks come back at the frame's (H, W).

One target chosen by the caller (a text-selected object, say): pass as ``boxes_from`` any callable
that returns a one-detection Detections, e.g. ``lambda s: ground_truth(s).take([k])``, or call
:meth:`SamSource.masks` with the box itself.
"""
from __future__ import annotations

import logging
import pickle
import re
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import torch

import manifests
from amodal.evaluation.detections import Detections, VisibleSource, ground_truth
from manifests.errors import InputError
from manifests.sample import mask_boxes
from manifests.shard import sha256_file

if TYPE_CHECKING:
    from segment_anything import SamPredictor

log = logging.getLogger(__name__)

PATCH_EMBED = "image_encoder.patch_embed.proj.weight"
POS_EMBED = "image_encoder.pos_embed"
BLOCK_REL_POS = re.compile(r"^image_encoder\.blocks\.(\d+)\.attn\.rel_pos_h$")
IMAGE_SIZE, PATCH_SIZE, WINDOW_SIZE = 1024, 16, 14  # fixed by segment_anything's _build_sam
INSTALL_HINT = 'install the SAM extra: pip install -e ".[sam]"'


def sam_config(state: dict[str, torch.Tensor], where: str = "state dict") -> dict[str, object]:
    """The ``segment_anything.build_sam._build_sam`` arguments that make a model for ``state``:
    embed dim (patch-embedding weight), depth (image-encoder blocks), head count (embed dim /
    the rel-pos tables' head dim) and the global-attention blocks (rel-pos tables spanning the
    whole 64x64 patch grid rather than a 14x14 window). InputError, naming ``where``, otherwise."""
    if not isinstance(state, dict) or not isinstance(state.get(PATCH_EMBED), torch.Tensor):
        raise InputError(f"{where}: not a SAM state dict (no tensor {PATCH_EMBED!r})")
    embed_dim = state[PATCH_EMBED].shape[0]
    if tuple(state[PATCH_EMBED].shape[1:]) != (3, PATCH_SIZE, PATCH_SIZE):
        raise InputError(f"{where}: {PATCH_EMBED} has shape {tuple(state[PATCH_EMBED].shape)}, "
                         f"expected ({embed_dim}, 3, {PATCH_SIZE}, {PATCH_SIZE})")
    grid = IMAGE_SIZE // PATCH_SIZE
    pos = state.get(POS_EMBED)
    if pos is not None and tuple(getattr(pos, "shape", ())) != (1, grid, grid, embed_dim):
        raise InputError(f"{where}: {POS_EMBED} has shape {tuple(getattr(pos, 'shape', ()))}; the SAM builder makes "
                         f"(1, {grid}, {grid}, {embed_dim}) ({IMAGE_SIZE} px images)")
    tables = {int(m.group(1)): value for key, value in state.items()
              if isinstance(key, str) and (m := BLOCK_REL_POS.match(key))
              and isinstance(value, torch.Tensor) and value.ndim == 2}
    depth = len(tables)
    if not depth or sorted(tables) != list(range(depth)):
        raise InputError(f"{where}: image-encoder blocks with rel_pos_h tables are {sorted(tables)}, "
                         f"expected 0..n-1 for some n >= 1")
    head_dims = sorted({t.shape[1] for t in tables.values()})
    if len(head_dims) != 1 or not head_dims[0] or embed_dim % head_dims[0]:
        raise InputError(f"{where}: rel_pos_h head dims {head_dims} do not divide the embed dim "
                         f"{embed_dim} into one head count")
    head_dim = head_dims[0]
    spans = {i: t.shape[0] for i, t in tables.items()}
    bad = {i: n for i, n in spans.items() if n not in (2 * grid - 1, 2 * WINDOW_SIZE - 1)}
    if bad:
        raise InputError(f"{where}: rel_pos_h lengths {bad} (block: length) are neither "
                         f"{2 * grid - 1} (global) nor {2 * WINDOW_SIZE - 1} ({WINDOW_SIZE}-window)")
    return {"encoder_embed_dim": int(embed_dim), "encoder_depth": depth,
            "encoder_num_heads": int(embed_dim // head_dim),
            "encoder_global_attn_indexes": [i for i in range(depth) if spans[i] == 2 * grid - 1]}


def xyxy_boxes(masks: np.ndarray) -> np.ndarray:
    """(K, 4) float64 ``[x_min, y_min, x_max, y_max]`` of (K, H, W) bool masks (module docstring);
    zeros for an empty mask."""
    boxes = mask_boxes(np.asarray(masks, dtype=bool))
    boxes[:, 2:] += boxes[:, :2]
    return boxes


def _describe(source: VisibleSource) -> object:
    """What a record says of a box source: its own record, else its name."""
    return getattr(source, "record", None) or getattr(source, "__qualname__", type(source).__name__)


class SamSource:
    """A SAM model as a visible source prompted by a box source's boxes (module docstring).

    ``record`` is what reports store of it: the checkpoint, its sha256, the architecture and the
    box source (``"gt"`` or that source's own record).
    """

    def __init__(self, predictor: SamPredictor, *, boxes_from: VisibleSource | None = None,
                 record: dict | None = None) -> None:
        self.predictor = predictor
        self.boxes_from = ground_truth if boxes_from is None else boxes_from
        self.record = {**(record or {}),
                       "boxes_from": "gt" if boxes_from is None else _describe(boxes_from)}

    def sam_boxes(self, boxes: np.ndarray, size: tuple[int, int]) -> torch.Tensor:
        """(K, 4) frame-pixel xyxy ``boxes`` of an (H, W) = ``size`` frame in SAM's resized input frame."""
        tensor = torch.as_tensor(np.asarray(boxes, dtype=np.float32).reshape(-1, 4), device=self.predictor.device)
        return self.predictor.transform.apply_boxes_torch(tensor, tuple(size))

    @torch.inference_mode()
    def masks(self, rgb: np.ndarray, boxes: np.ndarray) -> np.ndarray:
        """(K, H, W) bool: SAM's mask for each of the (K, 4) frame-pixel xyxy ``boxes`` of the
        (H, W, 3) uint8 RGB image ``rgb``, all prompted in one batch, in the boxes' order."""
        h, w = rgb.shape[:2]
        boxes = np.asarray(boxes, dtype=np.float64).reshape(-1, 4)
        if not len(boxes):
            return np.zeros((0, h, w), dtype=bool)
        self.predictor.set_image(np.ascontiguousarray(rgb), image_format="RGB")
        out, _, _ = self.predictor.predict_torch(None, None, boxes=self.sam_boxes(boxes, (h, w)),
                                                 multimask_output=False)
        return out[:, 0].cpu().numpy().astype(bool)

    def __call__(self, sample: manifests.Sample) -> Detections:
        """SAM's masks for the boxes of ``boxes_from(sample)``, with that source's labels."""
        prompts = self.boxes_from(sample)
        h, w = sample.rgb.shape[:2]
        if prompts.masks.ndim != 3 or prompts.masks.shape[1:] != (h, w):
            raise InputError(f"image {sample.key!r}: the box source gave masks of shape {prompts.masks.shape}, "
                             f"the image is {h}x{w}")
        masks = np.zeros((len(prompts), h, w), dtype=bool)
        present = np.flatnonzero(prompts.masks.any(axis=(1, 2)))
        if len(present):
            masks[present] = self.masks(sample.rgb, xyxy_boxes(prompts.masks[present]))
        return Detections(masks, list(prompts.categories), np.asarray(prompts.scores, dtype=np.float32),
                          None if prompts.instance_ids is None else np.asarray(prompts.instance_ids, dtype=np.int64),
                          prompts.class_probs, prompts.classes)


def load_sam(path: str | Path, *, boxes_from: VisibleSource | None = None, device: str = "cpu") -> SamSource:
    """The SAM checkpoint at ``path`` (a state dict, any size: :func:`sam_config`) on ``device``,
    prompted by ``boxes_from`` (default: the ground-truth visible masks' boxes)."""
    try:
        from segment_anything import SamPredictor
        from segment_anything.build_sam import _build_sam
    except ImportError:
        raise InputError(f"{path}: SAM needs the segment-anything package; {INSTALL_HINT}") from None
    path = Path(path)
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except (OSError, RuntimeError, ValueError, EOFError, pickle.UnpicklingError) as exc:
        raise InputError(f"{path}: cannot read a SAM checkpoint "
                         f"({(str(exc).splitlines() or [type(exc).__name__])[0]})") from None
    config = sam_config(state, str(path))
    model = _build_sam(**config)
    expected = model.state_dict()
    missing, unexpected = sorted(expected.keys() - state.keys()), sorted(state.keys() - expected.keys())
    wrong = sorted(k for k in expected.keys() & state.keys()
                   if tuple(getattr(state[k], "shape", ())) != tuple(expected[k].shape))
    if missing or unexpected or wrong:
        raise InputError(f"{path}: does not fit the SAM the builder makes for {config}: "
                         f"{len(missing)} missing (first {missing[:2]}), {len(unexpected)} unexpected "
                         f"(first {unexpected[:2]}), {len(wrong)} of another shape (first {wrong[:2]})")
    model.load_state_dict(state)
    model.to(torch.device(device)).eval()
    log.info("SAM %s: embed dim %d, depth %d, %d heads, global attention in blocks %s", path,
             config["encoder_embed_dim"], config["encoder_depth"], config["encoder_num_heads"],
             config["encoder_global_attn_indexes"])
    record = {"sam": str(path), "sam_sha256": sha256_file(path), "sam_config": config, "device": str(device)}
    return SamSource(SamPredictor(model), boxes_from=boxes_from, record=record)
