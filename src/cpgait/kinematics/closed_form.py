"""The closed-form FK and IK of a yaw-pitch-pitch or roll-pitch-pitch leg in its hip frame, with the exact
workspace clamp (:mod:`cpgait.kinematics`, the convention).

The workspace is the planar region bounded by four circle arcs (femur or tibia at a limit) swept
about the coxa axis over the coxa range, so the nearest reachable point of a target outside it is
found in closed form (:func:`ik_hip_into`). :class:`IKConsts` holds the arcs, built once per leg
and knee branch by :func:`ik_consts`."""

from __future__ import annotations

import math
from functools import lru_cache
from typing import NamedTuple

import numpy as np
from numba import njit

from ..errors import CpgaitError, check_shape
from ._jit import _INLINE, _LEG, _arrays, _rows
from .constants import _AXIS_TOL_M, _MISS_TOL_M, _TWO_PI, LIMIT_TOL_RAD, REACH_TOL_M
from .limits import _branch_limits, _knee_of, _lengths, _limits


class IKConsts(NamedTuple):
    """Everything :func:`ik_hip_into` needs about one leg and knee branch (build: :func:`ik_consts`).

    ``lengths (3,)`` L1, L2, L3 [m]; ``lo``, ``hi (3,)`` branch joint limits [rad] and ``lo_tol``,
    ``hi_tol (3,)`` the same widened by ``LIMIT_TOL_RAD``; ``r2_min``, ``r2_max`` the squared reach
    bounds [m^2] (femur joint -> foot, with ``REACH_TOL_M``); ``knee_up``; the four arcs bounding the
    planar (rho, z) workspace: ``arc_centre (4, 2)`` [m], ``arc_radius (4,)`` [m], ``arc_t0``,
    ``arc_span (4,)`` [rad] (start angle, counter-clockwise extent), ``arc_is_b (4,)`` (tibia at a
    limit; else the femur), ``arc_fixed (4,)`` (that limit) [rad], ``arc_offset (4,)`` (femur angle =
    arc angle - offset on a tibia arc) [rad]; ``cand_a``, ``cand_b (k,)`` femur, tibia angles [rad] of
    the constant candidate points (arc end points, arc crossings of the coxa axis).
    """

    lengths: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    lo_tol: np.ndarray
    hi_tol: np.ndarray
    r2_min: float
    r2_max: float
    knee_up: bool
    arc_centre: np.ndarray
    arc_radius: np.ndarray
    arc_t0: np.ndarray
    arc_span: np.ndarray
    arc_is_b: np.ndarray
    arc_fixed: np.ndarray
    arc_offset: np.ndarray
    cand_a: np.ndarray
    cand_b: np.ndarray


def _arcs(leg, lo, hi):
    """The four circle arcs bounding the planar (u = horizontal from the coxa axis, z) workspace:
    tuples ``(centre (2,), radius, t0, t1, kind, fixed)``; ``kind`` 'b' = tibia at limit ``fixed``
    (arc about the femur joint, femur free), 'a' = femur at limit ``fixed`` (arc about the knee)."""
    l1, l2, l3 = _lengths(leg)
    arcs = []
    for b in (lo[2], hi[2]):
        w = complex(l2, 0.0) + l3 * np.exp(1j * b)
        g = float(np.angle(w))
        arcs.append((np.array([l1, 0.0]), float(abs(w)), lo[1] + g, hi[1] + g, "b", float(b)))
    for a in (lo[1], hi[1]):
        centre = np.array([l1 + l2 * np.cos(a), l2 * np.sin(a)])
        arcs.append((centre, l3, a + lo[2], a + hi[2], "a", float(a)))
    return arcs


def ik_consts(leg, knee: str | None = None) -> IKConsts:
    """The :class:`IKConsts` of ``leg`` (a :class:`~cpgait.robots.spec.LegSpec`) and knee branch
    ``knee`` ('up' | 'down', default ``leg.knee``); cached: do not modify its arrays."""
    return _ik_consts(leg, _knee_of(leg, knee))


@lru_cache(maxsize=64)
def _ik_consts(leg, knee: str) -> IKConsts:
    # a generic leg has no knee branch: the damped least squares keeps to the whole joint ranges
    lo, hi = _limits(leg) if leg.topology == "generic" else _branch_limits(leg, knee)
    _, l2, l3 = _lengths(leg)
    arcs = _arcs(leg, lo, hi)
    centre = np.array([c for c, *_ in arcs])
    radius = np.array([r for _, r, *_ in arcs])
    t0 = np.array([t for _, _, t, *_ in arcs])
    span = np.array([t1 - t0_ for _, _, t0_, t1, *_ in arcs])
    is_b = np.array([kind == "b" for *_, kind, _ in arcs])
    fixed = np.array([f for *_, f in arcs])
    offset = np.where(is_b, np.angle(l2 + l3 * np.exp(1j * fixed)), 0.0)
    cand_a, cand_b = [], []
    for k in range(4):
        ts = [t0[k], t0[k] + span[k]]                               # arc end points (box corners)
        if radius[k] >= abs(centre[k, 0]):                          # crossings of the axis rho = 0
            h = np.sqrt(radius[k] ** 2 - centre[k, 0] ** 2)
            for zc in (centre[k, 1] + h, centre[k, 1] - h):
                dc = (np.arctan2(zc - centre[k, 1], -centre[k, 0]) - t0[k]) % (2.0 * np.pi)
                if dc <= span[k] + 1e-12:
                    ts.append(t0[k] + min(dc, span[k]))
        for t in ts:
            cand_a.append(t - offset[k] if is_b[k] else fixed[k])
            cand_b.append(fixed[k] if is_b[k] else t - fixed[k])
    lengths, lo, hi, lo_tol, hi_tol = _arrays(np.array(_lengths(leg)), lo, hi, lo - LIMIT_TOL_RAD,
                                              hi + LIMIT_TOL_RAD)
    arrays = _arrays(centre, radius, t0, span, is_b, fixed, offset, np.array(cand_a, dtype=float),
                     np.array(cand_b, dtype=float))
    return IKConsts(lengths, lo, hi, lo_tol, hi_tol, float((abs(l2 - l3) - REACH_TOL_M) ** 2),
                    float((l2 + l3 + REACH_TOL_M) ** 2), knee == "up", *arrays)


# --------------------------------------------------------------------------------------------
# compiled kernels: one leg
# --------------------------------------------------------------------------------------------


@njit(**_LEG)
def _fk(l1, l2, l3, q1, q2, q3):
    """Foot (x, y, z) [m, hip frame] of joint angles q1, q2, q3 [rad] (the convention:
    :mod:`cpgait.kinematics`)."""
    rho = l1 + l2 * math.cos(q2) + l3 * math.cos(q2 + q3)
    z = l2 * math.sin(q2) + l3 * math.sin(q2 + q3)
    return rho * math.cos(q1), rho * math.sin(q1), z


@njit(**_LEG)
def fk_hip_into(l1, l2, l3, q, out):
    """FK of one leg: writes the foot ``out (3,)`` [m, hip frame] for ``q (3,)`` [rad]; lengths [m]."""
    x, y, z = _fk(l1, l2, l3, q[0], q[1], q[2])
    out[0] = x
    out[1] = y
    out[2] = z


@njit(**_LEG)
def _planar_ik(d, z, l2, l3, knee_up):
    """Femur and tibia angles [rad] putting the foot at ``d`` [m] out from the femur joint and ``z``
    [m] up, and ``r2`` [m^2], the squared femur-joint -> foot distance (the tibia angle of the
    cosine rule clipped to [-1, 1], so a point out of reach gets the leg stretched towards it)."""
    r2 = d * d + z * z
    c3 = (r2 - (l2 * l2 + l3 * l3)) * (1.0 / (2.0 * l2 * l3))
    c3 = min(max(c3, -1.0), 1.0)
    q3 = math.acos(c3)
    if knee_up:
        q3 = -q3
    q2 = math.atan2(z, d) - math.atan2(l3 * math.sin(q3), l2 + l3 * c3)
    q2 = (q2 + math.pi) % _TWO_PI - math.pi
    return q2, q3, r2


@njit(**_LEG)
def _wrap(a):
    return (a + math.pi) % _TWO_PI - math.pi


@njit(**_INLINE)
def _nearest_planar(u, z, c):
    """Femur and tibia angles [rad] of the point of the planar workspace {(rho, z) : limits, rho >= 0}
    nearest to ``(u, z)`` [m].

    Exact: the candidates are the nearest points of the four boundary arcs (the radial projection
    if within the arc, else the nearer end; when at rho >= 0), the arcs' end points and their
    crossings of the axis rho = 0, the target itself and its projection on the axis rho = 0 (each
    when reachable). The first nearest candidate in that order wins.
    """
    l1, l2, l3 = c.lengths[0], c.lengths[1], c.lengths[2]
    lo_tol, hi_tol = c.lo_tol, c.hi_tol
    best = np.inf
    best_a = best_b = 0.0
    n_cand = 4 + c.cand_a.shape[0] + 2
    for k in range(n_cand):
        ok = True
        if k < 4:
            theta = math.atan2(z - c.arc_centre[k, 1], u - c.arc_centre[k, 0])
            t0, span = c.arc_t0[k], c.arc_span[k]
            delta = (theta - t0) % _TWO_PI
            if delta <= span:
                t = t0 + delta
            elif _TWO_PI - delta < delta - span:
                t = t0
            else:
                t = t0 + span
            if c.arc_is_b[k]:
                a, b = t - c.arc_offset[k], c.arc_fixed[k]
            else:
                a, b = c.arc_fixed[k], t - c.arc_fixed[k]
        elif k < n_cand - 2:
            a, b = c.cand_a[k - 4], c.cand_b[k - 4]
        else:  # the target itself (only the coxa limit violated), then its projection on rho = 0
            d = (max(u, 0.0) if k == n_cand - 2 else 0.0) - l1
            a, b, r2 = _planar_ik(d, z, l2, l3, c.knee_up)
            ok = (lo_tol[1] <= a <= hi_tol[1] and lo_tol[2] <= b <= hi_tol[2]
                  and c.r2_min <= r2 <= c.r2_max)
        cu = l1 + l2 * math.cos(a) + l3 * math.cos(a + b)
        cz = l2 * math.sin(a) + l3 * math.sin(a + b)
        if k < n_cand - 2:
            ok = cu >= -_AXIS_TOL_M
        dist2 = (cu - u) * (cu - u) + (cz - z) * (cz - z) if ok else np.inf
        if k == 0 or dist2 < best:
            best, best_a, best_b = dist2, a, b
    return min(max(best_a, c.lo[1]), c.hi[1]), min(max(best_b, c.lo[2]), c.hi[2])


@njit(**_INLINE)
def _ik_hip(px, py, pz, c):
    """:func:`ik_hip_into` returning ``(q1, q2, q3, bad, miss_m)``."""
    l1, l2, l3 = c.lengths[0], c.lengths[1], c.lengths[2]
    q1 = math.atan2(py, px)
    rho = math.hypot(px, py)
    q2, q3, r2 = _planar_ik(rho - l1, pz, l2, l3, c.knee_up)
    lo_tol, hi_tol = c.lo_tol, c.hi_tol
    if (lo_tol[0] <= q1 <= hi_tol[0] and lo_tol[1] <= q2 <= hi_tol[1] and lo_tol[2] <= q3 <= hi_tol[2]
            and c.r2_min <= r2 <= c.r2_max):
        return q1, q2, q3, False, 0.0
    lo0, hi0 = c.lo[0], c.hi[0]
    if lo0 <= q1 <= hi0:
        qc = q1
    else:
        qc = lo0 if abs(_wrap(q1 - lo0)) <= abs(_wrap(q1 - hi0)) else hi0
    a, b = _nearest_planar(rho * math.cos(q1 - qc), pz, c)
    x, y, z = _fk(l1, l2, l3, qc, a, b)
    dx, dy, dz = x - px, y - py, z - pz
    miss = math.sqrt(dx * dx + dy * dy + dz * dz)
    if miss <= _MISS_TOL_M:   # a target the nearest-point search reaches to round-off is not a miss
        return qc, a, b, False, 0.0
    return qc, a, b, True, miss


@njit(**_INLINE)
def ik_hip_into(px, py, pz, c, q_out):
    """IK of one leg: joint angles ``q_out (3,)`` [rad] putting the foot at ``(px, py, pz)`` [m, hip
    frame], ``c`` the leg's :class:`IKConsts`. Returns ``(bad, miss_m)``: a target outside the
    workspace gets the joint angles of the exact nearest reachable point, ``bad = True`` and its
    distance ``miss_m`` [m] (a target reached to 1e-9 m is not bad, miss 0).

    The workspace is a solid of revolution of the planar region about the coxa axis over the coxa
    range: the nearest point lies in the half-plane of the target's azimuth, or of the nearer coxa limit.
    """
    q1, q2, q3, bad, miss = _ik_hip(px, py, pz, c)
    q_out[0] = q1
    q_out[1] = q2
    q_out[2] = q3
    return bad, miss


# --------------------------------------------------------------------------------------------
# compiled loops behind the numpy API
# --------------------------------------------------------------------------------------------


@njit(cache=True)
def _fk_many(l1, l2, l3, q, out):
    for k in range(q.shape[0]):
        out[k, 0], out[k, 1], out[k, 2] = _fk(l1, l2, l3, q[k, 0], q[k, 1], q[k, 2])


@njit(cache=True)
def _ik_many(p, c, q_out, bad_out, miss_out):
    for k in range(p.shape[0]):
        q_out[k, 0], q_out[k, 1], q_out[k, 2], bad_out[k], miss_out[k] = _ik_hip(p[k, 0], p[k, 1], p[k, 2], c)


# --------------------------------------------------------------------------------------------
# the numpy API: hip frame
# --------------------------------------------------------------------------------------------


def fk_hip(leg, q) -> np.ndarray:
    """Foot position in the hip frame [m], shape ``(..., 3)``, from joint angles ``q`` ``(..., 3)`` [rad].

    ``leg`` is a :class:`~cpgait.robots.spec.LegSpec` (only its lengths are used; limits are not checked).
    """
    _closed_form(leg, "fk_hip")
    q = np.asarray(q, dtype=float)
    check_shape("q", q, (3,))
    flat = _rows(q, 3)
    out = np.empty(flat.shape)
    _fk_many(*_lengths(leg), flat, out)
    return out.reshape(q.shape)


def jacobian_hip(leg, q) -> np.ndarray:
    """Jacobian ``d foot_hip / d q`` [m/rad], shape ``(..., 3, 3)`` (row = x, y, z; column = joint)."""
    _closed_form(leg, "jacobian_hip")
    q = np.asarray(q, dtype=float)
    check_shape("q", q, (3,))
    l1, l2, l3 = _lengths(leg)
    q1, q2, q3 = q[..., 0], q[..., 1], q[..., 2]
    c1, s1 = np.cos(q1), np.sin(q1)
    c23, s23 = np.cos(q2 + q3), np.sin(q2 + q3)
    rho = l1 + l2 * np.cos(q2) + l3 * c23
    z = l2 * np.sin(q2) + l3 * s23
    drho2, drho3 = -z, -l3 * s23
    dz2, dz3 = rho - l1, l3 * c23
    zero = np.zeros_like(q1)
    return np.stack([
        np.stack([-rho * s1, c1 * drho2, c1 * drho3], axis=-1),
        np.stack([rho * c1, s1 * drho2, s1 * drho3], axis=-1),
        np.stack([zero, dz2, dz3], axis=-1),
    ], axis=-2)


def _closed_form(leg, what: str) -> None:
    if leg.topology == "generic":
        raise CpgaitError(f"{what}: leg.topology = 'generic' has one chain per leg; the body-frame functions "
                          f"(foot_body_from_q, q_from_foot_body) are required")
