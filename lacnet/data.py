"""Per-instance crops of a manifest for LAC-Net, read only through ``manifests.load``.

Crop protocol (docs/MODEL.md, LAC-Net/C2F-Seg): the instance's box ``[x, y, w, h]``
(``w = x_max - x_min``, pixel indices) covers pixels ``x .. x + w``; the window is that extent
enlarged x2 about its centre, ``[x - (w+1)/2, x + w + 1 + (w+1)/2)`` rounded outwards, clipped to
the image, and resized independently in H and W to ``size x size`` (aspect not kept):
RGB and masks bilinearly (masks thresholded at 0.5), depth by nearest neighbour.

Normalisation (docs/MODEL.md, departure 3), the same for every dataset:

- RGB: ``(rgb / 255 - IMAGENET_MEAN) / IMAGENET_STD``;
- depth: invalid pixels (0) are filled by OpenCV TELEA inpainting, radius 3 (on uint16 mm,
  since OpenCV's float inpainting extrapolates out of range), then metres are clipped to
  the window [DEPTH_NEAR, DEPTH_FAR] = [0.25, 1.5] m (the UOAIS-Sim and OSD training windows)
  and mapped linearly to [-1, 1].

Training augmentation (``augment``): the visible-mask perturbation of ``lacnet.augment`` and, when
given, the image-level ops of ``lacnet.image_augment``: the box jittered (``crop_jitter``) before the
window is taken, the photometric ops on the window of RGB and depth at the image's resolution
before the crop is resized and normalised (depth holes they make are inpainted as above, like a
real sensor's). Targets are the crops of the same window, unaugmented.

An item of :class:`InstanceCrops` (S = size) is a dict:
``rgb`` (3,S,S) float32, ``depth`` (1,S,S) float32, ``visible`` (1,S,S) float32 {0,1} (the model
input, augmented when ``augment``), ``visible_target`` and ``amodal_target`` (1,S,S) float32
{0,1}, and the paste-back record: ``window`` (4,) int64 ``x0, y0, x1, y1`` (x1, y1 exclusive)
in the full image, ``image_size`` (2,) int64 ``H, W``, ``image`` (index in the split),
``instance`` (row in the image's instance stack), ``key`` (the image key).
"""
from __future__ import annotations

import logging
import math
from pathlib import Path

import cv2
import numpy as np
import torch
from torch.utils.data import Dataset, DistributedSampler

import manifests
from lacnet.augment import augment_visible
from lacnet.crop_box import check_crop_box
from lacnet.image_augment import ImageAugment, augment_rgbd, jitter_box
from manifests.errors import InputError
from manifests.progress import progress

IMAGENET_MEAN = np.array([0.485, 0.456, 0.406], dtype=np.float32)
IMAGENET_STD = np.array([0.229, 0.224, 0.225], dtype=np.float32)
DEPTH_NEAR, DEPTH_FAR = 0.25, 1.5
INPAINT_RADIUS = 3

log = logging.getLogger(__name__)

Window = tuple[int, int, int, int]


def crop_window(box: np.ndarray, height: int, width: int) -> Window:
    """The x2 window ``(x0, y0, x1, y1)`` (exclusive ends) of box ``[x, y, w, h]``, clipped."""
    x, y, w, h = (float(v) for v in box)
    ext_w, ext_h = w + 1, h + 1
    x0 = max(0, math.floor(x - ext_w / 2))
    y0 = max(0, math.floor(y - ext_h / 2))
    x1 = min(width, math.ceil(x + ext_w + ext_w / 2))
    y1 = min(height, math.ceil(y + ext_h + ext_h / 2))
    return x0, y0, x1, y1


def resize_mask(mask: np.ndarray, window: Window, size: int) -> np.ndarray:
    """The (size, size) bool crop of an (H, W) bool mask over ``window``."""
    x0, y0, x1, y1 = window
    crop = mask[y0:y1, x0:x1].astype(np.uint8) * 255
    return cv2.resize(crop, (size, size), interpolation=cv2.INTER_LINEAR) > 127


def normalise_rgb(rgb: np.ndarray, window: Window, size: int) -> np.ndarray:
    """(3, size, size) float32 ImageNet-normalised crop of an (H, W, 3) uint8 RGB image."""
    x0, y0, x1, y1 = window
    crop = cv2.resize(rgb[y0:y1, x0:x1], (size, size), interpolation=cv2.INTER_LINEAR)
    return ((crop.astype(np.float32) / 255.0 - IMAGENET_MEAN) / IMAGENET_STD).transpose(2, 0, 1)


def normalise_depth(depth: np.ndarray, window: Window, size: int) -> np.ndarray:
    """(1, size, size) float32 crop of (H, W) metres: holes inpainted, window mapped to [-1, 1]."""
    x0, y0, x1, y1 = window
    crop = cv2.resize(depth[y0:y1, x0:x1], (size, size), interpolation=cv2.INTER_NEAREST)
    holes = ~(crop > 0)
    if holes.any():
        mm = np.clip(np.nan_to_num(crop) * 1000.0, 0, 65535).astype(np.uint16)
        crop = cv2.inpaint(mm, holes.astype(np.uint8), INPAINT_RADIUS, cv2.INPAINT_TELEA) / 1000.0
    metres = np.clip(crop, DEPTH_NEAR, DEPTH_FAR)
    return ((metres - DEPTH_NEAR) * (2.0 / (DEPTH_FAR - DEPTH_NEAR)) - 1.0).astype(np.float32)[None]


def paste_back(prob: np.ndarray, window: Window, height: int, width: int) -> np.ndarray:
    """(H, W) bool: the (S, S) probability crop resized onto ``window``, > 0.5, zeros elsewhere."""
    x0, y0, x1, y1 = window
    full = np.zeros((height, width), dtype=bool)
    full[y0:y1, x0:x1] = cv2.resize(prob.astype(np.float32), (x1 - x0, y1 - y0),
                                    interpolation=cv2.INTER_LINEAR) > 0.5
    return full


def instance_boxes(sample: manifests.Sample, crop_box: str) -> np.ndarray:
    """(N, 4) boxes the crops are taken about: visible (default) or amodal ground truth."""
    check_crop_box(crop_box)
    return sample.visible_boxes if crop_box == "visible" else sample.amodal_boxes


class InstanceCrops(Dataset):
    """One item per usable instance of a manifest split (see the module docstring for items).

    Instances with an empty visible or amodal mask are left out (they have no crop to learn
    from; the count is logged). ``augment`` (training) perturbs the fed visible mask and applies
    ``image_augment`` and ``crop_jitter`` (module docstring). ``set_epoch`` makes the augmentation
    of item i a function of (seed, epoch, i) only, so any worker count and any resume point gives
    the same tensors.
    The last decoded image is kept per process: iterated image-grouped (``ImageGroupedSampler``)
    each image is decoded once per epoch however many instances it has; with DataLoader workers,
    which take whole batches in turn, an image split across two batches may be decoded twice.
    """

    def __init__(self, manifest: str | Path, split: str | None, size: int = 256,
                 crop_box: str = "visible", augment: bool = True, seed: int = 0,
                 image_augment: ImageAugment | None = None, crop_jitter: float = 0.0) -> None:
        check_crop_box(crop_box)
        if size <= 0 or size % 16:
            raise InputError(f"crop size {size}: must be a positive multiple of 16")
        self.images = manifests.load(manifest, split)
        self.size, self.crop_box, self.augment, self.seed = size, crop_box, augment, seed
        self.image_augment, self.crop_jitter = image_augment or ImageAugment(), crop_jitter
        self.epoch = 0
        self.reads = 0
        self._cached: tuple[int, manifests.Sample] | None = None
        self.index = self._scan()

    def _scan(self) -> np.ndarray:
        """(M, 2) int64 rows (image index, instance row) of every usable instance."""
        rows, dropped = [], 0
        for i in progress(range(len(self.images)), total=len(self.images),
                          desc="index instances", unit="img"):
            table = self.images.instances(i)
            usable = np.flatnonzero((table["visible_area"] > 0) & (table["amodal_area"] > 0))
            dropped += len(table) - len(usable)
            rows.extend((i, int(k)) for k in usable)
        if dropped:
            log.info("%s: %d instances with an empty mask left out", self.images.path, dropped)
        if not rows:
            raise InputError(f"{self.images.path}: split {self.images.split!r} has no instance "
                             "with non-empty visible and amodal masks")
        return np.asarray(rows, dtype=np.int64).reshape(-1, 2)

    def set_epoch(self, epoch: int) -> None:
        """Select the augmentation draws of ``epoch``."""
        self.epoch = epoch

    def __len__(self) -> int:
        return len(self.index)

    def image_of(self) -> np.ndarray:
        """(M,) image index of every item, for image-grouped iteration."""
        return self.index[:, 0]

    def sample(self, image: int) -> manifests.Sample:
        """Image ``image`` of the split, decoded at most once in a row."""
        if self._cached is None or self._cached[0] != image:
            self._cached = (image, self.images[image])
            self.reads += 1
        return self._cached[1]

    def __getitem__(self, item: int) -> dict:
        image, k = (int(v) for v in self.index[item])
        s = self.sample(image)
        box, key = instance_boxes(s, self.crop_box)[k], (self.seed, self.epoch, item)
        if self.augment:
            box = jitter_box(box, self.crop_jitter, key)
        window = crop_window(box, s.height, s.width)
        visible = resize_mask(s.visible_masks[k], window, self.size)
        fed, rgb, depth, window_in = visible, s.rgb, s.depth, window
        if self.augment:
            fed = augment_visible(visible, np.random.default_rng(key))
            x0, y0, x1, y1 = window
            rgb, depth = augment_rgbd(rgb[y0:y1, x0:x1], depth[y0:y1, x0:x1], self.image_augment, key)
            window_in = (0, 0, x1 - x0, y1 - y0)
        return {
            "rgb": torch.from_numpy(normalise_rgb(rgb, window_in, self.size)),
            "depth": torch.from_numpy(normalise_depth(depth, window_in, self.size)),
            "visible": torch.from_numpy(fed[None].astype(np.float32)),
            "visible_target": torch.from_numpy(visible[None].astype(np.float32)),
            "amodal_target": torch.from_numpy(
                resize_mask(s.amodal_masks[k], window, self.size)[None].astype(np.float32)),
            "window": torch.tensor(window, dtype=torch.int64),
            "image_size": torch.tensor((s.height, s.width), dtype=torch.int64),
            "image": image, "instance": k, "key": s.key,
        }

    def __getstate__(self) -> dict:
        state = dict(self.__dict__)
        state["_cached"] = None
        return state


class ImageGroupedSampler(DistributedSampler):
    """This rank's item order for one epoch: images shuffled, each image's instances together.

    The global order of an epoch depends on (seed, epoch) only. Step t of an epoch uses the
    items ``order[t*G : (t+1)*G]`` (G = ``batch_size * num_replicas``, the global batch) and rank r
    takes the contiguous slice ``[t*G + r*b, t*G + (r+1)*b)`` of it (b = ``batch_size``), so one
    process with batch G sees the same items per step as ``num_replicas`` processes with batch b.
    The incomplete last global batch is dropped. ``set_position(epoch, step)`` resumes mid-epoch.

    .. note::
        ``DistributedSampler``'s own interleaved order would hand every image's instances to
        all ranks (each rank decoding every image); only its bookkeeping is reused here.
    """

    def __init__(self, crops: InstanceCrops, *, batch_size: int, num_replicas: int = 1,
                 rank: int = 0, seed: int = 0) -> None:
        super().__init__(crops, num_replicas=num_replicas, rank=rank, shuffle=True, seed=seed,
                         drop_last=True)
        self.images_of_items = crops.image_of()
        self.batch_size = batch_size
        self.steps_per_epoch = len(crops) // (batch_size * num_replicas)
        if self.steps_per_epoch == 0:
            raise InputError(f"{crops.images.path}: {len(crops)} usable instances, fewer than one "
                             f"global batch of {batch_size * num_replicas}")
        self.start_step = 0

    def set_position(self, epoch: int, step: int) -> None:
        """Start the next iteration at ``step`` (0-based, within the epoch) of ``epoch``."""
        self.set_epoch(epoch)
        self.start_step = step

    def order(self) -> np.ndarray:
        """The global item order of the current epoch."""
        items = np.arange(len(self.images_of_items))
        rng = np.random.default_rng((self.seed, self.epoch))
        images = np.unique(self.images_of_items)
        rank_of_image = np.empty(images.max() + 1, dtype=np.int64)
        rank_of_image[rng.permutation(images)] = np.arange(len(images))
        tiebreak = rng.permutation(len(items))
        return items[np.lexsort((tiebreak, rank_of_image[self.images_of_items]))]

    def __iter__(self):
        order, b, g = self.order(), self.batch_size, self.batch_size * self.num_replicas
        for t in range(self.start_step, self.steps_per_epoch):
            start = t * g + self.rank * b
            yield from order[start:start + b].tolist()

    def __len__(self) -> int:
        return (self.steps_per_epoch - self.start_step) * self.batch_size
