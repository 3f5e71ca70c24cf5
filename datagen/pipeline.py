"""``amodal generate``: scenes -> samples in the unified format, parallel, sharded and resumable.

A task is one scene ``{"scene": i, "seed": s}``; scene seeds come from ``SeedSequence([seed,
i])``, so a scene is the same whichever worker or cluster slice makes it. A scene yields one
sample per view, keyed ``s<scene:06d>_v<view>``, in split ``val`` for about ``val_fraction`` of
the scenes (chosen by the scene seed) and ``train`` otherwise.

Per scene: PyBullet physics (drop, foam) settles the backend-free scene description
(:mod:`datagen.scene`); the renderer ``config.renderer`` names in
:data:`~datagen.render.registry.RENDERERS` draws it; amodal masks are the silhouettes the
PyBullet renderer draws of the world built from it (:mod:`datagen.masks`), united with the
image's visible masks, so that amodal contains visible whichever renderer drew the image.

Per sample: instances are the objects with at least ``min_visible_px`` visible pixels (instance
id = object index + 1, the same in every view of a scene); the others stay in provenance.
``sample.meta`` (the provenance; everything needed to rebuild the scene with
:func:`rebuild_world`):

- ``generator``: ``"amodal generate"``, ``datagen_version``: layout version of the meta (3: with a
  room, object textures and materials, view geometry and RGB effects; 2: lights in physical terms;
  1 recorded the PyBullet renderer's light coefficients)
- ``scene_index``, ``scene_seed``, ``view``: which scene and which of its views
- ``scene``: :meth:`datagen.scene.Scene.to_dict` (support, objects with ``mesh_id``, ``scale``,
  ``color``, ``color_name`` (:mod:`datagen.object_colours`), ``position``, ``orientation``;
  foam parameters with its ``seed``, its ``placement`` (1: procedural, 2: then settled; absent
  = 1) and the checksum of the placed spheres; all cameras and lights)
- ``camera``: this view's camera (``K``, ``width``, ``height``, ``world_from_camera``,
  ``near``, ``far``), ``light``: this view's light
- ``view_geometry``: where this view looks from (:func:`datagen.cameras.view_geometry`, read from
  its pose): ``elevation_deg`` above the support surface, ``azimuth_deg``, ``distance_m`` from the
  look-at point on the surface, ``height_m`` above the surface (absent in datasets made before it)
- ``instance_objects``: scene object index of each instance; ``objects_in_view``: indices of
  objects with any visible pixel
- ``rgb_effects``: the camera effects applied to this view's RGB after rendering
  (:func:`datagen.rgb_effects.draw_effects`: every parameter and the noise's seed; None when
  ``--rgb-effects off`` or in datasets made before them); :func:`render_recorded` redraws the image
- ``depth_noise``: ``"none"``, ``"realsense"`` or ``"d435"``; ``counters``: ``small_objects`` (objects in
  view but under ``min_visible_px``)
"""
from __future__ import annotations

import functools
import time
from collections.abc import Callable, Iterator
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pybullet as pb

from datagen.assets import Library
from datagen.builder import World, add_foam, build_world
from datagen.cameras import view_geometry
from datagen.compose import compose
from datagen.config import GenerateConfig
from datagen.d435 import d435
from datagen.foam import place_foam
from datagen.foam_store import FoamStore
from datagen.masks import amodal_masks
from datagen.noise import realsense
from datagen.object_colours import name_own_colours
from datagen.physics import drop
from datagen.quiet_pybullet import import_pybullet_quietly
from datagen.render.base import Frame, Renderer, Silhouettes
from datagen.render.pybullet_render import PyBulletRenderer
from datagen.render.registry import RENDERERS
from datagen.rgb_effects import apply_effects, draw_effects
from datagen.scene import Camera, Light, Scene
from datagen.settle import settle_foam
from manifests import jobs
from manifests.errors import InputError
from manifests.sample import Sample

DATAGEN_VERSION = 3
REALSENSE_DEPTH_SCALE = 1e-3


def scene_seed(seed: int, index: int) -> int:
    """The seed of scene ``index`` of a run with ``seed``."""
    return int(np.random.SeedSequence([seed, index]).generate_state(1)[0])


def tasks(config: GenerateConfig) -> list[dict]:
    """One task per scene."""
    return [{"scene": i, "seed": scene_seed(config.seed, i)} for i in range(config.scenes)]


class Timer:
    """Seconds spent per stage, summed over calls (``with timer("render"): ...``); ``clock`` is
    ``time.perf_counter`` (wall) or e.g. ``time.process_time`` (this process's CPU time)."""

    def __init__(self, clock: Callable[[], float] = time.perf_counter):
        self.clock = clock
        self.seconds: dict[str, float] = {}

    def __call__(self, stage: str) -> Timer:
        self._stage = stage
        return self

    def __enter__(self) -> None:
        self._start = self.clock()

    def __exit__(self, *exc) -> None:
        self.seconds[self._stage] = self.seconds.get(self._stage, 0.0) + self.clock() - self._start


WorldMaker = Callable[[Scene, int, Library, Timer], World]
MaskMaker = Callable[[Silhouettes, Camera, list[int]], np.ndarray]


def dropped_world(scene: Scene, client: int, library: Library, timer: Timer) -> World:
    """Build ``scene`` in ``client`` without its foam and drop its objects (timed as ``physics``)."""
    with timer("physics"):
        world = build_world(scene, client, library, foam=False)
        drop(world, scene.objects)
    return world


def make_world(scene: Scene, client: int, library: Library, timer: Timer) -> World:
    """Build ``scene`` in ``client``, drop its objects and add its foam (timed per stage: the drop is
    ``physics``, placing the foam ``foam``, settling it ``settle``); fills ``scene.foam.spheres``."""
    world = dropped_world(scene, client, library, timer)
    if scene.foam is not None:
        with timer("foam"):
            place_foam(scene.foam, world)
        with timer("settle"):
            settle_foam(scene, library)
        with timer("foam"):
            add_foam(world, scene.foam)
    return world


def make_renderer(config: GenerateConfig, scene: Scene, library: Library,
                  world_renderer: PyBulletRenderer) -> Renderer:
    """The renderer of the settled ``scene`` that ``config.renderer`` names in
    :data:`~datagen.render.registry.RENDERERS`; ``world_renderer`` draws the world built from it."""
    return RENDERERS[config.renderer].make(config, scene, library, world_renderer)


def _split(seed: int, val_fraction: float) -> str:
    return "val" if np.random.default_rng([seed, 7]).random() < val_fraction else "train"


def scene_samples(config: GenerateConfig, task: dict, timer: Timer | None = None, *, build: WorldMaker = make_world,
                  masks: MaskMaker = amodal_masks) -> Iterator[tuple[Sample, str]]:
    """All views of one scene as ``(sample, split)`` pairs: ``build`` settles the composed scene in
    a PyBullet client, ``masks(silhouettes, camera, indices)`` draws the instances' (N, H, W) bool
    amodal masks (the benchmarks' naive generator swaps both for its own)."""
    timer = timer or Timer()
    library = config.library()
    scene = compose(task["seed"], config.ranges(library), library)
    split = _split(task["seed"], config.val_fraction)
    client = pb.connect(pb.DIRECT)
    try:
        world = build(scene, client, library, timer)
        silhouettes = PyBulletRenderer(world)
        name_own_colours(scene, silhouettes)
        renderer = make_renderer(config, scene, library, silhouettes)
        noise_rng = np.random.default_rng([task["seed"], 3])
        out = []
        for view, (camera, light) in enumerate(zip(scene.cameras, scene.lights)):
            with timer("render"):
                frame = renderer.render(camera, light)
            counts = np.bincount(frame.labels.ravel(), minlength=len(scene.objects) + 1)[1:]
            instances = [k for k in range(len(scene.objects)) if counts[k] >= config.min_visible_px]
            ids = np.array(instances, dtype=np.int64) + 1
            visible = frame.labels[None] == ids[:, None, None]
            with timer("masks"):
                amodal = masks(silhouettes, camera, instances) | visible
            depth, scale = frame.depth, None
            with timer("sensor"):
                if config.depth_noise == "realsense":
                    depth, scale = realsense(depth, np.asarray(camera.K), noise_rng), REALSENSE_DEPTH_SCALE
                elif config.depth_noise == "d435":
                    depth, scale = d435(depth, np.asarray(camera.K), noise_rng, frame.rgb), REALSENSE_DEPTH_SCALE
                effects = draw_effects(np.random.default_rng([task["seed"], 5, view])) if config.rgb_effects else None
                rgb = apply_effects(frame.rgb, effects)
            out.append((Sample(rgb=rgb, depth=depth, K=np.asarray(camera.K),
                               visible_masks=visible, amodal_masks=amodal, instance_ids=ids,
                               categories=[scene.objects[k].category for k in instances],
                               meta=_meta(config, task, scene, view, instances, counts, effects), depth_scale=scale,
                               key=f"s{task['scene']:06d}_v{view}"), split))
        return iter(out)
    finally:
        pb.disconnect(client)


def _meta(config: GenerateConfig, task: dict, scene: Scene, view: int, instances: list[int],
          counts: np.ndarray, effects: dict | None) -> dict:
    """The provenance of one view (see the module docstring)."""
    return {"generator": "amodal generate", "datagen_version": DATAGEN_VERSION,
            "scene_index": task["scene"], "scene_seed": task["seed"], "view": view, "scene": scene.to_dict(),
            "camera": asdict(scene.cameras[view]), "light": asdict(scene.lights[view]),
            "view_geometry": view_geometry(scene.cameras[view], scene.setup.floor),
            "instance_objects": instances, "objects_in_view": [int(k) for k in np.flatnonzero(counts)],
            "rgb_effects": effects, "depth_noise": config.depth_noise,
            "counters": {"small_objects": int(((counts > 0) & (counts < config.min_visible_px)).sum())}}


def rebuild_world(meta: dict, client: int, library: Library, *, foam: bool = True,
                  foam_bodies: bool = False, foam_visuals: bool = True,
                  foam_store: FoamStore | None = None) -> tuple[Scene, World]:
    """The scene of a generated sample's ``meta`` rebuilt in ``client``, foam regenerated exactly
    (``scene.foam.spheres``), or taken from ``foam_store`` where it holds this scene's (and kept
    there when regenerated); ``foam_visuals=False`` places it but adds none of it to the world.

    Raises InputError when the regenerated foam does not match the recorded checksum (a
    different PyBullet version or object library).
    """
    scene = Scene.from_dict(meta["scene"])
    world = build_world(scene, client, library, foam=False)
    if foam and scene.foam is not None:
        if foam_store is None or not foam_store.fill(meta["scene"], scene.foam):
            place_foam(scene.foam, world)
            settle_foam(scene, library)
            recorded = meta["scene"]["foam"]["sphere_sha256"]
            if scene.foam.sphere_digest() != recorded:
                raise InputError(f"scene {meta.get('scene_index')}: regenerated foam differs from the recorded one")
            if foam_store is not None:
                foam_store.keep(meta["scene"], scene.foam)
        if foam_visuals:
            add_foam(world, scene.foam, bodies=foam_bodies)
    return scene, world


def render_recorded(meta: dict, client: int, library: Library) -> Frame:
    """A generated sample's view drawn again by the PyBullet renderer in its scene rebuilt from
    ``meta`` (:func:`rebuild_world`), with the recorded RGB effects: the sample's RGB exactly,
    its depth as rendered (before any depth noise)."""
    _, world = rebuild_world(meta, client, library)
    frame = PyBulletRenderer(world).render(Camera(**meta["camera"]), Light.from_dict(meta["light"]))
    return Frame(rgb=apply_effects(frame.rgb, meta.get("rgb_effects")), depth=frame.depth, labels=frame.labels)


def _describe(task: dict) -> str:
    return f"scene {task['scene']}"


def run(config: GenerateConfig, out_dir: str | Path, *, workers: int = 1, slice_: tuple[int, int] | None = None,
        version: str = "", show_progress: bool | None = None) -> Path:
    """Generate (or resume) the dataset of ``config`` into ``out_dir``; returns the manifest path.

    The producer record holds ``config`` without ``cache_dir`` (which changes no output)."""
    config.validate()
    config.library().expand(config.classes)
    recorded = {k: v for k, v in asdict(config).items() if k != "cache_dir"}
    producer = {"tool": "amodal generate", "version": version, "config": recorded, "seed": config.seed}
    job = jobs.Job(out_dir=Path(out_dir), name=Path(out_dir).name or "generated", producer=producer,
                   tasks=tasks(config), produce=functools.partial(scene_samples, config),
                   shard_size=config.shard_scenes, describe=_describe, unit="scene",
                   worker_setup=import_pybullet_quietly)
    return jobs.run(job, workers=workers, slice_=slice_, show_progress=show_progress)
