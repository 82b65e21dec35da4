"""What the viewer shows at one step of a trace, from the trace's arrays (numpy only).

The same functions serve the live walk (:mod:`.session`, its rolling window of the walk's trace
buffers) and a replay (:mod:`.replay`, the arrays read back from ``trace.csv``): the arrays are
those of :data:`cpgait.pipeline.trace.TRACE_SCHEMA`, time first, by name (``q`` ``(T, N, 3)``
[rad], ``body_pose`` ``(T, 6)`` [m, rad], ``feet_world`` ``(T, N, 3)`` [m], ``contact`` /
``stance`` ``(T, N)`` bool, ``com_world`` ``(T, 3)`` [m], optionally ``cop`` / ``pcrg`` ``(T, 2)``
[m, world], ``force`` / ``ref_force`` ``(T, N)`` [N], ``ssm_m`` / ``ssm_best_m`` ``(T,)`` [m]).

A step carries the body pose and the joint angles (what the MuJoCo model's geometry is posed from,
:mod:`.scene`) and the kinematic model's links: per leg the coxa joint (the mount), the femur
joint, the tibia joint and the foot, from the joint angles by the leg's forward kinematics
(:mod:`cpgait.kinematics`, the one FK), placed in the world by the body pose.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import kinematics
from ..kinematics.body import _foot_body_many
from ..robots.spec import RobotSpec
from ..stability.geometry import support_polygon

#: Lift of the ground overlays (support polygon, COM / COP / PCRG marks) above the feet's contact
#: height [m], so that they are drawn over the ground, not in it.
OVERLAY_LIFT_M = 0.002
#: Length of the feet's drawn recent paths [s].
TRAIL_S = 2.0


def rotation_rpy(rpy) -> np.ndarray:
    """The body -> world rotation ``(3, 3)`` of roll, pitch, yaw [rad] (z-y-x Euler: R = Rz Ry Rx,
    the angles of ``body_pose``)."""
    r, p, y = (float(v) for v in rpy)
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def quat_wxyz_rpy(rpy) -> np.ndarray:
    """The unit quaternion ``(4,)`` (w, x, y, z) of the same rotation as :func:`rotation_rpy`."""
    r, p, y = (0.5 * float(v) for v in rpy)
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
                     cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy])


def link_points_body(robot: RobotSpec, q) -> np.ndarray:
    """The joints and the foot of every leg ``(N, 4, 3)`` [m, body frame] for joint angles ``q``
    ``(N, 3)`` [rad]: coxa joint (the mount), femur joint, tibia joint, foot.

    Point ``k`` is the foot of the leg with only its first ``k`` links kept, by the robot's own FK
    (the kernel of :func:`cpgait.kinematics.foot_body_from_q`, dispatched on the leg topology) of
    its :class:`~cpgait.kinematics.LegFrames` with the closed forms' lengths L1, L2, L3 and a
    generic chain's ``links`` (hip -> femur joint -> tibia joint -> foot) set to 0 from link ``k``
    on: one mechanism for every topology; point 3, nothing cut, is the FK foot."""
    q = np.ascontiguousarray(q, dtype=float).reshape(1, robot.n_legs, 3)
    frames = kinematics.leg_frames(robot)
    out = np.empty((4, robot.n_legs, 3))
    for k in range(4):
        keep = (np.arange(3) < k).astype(float)
        cut = frames._replace(lengths=frames.lengths * keep, links=frames.links * keep[:, None])
        _foot_body_many(cut, q, out[k:k + 1])
    return out.transpose(1, 0, 2).copy()


def to_world(points_body, body_pose) -> np.ndarray:
    """Body-frame points ``(..., 3)`` [m] in the world frame of ``body_pose`` ``(6,)`` (x, y, z [m],
    roll, pitch, yaw [rad])."""
    pose = np.asarray(body_pose, dtype=float)
    return np.asarray(points_body, dtype=float) @ rotation_rpy(pose[3:]).T + pose[:3]


@dataclass
class StepView:
    """The scene of one step. Lengths [m, world frame].

    ``t`` [s]; ``q`` ``(N, 3)`` the joint angles [rad] (measured where the run measured them, else
    the references); ``links`` ``(N, 4, 3)`` (coxa joint, femur
    joint, tibia joint, foot per leg); ``body_xyz`` ``(3,)`` and ``body_wxyz`` ``(4,)`` the body's pose; ``contact`` / ``stance``
    ``(N,)`` measured / planned support; ``support`` ``(M, 3)`` the support polygon of the feet in
    contact at ``ground_z``; ``com`` ``(3,)``; ``cop`` / ``pcrg`` ``(3,)`` on the ground or None;
    ``trails`` ``(N, T, 3)`` the feet's paths over the last :data:`TRAIL_S`; ``feet`` ``(N, 3)``
    the foot points; ``forces`` ``(N,)`` [N] the measured foot normal forces, or None where
    nothing is measured.
    """

    t: float
    q: np.ndarray
    links: np.ndarray
    body_xyz: np.ndarray
    body_wxyz: np.ndarray
    contact: np.ndarray
    stance: np.ndarray
    ground_z: float
    support: np.ndarray
    com: np.ndarray
    cop: np.ndarray | None
    pcrg: np.ndarray | None
    trails: np.ndarray
    feet: np.ndarray | None = None
    forces: np.ndarray | None = None


def step_view(robot: RobotSpec, a: dict, k: int, trail_rows: int) -> StepView:
    """The :class:`StepView` of row ``k`` of the arrays ``a`` (module docstring); the trails hold
    up to ``trail_rows`` rows ending at ``k``."""
    pose = a["body_pose"][k]
    feet = a["feet_world"][k]
    contact = np.asarray(a["contact"][k], dtype=bool)
    down = feet[contact, 2] if contact.any() else feet[:, 2]
    ground = float(np.min(down)) + OVERLAY_LIFT_M
    hull = support_polygon(feet[:, :2], contact)
    support = np.column_stack([hull, np.full(len(hull), ground)])

    def on_ground(name):
        if name not in a or len(a[name]) == 0:
            return None
        return np.array([a[name][k][0], a[name][k][1], ground])

    measured = "q_meas" in a and len(a["q_meas"]) > k   # physics: the legs as they were, else as commanded
    q = np.array(a["q_meas" if measured else "q"][k], dtype=float).reshape(robot.n_legs, 3)
    return StepView(float(a["t"][k]), q, to_world(link_points_body(robot, q), pose),
                    np.array(pose[:3], dtype=float), quat_wxyz_rpy(pose[3:]), contact,
                    np.asarray(a["stance"][k], dtype=bool), ground, support, com_point(a, k),
                    on_ground("cop"), on_ground("pcrg"),
                    np.swapaxes(a["feet_world"][max(0, k - trail_rows + 1):k + 1], 0, 1).copy(),
                    np.array(feet, dtype=float),
                    np.array(a["force"][k], dtype=float) if "force" in a and len(a["force"]) > k else None)


def com_point(a: dict, k: int) -> np.ndarray:
    """The centre of mass ``(3,)`` [m, world] of row ``k``; a trace.csv records only its x, y: its
    height is then the body's."""
    com = np.asarray(a["com_world"][k], dtype=float)
    return com if com.shape[0] == 3 else np.array([com[0], com[1], a["body_pose"][k][2]])


def plot_window(a: dict, k: int, rows: int) -> dict:
    """The live plots' series over the ``rows`` rows ending at row ``k``: ``t`` ``(T,)`` [s];
    ``stance`` / ``contact`` ``(N, T)`` 0/1 (planned / measured support); ``ssm_mm`` and
    ``ssm_best_mm`` ``(T,)`` [mm] (the margin and its bound, the largest margin any point could
    have on the support); ``force`` ``(N, T)`` [N] (measured, or the reference forces of the BFP
    where nothing is measured) and ``measured`` (bool: which of the two)."""
    sl = slice(max(0, k - rows + 1), k + 1)
    measured = "force" in a and len(a["force"]) > 0
    out = {"t": np.asarray(a["t"][sl], dtype=float),
           "stance": np.asarray(a["stance"][sl], dtype=float).T,
           "contact": np.asarray(a["contact"][sl], dtype=float).T,
           "force": np.asarray(a["force" if measured else "ref_force"][sl], dtype=float).T,
           "measured": measured}
    for name in ("ssm_m", "ssm_best_m"):
        out[name[:-2] + "_mm"] = 1e3 * np.asarray(a[name][sl], dtype=float) if name in a else np.zeros(len(out["t"]))
    return out
