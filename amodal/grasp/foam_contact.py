"""Foam in a grasp trial (``--foam-physics local``): the heap the hand reaches into pushes back.

Only the foam near the grasp takes part: the stored top-layer spheres within ``window`` (10 cm)
of the grasp point or of the target's footprint. It has two parts.

- **Top-layer spheres** become rigid bodies (their stored size, 30 kg/m^3 expanded polystyrene)
  when a finger or the palm comes within ``margin`` of them, and spheres resting on the target
  are bodies from the start, so they ride on it when it is lifted.
  Until then they are part of the static stand-in. A sphere that does not rest on the scene
  rests on a pedestal (a 2 mm static box, the bead below it, which touches foam spheres only).
  When the hand touches a sphere it sinks: the pedestals no longer hold it, the hand pushes it
  into the bulk, and once it is a diameter below where it lay the bulk absorbs it (it stops
  colliding and sleeps; bodies are never removed, as PyBullet then misnumbers new ones).
- **The bulk** below the top layer (never stored) is a static stand-in whose surface is the top
  of the stored spheres. It resists what moves through it with the quasi-static drag of dry
  grains, hydrostatic-like: pressure ``resistance * rho * g * depth`` (``rho`` the bulk density,
  ``resistance`` a factor of order 10 set by the grains' friction; Brzinski, Mayor and Durian,
  PRL 110, 2013; Kang et al., Nat. Commun. 9, 2018) on the fingertips and the palm going down
  and on the fingers' faces moving sideways; and the foam over the target's buried top weighs on
  it when it is lifted (``uplift`` times that foam's weight, the breakout factor of a shallow
  anchor in sand). The guarded descent feels the bulk's push as it feels contact force.

Contact settings, chosen for cost (``benchmarks/grasp.py``; what they save: docs/EXPERIMENTS.md,
"Defaults set in code"): a contact breaking threshold of 0.5 mm instead of PyBullet's 20 mm (with
20 mm each 5-6 mm sphere keeps contact pairs with all spheres within 2 cm); sphere collision radii 0.3 mm under
the stored ones, so resting neighbours (stored up to touching) make no contact pairs; the AND
collision filter (PyBullet's default OR would let the pedestals touch the hand and the target);
contacts of a sphere as soft as an EPS bead (2 N at 1 mm squeeze); 10 solver iterations instead of
PyBullet's 50 for the whole trial (less time per step). Sleeping does not pay: Bullet
wakes an island of spheres whose bounding boxes overlap, which is the whole layer; the spheres
are made lazily instead, so a trial simulates tens to a few hundred at a time.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet as pb
from scipy import ndimage

from amodal.grasp.kinova import FINGER, PALM, KinovaArm
from datagen.builder import FOAM_DENSITY
from datagen.foam import PACKING
from datagen.physics import contact_threshold
from datagen.scene import Foam
from datagen.settle import BEAD_FRICTION, BEAD_ROLLING, rays, supports

FOAM_PHYSICS = ("off", "local")
GRAVITY = 9.81
SHRINK = 0.0003           # m: collision radius under the stored radius
PEDESTAL_HALF = 0.001     # m: half side of a pedestal box
BEAD_STIFFNESS = 2000.0   # N/m: an EPS bead squeezed 1 mm pushes back about 2 N
BEAD_DAMPING = 10.0
SURFACE_STEP = 0.005      # m: grid of the bulk's surface
SMOOTH_SPEED = 0.01       # m/s: below this the drag grows from zero with the speed
CHECK_EVERY = 2           # steps between making spheres near the hand and absorbing sunk ones
FOAM_GROUP, STAND_GROUP = 8, 16


@dataclass
class FoamContactConfig:
    """How the foam near a grasp is simulated (module docstring); lengths in metres."""

    window: float = 0.10
    margin: float = 0.005
    density: float = FOAM_DENSITY
    resistance: float = 10.0
    uplift: float = 3.0
    contact_threshold: float = 0.0005
    solver_iterations: int = 10


def window_spheres(spheres: np.ndarray, grasp_xy: np.ndarray, footprint: np.ndarray, window: float) -> np.ndarray:
    """Indices of ``spheres`` (N, 4) within ``window`` (horizontally) of the grasp point (2,) or of
    the ``footprint`` box [[x0, y0], [x1, y1]]."""
    xy = spheres[:, :2]
    to_box = np.linalg.norm(np.maximum(np.maximum(footprint[0] - xy, xy - footprint[1]), 0.0), axis=1)
    to_point = np.linalg.norm(xy - grasp_xy, axis=1)
    return np.flatnonzero(np.minimum(to_box, to_point) <= window)


class Surface:
    """The bulk's surface: the highest sphere top per ``SURFACE_STEP`` cell over the spheres'
    extent, gaps between spheres closed (one cell), -inf where no foam lies."""

    def __init__(self, spheres: np.ndarray) -> None:
        self.origin = spheres[:, :2].min(axis=0) - SURFACE_STEP
        cells = np.floor((spheres[:, :2] - self.origin) / SURFACE_STEP).astype(int)
        shape = cells.max(axis=0) + 2
        top = np.full(shape, -np.inf)
        np.maximum.at(top, (cells[:, 0], cells[:, 1]), spheres[:, 2] + spheres[:, 3])
        self.top = ndimage.grey_dilation(top, size=3)

    def at(self, xy: np.ndarray) -> np.ndarray:
        """Surface height (m) at points (N, 2); -inf off the foam."""
        cells = np.floor((np.atleast_2d(xy) - self.origin) / SURFACE_STEP).astype(int)
        inside = ((cells >= 0) & (cells < self.top.shape)).all(axis=1)
        out = np.full(len(cells), -np.inf)
        out[inside] = self.top[cells[inside, 0], cells[inside, 1]]
        return out


def _drag(force: np.ndarray, velocity: np.ndarray) -> np.ndarray:
    """``force`` (3,) magnitudes per axis against ``velocity`` (3,), faded in below SMOOTH_SPEED."""
    return -force * np.asarray(velocity) / max(float(np.linalg.norm(velocity)), SMOOTH_SPEED)


class LocalFoam:
    """The foam near one grasp in the trial's client, for the ``with`` block the trial runs in
    (which holds its contact settings): call :meth:`step` after every simulation step;
    :meth:`hand_force` is the bulk's push on the hand now; :meth:`record` the trial's figures."""

    def __init__(self, arm: KinovaArm, target: int, foam: Foam, grasp_xy: np.ndarray,
                 config: FoamContactConfig | None = None) -> None:
        self.config = config = config or FoamContactConfig()
        self.arm, self.target, self.client = arm, target, arm.client
        self._threshold = contact_threshold(self.client, config.contact_threshold)
        lo, hi = (np.array(v) for v in pb.getAABB(target, physicsClientId=self.client))
        chosen = window_spheres(foam.spheres, np.asarray(grasp_xy)[:2], np.stack([lo[:2], hi[:2]]), config.window)
        self.spheres = foam.spheres[chosen]
        self.rho = config.density * PACKING
        self.surface = Surface(self.spheres) if len(self.spheres) else None
        self.support = self._supports()
        self.buried = self._buried_top(lo, hi)
        self.start = np.array(pb.getBasePositionAndOrientation(target, physicsClientId=self.client)[0])
        self.body = np.full(len(self.spheres), -1, dtype=np.int64)
        self.waiting = np.arange(len(self.spheres))
        self.index: dict[int, int] = {}
        self.pedestal: dict[int, int] = {}
        self.sunk: set[int] = set()
        self.shapes: dict[float, int] = {}
        self.pedestal_shape = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=[PEDESTAL_HALF] * 3,
                                                      physicsClientId=self.client)
        self.links = [arm.tool_link] + list(arm.fingers)
        self.steps, self.absorbed = 0, 0
        self.push = 0.0
        self.peak_push, self.peak_load = 0.0, 0.0

    def __enter__(self) -> LocalFoam:
        """Set the trial's contact settings and make the spheres resting on the target."""
        self._threshold.__enter__()
        pb.setPhysicsEngineParameter(collisionFilterMode=0, numSolverIterations=self.config.solver_iterations,
                                     physicsClientId=self.client)
        self._make(np.flatnonzero(self.support == self.target))
        return self

    def __exit__(self, *exc) -> None:
        """Put PyBullet's contact breaking threshold back: it is one for the whole process."""
        self._threshold.__exit__(*exc)

    def _supports(self) -> np.ndarray:
        """Body each sphere rests on (within 1 mm below it), -1 for the bulk."""
        return supports(self.client, self.spheres) if len(self.spheres) else np.zeros(0, dtype=np.int64)

    def _buried_top(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """Depth (m) of foam over the target's top, per SURFACE_STEP cell of its footprint."""
        if self.surface is None:
            return np.zeros(0)
        xs = np.arange(lo[0] + SURFACE_STEP / 2, hi[0], SURFACE_STEP)
        ys = np.arange(lo[1] + SURFACE_STEP / 2, hi[1], SURFACE_STEP)
        X, Y = np.meshgrid(xs, ys)
        xy = np.c_[X.ravel(), Y.ravel()]
        above = np.c_[xy, np.full(len(xy), hi[2] + 0.01)]
        hits = rays(self.client, above, np.c_[xy, np.full(len(xy), lo[2] - 0.01)])
        on = np.array([h[0] == self.target for h in hits], dtype=bool)
        if not on.any():
            return np.zeros(0)
        tops = np.array([h[3][2] for h in hits])[on]
        return np.clip(self.surface.at(xy[on]) - tops, 0.0, None)

    def _make(self, chosen: np.ndarray) -> None:
        """Make bodies of the spheres ``chosen`` (indices), with pedestals where they rest on the bulk."""
        if not len(chosen):
            return
        self.waiting = np.setdiff1d(self.waiting, chosen, assume_unique=True)
        client, s = self.client, self.spheres
        radii = np.round(s[chosen, 3], 4)
        for r in np.unique(radii):
            part = chosen[radii == r]
            if r not in self.shapes:
                self.shapes[r] = pb.createCollisionShape(pb.GEOM_SPHERE, radius=float(r) - SHRINK,
                                                         physicsClientId=client)
            at = s[part, :3] - [0.0, 0.0, SHRINK]
            mass = self.config.density * 4 / 3 * np.pi * r ** 3
            self.body[part] = np.atleast_1d(pb.createMultiBody(mass, self.shapes[r], -1, batchPositions=at.tolist(),
                                                               useMaximalCoordinates=1, physicsClientId=client))
        for k in chosen:
            body = int(self.body[k])
            self.index[body] = int(k)
            pb.setCollisionFilterGroupMask(body, -1, FOAM_GROUP, -1, physicsClientId=client)
            pb.changeDynamics(body, -1, lateralFriction=BEAD_FRICTION, rollingFriction=BEAD_ROLLING,
                              spinningFriction=BEAD_ROLLING, restitution=0.0, contactStiffness=BEAD_STIFFNESS,
                              contactDamping=BEAD_DAMPING, physicsClientId=client)
        held = chosen[self.support[chosen] < 0]
        if len(held):
            at = s[held, :3] - np.c_[np.zeros((len(held), 2)), s[held, 3] + PEDESTAL_HALF]
            pedestals = np.atleast_1d(pb.createMultiBody(0, self.pedestal_shape, -1, batchPositions=at.tolist(),
                                                         useMaximalCoordinates=1, physicsClientId=client))
            for k, pedestal in zip(held, pedestals):
                pb.setCollisionFilterGroupMask(int(pedestal), -1, STAND_GROUP, FOAM_GROUP, physicsClientId=client)
                self.pedestal[int(self.body[k])] = int(pedestal)

    def _near(self) -> np.ndarray:
        """Spheres not yet bodies within ``margin`` of the palm or a finger."""
        boxes = np.array([pb.getAABB(self.arm.body, link, physicsClientId=self.client) for link in self.links])
        boxes += [[-self.config.margin], [self.config.margin]]
        waiting = self.waiting[((self.spheres[self.waiting, :3] >= boxes[:, 0].min(axis=0)) &
                                (self.spheres[self.waiting, :3] <= boxes[:, 1].max(axis=0))).all(axis=1)]
        centres = self.spheres[waiting, :3]
        near = ((centres[None] >= boxes[:, None, 0]) & (centres[None] <= boxes[:, None, 1])).all(axis=2).any(axis=0)
        return waiting[near]

    def _target_position(self) -> np.ndarray:
        """(3,) the target's base position now."""
        return np.array(pb.getBasePositionAndOrientation(self.target, physicsClientId=self.client)[0])

    def _sink(self) -> None:
        """Spheres the hand touches stop colliding with the pedestals."""
        for contact in pb.getContactPoints(bodyA=self.arm.body, physicsClientId=self.client):
            if self.pedestal.pop(contact[2], None) is not None:
                pb.setCollisionFilterGroupMask(contact[2], -1, FOAM_GROUP, ~STAND_GROUP, physicsClientId=self.client)
                self.sunk.add(contact[2])

    def _absorb(self) -> None:
        """Sunk spheres a diameter below where they lay leave the simulation (the bulk took them)."""
        for body in list(self.sunk):
            k = self.index[body]
            z = pb.getBasePositionAndOrientation(body, physicsClientId=self.client)[0][2]
            if z < self.spheres[k, 2] - 2 * self.spheres[k, 3]:
                pb.setCollisionFilterGroupMask(body, -1, 0, 0, physicsClientId=self.client)
                pb.changeDynamics(body, -1, activationState=pb.ACTIVATION_STATE_SLEEP, physicsClientId=self.client)
                self.sunk.discard(body)
                self.absorbed += 1

    def _hand_drag(self) -> float:
        """Apply the bulk's drag on the palm and the fingers for the next step; its size (N)."""
        _, thickness, width, _ = FINGER
        boxes = np.array([pb.getAABB(self.arm.body, link, physicsClientId=self.client) for link in self.links])
        depths = self.surface.at((boxes[:, 0, :2] + boxes[:, 1, :2]) / 2) - boxes[:, 0, 2]
        total = 0.0
        for link, depth in zip(self.links, depths):
            if depth <= 0:
                continue
            state = pb.getLinkState(self.arm.body, link, computeLinkVelocity=1, physicsClientId=self.client)
            velocity = np.asarray(state[6])
            pressure = self.config.resistance * self.rho * GRAVITY
            if link == self.arm.tool_link:
                force = np.array([0.0, 0.0, pressure * depth * np.pi * PALM[0] ** 2 * (velocity[2] < 0)])
            else:
                side = pressure * depth ** 2 / 2 * width
                force = np.array([side, side, pressure * depth * thickness * width * (velocity[2] < 0)])
            push = _drag(force, velocity)
            pb.applyExternalForce(self.arm.body, link, push.tolist(), state[0], pb.WORLD_FRAME,
                                  physicsClientId=self.client)
            total += float(np.linalg.norm(push))
        return total

    def _target_load(self) -> float:
        """Apply the weight of the foam over the target as it rises (for the next step); its size (N)."""
        if not len(self.buried):
            return 0.0
        rise = max(0.0, float(self._target_position()[2] - self.start[2]))
        volume = float(np.clip(self.buried - rise, 0.0, None).sum()) * SURFACE_STEP ** 2
        velocity = np.asarray(pb.getBaseVelocity(self.target, physicsClientId=self.client)[0])
        if volume <= 0 or velocity[2] <= 0:
            return 0.0
        load = _drag(np.array([0.0, 0.0, self.config.uplift * self.rho * GRAVITY * volume]), velocity)
        pb.applyExternalForce(self.target, -1, load.tolist(), self._target_position().tolist(), pb.WORLD_FRAME,
                              physicsClientId=self.client)
        return float(np.linalg.norm(load))

    def step(self) -> None:
        """After a simulation step: sink touched spheres, make spheres near the hand, absorb sunk
        ones, and set the bulk's forces for the next step."""
        if self.surface is None:
            return
        self.steps += 1
        self._sink()
        if self.steps % CHECK_EVERY == 0:
            self._make(self._near())
            self._absorb()
        self.push = self._hand_drag()
        self.peak_push = max(self.peak_push, self.push)
        self.peak_load = max(self.peak_load, self._target_load())

    def hand_force(self) -> float:
        """The bulk's push on the hand at the last step (N), felt by the guarded descent."""
        return self.push

    def record(self) -> dict:
        """The trial's foam figures: spheres in the window, made bodies, sunk into the bulk, peak
        bulk push on the hand and peak load on the target (N)."""
        return {"spheres": int(len(self.spheres)), "bodies": int((self.body >= 0).sum()),
                "sunk": int(len(self.sunk) + self.absorbed), "peak_hand_push": round(self.peak_push, 4),
                "peak_target_load": round(self.peak_load, 4)}
