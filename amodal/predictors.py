"""The one name -> predictor lookup (``--method`` of eval, ``--masks`` of grasp, the demo's methods).

A name is a baseline of :data:`amodal.evaluation.BASELINES` (``visible``, ``convex-hull``, the
depth-cut hulls ``convex-hull-depth`` and ``convex-hull-depth-5mm``, the ground truth ``gt-amodal``)
or names a predictor of a kind of :data:`PREDICTOR_KINDS` (today one: ``lacnet``, the path of a
LAC-Net checkpoint file). Library functions take the predictor itself; whatever starts from a name (the
commands, the demo, the benchmark scripts) resolves it here, and the commands' ``--help`` lists the
names from the same two registries (:func:`method_help`).
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from amodal.evaluation import BASELINES, Predictor
from amodal.evaluation.baselines import DepthCut, baseline_help
from manifests.errors import InputError
from manifests.registry import Registry

# Grasp points (``amodal grasp``, the demo's replays) come from a checkpoint's masks predicted
# without the mirror-image average, whatever the checkpoint's setting; why: docs/EXPERIMENTS.md,
# "Defaults set in code".
GRASP_FLIP_AVERAGE = False


@dataclass(frozen=True)
class PredictorOptions:
    """How a loaded model predicts: it runs on ``device``, crops each instance by ``crop_box``
    (``lacnet.crop_box.CROP_BOXES``), averages with the mirror image as ``flip_average`` says
    (None: as its checkpoint says) and, with ``depth_cut``, drops what the depth shows behind each
    object (``amodal.evaluation.baselines.DepthCut``). Baselines ignore them (the depth-cut hulls
    are the hull cut so)."""

    crop_box: str = "visible"
    device: str = "cpu"
    flip_average: bool | None = None
    depth_cut: bool = False


@dataclass(frozen=True)
class PredictorKind:
    """A kind of predictor named by something other than a baseline's name: ``what`` such a name
    is (help and messages: ``an existing LAC-Net checkpoint file``), whether a name ``matches`` the
    kind, and ``load(name, options)``, the predictor it names."""

    what: str
    matches: Callable[[str], bool]
    load: Callable[[str, PredictorOptions], Predictor]


def _lacnet(name: str, options: PredictorOptions) -> Predictor:
    """The LAC-Net checkpoint file ``name`` as a predictor."""
    from lacnet.predict import load_predictor
    predictor = load_predictor(name, crop_box=options.crop_box, device=options.device,
                               flip_average=options.flip_average)
    return DepthCut(predictor) if options.depth_cut else predictor


PREDICTOR_KINDS: Registry[PredictorKind] = Registry("predictor kind")
PREDICTOR_KINDS.register("lacnet", PredictorKind("an existing LAC-Net checkpoint file",
                                                 lambda name: Path(name).is_file(), _lacnet))


def method_help() -> str:
    """The names :func:`resolve` takes, in words, for ``--help``: every predictor kind, then every
    baseline with its description."""
    kinds = ", ".join(kind.what for _, kind in PREDICTOR_KINDS.items())
    return f"{kinds}, or a baseline: {', '.join(baseline_help(name) for name in BASELINES)}"


def resolve(name: str, *, option: str = "--method", crop_box: str = PredictorOptions.crop_box,
            device: str = PredictorOptions.device, flip_average: bool | None = None,
            depth_cut: bool = PredictorOptions.depth_cut) -> Predictor:
    """The predictor ``name`` (given to ``option``) stands for: a baseline, else the first
    predictor kind it matches, loaded with these options (:class:`PredictorOptions`)."""
    if name in BASELINES:
        return BASELINES[name]
    for _, kind in PREDICTOR_KINDS.items():
        if kind.matches(name):
            return kind.load(name, PredictorOptions(crop_box=crop_box, device=device, flip_average=flip_average,
                                                    depth_cut=depth_cut))
    kinds = " nor ".join(kind.what for _, kind in PREDICTOR_KINDS.items())
    raise InputError(f"{option} {name!r}: neither a baseline ({', '.join(BASELINES)}) nor {kinds}")
