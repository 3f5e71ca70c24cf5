"""Text targets ("blue bowl"): which object of an image a text names, among a visible source's
detections or the ground truth, as the grasp replay's ``--target`` uses them (no simulator needed).

A target text is ``[colour] category``: an optional basic colour term of
:data:`datagen.colour_names.PALETTE` ("grey" is read as gray), then a category of the dataset,
written with spaces or underscores ("power drill" is ``power_drill``). :data:`EACH` ("each")
stands for every uniquely nameable object of an image in turn (:func:`nameable`).

Names: an object's name is the pair (colour name, category). A ground-truth instance's colour is
the one its scene object recorded (:func:`datagen.object_colours.recorded_colour_name`), else
that of its visible pixels in the image (:func:`datagen.colour_names.pixels_colour_name`). A
detection's category is its predicted one; its colour is its instance's recorded one when the
detections carry instance ids (the ground truth; a detections file written with them), else
that of the image's pixels under its visible mask.

Selection is a value, never an error: ``selected``, ``target not found`` or ``target ambiguous``.
By names (:func:`select`; the ground truth, detections with one category each): the one object
whose name matches is selected, none is not found, two or more are ambiguous. By probability
(:func:`select_detection`, for detections that carry a segmenter's class probabilities): among
the detections of the target's colour, the one most probably of its category, so a target is
found when the segmenter ranks its category below another one; none of that colour (or only
probability 0) is not found, two equally probable are ambiguous.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import manifests
from amodal.evaluation.detections import Detections
from datagen.colour_names import PALETTE, pixels_colour_name
from datagen.object_colours import recorded_colour_name
from manifests.errors import InputError

EACH = "each"
ALIASES = {"grey": "gray"}
SELECTED, NOT_FOUND, AMBIGUOUS = "selected", "target not found", "target ambiguous"

Name = tuple[str | None, str]


@dataclass(frozen=True)
class Target:
    """A parsed target text: ``colour`` (a palette term, None: any) and ``category``."""

    colour: str | None
    category: str

    def __str__(self) -> str:
        return self.category if self.colour is None else f"{self.colour} {self.category}"

    def matches(self, name: Name) -> bool:
        """Whether an object named ``name`` (colour, category) is what the target names."""
        colour, category = name
        return category == self.category and self.has_colour(colour)

    def has_colour(self, colour: str | None) -> bool:
        """Whether an object of colour name ``colour`` has the target's colour (any, without one)."""
        return self.colour is None or colour == self.colour


def parse_target(text: str, categories: list[str], *, option: str = "--target") -> Target:
    """The target ``text`` names (module docstring), its category one of ``categories``; raises
    InputError naming the palette and the categories when it names none."""
    words = text.split()
    known = sorted(set(categories))
    expected = (f"expected '[colour] category' with a colour of {', '.join(PALETTE)} and a category of "
                f"{', '.join(known) or '(none: the dataset has no instances)'}")
    if not words:
        raise InputError(f"{option} {text!r}: empty; {expected}")
    if "_".join(words) in known:
        return Target(None, "_".join(words))
    colour = ALIASES.get(words[0].lower(), words[0].lower())
    category = "_".join(words[1:])
    if colour not in PALETTE:
        raise InputError(f"{option} {text!r}: {words[0]!r} is not a colour and {'_'.join(words)!r} not a "
                         f"category; {expected}")
    if category not in known:
        problem = "no category after the colour" if not category else f"no category {category!r} in the dataset"
        raise InputError(f"{option} {text!r}: {problem}; {expected}")
    return Target(colour, category)


def instance_names(sample: manifests.Sample) -> list[Name]:
    """(colour name, category) of each ground-truth instance of ``sample`` (module docstring)."""
    objects = (sample.meta or {}).get("scene", {}).get("objects", [])
    index = (sample.meta or {}).get("instance_objects", [])
    names = []
    for k, category in enumerate(sample.categories):
        colour = recorded_colour_name(objects[index[k]]) if k < len(index) else None
        names.append((colour or pixels_colour_name(sample.rgb, sample.visible_masks[k]), category))
    return names


def detection_names(detections: Detections, sample: manifests.Sample) -> list[Name]:
    """(colour name, category) of each detection of ``sample``'s image (module docstring)."""
    if detections.instance_ids is not None:
        truth = dict(zip(sample.instance_ids.tolist(), instance_names(sample)))
        return [(truth[int(i)][0], c) for i, c in zip(detections.instance_ids, detections.categories)]
    return [(pixels_colour_name(sample.rgb, mask), c) for mask, c in zip(detections.masks, detections.categories)]


@dataclass(frozen=True)
class Selection:
    """What a target found among named objects: ``status`` (``SELECTED``, ``NOT_FOUND`` or
    ``AMBIGUOUS``), ``index`` of the one selected (None otherwise), every ``matches``."""

    status: str
    index: int | None
    matches: tuple[int, ...]


def select(target: Target, names: list[Name]) -> Selection:
    """The object of ``names`` that ``target`` names (module docstring)."""
    found = tuple(j for j, name in enumerate(names) if target.matches(name))
    if len(found) == 1:
        return Selection(SELECTED, found[0], found)
    return Selection(NOT_FOUND if not found else AMBIGUOUS, None, found)


def select_detection(target: Target, detections: Detections, names: list[Name]) -> Selection:
    """The detection of ``detections`` (named ``names``) that ``target`` names: by probability
    when they carry class probabilities, else by :func:`select` (module docstring)."""
    if detections.class_probs is None:
        return select(target, names)
    found = tuple(j for j, (colour, _) in enumerate(names) if target.has_colour(colour))
    classes = list(detections.classes or [])
    probs = (detections.class_probs[list(found), classes.index(target.category)] if target.category in classes
             else np.zeros(len(found)))
    if not len(found) or probs.max() <= 0:
        return Selection(NOT_FOUND, None, found)
    best = np.flatnonzero(probs == probs.max())
    if len(best) > 1:
        return Selection(AMBIGUOUS, None, tuple(found[b] for b in best))
    return Selection(SELECTED, found[best[0]], found)


def nameable(names: list[Name]) -> list[int]:
    """The objects of ``names`` whose (colour, category) pair no other one has, in order."""
    return [j for j, name in enumerate(names) if names.count(name) == 1]


def target_instance(target: Target, sample: manifests.Sample) -> int | None:
    """The ground-truth instance of ``sample`` that ``target`` names, None when it names none or
    several (the text then defines no trial on this image)."""
    chosen = select(target, instance_names(sample))
    return chosen.index


def choose(detections: Detections, frame: manifests.Sample, text: str | None,
           categories: list[str] | None = None) -> tuple[int, Name]:
    """The detection of a raw ``frame`` that ``text`` names (its categories one of ``categories``,
    default the detections' own), or the only detection when ``text`` is None; InputError naming
    what was found when none or several match."""
    names = detection_names(detections, frame)
    found = ", ".join(f"{c or '?'} {k} ({s:.2f})" for (c, k), s in zip(names, detections.scores)) or "nothing"
    if text is None:
        if len(detections) != 1:
            raise InputError(f"{frame.key}: {len(detections)} objects detected ({found}); name one with --target")
        return 0, names[0]
    target = parse_target(text, categories or detections.classes or list(detections.categories))
    chosen = select_detection(target, detections, names)
    if chosen.status != SELECTED:
        raise InputError(f"{frame.key}: --target {text!r}: {chosen.status} among the detections ({found})")
    return chosen.index, names[chosen.index]
