"""The robot as ROS sees it: its URDF's joint names and link frames, and the map between cpgait's
joint angles and the URDF's.

cpgait's joint angles (``q_<leg>_<joint>`` of ``trace.csv``) are the URDF's for the built-in robots
(:func:`cpgait.robots.urdf.build_urdf`). An imported robot's URDF is its model's own tree
(:func:`cpgait.backends.mujoco.urdf_export.model_urdf`), whose joints map as
``q_model = sign (q - offset)`` (:class:`cpgait.robots.spec.ModelLeg`). :class:`cpgait.backends.mujoco.urdf_kinematics.UrdfKinematics`
computes the foot links' poses by the URDF itself, compiled by MuJoCo's URDF reader, so that what a
ROS tool draws from the URDF and what cpgait wrote agree by construction.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..legs import JOINTS

#: The fixed frame of the walk's world (REP 105's ``odom``: continuous, drifting with the robot).
ODOM_FRAME = "odom"


@dataclass(frozen=True)
class UrdfJoints:
    """The leg joints of a robot's URDF in cpgait's leg order (coxa, femur, tibia per leg).

    ``names`` (3N,) the URDF joint names, ``sign`` and ``offset`` (3N,) [1, rad] with
    ``q_urdf = sign (q - offset)``, ``base_link`` the URDF's root link (the frame of ``body_*`` in
    ``trace.csv``), ``foot_links`` (N,) the fixed ``<leg>_foot`` links at the foot points."""

    names: tuple
    sign: np.ndarray
    offset: np.ndarray
    base_link: str
    foot_links: tuple

    def to_urdf(self, q) -> np.ndarray:
        """cpgait joint angles ``(..., N, 3)`` [rad] -> the URDF's ``(..., 3N)``."""
        q = np.asarray(q, dtype=float)
        return (q.reshape(*q.shape[:-2], -1) - self.offset) * self.sign

    def effort_to_urdf(self, effort) -> np.ndarray:
        """Joint torques ``(..., N, 3)`` [N m] about cpgait's joint axes -> about the URDF's ``(..., 3N)``."""
        e = np.asarray(effort, dtype=float)
        return e.reshape(*e.shape[:-2], -1) * self.sign


def urdf_joints(robot) -> UrdfJoints:
    """The :class:`UrdfJoints` of a :class:`~cpgait.robots.spec.RobotSpec` (built-in or imported)."""
    feet = tuple(f"{leg}_foot" for leg in robot.leg_names)
    if robot.model is None:
        names = tuple(f"{leg}_{j}" for leg in robot.leg_names for j in JOINTS)
        n = len(names)
        return UrdfJoints(names, np.ones(n), np.zeros(n), "body", feet)
    legs = robot.model.legs
    names = tuple(j for leg in legs for j in leg.joints)
    sign = np.array([s for leg in legs for s in leg.sign], dtype=float)
    offset = np.array([o for leg in legs for o in leg.offset_rad], dtype=float)
    return UrdfJoints(names, sign, offset, robot.model.base, feet)


def euler_to_quaternion(roll, pitch, yaw) -> np.ndarray:
    """Quaternions ``(..., 4)`` (x, y, z, w: ROS's order) of z-y-x Euler angles [rad] (cpgait's
    ``body_roll``, ``body_pitch``, ``body_yaw``): R = Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = (np.asarray(a, dtype=float) / 2.0 for a in (roll, pitch, yaw))
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.stack([sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
                     cr * cp * sy - sr * sp * cy, cr * cp * cy + sr * sp * sy], axis=-1)


def euler_to_matrix(roll, pitch, yaw) -> np.ndarray:
    """Rotation matrices ``(..., 3, 3)`` of z-y-x Euler angles [rad]: Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = (np.asarray(a, dtype=float) for a in (roll, pitch, yaw))
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    return np.stack([np.stack([cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr], -1),
                     np.stack([sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr], -1),
                     np.stack([-sp, cp * sr, cp * cr], -1)], -2)
