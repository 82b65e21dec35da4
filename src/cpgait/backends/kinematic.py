"""The kinematic backend: an ideal walker without physics (issue 3 section 6).

Feet that touch the ground stay where they touched down and the body moves with them: at every
step the body's planar motion is the rigid transform (rotation about z and translation, a 2-D
Kabsch fit) that keeps the feet in contact at the world positions they had the step before. The
body height is the neutral stance height, its roll and pitch zero; the ground is the plane z = 0.
A foot is in contact when its height above the ground is at most ``contact_tol_m``.

Backend interface (shared with the MuJoCo and SSC-32 backends):
``start(q_ref)``, ``apply(q_ref)`` with ``q_ref`` ``(N, 3)`` [rad], ``read() -> Sensing``, ``close()``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import kinematics
from ..robots.mass import com_body
from ..robots.spec import RobotSpec


@dataclass(frozen=True)
class Sensing:
    """What a backend reports after a step (``None`` where the backend cannot sense it).

    Attributes:
        t: time [s].
        q: ``(N, 3)`` [rad] joint angles (measured, or the applied references for ideal backends).
        feet_world: ``(N, 3)`` [m] foot positions in the world frame.
        contact: ``(N,)`` bool, foot on the ground.
        body_pose: ``(6,)`` x, y, z [m], roll, pitch, yaw [rad] of the body frame in the world.
        com_world: ``(3,)`` [m] whole-robot centre of mass.
        forces: ``(N,)`` [N] measured foot normal forces, or None.
        shoulder_acc_z: ``(N,)`` [m/s^2] vertical acceleration at each shoulder, or None.
    """

    t: float
    q: np.ndarray
    feet_world: np.ndarray
    contact: np.ndarray
    body_pose: np.ndarray
    com_world: np.ndarray
    forces: np.ndarray | None = None
    shoulder_acc_z: np.ndarray | None = None


def _rot(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s], [s, c]])


def rigid_fit_2d(src: np.ndarray, dst: np.ndarray) -> tuple[float, np.ndarray]:
    """Rotation angle and translation ``(yaw, t (2,))`` minimising |R(yaw) src + t - dst| over ``(K, 2)`` points."""
    if len(src) == 1:
        return 0.0, dst[0] - src[0]
    cs, cd = src.mean(axis=0), dst.mean(axis=0)
    a, b = src - cs, dst - cd
    yaw = float(np.arctan2(np.sum(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]), np.sum(a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1])))
    return yaw, cd - _rot(yaw) @ cs


class KinematicBackend:
    """Ideal walker for one robot. ``dt`` is the control period [s]."""

    name = "kinematic"

    def __init__(self, robot: RobotSpec, dt: float, contact_tol_m: float = 1e-6):
        self.robot = robot
        self.dt = dt
        self.contact_tol_m = contact_tol_m
        self._t = 0.0
        self._xy = np.zeros(2)
        self._yaw = 0.0
        self._feet_body = None
        self._q = None

    def _world(self, p_body: np.ndarray) -> np.ndarray:
        out = np.empty_like(p_body)
        out[..., :2] = p_body[..., :2] @ _rot(self._yaw).T + self._xy
        out[..., 2] = p_body[..., 2] + self.robot.stance_height_m
        return out

    def _contact(self, feet_body: np.ndarray) -> np.ndarray:
        return feet_body[:, 2] + self.robot.stance_height_m <= self.contact_tol_m

    def start(self, q_ref: np.ndarray) -> None:
        """Place the robot at the world origin, heading +x, with joint angles ``q_ref`` ``(N, 3)``."""
        self._t, self._xy, self._yaw = 0.0, np.zeros(2), 0.0
        self._q = np.asarray(q_ref, dtype=float).copy()
        self._feet_body = kinematics.foot_body_from_q(self.robot, self._q)

    def apply(self, q_ref: np.ndarray) -> None:
        """Move the joints to ``q_ref`` ``(N, 3)`` [rad] and advance one control period."""
        q = np.asarray(q_ref, dtype=float)
        feet = kinematics.foot_body_from_q(self.robot, q)
        held = self._contact(self._feet_body) & self._contact(feet)
        if held.any():
            dst = self._world(self._feet_body)[held, :2]  # contact feet stay put in the world
            yaw, t = rigid_fit_2d(feet[held, :2], dst)
            self._yaw, self._xy = yaw, t
        self._feet_body, self._q = feet, q.copy()
        self._t += self.dt

    def read(self) -> Sensing:
        """The state after the last :meth:`apply`."""
        com = com_body(self.robot, self._q)
        pose = np.array([self._xy[0], self._xy[1], self.robot.stance_height_m, 0.0, 0.0, self._yaw])
        return Sensing(self._t, self._q.copy(), self._world(self._feet_body), self._contact(self._feet_body),
                       pose, self._world(com), None, None)

    def close(self) -> None:
        """Nothing to release."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False
