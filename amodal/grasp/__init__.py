"""Grasping from amodal masks: grasp points and Region A/B (``points``, ``regions``, numpy only),
the replay of top grasps with a Kinova Gen2 arm in PyBullet on rebuilt generated scenes
(``kinova``, ``arm_trial``, ``trial_selection``, ``runner``), text targets such as "blue bowl" (``targets``),
and grasp points on any manifest (``point_survey``). Outcomes follow docs/METRICS.md (grasp
outcome).

    import amodal.grasp
    report = amodal.grasp.replay("data/grasp/manifest.json", my_predictor)
    report["table"]["total"]            # {"Good": ..., "Poor": ..., "Fail": ...}
    report = amodal.grasp.replay("data/multi/manifest.json", my_predictor,
                                 amodal.grasp.ReplayConfig(scene="multi", target="blue bowl"), visible=my_segmenter)

The masks come from any predictor (:mod:`amodal.evaluation.predictor`), fed the visible masks of any
visible source (:mod:`amodal.evaluation.detections`; the ground truth's by default). ``replay``,
``ReplayConfig`` and ``survey`` are imported on first use, so the numpy-only modules
(``points``, ``regions``) load without PyBullet.
"""
from manifests.lazy import lazy_exports

EXPORTS = {"replay": "amodal.grasp.runner", "ReplayConfig": "amodal.grasp.runner",
           "survey": "amodal.grasp.point_survey"}
__all__ = list(EXPORTS)
__getattr__ = lazy_exports(__name__, EXPORTS)
