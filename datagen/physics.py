"""Dropping objects: stack them without overlap over the drop area, simulate until every object
is at rest, then read the poses and leave the world exactly at them.

"At rest" means every object's linear speed is below ``linear_tol`` (m/s) and angular speed
below ``angular_tol`` (rad/s) at a check (every ``check_every`` steps); ``max_time`` (simulated
seconds) caps scenes that never settle (an object rolling away). Deterministic: PyBullet
steps a fresh client identically for identical inputs.
"""
from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np
import pybullet as pb

from datagen.builder import World
from datagen.scene import SceneObject

DEFAULT_CONTACT_THRESHOLD = 0.02  # m: PyBullet's contact breaking threshold


@contextmanager
def contact_threshold(client: int, threshold: float) -> Iterator[None]:
    """PyBullet's contact breaking threshold set to ``threshold`` (m) for the block, then back to the
    default: it is one value for the whole process (Bullet's ``gContactBreakingThreshold``), kept
    after ``client`` disconnects, so left changed it would change every later simulation (the next
    scene's drop)."""
    pb.setPhysicsEngineParameter(contactBreakingThreshold=threshold, physicsClientId=client)
    try:
        yield
    finally:
        pb.setPhysicsEngineParameter(contactBreakingThreshold=DEFAULT_CONTACT_THRESHOLD, physicsClientId=client)


@dataclass
class SettleConfig:
    """Time step (s), rest thresholds and time cap of a drop."""

    time_step: float = 1 / 240
    linear_tol: float = 0.01
    angular_tol: float = 0.1
    max_time: float = 3.0
    check_every: int = 12


def at_rest(world: World, cfg: SettleConfig) -> bool:
    """Whether every object moves slower than the rest thresholds."""
    for body in world.objects:
        lin, ang = pb.getBaseVelocity(body, physicsClientId=world.client)
        if np.linalg.norm(lin) > cfg.linear_tol or np.linalg.norm(ang) > cfg.angular_tol:
            return False
    return True


def stack(world: World, objects: list[SceneObject], gap: float = 0.005) -> None:
    """Raise each object (in order) just above the floor or above the objects placed before it
    whose footprints it overlaps, so that none starts inside another."""
    client = world.client
    placed: list[np.ndarray] = []
    for obj, body in zip(objects, world.objects):
        lo, hi = (np.array(v) for v in pb.getAABB(body, physicsClientId=client))
        under = [box[1, 2] for box in placed if (box[0, :2] < hi[:2]).all() and (lo[:2] < box[1, :2]).all()]
        lift = max([obj.position[2]] + under) + gap - lo[2]
        pos, orn = pb.getBasePositionAndOrientation(body, physicsClientId=client)
        pb.resetBasePositionAndOrientation(body, [pos[0], pos[1], pos[2] + lift], orn, physicsClientId=client)
        placed.append(np.stack([lo, hi]) + [[0, 0, lift], [0, 0, lift]])


def drop(world: World, objects: list[SceneObject], cfg: SettleConfig | None = None) -> float:
    """Stack, then settle; returns the simulated time in seconds."""
    stack(world, objects)
    return settle(world, objects, cfg)


def settle(world: World, objects: list[SceneObject], cfg: SettleConfig | None = None) -> float:
    """Simulate until rest (or the cap), write the final poses into ``objects`` and reset the
    bodies to exactly those poses (so a rebuilt world matches bit for bit); returns the
    simulated time in seconds."""
    cfg = cfg or SettleConfig()
    client = world.client
    pb.setPhysicsEngineParameter(fixedTimeStep=cfg.time_step, physicsClientId=client)
    steps = 0
    max_steps = int(round(cfg.max_time / cfg.time_step))
    while steps < max_steps:
        for _ in range(cfg.check_every):
            pb.stepSimulation(physicsClientId=client)
        steps += cfg.check_every
        if at_rest(world, cfg):
            break
    for obj, body in zip(objects, world.objects):
        pos, orn = pb.getBasePositionAndOrientation(body, physicsClientId=client)
        obj.position, obj.orientation = list(pos), list(orn)
        pb.resetBasePositionAndOrientation(body, pos, orn, physicsClientId=client)
        pb.resetBaseVelocity(body, [0, 0, 0], [0, 0, 0], physicsClientId=client)
    return steps * cfg.time_step
