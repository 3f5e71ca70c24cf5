"""Images and visible-instance targets of a manifest for the segmenter, read only through
``manifests``.

Input image (:func:`image_tensor`): (C, H, W) float32, channels R, G, B = ``rgb / 255`` and,
for ``rgbd``, a fourth depth channel: holes (0 or non-finite) filled by OpenCV TELEA
inpainting (radius 3, on uint16 millimetres), metres clipped to UOAIS-Net's window
[0.25, 1.5] m and mapped linearly to 0..1 (the model normalises it further, ``amodal.segment.model``).

Target of one image (:func:`targets`), torchvision's detection format: ``boxes`` (N, 4) float32
``x0, y0, x1, y1`` with x1, y1 one past the last pixel of the VISIBLE mask, ``labels`` (N,)
int64 (1 + the category's index in the class list; 0 is the background), ``masks`` (N, H, W)
uint8 {0, 1}, the visible masks. Instances whose visible mask is empty are left out.

Augmentation (training only): when given, the image-level ops of ``lacnet.image_augment`` on the
image's RGB, depth and visible masks (scale and crop, then the photometric ops; the targets are made
from the moved masks, and depth holes go through the inpainting above, as a real sensor's do), then
a horizontal flip of image and targets with probability 0.5. All are drawn from
``(seed, epoch, image index)`` alone, so any worker count or a resumed run sees the same draws.
"""
from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import torch
from torch.utils.data import Dataset, Sampler

import manifests
from amodal.segment.model import input_channels
from lacnet.data import DEPTH_FAR, DEPTH_NEAR, INPAINT_RADIUS
from lacnet.image_augment import ImageAugment, augment_rgbd, scale_crop
from manifests.errors import ConfigError, InputError
from manifests.sample import mask_boxes


def depth_channel(depth: np.ndarray) -> np.ndarray:
    """(H, W) float32 in 0..1 from (H, W) metres (module docstring)."""
    depth = np.nan_to_num(np.asarray(depth, dtype=np.float32), nan=0.0, posinf=0.0, neginf=0.0)
    holes = ~(depth > 0)
    if holes.any() and not holes.all():
        mm = np.clip(depth * 1000.0, 0, 65535).astype(np.uint16)
        depth = cv2.inpaint(mm, holes.astype(np.uint8), INPAINT_RADIUS, cv2.INPAINT_TELEA) / 1000.0
    metres = np.clip(depth, DEPTH_NEAR, DEPTH_FAR)
    return ((metres - DEPTH_NEAR) / (DEPTH_FAR - DEPTH_NEAR)).astype(np.float32)


def image_tensor(rgb: np.ndarray, depth: np.ndarray, input: str) -> torch.Tensor:
    """(C, H, W) float32 model input of an (H, W, 3) uint8 RGB image and (H, W) metres."""
    channels = [np.asarray(rgb, dtype=np.float32).transpose(2, 0, 1) / 255.0]
    if input_channels(input) == 4:
        channels.append(depth_channel(depth)[None])
    return torch.from_numpy(np.ascontiguousarray(np.concatenate(channels)))


def class_names(ds: manifests.Dataset) -> list[str]:
    """The manifest's categories, sorted: class i + 1 of the model (0 is the background)."""
    names = sorted(ds.manifest.get("stats", {}).get("categories", {}))
    if not names:
        raise InputError(f"{ds.path}: the manifest has no instances (no categories) to train on")
    return names


def targets(sample: manifests.Sample, classes: list[str], masks: np.ndarray | None = None) -> dict[str, torch.Tensor]:
    """The detection target of ``sample``'s non-empty visible masks (module docstring); ``masks``:
    (N, H, W) bool to use instead of them, row for row (the augmented ones)."""
    masks = sample.visible_masks if masks is None else masks
    index = {name: i + 1 for i, name in enumerate(classes)}
    keep = np.flatnonzero(masks.any(axis=(1, 2)))
    unknown = sorted({sample.categories[k] for k in keep} - set(index))
    if unknown:
        raise InputError(f"image {sample.key}: categories {unknown} are not among the model's "
                         f"classes ({', '.join(classes)})")
    masks = masks[keep]
    boxes = mask_boxes(masks).astype(np.float32).reshape(-1, 4)
    boxes[:, 2:] += boxes[:, :2] + 1
    return {"boxes": torch.from_numpy(boxes),
            "labels": torch.tensor([index[sample.categories[k]] for k in keep], dtype=torch.int64),
            "masks": torch.from_numpy(masks.astype(np.uint8))}


def flip(image: torch.Tensor, target: dict[str, torch.Tensor]) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
    """Image and target mirrored left to right."""
    width = image.shape[-1]
    boxes = target["boxes"].clone()
    boxes[:, 0], boxes[:, 2] = width - target["boxes"][:, 2], width - target["boxes"][:, 0]
    return image.flip(-1), {**target, "boxes": boxes, "masks": target["masks"].flip(-1)}


def flips(seed: int, epoch: int, index: int) -> bool:
    """Whether image ``index`` is mirrored in ``epoch`` (module docstring)."""
    return bool(np.random.default_rng([seed, epoch, index]).random() < 0.5)


class VisibleInstances(Dataset):
    """``ds[i]`` = (image tensor, target) of image i of a manifest split (module docstring);
    ``classes`` default to the manifest's categories. Hand it to a DataLoader with
    :func:`collate`; call ``set_epoch`` before each epoch's loader is made. ``augment`` (training):
    flip, and apply ``image_augment`` and ``scale_jitter`` (module docstring)."""

    def __init__(self, manifest: str | Path, split: str | None, *, input: str = "rgbd",
                 classes: list[str] | None = None, augment: bool = False, seed: int = 0,
                 image_augment: ImageAugment | None = None, scale_jitter: float = 0.0) -> None:
        input_channels(input)
        self.images = manifests.load(manifest, split)
        self.classes = list(classes) if classes is not None else class_names(self.images)
        self.input, self.augment, self.seed, self.epoch = input, augment, seed, 0
        self.image_augment, self.scale_jitter = image_augment or ImageAugment(), scale_jitter

    def set_epoch(self, epoch: int) -> None:
        """Draw the augmentation of ``epoch`` from now on."""
        self.epoch = epoch

    def __len__(self) -> int:
        return len(self.images)

    def __getitem__(self, index: int) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        sample = self.images[index]
        rgb, depth, masks = sample.rgb, sample.depth, sample.visible_masks
        if self.augment:
            key = (self.seed, self.epoch, index)
            rgb, depth, masks = scale_crop(rgb, depth, masks, self.scale_jitter, key)
            rgb, depth = augment_rgbd(rgb, depth, self.image_augment, key)
        image, target = image_tensor(rgb, depth, self.input), targets(sample, self.classes, masks)
        if self.augment and flips(self.seed, self.epoch, index):
            image, target = flip(image, target)
        return image, target


def collate(batch: list[tuple]) -> tuple[list[torch.Tensor], list[dict[str, torch.Tensor]]]:
    """A DataLoader batch as torchvision's detection models take it: (images, targets) lists."""
    return [image for image, _ in batch], [target for _, target in batch]


class EpochBatches(Sampler):
    """Batches of ``batch_size`` image indices of one epoch, from a given step on: a permutation
    drawn from ``(seed, epoch)``, cut into ``steps_per_epoch`` full batches (the rest dropped)."""

    def __init__(self, count: int, *, batch_size: int, seed: int) -> None:
        if not 1 <= batch_size <= count:
            raise ConfigError("batch_size", batch_size, f"need 1..{count} (the training images)")
        self.count, self.batch_size, self.seed = count, batch_size, seed
        self.steps_per_epoch = count // batch_size
        self.epoch, self.start = 0, 0

    def set_position(self, epoch: int, step: int) -> None:
        """Start at batch ``step`` of ``epoch``."""
        self.epoch, self.start = epoch, step

    def __iter__(self):
        order = np.random.default_rng([self.seed, self.epoch]).permutation(self.count)
        for step in range(self.start, self.steps_per_epoch):
            yield order[step * self.batch_size:(step + 1) * self.batch_size].tolist()

    def __len__(self) -> int:
        return self.steps_per_epoch - self.start
