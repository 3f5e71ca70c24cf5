"""The naive generator, the baseline of :mod:`benchmarks.datagen`: ``amodal generate``'s pipeline
(:func:`datagen.pipeline.scene_samples`) with the two costly steps done the obvious way.

- Foam (:func:`pour_foam`): every sphere of the foam's volume dropped, batch after batch, and
  simulated until they all rest, stopped after a wall-clock limit (so its cost is a lower bound
  when the pour did not finish); heaped foam only (the same surface profile as
  :func:`datagen.foam.place_foam`'s), each sphere a PyBullet body that the renderer draws.
- Amodal masks (:func:`full_image_masks`): each object drawn alone over the full image, where
  :func:`datagen.masks.amodal_masks` draws it in its own window; the masks are the same.

Everything else (scene, drop, views, renderer, depth and RGB effects, provenance) is the product's.
"""
from __future__ import annotations

import functools
import logging
import time
from collections.abc import Iterator

import numpy as np
import pybullet as pb

from datagen.assets import Library
from datagen.builder import World
from datagen.config import GenerateConfig
from datagen.foam import PACKING, PROFILE_STEP
from datagen.foam_surface import grid, profile
from datagen.physics import contact_threshold
from datagen.pipeline import Timer, dropped_world, scene_samples
from datagen.render.base import Silhouettes, Window
from datagen.scene import Camera, Foam, Scene
from manifests.sample import Sample

log = logging.getLogger(__name__)


def naive_samples(config: GenerateConfig, task: dict, timer: Timer | None = None, *,
                  wall_limit: float | None = None) -> Iterator[tuple[Sample, str]]:
    """All views of one scene as ``(sample, split)`` pairs, made the naive way (the module
    docstring); the pour stops after ``wall_limit`` wall seconds (None: when every sphere rests)."""
    return scene_samples(config, task, timer, build=functools.partial(poured_world, wall_limit=wall_limit),
                         masks=full_image_masks)


def poured_world(scene: Scene, client: int, library: Library, timer: Timer, *,
                 wall_limit: float | None = None) -> World:
    """``scene`` built in ``client`` with its objects dropped (timed as ``physics``) and its foam
    poured (:func:`pour_foam`, timed as ``foam``)."""
    world = dropped_world(scene, client, library, timer)
    if scene.foam is not None:
        with timer("foam"):
            pour_foam(scene.foam, world, wall_limit=wall_limit)
    return world


def full_image_masks(silhouettes: Silhouettes, camera: Camera, indices: list[int]) -> np.ndarray:
    """(N, H, W) bool amodal masks of the objects ``indices``, each drawn alone over the full image."""
    masks = np.zeros((len(indices), camera.height, camera.width), dtype=bool)
    for n, index in enumerate(indices):
        masks[n] = silhouettes.silhouette(camera, index, Window.full(camera))
    return masks


def pour_foam(foam: Foam, world: World, *, batch: int = 2000, max_batch_time: float = 0.5,
              wall_limit: float | None = None) -> float:
    """Drop every sphere of the foam's volume into ``world`` and simulate until all rest.

    Spheres fall in batches of ``batch`` over the profile (more where it is higher); each batch
    is simulated until its spheres rest or for ``max_batch_time`` simulated seconds. Stops early
    once ``wall_limit`` seconds have passed. Fills ``foam.spheres``; returns the fraction poured.
    """
    if foam.cover is not None:
        raise ValueError("the naive pour (a benchmark baseline) makes heaped foam only, not a burying mound")
    rng = np.random.default_rng([foam.seed, 2])
    xs, ys = grid(foam.region, PROFILE_STEP)
    F = profile(foam, xs, ys)
    client = world.client
    with contact_threshold(client, 0.001):
        return _pour(foam, world, batch, max_batch_time, wall_limit, rng, xs, ys, F)


def _pour(foam: Foam, world: World, batch: int, max_batch_time: float, wall_limit: float | None,
          rng: np.random.Generator, xs: np.ndarray, ys: np.ndarray, F: np.ndarray) -> float:
    """The batches of :func:`pour_foam` (under its lowered contact breaking threshold)."""
    client = world.client
    mean_r = (foam.radius_min + foam.radius_max) / 2
    cell = (xs[1] - xs[0]) * (ys[1] - ys[0])
    total = int(F.sum() * cell * PACKING / (4 / 3 * np.pi * mean_r ** 3))
    weights = (F / F.sum()).ravel() if F.sum() > 0 else None
    top = max(pb.getAABB(b, physicsClientId=client)[1][2] for b in world.objects) if world.objects else foam.floor
    start, poured = time.perf_counter(), 0
    shapes, radii = {}, []
    while poured < total and (wall_limit is None or time.perf_counter() - start < wall_limit):
        n = min(batch, total - poured)
        cells = rng.choice(F.size, size=n, p=weights)
        x = xs[cells % len(xs)] + rng.uniform(-0.5, 0.5, n) * (xs[1] - xs[0])
        y = ys[cells // len(xs)] + rng.uniform(-0.5, 0.5, n) * (ys[1] - ys[0])
        z = top + 0.01 + rng.uniform(0, 0.05, n)
        r = np.round(rng.uniform(foam.radius_min, foam.radius_max, n), 4)
        for radius in np.unique(r):
            if radius not in shapes:
                shapes[radius] = (pb.createCollisionShape(pb.GEOM_SPHERE, radius=radius, physicsClientId=client),
                                  pb.createVisualShape(pb.GEOM_SPHERE, radius=radius, rgbaColor=foam.color,
                                                       physicsClientId=client))
            col, vis = shapes[radius]
            at = np.c_[x, y, z][r == radius]
            ids = pb.createMultiBody(1e-4, col, vis, batchPositions=at.tolist(), useMaximalCoordinates=1,
                                     physicsClientId=client)
            world.foam_spheres += list(np.atleast_1d(ids))
            radii += [float(radius)] * len(at)
        poured += n
        for _ in range(int(max_batch_time * 240) // 12):
            for _ in range(12):
                pb.stepSimulation(physicsClientId=client)
            speeds = [np.linalg.norm(pb.getBaseVelocity(b, physicsClientId=client)[0]) for b in world.foam_spheres[-n:]]
            if max(speeds) < 0.02 or (wall_limit is not None and time.perf_counter() - start > wall_limit):
                break
    states = [pb.getBasePositionAndOrientation(b, physicsClientId=client)[0] for b in world.foam_spheres]
    foam.spheres = np.c_[np.asarray(states).reshape(-1, 3), radii]
    if poured < total:
        log.info("naive foam: stopped after %.0f s with %d of %d spheres poured", time.perf_counter() - start,
                 poured, total)
    return poured / max(total, 1)
