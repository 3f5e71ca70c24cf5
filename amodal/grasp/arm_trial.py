"""One top-grasp trial with the Kinova arm in a built PyBullet world, judged from true poses.

Sequence: plan every joint waypoint with IK first (pre-grasp ``pregrasp_height`` above the seen
surface, then a vertical line down until the fingertips are ``floor_clearance`` above the
support); if any waypoint is out of reach, the trial fails as ``unreachable`` without
moving. Otherwise the arm is put at the pre-grasp pose (free-space transfer is not simulated:
nothing is in the way above the scene) with the fingers opened ``opening_margin`` wider than
the mask is across, the world settles, and the hand descends until the support is near or the
hand is stopped: a guarded move, ended by a force above ``stop_force`` on the hand (the top of an
object under the palm, a fingertip on its rim or on a bin wall, or the foam's push: with
``foam`` given, a :class:`amodal.grasp.foam_contact.LocalFoam`, the foam near the grasp takes part in
the physics; without it the hand passes through the foam). Then the fingers close, the hand goes
back up the same line by ``lift`` and holds.

Held: at the end of the hold an object is ``held_fraction * lift`` or more above where it
started and at least one finger touches it. The trial's result says whether the target is held,
and which of the ``others`` (the scene's other objects) are (the hand took another object than
the one aimed at, or two at once). The gripper centre at closure is recorded in the target's
frame, so that it can be scored on the target's full mask as it lay before the grasp. Lengths
in metres, times in simulated seconds.
"""
from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pybullet as pb

from amodal.grasp.foam_contact import LocalFoam
from amodal.grasp.kinova import FINGER_LIMITS, FINGERTIP_REACH, READY, KinovaArm, finger_opening
from amodal.grasp.points import GraspPose
from datagen.scene import pose_matrix


@dataclass
class GraspConfig:
    """Motion parameters of a trial (see the module docstring)."""

    pregrasp_height: float = 0.15
    opening_margin: float = 0.04
    floor_clearance: float = 0.004
    stop_force: float = 3.0
    lift: float = 0.10
    speed: float = 0.2
    waypoint_spacing: float = 0.01
    settle_time: float = 0.2
    close_time: float = 0.6
    hold_time: float = 0.5
    held_fraction: float = 0.5
    time_step: float = 1 / 240


@dataclass
class TrialResult:
    """``held`` or not, and why (``reason`` is empty when held); ``grasp_in_object`` (3,) the
    gripper centre at closure in the target's frame; ``rise`` how far the target ended up;
    ``lifted`` the bodies of the other objects held at the end, the most risen first."""

    held: bool
    reason: str
    grasp_in_object: np.ndarray | None = None
    rise: float = 0.0
    lifted: tuple[int, ...] = ()


def body_pose(arm: KinovaArm, body: int) -> np.ndarray:
    """4x4 world pose of ``body`` (its base frame) in the arm's client now."""
    return pose_matrix(*pb.getBasePositionAndOrientation(body, physicsClientId=arm.client))


@dataclass
class Plan:
    """Joint angles (6,) of the pre-grasp pose and of each waypoint of the line down."""

    pregrasp: np.ndarray
    descent: list[np.ndarray]


def _line(start: np.ndarray, end: np.ndarray, spacing: float) -> list[np.ndarray]:
    n = max(1, int(np.ceil(np.linalg.norm(end - start) / spacing)))
    return [start + (end - start) * k / n for k in range(1, n + 1)]


def _solve(arm: KinovaArm, rotation: np.ndarray, positions: list[np.ndarray]) -> tuple[list | None, str]:
    """IK of every waypoint, each seeded by the one before: (joint angles, "") or (None, why the
    first unreachable one fails)."""
    seed, solved = np.asarray(READY), []
    for position in positions:
        target = np.eye(4)
        target[:3, :3], target[:3, 3] = rotation, position
        q, dp, da = arm.solve(target, seed)
        if not arm.reachable(dp, da):
            return None, (f"unreachable: IK misses the pose at ({position[0]:.3f}, {position[1]:.3f}, "
                          f"{position[2]:.3f}) m by {dp * 1000:.1f} mm / {np.degrees(da):.1f} deg")
        solved.append(q)
        seed = q
    return solved, ""


def opening(grasp: GraspPose, config: GraspConfig) -> float:
    """Finger joint value of the open hand: ``opening_margin`` wider than the mask is across."""
    return finger_opening(grasp.width + config.opening_margin)


def plan(arm: KinovaArm, grasp: GraspPose, floor: float, config: GraspConfig) -> tuple[Plan | None, str]:
    """The waypoints for the first reachable of the two symmetric gripper yaws, or
    ``(None, reason)`` when neither is reachable."""
    top = grasp.point_world + [0.0, 0.0, config.pregrasp_height]
    bottom = np.r_[grasp.point_world[:2], floor + config.floor_clearance + FINGERTIP_REACH]
    positions = [top] + _line(top, bottom, config.waypoint_spacing)
    reasons = []
    for flip in (1.0, -1.0):
        solved, reason = _solve(arm, grasp.rotation * [flip, flip, 1.0], positions)
        if solved is not None:
            return Plan(solved[0], solved[1:]), ""
        reasons.append(reason)
    return None, reasons[0]


def hand_force(arm: KinovaArm) -> float:
    """Total normal force (N) on the hand (palm and fingers) from the scene."""
    contacts = pb.getContactPoints(bodyA=arm.body, physicsClientId=arm.client)
    return sum(c[9] for c in contacts if c[3] >= arm.tool_link)


def descend(arm: KinovaArm, waypoints: list[np.ndarray], steps_per_waypoint: int, stop_force: float,
            step: Callable[[], None], push: Callable[[], float] = lambda: 0.0) -> int:
    """Follow ``waypoints`` until the hand is stopped (then hold still); how many were commanded.
    ``step`` advances the simulation by one time step; ``push`` is a force on the hand (N) that
    is not a contact (the foam's bulk)."""
    for k, q in enumerate(waypoints):
        arm.command(q)
        for _ in range(steps_per_waypoint):
            step()
            if hand_force(arm) + push() > stop_force:
                arm.command(arm.joint_angles())
                return k + 1
    return len(waypoints)


def held_others(arm: KinovaArm, starts: dict[int, float], needed: float) -> tuple[int, ...]:
    """The bodies of ``starts`` (body -> its height before the grasp) now ``needed`` or more above
    it and touched by a finger, the most risen first."""
    rises = {body: float(body_pose(arm, body)[2, 3]) - start for body, start in starts.items()}
    held = [body for body, rise in rises.items() if rise >= needed and arm.touching(body)]
    return tuple(sorted(held, key=lambda body: -rises[body]))


def run_trial(arm: KinovaArm, target: int, grasp: GraspPose, floor: float, config: GraspConfig | None = None,
              observer: Callable[[], None] | None = None, foam: LocalFoam | None = None,
              others: tuple[int, ...] = ()) -> TrialResult:
    """Grasp body ``target`` at ``grasp`` (module docstring); ``floor`` = height of the support;
    ``observer`` is called after every simulation step (to record frames), after ``foam``;
    ``others``: the bodies of the scene's other objects, checked for being held at the end."""
    config = config or GraspConfig()
    client = arm.client
    motion, reason = plan(arm, grasp, floor, config)
    if motion is None:
        return TrialResult(False, reason)
    pb.setPhysicsEngineParameter(fixedTimeStep=config.time_step, physicsClientId=client)
    per_waypoint = max(1, int(round(config.waypoint_spacing / config.speed / config.time_step)))

    def step() -> None:
        pb.stepSimulation(physicsClientId=client)
        if foam is not None:
            foam.step()
        if observer is not None:
            observer()

    def wait(seconds: float) -> None:
        for _ in range(max(1, int(round(seconds / config.time_step)))):
            step()

    def height() -> float:
        return float(body_pose(arm, target)[2, 3])

    arm.teleport(motion.pregrasp, opening(grasp, config))
    wait(config.settle_time)
    start = height()
    starts = {body: float(body_pose(arm, body)[2, 3]) for body in others}
    reached = descend(arm, motion.descent, per_waypoint, config.stop_force, step,
                      foam.hand_force if foam is not None else lambda: 0.0)
    wait(config.settle_time)
    arm.command_fingers(FINGER_LIMITS[1])
    wait(config.close_time)
    grasp_in_object = (np.linalg.inv(body_pose(arm, target)) @ arm.tool_pose()[:, 3])[:3]
    way_up = ([motion.pregrasp] + motion.descent[:reached - 1])[::-1]
    best_rise = 0.0
    for q in way_up[:int(round(config.lift / config.waypoint_spacing))]:
        arm.command(q)
        for _ in range(per_waypoint):
            step()
        best_rise = max(best_rise, height() - start)
    wait(config.hold_time)
    rise = height() - start
    needed = config.held_fraction * config.lift
    lifted = held_others(arm, starts, needed)
    if rise >= needed and arm.touching(target):
        return TrialResult(True, "", grasp_in_object, rise, lifted)
    if best_rise >= needed:
        return TrialResult(False, "dropped during the lift or hold", grasp_in_object, rise, lifted)
    return TrialResult(False, "missed: the object was not lifted", grasp_in_object, rise, lifted)
