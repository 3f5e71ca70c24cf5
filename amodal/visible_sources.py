"""The one ``--visible`` spec -> visible source lookup (eval, grasp, predict, the demo).

A spec is ``gt`` (the ground-truth visible masks), ``KIND:REST`` for a kind of
:data:`VISIBLE_KINDS`, or else the path of a detections file (``amodal segment predict --out``,
:mod:`amodal.evaluation.detections`). The kinds registered here:

- ``segmenter:CKPT``: a checkpoint of ``amodal segment train``, run on each image;
- ``sam:CKPT`` (Segment Anything prompted by the boxes of the ground-truth visible masks) or
  ``sam:CKPT,boxes-from=segmenter:SEG`` (prompted by the segmenter's boxes);
- ``coco:RESULTS.json,gt=GT[,min-score=S]``: a detector's COCO results JSON, its image and
  category ids those of ``GT`` (an ``instances_<split>.json`` of ``amodal export coco`` or the
  export folder); detections scored below S, default 0.5, dropped (:mod:`amodal.evaluation.coco_results`).

Register a :class:`VisibleKind` in :data:`VISIBLE_KINDS` to add one: :func:`resolve_visible`
takes it and :func:`spec_help` (the commands' ``--help``) lists it.
"""
from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from amodal.evaluation.detections import VISIBLE_GT, DetectionsFile, VisibleSource, ground_truth
from manifests.errors import InputError
from manifests.registry import Registry

COCO_OPTIONS = ("gt", "min-score")


@dataclass(frozen=True)
class Spec:
    """One ``KIND:REST`` spec being resolved: the whole ``text``, its ``rest`` after ``KIND:``,
    the ``option`` it was given to (named in messages) and the torch ``device`` models run on."""

    text: str
    rest: str
    option: str = "--visible"
    device: str = "cpu"

    def error(self, problem: str) -> InputError:
        """The InputError of this spec: ``--visible 'sam:x.pt': PROBLEM``."""
        return InputError(f"{self.option} {self.text!r}: {problem}")

    def existing(self, path: str, what: str = "checkpoint file", *, folder: bool = False) -> str:
        """``path``, checked to be a file (or a folder, when ``folder``)."""
        if not (Path(path).exists() if folder else Path(path).is_file()):
            raise self.error(f"no such {what} {path!r}")
        return path


@dataclass(frozen=True)
class VisibleKind:
    """A kind of ``KIND:REST`` spec: its ``syntax`` (``sam:CKPT[,boxes-from=segmenter:CKPT]``),
    its ``help`` text (what it is, for ``--help``) and ``build(spec)``, the source it names."""

    syntax: str
    help: str
    build: Callable[[Spec], VisibleSource]


def _segmenter(spec: Spec) -> VisibleSource:
    """The segmenter checkpoint of a ``segmenter:CKPT`` spec."""
    from amodal.segment.predict import load_segmenter
    return load_segmenter(spec.existing(spec.rest), device=spec.device)


def _sam(spec: Spec) -> VisibleSource:
    """Segment Anything of a ``sam:CKPT[,boxes-from=segmenter:SEG]`` spec."""
    path, _, boxes = spec.rest.partition(",")
    boxes_from = None
    if boxes:
        name, eq, inner = boxes.partition("=")
        if name != "boxes-from" or not eq or not inner.startswith("segmenter:"):
            raise spec.error(f"after the SAM checkpoint expected ',boxes-from=segmenter:CKPT', got {boxes!r}")
        boxes_from = resolve_visible(inner, option=spec.option, device=spec.device)
    from amodal.segment.sam import load_sam
    return load_sam(spec.existing(path), boxes_from=boxes_from, device=spec.device)


def _coco(spec: Spec) -> VisibleSource:
    """The detections of a ``coco:RESULTS.json,gt=GT[,min-score=S]`` spec."""
    from amodal.evaluation.coco_results import DEFAULT_MIN_SCORE, CocoResults

    results, *pairs = spec.rest.split(",")
    options = {}
    for pair in pairs:
        name, eq, value = pair.partition("=")
        if name not in COCO_OPTIONS or not eq or not value or name in options:
            raise spec.error(f"after the results file expected ',gt=GT' and optionally ',min-score=S', got {pair!r}")
        options[name] = value
    if "gt" not in options:
        raise spec.error("add ',gt=GT', the COCO annotations the detector was run on (an instances_<split>.json "
                         "of 'amodal export coco', or its folder): results name images and classes by its ids")
    spec.existing(results, "results file")
    spec.existing(options["gt"], "ground truth", folder=True)
    try:
        min_score = float(options.get("min-score", DEFAULT_MIN_SCORE))
    except ValueError:
        raise spec.error(f"min-score {options['min-score']!r} is not a number") from None
    return CocoResults(results, options["gt"], min_score=min_score)


VISIBLE_KINDS: Registry[VisibleKind] = Registry("visible source kind")
VISIBLE_KINDS.register("segmenter", VisibleKind(
    "segmenter:CKPT", "a checkpoint of 'amodal segment train', run on each image", _segmenter))
VISIBLE_KINDS.register("sam", VisibleKind(
    "sam:CKPT[,boxes-from=segmenter:CKPT]", "Segment Anything prompted by the ground-truth boxes, or with "
    "boxes-from=segmenter:SEG by the segmenter's boxes", _sam))
VISIBLE_KINDS.register("coco", VisibleKind(
    "coco:RESULTS.json,gt=GT[,min-score=S]", "a detector's COCO results JSON, e.g. detectron2's "
    "coco_instances_results.json, run on the images of 'amodal export coco'; GT: the export's "
    "annotations/instances_<split>.json it was run on, or the export folder; detections scored below S, "
    "default 0.5, are dropped", _coco))


def spec_help(*, ground_truth: bool = True) -> str:
    """The specs :func:`resolve_visible` takes, in words, for ``--help`` (``gt`` left out when
    ``ground_truth`` is False: a raw frame has none)."""
    gt = [f"{VISIBLE_GT} (ground truth, default)"] if ground_truth else []
    kinds = [f"{kind.syntax} ({kind.help})" for _, kind in VISIBLE_KINDS.items()]
    return f"visible masks fed to the method: {', '.join(gt + kinds)}, or a detections .npz file " \
           f"(amodal segment predict --out)"


def resolve_visible(spec: str, *, option: str = "--visible", device: str = "cpu") -> VisibleSource:
    """The visible source ``spec`` (given to ``option``) stands for, models run on ``device``."""
    if spec == VISIBLE_GT:
        return ground_truth
    kind, sep, rest = spec.partition(":")
    if sep and kind in VISIBLE_KINDS:
        return VISIBLE_KINDS[kind].build(Spec(spec, rest, option, device))
    if not Path(spec).is_file():
        syntaxes = ", ".join([VISIBLE_GT] + [kind.syntax for _, kind in VISIBLE_KINDS.items()])
        raise InputError(f"{option} {spec!r}: neither {syntaxes} nor an existing detections file")
    return DetectionsFile(spec)


@contextmanager
def opened_visible(spec: str, *, option: str = "--visible", device: str = "cpu") -> Iterator[VisibleSource]:
    """:func:`resolve_visible`'s source, closed on leaving when it holds a file open."""
    source = resolve_visible(spec, option=option, device=device)
    try:
        yield source
    finally:
        if hasattr(source, "close"):
            source.close()
