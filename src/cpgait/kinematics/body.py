"""FK and IK of any leg, dispatched on its topology code (``LegFrames.topology``): the closed forms
(:mod:`.closed_form`) or the generic chain (:mod:`.generic`); the body-frame FK and IK of every
leg of a step (:func:`q_from_feet_body_into`, :func:`foot_body_into`) and the numpy FK
:func:`foot_body_from_q`."""

from __future__ import annotations

import numpy as np
from numba import njit

from ._jit import _INLINE
from .closed_form import _fk, ik_hip_into
from .constants import GENERIC
from .frames import _body_from_hip, _hip_from_body, _per_leg
from .generic import _chain, _dls_leg


# --------------------------------------------------------------------------------------------
# compiled kernels: one leg of any topology
# --------------------------------------------------------------------------------------------


@njit(**_INLINE)
def ik_leg_into(frames, i, px, py, pz, c, q, max_iter):
    """IK of leg ``i`` of ``frames`` for the hip-frame target ``(px, py, pz)`` [m] into ``q (3,)``
    [rad], dispatched on ``frames.topology``: the closed form of :func:`ik_hip_into`, or for a generic
    leg :func:`dls_ik` started from ``q``'s angles (the leg's previous ones; its seed where they are
    not finite) with at most ``max_iter`` iterations. Returns ``(bad, miss_m)`` as :func:`ik_hip_into`."""
    if frames.topology != GENERIC:      # the closed forms first
        return ik_hip_into(px, py, pz, c, q)
    q1, q2, q3, bad, miss = _dls_leg(frames, i, px, py, pz, c.lo, c.hi, q[0], q[1], q[2], max_iter)
    q[0] = q1
    q[1] = q2
    q[2] = q3
    return bad, miss


@njit(**_INLINE)
def _foot_hip(frames, i, q1, q2, q3):
    """Foot (x, y, z) [m, hip frame] of leg ``i`` at ``q`` [rad], dispatched on ``frames.topology``."""
    if frames.topology == GENERIC:
        return _chain(frames.axes[i], frames.links[i], q1, q2, q3)[0]
    l = frames.lengths
    return _fk(l[0], l[1], l[2], q1, q2, q3)


@njit(**_INLINE)
def _foot_body(frames, i, q1, q2, q3):
    x, y, z = _foot_hip(frames, i, q1, q2, q3)
    return _body_from_hip(frames, i, x, y, z)


@njit(**_INLINE)
def foot_body_into(frames, i, q, out):
    """Foot of leg ``i`` ``out (3,)`` [m, body frame] for its joint angles ``q (3,)`` [rad]."""
    bx, by, bz = _foot_body(frames, i, q[0], q[1], q[2])
    out[0] = bx
    out[1] = by
    out[2] = bz


@njit(cache=True)
def q_from_feet_body_into(frames, c, feet, q_out, bad_out, miss_out, max_iter):
    """IK of one step, every leg: ``feet (N, 3)`` [m, body frame] -> ``q_out (N, 3)`` [rad] (nearest
    reachable where unreachable), ``bad_out (N,)``, ``miss_out (N,)`` [m]; ``c`` the :class:`IKConsts`.
    Generic legs start from ``q_out``'s angles (:func:`ik_leg_into`, at most ``max_iter`` iterations)."""
    for i in range(feet.shape[0]):
        hx, hy, hz = _hip_from_body(frames, i, feet[i, 0], feet[i, 1], feet[i, 2])
        bad_out[i], miss_out[i] = ik_leg_into(frames, i, hx, hy, hz, c, q_out[i], max_iter)


# --------------------------------------------------------------------------------------------
# compiled loops behind the numpy API
# --------------------------------------------------------------------------------------------


@njit(cache=True)
def _ik_legs_many(frames, c, p, q_out, bad_out, miss_out, max_iter):
    for k in range(p.shape[0]):
        for i in range(p.shape[1]):
            bad_out[k, i], miss_out[k, i] = ik_leg_into(frames, i, p[k, i, 0], p[k, i, 1], p[k, i, 2], c, q_out[k, i],
                                                        max_iter)


@njit(cache=True)
def _foot_body_many(frames, q, out):
    for k in range(q.shape[0]):
        for i in range(q.shape[1]):
            out[k, i, 0], out[k, i, 1], out[k, i, 2] = _foot_body(frames, i, q[k, i, 0], q[k, i, 1], q[k, i, 2])


# --------------------------------------------------------------------------------------------
# the numpy API
# --------------------------------------------------------------------------------------------


def foot_body_from_q(spec, q) -> np.ndarray:
    """Foot positions ``(..., n_legs, 3)`` [m, body frame] from joint angles ``(..., n_legs, 3)`` [rad]."""
    return _per_leg(_foot_body_many, spec, "q", q)
