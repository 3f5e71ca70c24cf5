"""Occlusion by pasting: real frames with visible labels -> an amodal dataset with known hidden parts.

For every instance of a frame (the *target*, in instance order) and each of ``per_object``
versions, another instance of the same frame (the *occluder*, drawn at random) is copied, its
visible pixels only, RGB and depth, shifted by a whole-pixel image offset ``(dx, dy)`` so that
it covers a share of the target's visible area drawn from ``cover = (lo, hi)``, and put in front:
its depth moved nearer by ``depth_shift`` metres (<= 0) so that each of its valid pixels lies at
least ``gap`` metres in front of the valid depth it covers at that pixel (not moved when all do).
One output sample per version, key ``<source key>_t<target id>_v<version>``, split as the source's:

- ``rgb`` (H, W, 3) uint8 and ``depth`` (H, W) float32 metres: the source frame with the pasted
  pixels written over it (an invalid, 0, occluder depth pixel stays 0); uint16 storage with the
  source's ``meta["depth_scale"]`` when it has one (the depth shift is then a whole number of
  counts, so the depth stays exact);
- every source instance keeps its id and amodal mask (for a frame of ``amodal convert
  rgbd-folder``, its visible mask in the source frame); its visible mask loses the pasted pixels;
- the pasted copy is one more instance (id = the largest + 1, the occluder's category) with
  amodal = visible = the pasted mask;
- ``meta``: ``source`` and scene fields (``scene_index`` / ``scene_id``; else ``scene_id`` = the
  source key, so versions of one frame count as one scene), ``depth_scale`` when known,
  ``amodal`` (``"pasted"`` for a source whose amodal masks were unknown: only the hidden parts
  the paste made are known; else as the source had it) and ``occlusion_paste``: ``source_key``,
  ``target``, ``occluder``, ``pasted`` (instance ids), ``version``, ``shift`` [dx, dy] pixels,
  ``depth_shift`` metres, ``covered`` (the share of the target's visible area now hidden),
  ``requested`` (the share drawn), ``cover``, ``gap``, ``seed`` and ``hidden_in_frame``: the ids of
  the source instances that the source frame already shows partly hidden (:func:`hidden_in_frame`;
  for a source whose amodal masks were unknown their amodal masks, the visible ones, may be too small).

The shift is drawn among those that keep the whole copy inside the image, cover a share inside
``cover`` and come within ``TOLERANCE`` of the share drawn as near as any does; a version that no
shift can make (the occluder is too small for the target, say), or with no other instance, no
valid occluder depth or one that the shift would put at or behind the camera, is not made.
Random draws come from ``numpy.random.default_rng([seed, frame index])``: the same seed gives
the same dataset for any worker count.
"""
from __future__ import annotations

import functools
from dataclasses import asdict, dataclass
from pathlib import Path

import cv2
import numpy as np
from scipy.signal import fftconvolve

import manifests
from converters.job import SHARD_SIZE
from converters.rgbd_folder import AMODAL_UNKNOWN
from manifests import jobs
from manifests.codecs import counts_to_depth, mask_crops
from manifests.errors import ConfigError
from manifests.sample import SCENE_FIELDS, Sample

TOLERANCE = 0.02     # shares within this of the best reachable one are drawn from alike
HIDDEN_RING = 2      # px: the ring just outside a visible mask that hidden_in_frame reads
HIDDEN_SHARE = 0.1   # share of that ring's valid pixels that must lie nearer for "hidden in the frame"
PASTED = "pasted"    # meta["amodal"] of a version of a frame whose amodal masks were unknown


@dataclass
class OccludeConfig:
    """What to occlude and how: the source dataset, the covered share range, versions per object,
    the seed and the depth gap (metres) between a pasted object and what it covers."""

    dataset: str
    cover: tuple[float, float] = (0.2, 0.5)
    per_object: int = 1
    seed: int = 0
    gap: float = 0.02

    def __post_init__(self) -> None:
        lo, hi = self.cover = tuple(float(v) for v in self.cover)
        if not 0 < lo <= hi < 1:
            raise ConfigError("cover", f"{lo}:{hi}", "need 0 < LO <= HI < 1 (shares of the target's visible area)")
        if self.per_object < 1:
            raise ConfigError("per_object", self.per_object, "need >= 1")
        if not self.gap > 0:
            raise ConfigError("gap", self.gap, "need > 0 metres")


@functools.lru_cache(maxsize=2)
def _dataset(path: str) -> manifests.Dataset:
    """The source dataset, opened once per process."""
    return manifests.load(path)


def build_tasks(config: OccludeConfig) -> list[dict]:
    """One task per source frame: its key, split and index (the index seeds its draws)."""
    ds = _dataset(config.dataset)
    splits = {key: split for split, keys in ds.manifest["splits"].items() for key in keys}
    return [{"key": key, "split": splits.get(key), "index": i} for i, key in enumerate(ds.keys)]


def cover_counts(target: np.ndarray, occluder: np.ndarray) -> tuple[np.ndarray, int, int]:
    """How many target pixels the occluder covers at every shift: ``(counts (A, B) int64, dy0, dx0)``,
    ``counts[a, b]`` for the shift ``(dy0 + a, dx0 + b)`` of (H, W) bool ``occluder`` onto ``target``."""
    (tx, ty, tw, th), (ox, oy, ow, oh) = mask_crops(np.stack([target, occluder]))
    t = target[ty:ty + th, tx:tx + tw].astype(np.float64)
    o = occluder[oy:oy + oh, ox:ox + ow].astype(np.float64)
    counts = np.rint(fftconvolve(t, o[::-1, ::-1], mode="full")).astype(np.int64)
    return counts, ty - oy - oh + 1, tx - ox - ow + 1


def choose_shift(target: np.ndarray, occluder: np.ndarray, share: float, cover: tuple[float, float],
                 rng: np.random.Generator) -> tuple[int, int, float] | None:
    """``(dy, dx, covered share)`` of a shift that keeps the occluder inside the image and covers
    about ``share`` of ``target``, a share inside ``cover`` (module docstring); None when none does."""
    h, w = target.shape
    counts, dy0, dx0 = cover_counts(target, occluder)
    (ox, oy, ow, oh), = mask_crops(occluder[None])
    dy = dy0 + np.arange(counts.shape[0])
    dx = dx0 + np.arange(counts.shape[1])
    inside = ((dy >= -oy) & (dy <= h - oh - oy))[:, None] & ((dx >= -ox) & (dx <= w - ow - ox))[None, :]
    shares = counts / np.count_nonzero(target)
    allowed = inside & (shares >= cover[0]) & (shares <= cover[1])
    error = np.where(allowed, np.abs(shares - share), np.inf)
    best = error.min()
    if not np.isfinite(best):
        return None
    rows, cols = np.nonzero(error <= best + TOLERANCE)
    pick = int(rng.integers(len(rows)))
    return int(dy[rows[pick]]), int(dx[cols[pick]]), float(shares[rows[pick], cols[pick]])


def depth_shift(source: np.ndarray, under: np.ndarray, gap: float, scale: float | None) -> float | None:
    """Metres (<= 0) to add to the occluder's depths ``source`` (its pixels in order) so that each
    valid one lies at least ``gap`` in front of the valid depth ``under`` it at its new pixel; whole
    counts of ``scale`` when given; None when the occluder has no valid depth."""
    if not (source > 0).any():
        return None
    both = (source > 0) & (under > 0)
    shift = min(0.0, float((under[both] - source[both]).min()) - gap) if both.any() else 0.0
    return shift if scale is None else float(np.floor(shift / scale)) * scale


def hidden_in_frame(depth: np.ndarray, visible: np.ndarray, gap: float) -> np.ndarray:
    """(N,) bool: which of the (N, H, W) bool ``visible`` masks the frame shows partly hidden behind
    something nearer: at least :data:`HIDDEN_SHARE` of the valid ``depth`` pixels (metres, 0 =
    invalid) of the :data:`HIDDEN_RING` px ring just outside the mask lie ``gap`` or more in front of
    the mask's nearest valid pixel within ``HIDDEN_RING + 1`` px of them (an occluder's outline is a
    depth step towards the camera)."""
    ring_kernel = np.ones((2 * HIDDEN_RING + 1,) * 2, np.uint8)
    near_kernel = np.ones((2 * HIDDEN_RING + 3,) * 2, np.uint8)
    far = np.float32(np.inf)
    measured = depth > 0
    out = np.zeros(len(visible), dtype=bool)
    for k, mask in enumerate(visible):
        ring = cv2.dilate(mask.astype(np.uint8), ring_kernel).astype(bool) & ~mask
        inside = np.where(mask & measured, depth, far).astype(np.float32)
        nearest = cv2.erode(inside, near_kernel, borderValue=float(far))   # min over the neighbourhood
        valid = ring & measured & np.isfinite(nearest)
        out[k] = valid.any() and float(np.mean(depth[valid] < nearest[valid] - gap)) >= HIDDEN_SHARE
    return out


def paste(sample: Sample, target: int, occluder: int, rng: np.random.Generator, config: OccludeConfig,
          version: int, *, hidden: list[int]) -> Sample | None:
    """One occluded version of ``sample`` (rows ``target`` and ``occluder``), or None when it
    cannot be made (module docstring); ``hidden`` the ids :func:`hidden_in_frame` found in it."""
    share = float(rng.uniform(*config.cover))
    placed = choose_shift(sample.visible_masks[target], sample.visible_masks[occluder], share, config.cover, rng)
    if placed is None:
        return None
    dy, dx, covered = placed
    ys, xs = np.nonzero(sample.visible_masks[occluder])
    scale = sample.meta.get("depth_scale")
    source_depth = sample.depth[ys, xs]
    shift = depth_shift(source_depth, sample.depth[ys + dy, xs + dx], config.gap, scale)
    if shift is None:
        return None
    if scale is None:
        moved = np.where(source_depth > 0, source_depth + np.float32(shift), 0).astype(np.float32)
    else:
        counts = np.rint(source_depth / scale) + round(shift / scale)
        moved = np.where(source_depth > 0, counts_to_depth(counts, scale), 0).astype(np.float32)
    if (moved[source_depth > 0] <= 0).any():  # moved to or behind the camera: no such scene
        return None
    rgb, depth = sample.rgb.copy(), sample.depth.copy()
    rgb[ys + dy, xs + dx] = sample.rgb[ys, xs]
    depth[ys + dy, xs + dx] = moved
    pasted = np.zeros(sample.visible_masks.shape[1:], dtype=bool)
    pasted[ys + dy, xs + dx] = True
    ids = sample.instance_ids
    new_id = int(ids.max()) + 1
    scene = {f: sample.meta[f] for f in SCENE_FIELDS if f in sample.meta} or {"scene_id": sample.key}
    meta = {"source": sample.meta.get("source", sample.key), **scene}
    if scale is not None:
        meta["depth_scale"] = scale
    amodal_state = sample.meta.get("amodal")
    if amodal_state is not None:
        meta["amodal"] = PASTED if amodal_state == AMODAL_UNKNOWN else amodal_state
    meta["occlusion_paste"] = {"source_key": sample.key, "target": int(ids[target]), "occluder": int(ids[occluder]),
                               "pasted": new_id, "version": version, "shift": [dx, dy], "depth_shift": shift,
                               "covered": covered, "requested": share, "cover": list(config.cover),
                               "gap": config.gap, "seed": config.seed, "hidden_in_frame": hidden}
    return Sample(rgb=rgb, depth=depth, depth_scale=scale,
                  visible_masks=np.concatenate([sample.visible_masks & ~pasted, pasted[None]]),
                  amodal_masks=np.concatenate([sample.amodal_masks, pasted[None]]), K=sample.K,
                  instance_ids=np.append(ids, new_id), categories=[*sample.categories, sample.categories[occluder]],
                  meta=meta, key=f"{sample.key}_t{int(ids[target])}_v{version}")


def occlude_frame(config: OccludeConfig, task: dict) -> list[tuple[Sample, str | None]]:
    """Every occluded version of one source frame, with the frame's split (the job's ``produce``)."""
    sample = _dataset(config.dataset).get(task["key"])
    rng = np.random.default_rng([config.seed, task["index"]])
    shown = np.flatnonzero(sample.visible_areas > 0)
    hidden = [int(i) for i in sample.instance_ids[hidden_in_frame(sample.depth, sample.visible_masks, config.gap)]]
    out = []
    for target in shown:
        others = shown[shown != target]
        for version in range(config.per_object if len(others) else 0):
            made = paste(sample, int(target), int(rng.choice(others)), rng, config, version, hidden=hidden)
            if made is not None:
                out.append((made, task["split"]))
    return out


def wanted_versions(config: OccludeConfig) -> int:
    """How many versions the source asks for: ``per_object`` for each instance with a visible pixel
    in a frame with at least two (what :func:`occlude_frame` tries)."""
    ds = _dataset(config.dataset)
    shown = [int(np.count_nonzero(ds.instances(i)["visible_area"] > 0)) for i in range(len(ds))]
    return config.per_object * sum(n for n in shown if n >= 2)


def make_job(out_dir: str | Path, config: OccludeConfig, *, producer: dict, shard_size: int = SHARD_SIZE) -> jobs.Job:
    """The sharded job writing the occluded dataset of ``config`` into ``out_dir``
    (``producer`` gets the config added)."""
    if shard_size < 1:
        raise ConfigError("shard_size", shard_size, "need >= 1")
    name = f"{_dataset(config.dataset).manifest.get('name')}-occluded"
    return jobs.Job(out_dir=Path(out_dir), name=name, producer={**producer, "config": asdict(config),
                                                                "seed": config.seed},
                    tasks=build_tasks(config), produce=functools.partial(occlude_frame, config),
                    shard_size=shard_size, describe=describe, unit="image")


def describe(task: dict) -> str:
    """What a task reads, for the job's messages: its source frame's key."""
    return task["key"]
