"""A Kinova Gen2 (Jaco2) 6-DoF curved-wrist arm with a three-finger KG-3 gripper (j2n6s300),
built in code from Kinova's published DH parameters, for PyBullet.

Kinematics: classic Denavit-Hartenberg rows ``T_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)`` with
``theta_i = sign_i * q_i + offset_i`` (Kinova, "DH parameters of Jaco2 6DOF curved wrist"):
D1 = 0.2755, D2 = 0.41, D3 = 0.2073, D4 = D5 = 0.0741, D6 = 0.16, e2 = 0.0098 m, and a wrist
bent by 2 * aa = 60 degrees per wrist joint (aa = 30 degrees for Jaco2; 55 degrees, aa = 27.5,
is the first-generation Jaco's). Frame 0 is the base (z up), frame 6 the tool: origin at the
gripper centre ("end effector", D6 beyond the last wrist actuator), +z the approach direction.
The PyBullet model is built from these rows, so its link frames equal the DH frames. Inverse
kinematics is damped least squares on the DH chain (geometric Jacobian), seeded by the previous
waypoint: PyBullet's ``calculateInverseKinematics`` converged on only about a third of the
reachable top-grasp poses tried, this solver on all of them within the arm's reach.

Geometry is simple: cylinders along each link, a cylindrical palm and three box fingers (a
thumb on the tool's +x side facing two fingers on its -x side, so the hand closes along tool x).
The fingers slide (one prismatic joint each, value = distance of the finger's inner face from
the tool axis, 0 = closed) instead of curling: their pads stay parallel to the approach, as the
KG-3's underactuated distal phalanges keep them when pinching, and the thumb pushes with the
force of the two fingers together, so a pinch does not shove the object sideways. Only the
wrist and the hand collide with the scene (the upper arm reaches over bin walls), and the arm
never collides with itself. The URDF is written once to ``<cache>/kinova/<sha>.urdf`` (atomically).
"""
from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pybullet as pb

from datagen.scene import pose_matrix
from manifests import atomic

D1, D2, D3, D4, D5, D6, E2 = 0.2755, 0.41, 0.2073, 0.0741, 0.0741, 0.16, 0.0098
WRIST_HALF_ANGLE = math.radians(30.0)
JOINTS = 6
LINK_RADII = (0.045, 0.045, 0.04, 0.035, 0.035, 0.035)
LINK_MASSES = (0.75, 1.0, 0.6, 0.4, 0.4, 0.6)
COLLIDING_LINKS = (5, 6)          # links (1-based) of the wrist and hand that touch the scene
PALM = (0.04, -0.16, -0.075)      # radius, z from, z to (tool frame, metres)
FINGER = (0.0125, 0.012, 0.022, 0.095)  # y offset of the pair, thickness, width, length (m)
FINGER_LIMITS = (0.085, 0.0)      # inner face from the tool axis (m): open .. closed
FINGER_MASS = 0.03
FINGERTIP_REACH = PALM[2] + FINGER[3]  # how far the fingertips reach beyond the gripper centre


@dataclass(frozen=True)
class DHRow:
    """One classic DH row; ``theta = sign * q + offset``."""

    alpha: float
    a: float
    d: float
    offset: float = 0.0
    sign: float = 1.0


def jaco2_curved_wrist() -> tuple[DHRow, ...]:
    """The six DH rows of the j2n6s300 arm (module docstring)."""
    ratio = math.sin(WRIST_HALF_ANGLE) / math.sin(2 * WRIST_HALF_ANGLE)
    d4b = D3 + ratio * D4
    d5b = ratio * (D4 + D5)
    d6b = ratio * D5 + D6
    wrist = 2 * WRIST_HALF_ANGLE
    return (DHRow(math.pi / 2, 0.0, D1, sign=-1.0),
            DHRow(math.pi, D2, 0.0, offset=-math.pi / 2),
            DHRow(math.pi / 2, 0.0, -E2, offset=math.pi / 2),
            DHRow(wrist, 0.0, -d4b),
            DHRow(wrist, 0.0, -d5b, offset=-math.pi),
            DHRow(math.pi, 0.0, -d6b, offset=math.pi / 2))


def rot_z(angle: float) -> np.ndarray:
    """4x4 rotation about z."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]], dtype=np.float64)


def fixed_part(row: DHRow) -> np.ndarray:
    """4x4 ``Tz(d) Tx(a) Rx(alpha)``: the part of a DH row after the joint rotation."""
    c, s = math.cos(row.alpha), math.sin(row.alpha)
    return np.array([[1, 0, 0, row.a], [0, c, -s, 0], [0, s, c, row.d], [0, 0, 0, 1]], dtype=np.float64)


def chain(q, rows: tuple[DHRow, ...]) -> list[np.ndarray]:
    """4x4 base-frame poses of DH frames 0..6 for joint angles ``q``."""
    frames = [np.eye(4)]
    for row, angle in zip(rows, q):
        frames.append(frames[-1] @ rot_z(row.sign * angle + row.offset) @ fixed_part(row))
    return frames


def forward_kinematics(q, rows: tuple[DHRow, ...] | None = None) -> np.ndarray:
    """4x4 pose of the tool frame in the base frame for joint angles ``q`` (6,) radians."""
    return chain(q, rows or jaco2_curved_wrist())[-1]


def rotation_error(current: np.ndarray, target: np.ndarray) -> np.ndarray:
    """(3,) rotation vector (axis * angle, base frame) turning 3x3 ``current`` into ``target``."""
    r = target @ current.T
    angle = math.acos(max(-1.0, min(1.0, (np.trace(r) - 1) / 2)))
    vee = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    if angle < 1e-9:
        return vee / 2
    if math.pi - angle < 1e-6:
        axis = np.sqrt(np.maximum((np.diag(r) + 1) / 2, 0.0))
        return axis * angle
    return vee * angle / (2 * math.sin(angle))


def solve_ik(target: np.ndarray, seed, rows: tuple[DHRow, ...] | None = None, *, iterations: int = 100,
             damping: float = 0.002, tolerance: float = 1e-5) -> np.ndarray:
    """Joint angles (6,) putting the tool at the 4x4 base-frame pose ``target``, by damped least
    squares on the DH chain (geometric Jacobian) from ``seed``; check the result's error."""
    rows = rows or jaco2_curved_wrist()
    q = np.asarray(seed, dtype=np.float64).copy()
    for _ in range(iterations):
        frames = chain(q, rows)
        tool = frames[-1]
        error = np.r_[target[:3, 3] - tool[:3, 3], rotation_error(tool[:3, :3], target[:3, :3])]
        if np.linalg.norm(error) < tolerance:
            break
        jac = np.zeros((6, JOINTS))
        for i, (row, frame) in enumerate(zip(rows, frames[:-1])):
            axis = row.sign * frame[:3, 2]
            jac[:3, i] = np.cross(axis, tool[:3, 3] - frame[:3, 3])
            jac[3:, i] = axis
        step = jac.T @ np.linalg.solve(jac @ jac.T + damping ** 2 * np.eye(6), error)
        q += step / max(1.0, np.abs(step).max() / 0.5)
    return q


def _rpy(m: np.ndarray) -> tuple[float, float, float]:
    """URDF roll-pitch-yaw (fixed-axis x, y, z) of a rotation matrix."""
    pitch = math.asin(max(-1.0, min(1.0, -m[2, 0])))
    if abs(math.cos(pitch)) < 1e-9:
        return math.atan2(-m[1, 2], m[1, 1]), pitch, 0.0
    return math.atan2(m[2, 1], m[2, 2]), pitch, math.atan2(m[1, 0], m[0, 0])


def _origin(m: np.ndarray) -> str:
    xyz = " ".join(f"{v:.6f}" for v in m[:3, 3])
    rpy = " ".join(f"{v:.9f}" for v in _rpy(m[:3, :3]))
    return f'<origin xyz="{xyz}" rpy="{rpy}"/>'


def _along(start: np.ndarray, end: np.ndarray) -> np.ndarray:
    """4x4 frame at the midpoint of a segment whose z axis points along it."""
    d = end - start
    m = np.eye(4)
    m[:3, 3] = (start + end) / 2
    z = d / np.linalg.norm(d)
    x = np.cross([0.0, 1.0, 0.0] if abs(z[1]) < 0.9 else [1.0, 0.0, 0.0], z)
    x /= np.linalg.norm(x)
    m[:3, :3] = np.stack([x, np.cross(z, x), z], axis=1)
    return m


def _shape(frame: np.ndarray, geometry: str, rgba: str, collide: bool) -> str:
    visual = f'<visual>{_origin(frame)}<geometry>{geometry}</geometry><material name="m{rgba}">' \
             f'<color rgba="{rgba}"/></material></visual>'
    return visual + (f"<collision>{_origin(frame)}<geometry>{geometry}</geometry></collision>" if collide else "")


def _inertial(mass: float) -> str:
    """A small, round inertia (the arm is position-controlled; its exact inertia does not matter)."""
    i = 0.4 * mass * 0.04 ** 2
    return (f'<inertial><mass value="{mass}"/>'
            f'<inertia ixx="{i}" iyy="{i}" izz="{i}" ixy="0" ixz="0" iyz="0"/></inertial>')


def finger_bases() -> list[tuple[float, float]]:
    """(y of the finger in the tool frame, side: +1 for the thumb on +x, -1 for the fingers)."""
    y = FINGER[0] + FINGER[2] / 2
    return [(0.0, 1.0), (y, -1.0), (-y, -1.0)]


def finger_opening(aperture: float) -> float:
    """Finger joint value that leaves ``aperture`` metres between thumb and fingers (clipped)."""
    return max(FINGER_LIMITS[1], min(FINGER_LIMITS[0], aperture / 2))


def urdf_text() -> str:
    """The arm's URDF (see the module docstring)."""
    rows = jaco2_curved_wrist()
    grey, dark = "0.25 0.25 0.28 1", "0.1 0.1 0.1 1"
    pedestal = _shape(_along(np.zeros(3), np.array([0.0, 0.0, 0.12])), '<cylinder radius="0.05" length="0.12"/>',
                      grey, False)
    parts = ['<?xml version="1.0"?>\n<robot name="j2n6s300">', f'<link name="base">{_inertial(1.0)}{pedestal}</link>']
    parent, before = "base", np.eye(4)
    for i, row in enumerate(rows, start=1):
        end = fixed_part(row)[:3, 3]
        if i == JOINTS:  # the last link stops where the palm begins, D6 before the gripper centre
            end = end * (1 - D6 / np.linalg.norm(end))
        radius = LINK_RADII[i - 1]
        shapes = _shape(_along(np.array([0, 0, -radius]), np.array([0, 0, radius])),
                        f'<cylinder radius="{radius}" length="{2 * radius}"/>', grey, i in COLLIDING_LINKS)
        if np.linalg.norm(end) > 1e-6:
            shapes += _shape(_along(np.zeros(3), end), f'<cylinder radius="{radius * 0.8}" '
                             f'length="{np.linalg.norm(end):.6f}"/>', grey, i in COLLIDING_LINKS)
        parts.append(f'<link name="link{i}">{_inertial(LINK_MASSES[i - 1])}{shapes}</link>')
        parts.append(f'<joint name="joint{i}" type="revolute"><parent link="{parent}"/><child link="link{i}"/>'
                     f'{_origin(before @ rot_z(row.offset))}<axis xyz="0 0 {row.sign:g}"/>'
                     f'<limit lower="{-2 * math.pi}" upper="{2 * math.pi}" effort="40" velocity="1.5"/></joint>')
        parent, before = f"link{i}", fixed_part(row)
    length = PALM[2] - PALM[1]
    palm = _shape(_along(np.array([0, 0, PALM[1]]), np.array([0, 0, PALM[2]])),
                  f'<cylinder radius="{PALM[0]}" length="{length}"/>', dark, True)
    parts.append(f'<link name="tool">{_inertial(0.5)}{palm}</link>')
    parts.append(f'<joint name="tool_fixed" type="fixed"><parent link="link6"/><child link="tool"/>'
                 f'{_origin(before)}</joint>')
    _, thickness, width, length = FINGER
    box = f'<box size="{thickness} {width} {length}"/>'
    for k, (y, side) in enumerate(finger_bases()):
        centre = np.eye(4)
        centre[:3, 3] = [side * thickness / 2, 0.0, length / 2]
        mount = np.eye(4)
        mount[:3, 3] = [0.0, y, PALM[2]]
        parts.append(f'<link name="finger{k}">{_inertial(FINGER_MASS)}{_shape(centre, box, dark, True)}</link>')
        parts.append(f'<joint name="finger{k}" type="prismatic"><parent link="tool"/><child link="finger{k}"/>'
                     f'{_origin(mount)}<axis xyz="{side:g} 0 0"/><limit lower="{FINGER_LIMITS[1]}" '
                     f'upper="{FINGER_LIMITS[0]}" effort="40" velocity="0.2"/></joint>')
    parts.append("</robot>\n")
    return "\n".join(parts)


def urdf_file(cache_dir: str | Path) -> Path:
    """The URDF written once under ``cache_dir/kinova`` (named by its content's sha256)."""
    text = urdf_text()
    path = Path(cache_dir) / "kinova" / f"j2n6s300_{hashlib.sha256(text.encode()).hexdigest()[:16]}.urdf"
    if not path.exists():
        atomic.write_bytes(path, text.encode())
    return path


@dataclass
class ArmConfig:
    """Where the arm stands and how strong it is: ``mount`` (3,) world position of the base
    (beside the workspace), ``mount_yaw`` rad; joint torque limits (N m) of the arm, force (N)
    of each of the two fingers (the thumb has twice that); IK acceptance tolerances (m, rad)."""

    mount: tuple[float, float, float] = (-0.42, 0.0, 0.0)
    mount_yaw: float = 0.0
    joint_forces: tuple[float, ...] = (80.0, 80.0, 80.0, 30.0, 30.0, 30.0)
    finger_force: float = 15.0
    finger_friction: float = 1.2
    ik_position_tolerance: float = 0.004
    ik_angle_tolerance: float = 0.03


READY = (0.11, 2.33, 4.37, 0.36, -1.3, 2.04)  # IK seed: the tool pointing down in front of the base


class KinovaArm:
    """The arm loaded into a PyBullet client; joint targets, IK and the tool pose in the world."""

    def __init__(self, client: int, cache_dir: str | Path, config: ArmConfig | None = None) -> None:
        self.client = client
        self.config = config or ArmConfig()
        orn = pb.getQuaternionFromEuler([0.0, 0.0, self.config.mount_yaw])
        self.body = pb.loadURDF(str(urdf_file(cache_dir)), list(self.config.mount), orn, useFixedBase=True,
                                physicsClientId=client)
        self.world_from_base = pose_matrix(self.config.mount, orn)
        self.tool_link, self.fingers = JOINTS, [JOINTS + 1 + k for k in range(3)]
        for link in range(-1, JOINTS):        # PyBullet link i - 1 is link i of the DH chain
            if link + 1 not in COLLIDING_LINKS:
                pb.setCollisionFilterGroupMask(self.body, link, 0, 0, physicsClientId=client)
        for link in self.fingers:
            pb.changeDynamics(self.body, link, lateralFriction=self.config.finger_friction,
                              spinningFriction=0.01, physicsClientId=client)
        self.teleport(READY, FINGER_LIMITS[0])

    def tool_pose(self) -> np.ndarray:
        """4x4 world pose of the tool frame (gripper centre) as simulated now."""
        state = pb.getLinkState(self.body, self.tool_link, computeForwardKinematics=True,
                                     physicsClientId=self.client)
        return pose_matrix(state[4], state[5])

    def tool_pose_at(self, q) -> np.ndarray:
        """4x4 world pose of the tool frame for joint angles ``q`` (DH forward kinematics)."""
        return self.world_from_base @ forward_kinematics(q)

    def solve(self, target: np.ndarray, seed) -> tuple[np.ndarray, float, float]:
        """IK for a 4x4 world tool pose from joint angles ``seed``: (q, position error m,
        angle error rad), the errors checked by forward kinematics."""
        q = solve_ik(np.linalg.inv(self.world_from_base) @ target, seed)
        reached = self.tool_pose_at(q)
        return (q, float(np.linalg.norm(reached[:3, 3] - target[:3, 3])),
                float(np.linalg.norm(rotation_error(reached[:3, :3], target[:3, :3]))))

    def reachable(self, position_error: float, angle_error: float) -> bool:
        """Whether an IK solution's errors are within the configured tolerances."""
        return position_error <= self.config.ik_position_tolerance and angle_error <= self.config.ik_angle_tolerance

    def joint_angles(self) -> np.ndarray:
        """(6,) arm joint angles as simulated now."""
        return np.array([s[0] for s in pb.getJointStates(self.body, list(range(JOINTS)),
                                                             physicsClientId=self.client)])

    def teleport(self, q, opening: float) -> None:
        """Set the joints (no simulation) and hold them there."""
        for joint, angle in enumerate(q):
            pb.resetJointState(self.body, joint, float(angle), physicsClientId=self.client)
        for joint in self.fingers:
            pb.resetJointState(self.body, joint, opening, physicsClientId=self.client)
        self.command(q)
        self.command_fingers(opening)

    def command(self, q) -> None:
        """Joint position targets of the arm (motors limited to the configured torques)."""
        pb.setJointMotorControlArray(self.body, list(range(JOINTS)), pb.POSITION_CONTROL,
                                          targetPositions=[float(a) for a in q],
                                          forces=list(self.config.joint_forces), physicsClientId=self.client)

    def command_fingers(self, opening: float) -> None:
        """Finger position target (FINGER_LIMITS[1] closes until the object stops them)."""
        force = self.config.finger_force
        pb.setJointMotorControlArray(self.body, self.fingers, pb.POSITION_CONTROL,
                                          targetPositions=[opening] * 3, forces=[2 * force, force, force],
                                          physicsClientId=self.client)

    def touching(self, body: int) -> int:
        """How many fingers touch ``body`` now."""
        return sum(bool(pb.getContactPoints(self.body, body, link, physicsClientId=self.client))
                   for link in self.fingers)
