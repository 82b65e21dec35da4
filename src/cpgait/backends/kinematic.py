"""The kinematic walker: an ideal walker without physics (issue 3 section 6).

Feet that touch the ground stay where they touched down and the body moves with them: at every
step the body's planar motion is the rigid transform (rotation about z and translation, a 2-D
Kabsch fit) that keeps the feet in contact at the world positions they had the step before. The
body height is the neutral stance height, its roll and pitch zero; the ground is the plane z = 0.
A foot is in contact when its height above the ground is at most ``contact_tol_m``.

The walker needs no backend (:mod:`cpgait.backends.contract`): its plant is the compiled kernels
(numba; plain Python with ``NUMBA_DISABLE_JIT=1``) that the step loop calls
(:mod:`cpgait.backends.plants`): :func:`kinematic_start` ``(q, state, consts)``,
:func:`kinematic_apply` ``(q, state, consts)`` with ``q`` ``(N, 3)`` [rad] and
:func:`kinematic_sense` ``(state, consts, feet_world, contact, body_pose, com_world, q_out)``, with
the :class:`KinematicState` of :func:`kinematic_state` and the :class:`KinematicConsts` of
:func:`kinematic_consts`.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from .. import kinematics
from ..kinematics.body import _foot_body
from ..robots.mass import MassModel, com_body_into, mass_model
from ..robots.spec import RobotSpec


class KinematicConsts(NamedTuple):
    """What the compiled plant needs about the robot (build: :func:`kinematic_consts`): ``frames``
    (:class:`~cpgait.kinematics.LegFrames`), ``mass`` (:class:`~cpgait.robots.mass.MassModel`),
    ``stance_height_m`` (body origin above the ground) and ``contact_tol_m`` [m]."""

    frames: kinematics.LegFrames
    mass: MassModel
    stance_height_m: float
    contact_tol_m: float


class KinematicState(NamedTuple):
    """The plant's state, arrays the kernels update in place (build: :func:`kinematic_state`).

    ``xy (2,)`` [m] and ``yaw (1,)`` [rad]: the body's planar pose in the world; ``feet_body (N, 3)``
    [m] the feet and ``q (N, 3)`` [rad] the joint angles after the last step; scratch of the kernels:
    ``feet_next (N, 3)``, ``fit_src``, ``fit_dst (N, 2)``, ``fit_work (2 N,)``.
    """

    xy: np.ndarray
    yaw: np.ndarray
    feet_body: np.ndarray
    q: np.ndarray
    feet_next: np.ndarray
    fit_src: np.ndarray
    fit_dst: np.ndarray
    fit_work: np.ndarray


def kinematic_consts(robot: RobotSpec, contact_tol_m: float = 1e-6) -> KinematicConsts:
    """The :class:`KinematicConsts` of ``robot`` with contact tolerance ``contact_tol_m`` [m]."""
    return KinematicConsts(kinematics.leg_frames(robot), mass_model(robot), float(robot.stance_height_m),
                           float(contact_tol_m))


def kinematic_state(n_legs: int) -> KinematicState:
    """A zeroed :class:`KinematicState` for ``n_legs`` legs (start it with :func:`kinematic_start`)."""
    return KinematicState(np.zeros(2), np.zeros(1), np.zeros((n_legs, 3)), np.zeros((n_legs, 3)),
                          np.zeros((n_legs, 3)), np.zeros((n_legs, 2)), np.zeros((n_legs, 2)), np.zeros(2 * n_legs))


@njit(cache=True)
def _np_sum(x, lo, n):
    """``x[lo:lo + n].sum()`` of a 1-D array in numpy's order (pairwise summation), for bit-equal sums."""
    if n < 8:
        res = 0.0
        for i in range(lo, lo + n):
            res += x[i]
        return res
    if n <= 128:
        r0, r1, r2, r3 = x[lo], x[lo + 1], x[lo + 2], x[lo + 3]
        r4, r5, r6, r7 = x[lo + 4], x[lo + 5], x[lo + 6], x[lo + 7]
        i = 8
        while i < n - n % 8:
            j = lo + i
            r0 += x[j]
            r1 += x[j + 1]
            r2 += x[j + 2]
            r3 += x[j + 3]
            r4 += x[j + 4]
            r5 += x[j + 5]
            r6 += x[j + 6]
            r7 += x[j + 7]
            i += 8
        res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
        while i < n:
            res += x[lo + i]
            i += 1
        return res
    res = 0.0   # more than 128 points (legs): numpy recurses pairwise; a plain sum is close enough
    for i in range(lo, lo + n):
        res += x[i]
    return res


@njit(cache=True)
def rigid_fit_2d_into(src, dst, work):
    """Rotation angle and translation ``(yaw, tx, ty)`` minimising |R(yaw) src + t - dst| over ``(K, 2)``
    points (a 2-D Kabsch fit); ``work (>= 2K,)`` scratch."""
    k_n = src.shape[0]
    if k_n == 1:
        return 0.0, dst[0, 0] - src[0, 0], dst[0, 1] - src[0, 1]
    csx = csy = cdx = cdy = 0.0
    for k in range(k_n):
        csx += src[k, 0]
        csy += src[k, 1]
        cdx += dst[k, 0]
        cdy += dst[k, 1]
    csx, csy, cdx, cdy = csx / k_n, csy / k_n, cdx / k_n, cdy / k_n
    for k in range(k_n):
        ax, ay = src[k, 0] - csx, src[k, 1] - csy
        bx, by = dst[k, 0] - cdx, dst[k, 1] - cdy
        work[k] = ax * by - ay * bx
        work[k_n + k] = ax * bx + ay * by
    yaw = math.atan2(_np_sum(work, np.int64(0), k_n), _np_sum(work, k_n, k_n))   # one _np_sum (int64, not a literal)
    c, s = math.cos(yaw), math.sin(yaw)
    return yaw, cdx - (c * csx - s * csy), cdy - (s * csx + c * csy)


@njit(cache=True, inline="always")
def _world_xy(state, x, y):
    c, s = math.cos(state.yaw[0]), math.sin(state.yaw[0])
    return c * x - s * y + state.xy[0], s * x + c * y + state.xy[1]


@njit(cache=True)
def kinematic_start(q, state, consts):
    """Place the robot at the world origin, heading +x, with joint angles ``q (N, 3)`` [rad]."""
    state.xy[0] = 0.0
    state.xy[1] = 0.0
    state.yaw[0] = 0.0
    feet = state.feet_body
    for i in range(q.shape[0]):
        for j in range(3):
            state.q[i, j] = q[i, j]
        feet[i, 0], feet[i, 1], feet[i, 2] = _foot_body(consts.frames, i, q[i, 0], q[i, 1], q[i, 2])


@njit(cache=True)
def kinematic_apply(q, state, consts):
    """One control period of the ideal walker: move the joints to ``q (N, 3)`` [rad].

    The feet in contact before and after (height above the ground <= ``contact_tol_m``) stay where
    they are in the world: the body's new planar pose is the rigid fit of their new body-frame
    positions to their old world positions. Updates ``state`` in place.
    """
    h, tol = consts.stance_height_m, consts.contact_tol_m
    n = q.shape[0]
    nxt = state.feet_next
    for i in range(n):
        nxt[i, 0], nxt[i, 1], nxt[i, 2] = _foot_body(consts.frames, i, q[i, 0], q[i, 1], q[i, 2])
    k = 0
    for i in range(n):
        if state.feet_body[i, 2] + h <= tol and state.feet_next[i, 2] + h <= tol:
            state.fit_src[k, 0] = state.feet_next[i, 0]
            state.fit_src[k, 1] = state.feet_next[i, 1]
            state.fit_dst[k, 0], state.fit_dst[k, 1] = _world_xy(state, state.feet_body[i, 0],
                                                                 state.feet_body[i, 1])
            k += 1
    if k > 0:
        yaw, tx, ty = rigid_fit_2d_into(state.fit_src[:k], state.fit_dst[:k], state.fit_work)
        state.yaw[0], state.xy[0], state.xy[1] = yaw, tx, ty
    for i in range(n):
        for j in range(3):
            state.feet_body[i, j] = state.feet_next[i, j]
            state.q[i, j] = q[i, j]


@njit(cache=True)
def kinematic_sense(state, consts, feet_world, contact, body_pose, com_world, q_out):
    """What the walker senses after the last step, into caller-owned arrays: ``feet_world (N, 3)``
    [m], ``contact (N,)`` bool, ``body_pose (6,)`` (x, y, z [m], roll, pitch, yaw [rad]),
    ``com_world (3,)`` [m], ``q_out (N, 3)`` [rad]."""
    h, tol = consts.stance_height_m, consts.contact_tol_m
    for i in range(state.q.shape[0]):
        x, y = _world_xy(state, state.feet_body[i, 0], state.feet_body[i, 1])
        feet_world[i, 0], feet_world[i, 1], feet_world[i, 2] = x, y, state.feet_body[i, 2] + h
        contact[i] = state.feet_body[i, 2] + h <= tol
        for j in range(3):
            q_out[i, j] = state.q[i, j]
    body_pose[0], body_pose[1], body_pose[2] = state.xy[0], state.xy[1], h
    body_pose[3], body_pose[4], body_pose[5] = 0.0, 0.0, state.yaw[0]
    com_body_into(state.q, consts.mass, com_world)
    com_world[0], com_world[1] = _world_xy(state, com_world[0], com_world[1])
    com_world[2] += h


def rigid_fit_2d(src: np.ndarray, dst: np.ndarray) -> tuple[float, np.ndarray]:
    """Rotation angle and translation ``(yaw, t (2,))`` minimising |R(yaw) src + t - dst| over ``(K, 2)`` points."""
    src = np.ascontiguousarray(src, dtype=float)
    yaw, tx, ty = rigid_fit_2d_into(src, np.ascontiguousarray(dst, dtype=float), np.empty(2 * len(src)))
    return float(yaw), np.array([tx, ty])
