"""Which trials a grasp replay runs: (image, ground-truth instance, target) in manifest order.

Without a target, every instance of the chosen scene kind is a trial (target None). With a
target text (:mod:`amodal.grasp.targets`), each image where the text names exactly one ground-truth
instance gives one trial of that instance; with ``each``, every uniquely nameable instance of an
image gives one, named by its own (colour, category) pair. Either way only instances at least
``min_occluded`` hidden count, and only images whose scene was made by ``amodal generate`` can
be replayed.
"""
from __future__ import annotations

from collections.abc import Iterator

import manifests
from amodal.grasp.targets import EACH, Target, instance_names, nameable, parse_target, target_instance
from manifests.errors import ConfigError, InputError

SCENES = ("single", "multi", "any")
GENERATOR = "amodal generate"

Trial = tuple[int, int, Target | None]


def has_provenance(sample: manifests.Sample) -> bool:
    """Whether the sample's scene can be rebuilt (it was made by ``amodal generate``)."""
    meta = sample.meta
    return meta.get("generator") == GENERATOR and all(k in meta for k in ("scene", "camera", "instance_objects"))


def scene_images(ds: manifests.Dataset, scene: str) -> Iterator[tuple[int, manifests.Sample]]:
    """(index, sample) of every image whose scene has one object (``single``), several
    (``multi``) or any number; InputError at the first image without scene provenance."""
    if scene not in SCENES:
        raise ConfigError("scene", scene, f"expected one of {', '.join(SCENES)}")
    for i in range(len(ds)):
        sample = ds[i]
        if not has_provenance(sample):
            raise InputError(f"{ds.path}: image {sample.key!r} has no scene provenance (it was not made by "
                             f"'{GENERATOR}'); replay needs it, 'amodal grasp points' does not")
        objects = len(sample.meta["scene"]["objects"])
        if scene == "any" or (objects == 1) == (scene == "single"):
            yield i, sample


def select_trials(ds: manifests.Dataset, scene: str, limit: int | None,
                  min_occluded: float = 0.0) -> list[tuple[int, int]]:
    """(image index, instance index) of the trials without a target (module docstring), at most
    ``limit``."""
    out = []
    for i, sample in scene_images(ds, scene):
        out += [(i, k) for k in range(len(sample)) if sample.occluded_rate[k] >= min_occluded]
        if limit is not None and len(out) >= limit:
            return out[:limit]
    return out


def dataset_categories(ds: manifests.Dataset) -> list[str]:
    """Every category of the dataset's instances (its manifest's statistics)."""
    return sorted(ds.manifest.get("stats", {}).get("categories", {}))


def select_target_trials(ds: manifests.Dataset, text: str, scene: str, limit: int | None,
                         min_occluded: float = 0.0) -> list[Trial]:
    """(image index, instance index, target) of the trials of target ``text`` or ``each``
    (module docstring), at most ``limit``; InputError when the text names no category of the
    dataset or no palette colour."""
    target = None if text == EACH else parse_target(text, dataset_categories(ds))
    out: list[Trial] = []
    for i, sample in scene_images(ds, scene):
        if target is None:
            names = instance_names(sample)
            picks = [(k, Target(*names[k])) for k in nameable(names)]
        else:
            k = target_instance(target, sample)
            picks = [] if k is None else [(k, target)]
        out += [(i, k, t) for k, t in picks if sample.occluded_rate[k] >= min_occluded]
        if limit is not None and len(out) >= limit:
            return out[:limit]
    return out
