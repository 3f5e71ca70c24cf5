"""Grasping from amodal masks: grasp points and Region A/B (``points``, ``regions``, numpy only),
the replay of top grasps with a Kinova Gen2 arm in PyBullet on rebuilt generated scenes
(``kinova``, ``trial``, ``trials``, ``runner``), text targets such as "blue bowl" (``targets``),
and grasp points on any manifest (``point_survey``). Outcomes follow docs/METRICS.md (grasp
outcome).

    import grasp
    report = grasp.replay("data/grasp/manifest.json", my_predictor)
    report["table"]["total"]            # {"Good": ..., "Poor": ..., "Fail": ...}
    report = grasp.replay("data/multi/manifest.json", my_predictor,
                          grasp.ReplayConfig(scene="multi", target="blue bowl"), visible=my_segmenter)

The masks come from any predictor (:mod:`evaluation.predictor`), fed the visible masks of any
visible source (:mod:`evaluation.detections`; the ground truth's by default). ``replay``,
``ReplayConfig`` and ``survey`` are imported on first use, so the numpy-only modules
(``points``, ``regions``) load without PyBullet.
"""
from importlib import import_module

EXPORTS = {"replay": "grasp.runner", "ReplayConfig": "grasp.runner", "survey": "grasp.point_survey"}
__all__ = list(EXPORTS)


def __getattr__(name: str):
    """``grasp.replay`` and friends, from the module that defines them (imported when first asked)."""
    if name not in EXPORTS:
        raise AttributeError(f"module 'grasp' has no attribute {name!r}")
    return getattr(import_module(EXPORTS[name]), name)
