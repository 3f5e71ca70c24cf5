"""Replay grasps in simulation: a generated sample's scene rebuilt exactly, the Kinova arm beside
it, one top grasp per instance at the grasp point of the chosen masks, scored as in the paper.

A trial is (image, instance). Its scene comes from the image's provenance (``sample.meta``,
written by ``amodal generate``: objects, poses, foam seed, camera) through
:func:`datagen.pipeline.rebuild_world` in a fresh PyBullet client, so every trial is
deterministic (nothing in it is random) and independent of the others; the scene's regenerated
foam is kept in a :class:`~datagen.foam_store.FoamStore` (``ReplayConfig.foam_store``), so the
next trial on the scene takes it from there instead of placing and settling it again (the same
spheres: a trial's record is the same either way). With ``foam_physics``
``local`` (the default) the foam near the grasp takes part in the physics
(:mod:`amodal.grasp.foam_contact`: its top-layer spheres as rigid bodies, the bulk below as a granular
drag on the hand and a load on the buried object, under its own contact settings; each trial's
record then has ``foam``, its figures); ``off`` leaves the foam out of the physics (the hand
passes through it). Outcome (docs/METRICS.md, grasp outcome):
``Good`` = held with the gripper centre in Region A of the object's ground-truth full mask,
``Poor`` = held with it in Region B, ``Fail`` = not held, with the reason (unreachable, no grasp
point, missed, dropped; not detected, target not found, target ambiguous: below). The gripper
centre is taken at finger closure, in the object's frame, and put back on the object as it lay
in the image (so pushing the object while closing does not move the score), then projected into
the image; its region is the third of the object's length it is level with (``Regions.band``:
the centre of a held object is inside it, but may project a pixel or two off a thin object's
mask). ``aimed_region`` is where the grasp point itself lies (``outside`` when off the full
mask).

Visible masks: the predictor is fed the masks of a visible source (``visible``:
:mod:`amodal.evaluation.detections`; the ground truth's by default) once per image; a trial is still a
ground-truth instance, grasped at the point of the amodal mask of the detection matched to it
(:func:`amodal.grasp.point_survey.completed`; recorded as ``detection`` unless the source is the
ground truth); an instance no detection is matched to is a ``Fail``, ``not detected``, without
simulation.

Targets (``ReplayConfig.target``: a text such as ``"blue bowl"``, or ``"each"``; trials chosen
by :mod:`amodal.grasp.trial_selection`): the trial's object is the ground-truth instance the text
names; the text is looked up among the source's detections (:func:`amodal.grasp.targets.select_detection`: by
name, or by class probability where a segmenter's detections carry them), the selected
detection's amodal mask gives the grasp point, and no match or several are a ``Fail`` (``target
not found``, ``target ambiguous``); a targeted trial records the ``target``, the selected
``detection``, every detection that ``matches`` (by probability: every one of the target's
colour) and the instance the selected one is matched to (``detection_instance_id``). One more
outcome counts then: ``Wrong object``, the hand held another object and not the target (Good and
Poor need the target held). Any trial in which another object ends up held records it
(``lifted_object``, ``lifted_category``).

    import amodal.grasp
    from amodal.evaluation.detections import DetectionsFile
    report = amodal.grasp.replay("data/multi/manifest.json", my_predictor,
                          grasp.ReplayConfig(scene="multi", target="each"),
                          visible=DetectionsFile("detections.npz"))
    report["table"]["total"]            # {"Good": ..., "Poor": ..., "Fail": ..., "Wrong object": ...}
"""
from __future__ import annotations

import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager, nullcontext
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import pybullet as pb

import manifests
from amodal.code_record import code_record
from amodal.evaluation.detections import VisibleSource, ground_truth
from amodal.evaluation.predictor import Predictor, predictor_name, predictor_record
from amodal.grasp.arm_trial import GraspConfig, run_trial
from amodal.grasp.foam_contact import FOAM_PHYSICS, FoamContactConfig, LocalFoam
from amodal.grasp.kinova import ArmConfig, KinovaArm
from amodal.grasp.point_survey import NOT_DETECTED, Completed, completed, source_settings, visible_words
from amodal.grasp.points import GraspPointError, project, top_grasp
from amodal.grasp.regions import REGION_A, split_regions
from amodal.grasp.table import OUTCOMES, TARGET_OUTCOMES, WRONG_OBJECT, count_by_class, markdown
from amodal.grasp.targets import SELECTED, Target, detection_names, select_detection
from amodal.grasp.trial_selection import SCENES, Trial, has_provenance, select_target_trials, select_trials
from amodal.grasp.video import Recorder
from datagen.assets import Library
from datagen.foam_store import FoamStore, entry_name
from datagen.pipeline import rebuild_world
from datagen.scene import pose_matrix
from manifests.errors import ConfigError, InputError
from manifests.progress import progress
from manifests.shard import sha256_file

__all__ = ["SCENES", "ReplayConfig", "has_provenance", "render_markdown", "replay", "replay_trial", "select_trials"]


@dataclass
class ReplayConfig:
    """Everything besides the data, the masks' predictor and the visible source that changes a
    replay's numbers."""

    trials: int | None = None
    scene: str = "single"
    min_occluded: float = 0.0
    method: str = "centroid"
    target: str | None = None  # a target text ("blue bowl") or "each"; None: every instance, no target
    cache_dir: str | None = None
    foam_store: str | None = None  # a folder of regenerated foam shared by replays (None: this replay's own)
    objects_dir: str | None = None  # the --objects folder of user meshes (default: the generator's)
    foam_visuals: bool = False  # draw the foam too (for videos)
    foam_physics: str = "local"  # "local": the foam near the grasp takes part in the physics; "off": none
    foam: FoamContactConfig = field(default_factory=FoamContactConfig)
    grasp: GraspConfig = field(default_factory=GraspConfig)
    arm: ArmConfig = field(default_factory=ArmConfig)


def regenerates_foam(config: ReplayConfig) -> bool:
    """Whether a trial of ``config`` regenerates its scene's foam: to draw it, or to put the foam
    near the grasp in the physics."""
    return config.foam_visuals or config.foam_physics == "local"


def trial_record(sample: manifests.Sample, k: int, reason: str = "") -> dict:
    """The record of a trial of instance ``k`` of ``sample`` before it runs: a Fail for ``reason``."""
    return {"key": sample.key, "instance_id": int(sample.instance_ids[k]), "category": sample.categories[k],
            "occluded_rate": float(sample.occluded_rate[k]), "outcome": "Fail", "reason": reason, "region": None,
            "aimed_region": None, "pixel": None, "rise": 0.0}


def replay_trial(sample: manifests.Sample, k: int, mask: np.ndarray, config: ReplayConfig, library: Library,
                 recorder: Recorder | None = None, caption: str = "", targeted: bool = False,
                 foam_store: FoamStore | None = None) -> dict:
    """One trial: the record of instance ``k`` of ``sample`` grasped at the point of ``mask``,
    its meshes from ``library``, its foam from ``foam_store`` when that holds it; ``recorder`` is
    attached to the trial's client and called after every simulation step (its frames captioned
    with the image, the instance and ``caption``); ``targeted``: the instance is a text target,
    another object held is ``Wrong object``."""
    started = time.perf_counter()
    meta = sample.meta
    index = int(meta["instance_objects"][k])
    camera = meta["camera"]
    record = trial_record(sample, k)
    regions = split_regions(sample.amodal_masks[k])
    try:
        grasp = top_grasp(mask, sample.depth, sample.K, np.asarray(camera["world_from_camera"]),
                          method=config.method)
    except GraspPointError as exc:
        record["reason"] = f"no grasp point: {exc}"
        return record | {"seconds": time.perf_counter() - started}
    record["pixel"] = [float(grasp.pixel[0]), float(grasp.pixel[1])]
    record["aimed_region"] = regions.classify(grasp.pixel)
    local = config.foam_physics == "local"
    client = pb.connect(pb.DIRECT)
    try:
        scene, world = rebuild_world(meta, client, library, foam=regenerates_foam(config),
                                     foam_visuals=config.foam_visuals, foam_store=foam_store)
        arm = KinovaArm(client, library.cache_dir, config.arm)
        foam = None
        if local and scene.foam is not None and len(scene.foam.spheres):
            foam = LocalFoam(arm, world.objects[index], scene.foam, grasp.point_world, config.foam)
        if recorder is not None:
            recorder.attach(client, f"{sample.key} instance {int(sample.instance_ids[k])} ({caption})")
        others = tuple(body for j, body in enumerate(world.objects) if j != index)
        with foam if foam is not None else nullcontext():
            result = run_trial(arm, world.objects[index], grasp, scene.setup.floor, config.grasp, recorder, foam,
                               others)
        if foam is not None:
            record["foam"] = foam.record()
    finally:
        pb.disconnect(client)
    record["rise"], record["reason"] = result.rise, result.reason
    if result.lifted:
        lifted = world.objects.index(result.lifted[0])
        record["lifted_object"], record["lifted_category"] = lifted, scene.objects[lifted].category
    if result.held:
        placed = meta["scene"]["objects"][index]
        before = pose_matrix(placed["position"], placed["orientation"]) @ np.r_[result.grasp_in_object, 1.0]
        pixel = project(before[:3], sample.K, np.asarray(camera["world_from_camera"]))
        record["region"] = regions.band(pixel)
        record["outcome"] = "Good" if record["region"] == REGION_A else "Poor"
    elif result.lifted:
        record["reason"] = (f"held object {record['lifted_object']} (a {record['lifted_category']}), "
                            f"not the {'target' if targeted else 'object aimed at'}")
        record["outcome"] = WRONG_OBJECT if targeted else "Fail"
    return record | {"seconds": time.perf_counter() - started}


def run_one(sample: manifests.Sample, k: int, target: Target | None, seen: Completed, names: list | None,
            config: ReplayConfig, library: Library, recorder: Recorder | None, caption: str,
            detailed: bool, foam_store: FoamStore) -> dict:
    """The record of trial ``(k, target)`` on ``sample`` as the visible source ``seen`` it (its
    detections' ``names`` for a target); ``detailed``: record which detection was used."""
    if target is None:
        row = int(seen.rows[k])
        if row < 0:
            return trial_record(sample, k, NOT_DETECTED) | {"detection": None, "seconds": 0.0}
        record = replay_trial(sample, k, seen.amodal[row], config, library, recorder, caption,
                              foam_store=foam_store)
        return record | {"detection": row} if detailed else record
    chosen = select_detection(target, seen.detections, names)
    about = {"target": str(target), "detection": chosen.index, "matches": list(chosen.matches),
             "detection_instance_id": None}
    if chosen.index is not None and seen.matched[chosen.index] >= 0:
        about["detection_instance_id"] = int(sample.instance_ids[seen.matched[chosen.index]])
    if chosen.status != SELECTED:
        return trial_record(sample, k, chosen.status) | about | {"seconds": 0.0}
    record = replay_trial(sample, k, seen.amodal[chosen.index], config, library, recorder, caption, targeted=True,
                          foam_store=foam_store)
    return record | about


def replay(dataset: manifests.Dataset | str | Path, predictor: Predictor, config: ReplayConfig | None = None, *,
           split: str | None = None, name: str | None = None, recorder: Recorder | None = None,
           visible: VisibleSource = ground_truth, visible_name: str | None = None) -> dict:
    """Run every selected trial of ``dataset`` (a Dataset, or a manifest path read at ``split``),
    grasping at the points of the masks ``predictor`` gives for the visible masks of ``visible``
    (the ground truth's by default; reported as ``visible_name``), at ``config.target`` when
    given (module docstring); the report (settings, with the ``code`` it ran on
    (:mod:`amodal.code_record`), per-class table, trials), naming the masks ``name`` (default: the
    predictor's own name)."""
    config = config or ReplayConfig()
    if config.foam_physics not in FOAM_PHYSICS:
        raise ConfigError("foam_physics", config.foam_physics, f"expected one of {', '.join(FOAM_PHYSICS)}")
    name = name or predictor_name(predictor)
    detailed = visible is not ground_truth or config.target is not None
    with manifests.opened(dataset, split) as ds, _foam_store(config.foam_store) as foam_store:
        chosen = chosen_trials(ds, config)
        library = replay_library(ds, config)
        records, current = [], None
        for i, k, target in progress(chosen, total=len(chosen), desc="grasp trials", unit="trial"):
            if i != current:
                sample, current = ds[i], i
                seen = completed(sample, visible, predictor)
                names = None if config.target is None else detection_names(seen.detections, sample)
            records.append(run_one(sample, k, target, seen, names, config, library, recorder, name, detailed,
                                   foam_store))
    outcomes = OUTCOMES if config.target is None else TARGET_OUTCOMES
    table = count_by_class(records, "outcome", outcomes)
    seconds = [r["seconds"] for r in records]
    settings = {"manifest": str(ds.path), "manifest_sha256": sha256_file(ds.path), "split": ds.split,
                "scene": config.scene,
                "min_occluded": config.min_occluded, "point": config.method, "trials": len(records),
                "masks": name, "checkpoint": None, "checkpoint_sha256": None, **predictor_record(predictor),
                **source_settings(visible, visible_name), "target": config.target,
                "foam_physics": config.foam_physics,
                "foam": asdict(config.foam) if config.foam_physics == "local" else None,
                "grasp": asdict(config.grasp), "arm": asdict(config.arm),
                "seconds_per_trial": float(np.mean(seconds)) if seconds else None, "code": code_record()}
    return {"settings": settings, "table": table, "trials": records}


def chosen_trials(ds: manifests.Dataset, config: ReplayConfig) -> list[Trial]:
    """The trials a replay of ``config`` runs on ``ds`` (:mod:`amodal.grasp.trial_selection`);
    InputError when there is none."""
    chosen: list[Trial] = (
        [(i, k, None) for i, k in select_trials(ds, config.scene, config.trials, config.min_occluded)]
        if config.target is None else
        select_target_trials(ds, config.target, config.scene, config.trials, config.min_occluded))
    if not chosen:
        named = "" if config.target is None else f" named by target {config.target!r}"
        raise InputError(f"{ds.path}: no trials: no instance{named} at least {config.min_occluded:g} occluded "
                         f"in an image of a {config.scene}-object scene")
    return chosen


def replay_library(ds: manifests.Dataset, config: ReplayConfig) -> Library:
    """The object library a replay rebuilds ``ds``'s scenes with: ``config.objects_dir``, else the
    user mesh folder the dataset was generated with."""
    generated_with = ds.manifest["producer"].get("config", {}).get("objects_dir")
    return Library(config.cache_dir, config.objects_dir or generated_with)


def replayed_images(dataset: str | Path, config: ReplayConfig) -> list[int]:
    """The images of ``dataset`` whose scenes' foam a replay of ``config`` regenerates, one per
    scene (the first of its views), in trial order; none when its trials leave the foam out."""
    if not regenerates_foam(config):
        return []
    images: dict[str, int] = {}
    with manifests.opened(dataset) as ds:
        for i in dict.fromkeys(i for i, _, _ in chosen_trials(ds, config)):
            images.setdefault(entry_name(ds[i].meta["scene"]), i)
    return list(images.values())


def fill_foam_store(dataset: str | Path, config: ReplayConfig, images: list[int]) -> None:
    """Regenerate into the store ``config.foam_store`` the foam of the scenes of ``images`` that it
    does not hold yet, so that replays started together find it there instead of each placing and
    settling the same spheres."""
    store = FoamStore(config.foam_store)
    with manifests.opened(dataset) as ds:
        library = replay_library(ds, config)
        for i in progress(images, total=len(images), desc="foam", unit="scene"):
            client = pb.connect(pb.DIRECT)
            try:
                rebuild_world(ds[i].meta, client, library, foam_visuals=False, foam_store=store)
            finally:
                pb.disconnect(client)


@contextmanager
def _foam_store(folder: str | None) -> Iterator[FoamStore]:
    """The foam store in ``folder``, or one of a temporary folder for one replay (its trials on
    the same scene regenerate the foam once)."""
    if folder is not None:
        yield FoamStore(folder)
        return
    with tempfile.TemporaryDirectory(prefix="amodal-foam-") as scratch:
        yield FoamStore(scratch)


def render_markdown(report: dict) -> str:
    """The report's per-class Good / Poor / Fail (/ Wrong object, with a target) table as
    markdown, with a title line."""
    st = report["settings"]
    occluded = f", objects at least {st['min_occluded']:.0%} occluded" if st["min_occluded"] else ""
    target = "" if st.get("target") is None else f", target {st['target']!r}"
    title = (f"## Grasp replay: {st['masks']} masks{visible_words(st)}, {st['point']} points{target}, "
             f"{st['scene']}-object scenes of {Path(st['manifest']).parent.name}{occluded} (split "
             f"{st['split'] or 'all'}), foam physics {st['foam_physics']}: {st['trials']} trials")
    return f"{title}\n\n{markdown(report['table'], OUTCOMES if st.get('target') is None else TARGET_OUTCOMES)}"
