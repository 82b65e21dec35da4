"""The generic leg: any 3-hinge chain of an imported model (``leg.topology = "generic"``), FK by
rotations about its joint axes (product of exponentials, :func:`_chain`) and IK by damped least
squares (:func:`dls_ik`, the joint limits clamped every iteration); the chains at ``q = 0`` are in
:class:`~cpgait.kinematics.frames.LegFrames` (``axes``, ``links``, ``seed``)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..errors import CpgaitError
from ._jit import _INLINE, _LEG
from .constants import _MISS_TOL_M, DLS_DAMPING, DLS_TOL_M


def generic_chains(spec) -> list:
    """Per leg ``(axes (3, 3), links (3, 3) [m], seed (3,) [rad])`` of a generic-topology robot,
    from its :class:`~cpgait.robots.spec.ModelLeg` entries (:class:`~cpgait.kinematics.frames.LegFrames`)."""
    legs = getattr(getattr(spec, "model", None), "legs", None)
    if not legs or any(getattr(ml, "axes", None) is None for ml in legs):
        raise CpgaitError(f"robot {spec.name!r}: leg.topology = 'generic' needs every [[model.leg]] to give its "
                          f"chain (axes, links_m, seed_deg); none given")
    return [(np.reshape(ml.axes, (3, 3)), np.reshape(ml.links_m, (3, 3)), np.asarray(ml.seed_rad)) for ml in legs]


# --------------------------------------------------------------------------------------------
# compiled kernels: the generic chain (FK by rotations about the axes, IK by damped least squares)
# --------------------------------------------------------------------------------------------


@njit(**_INLINE)
def _rot(a, c, s, v):
    """``v`` (3-tuple) turned about the unit axis ``a`` (3-tuple) by the angle of cosine ``c``, sine ``s``."""
    d = (a[0] * v[0] + a[1] * v[1] + a[2] * v[2]) * (1.0 - c)
    return (v[0] * c + (a[1] * v[2] - a[2] * v[1]) * s + a[0] * d,
            v[1] * c + (a[2] * v[0] - a[0] * v[2]) * s + a[1] * d,
            v[2] * c + (a[0] * v[1] - a[1] * v[0]) * s + a[2] * d)


@njit(**_LEG)
def _row(m, k):
    return (m[k, 0], m[k, 1], m[k, 2])


@njit(**_LEG)
def _chain(axes, links, q1, q2, q3):
    """The generic chain at ``q`` [rad] (product of exponentials; ``axes``, ``links (3, 3)`` at q = 0,
    :class:`LegFrames`): ``(foot, femur joint, tibia joint, femur axis, tibia axis)``, each a
    3-tuple in the hip frame [m] (the coxa joint is the origin, its axis ``axes[0]``)."""
    a1, a2, a3 = _row(axes, 0), _row(axes, 1), _row(axes, 2)
    c1, s1 = math.cos(q1), math.sin(q1)
    c2, s2 = math.cos(q2), math.sin(q2)
    c3, s3 = math.cos(q3), math.sin(q3)
    l1, l2 = _row(links, 1), _row(links, 2)
    w = _rot(a3, c3, s3, l2)                                       # tibia joint -> foot
    k2 = _rot(a2, c2, s2, l1)                                      # femur joint -> tibia joint
    v2 = _rot(a2, c2, s2, (l1[0] + w[0], l1[1] + w[1], l1[2] + w[2]))
    b3 = _rot(a2, c2, s2, a3)
    j2 = _rot(a1, c1, s1, _row(links, 0))
    f = _rot(a1, c1, s1, v2)
    k = _rot(a1, c1, s1, k2)
    foot = (j2[0] + f[0], j2[1] + f[1], j2[2] + f[2])
    j3 = (j2[0] + k[0], j2[1] + k[1], j2[2] + k[2])
    return foot, j2, j3, _rot(a1, c1, s1, a2), _rot(a1, c1, s1, b3)


@njit(**_LEG)
def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@njit(**_LEG)
def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@njit(**_LEG)
def _clip(v, lo, hi):
    return min(max(v, lo), hi)


@njit(cache=True)
def dls_ik(axes, links, px, py, pz, lo, hi, q01, q02, q03, max_iter):
    """Damped least-squares IK (Levenberg-Marquardt) of a generic chain (``axes``, ``links (3, 3)``,
    :class:`LegFrames`): joint angles [rad] putting the foot at ``(px, py, pz)`` [m, hip frame] from
    the start ``q0`` [rad], inside ``lo``, ``hi (3,)`` [rad].

    Each iteration solves ``(J^T J + lambda D) dq = J^T e`` for the error ``e`` [m] (a joint at a
    limit that the step would push out of it is frozen for that step), clamps ``q + dq`` to the
    limits and keeps it only if the error falls. The damping is Marquardt's, ``lambda diag(J^T J)``
    (each joint damped on its own scale), ``lambda`` from :data:`DLS_DAMPING`, /5 after a kept step,
    x10 after a refused one. It stops at
    :data:`DLS_TOL_M` or after ``max_iter`` iterations. Returns ``(q1, q2, q3, bad, miss_m)`` as
    :func:`ik_hip_into`: ``bad`` when the foot ends farther than 1e-9 m from the target, ``miss_m``
    that distance (the angles those of the nearest point it converged to).
    """
    a1 = _row(axes, 0)
    q1, q2, q3 = _clip(q01, lo[0], hi[0]), _clip(q02, lo[1], hi[1]), _clip(q03, lo[2], hi[2])
    foot, j2, j3, e2, e3 = _chain(axes, links, q1, q2, q3)
    ex, ey, ez = px - foot[0], py - foot[1], pz - foot[2]
    err2 = ex * ex + ey * ey + ez * ez
    mu = DLS_DAMPING
    tol2 = DLS_TOL_M * DLS_TOL_M
    for _ in range(max_iter):
        if err2 <= tol2:
            break
        e = (ex, ey, ez)
        ja = _cross(a1, foot)                                       # d foot / d q, one column a joint
        jb = _cross(e2, (foot[0] - j2[0], foot[1] - j2[1], foot[2] - j2[2]))
        jc = _cross(e3, (foot[0] - j3[0], foot[1] - j3[1], foot[2] - j3[2]))
        ga, gb, gc = _dot(ja, e), _dot(jb, e), _dot(jc, e)
        if (q1 <= lo[0] and ga < 0.0) or (q1 >= hi[0] and ga > 0.0):   # frozen at its limit
            ja, ga = (0.0, 0.0, 0.0), 0.0
        if (q2 <= lo[1] and gb < 0.0) or (q2 >= hi[1] and gb > 0.0):
            jb, gb = (0.0, 0.0, 0.0), 0.0
        if (q3 <= lo[2] and gc < 0.0) or (q3 >= hi[2] and gc > 0.0):
            jc, gc = (0.0, 0.0, 0.0), 0.0
        haa, hbb, hcc = _dot(ja, ja), _dot(jb, jb), _dot(jc, jc)
        hab, hac, hbc = _dot(ja, jb), _dot(ja, jc), _dot(jb, jc)
        floor = 1e-9 * (haa + hbb + hcc) + 1e-300   # Marquardt's scaling, kept off 0 for a weak joint
        a, b, c = haa + mu * (haa + floor), hbb + mu * (hbb + floor), hcc + mu * (hcc + floor)
        m11 = b * c - hbc * hbc                                     # (J^T J + lam I)^-1 by cofactors
        m12 = hac * hbc - hab * c
        m13 = hab * hbc - hac * b
        m22 = a * c - hac * hac
        m23 = hab * hac - a * hbc
        m33 = a * b - hab * hab
        det = a * m11 + hab * m12 + hac * m13
        if det == 0.0:   # every joint frozen at a limit it is pushed against: stuck
            break
        d1 = (m11 * ga + m12 * gb + m13 * gc) / det
        d2 = (m12 * ga + m22 * gb + m23 * gc) / det
        d3 = (m13 * ga + m23 * gb + m33 * gc) / det
        n1, n2, n3 = _clip(q1 + d1, lo[0], hi[0]), _clip(q2 + d2, lo[1], hi[1]), _clip(q3 + d3, lo[2], hi[2])
        nf, nj2, nj3, ne2, ne3 = _chain(axes, links, n1, n2, n3)
        nx, ny, nz = px - nf[0], py - nf[1], pz - nf[2]
        n_err2 = nx * nx + ny * ny + nz * nz
        if n_err2 < err2:
            q1, q2, q3, foot, j2, j3, e2, e3 = n1, n2, n3, nf, nj2, nj3, ne2, ne3
            ex, ey, ez, err2 = nx, ny, nz, n_err2
            mu = max(mu * 0.2, 1e-12)
        else:
            mu = mu * 10.0
            if mu > 1e12:   # no step lowers the error: converged to round-off or stuck at the limits
                break
    miss = math.sqrt(err2)
    if miss <= _MISS_TOL_M:
        return q1, q2, q3, False, 0.0
    return q1, q2, q3, True, miss


@njit(cache=True)
def _dls_leg(frames, i, px, py, pz, lo, hi, q01, q02, q03, max_iter):
    """:func:`dls_ik` of generic leg ``i`` from ``q0`` [rad], or from its seed where ``q0`` is not finite
    (not inlined: the closed forms' callers stay small)."""
    if not (math.isfinite(q01) and math.isfinite(q02) and math.isfinite(q03)):
        q01, q02, q03 = frames.seed[i, 0], frames.seed[i, 1], frames.seed[i, 2]
    return dls_ik(frames.axes[i], frames.links[i], px, py, pz, lo, hi, q01, q02, q03, max_iter)
