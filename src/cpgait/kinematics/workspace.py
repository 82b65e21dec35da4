"""The numpy IK against the workspace: joint angles for foot targets in the hip frame (:func:`ik_hip`)
or the body frame (:func:`q_from_foot_body`), a target outside the workspace replaced by its
nearest reachable point (``clamp=True``) or refused with a :class:`WorkspaceError` that names the
leg, the target, the miss and why; the miss distances and the up-front check of a whole path
(:func:`check_reachable`)."""

from __future__ import annotations

import math

import numpy as np

from ..errors import CpgaitError, check_shape
from ..legs import JOINTS
from ._jit import _rows
from .body import _ik_legs_many
from .closed_form import _closed_form, _ik_many, _planar_ik, ik_consts
from .constants import DLS_COLD_ITER, REACH_TOL_M
from .frames import hip_from_body, leg_frames
from .limits import _knee_of, _lengths


class WorkspaceError(CpgaitError):
    """A foot target the leg cannot reach. Attributes: ``leg`` (name), ``target_m`` (3,) in the
    frame named by ``frame``, ``miss_m`` (distance to the nearest reachable point) and ``reason``."""

    def __init__(self, message: str, *, leg: str, target_m, miss_m: float, reason: str, frame: str):
        super().__init__(message)
        self.leg = leg
        self.target_m = np.asarray(target_m, dtype=float)
        self.miss_m = float(miss_m)
        self.reason = reason
        self.frame = frame


def _solve(leg, p_hip, knee):
    """IK of hip-frame targets ``p_hip (..., 3)`` [m] with the nearest reachable solution for
    unreachable ones (:func:`ik_hip_into`, one target at a time).

    Returns ``q (..., 3)`` (nearest reachable where unreachable), ``bad (...)`` and ``miss_m (...)``.
    """
    p_in = np.asarray(p_hip, dtype=float)
    check_shape("p_hip", p_in, (3,))
    if not np.isfinite(p_in).all():
        raise CpgaitError("foot target is not finite (NaN or inf)")
    _closed_form(leg, "ik_hip")
    shape = p_in.shape[:-1]
    c = ik_consts(leg, _knee_of(leg, knee))
    p = _rows(p_in, 3)
    q = np.empty(p.shape)
    bad = np.empty(p.shape[0], dtype=np.bool_)
    miss = np.empty(p.shape[0])
    _ik_many(p, c, q, bad, miss)
    return q.reshape(shape + (3,)), bad.reshape(shape), miss.reshape(shape)


def _solve_legs(spec, p_hip, knee):
    """:func:`_solve` of per-leg hip-frame targets ``p_hip (..., n_legs, 3)`` [m]; a generic leg by
    :func:`dls_ik` from its seed angles (:data:`DLS_COLD_ITER` iterations)."""
    if spec.leg.topology != "generic":
        return _solve(spec.leg, p_hip, knee)
    p_in = np.asarray(p_hip, dtype=float)
    if not np.isfinite(p_in).all():
        raise CpgaitError("foot target is not finite (NaN or inf)")
    frames = leg_frames(spec)
    p = np.ascontiguousarray(p_in).reshape(-1, spec.n_legs, 3)
    q = np.empty(p.shape)   # C order, as the kernel is compiled for (np.array of a broadcast is not)
    q[...] = frames.seed
    bad = np.empty(p.shape[:2], dtype=np.bool_)
    miss = np.empty(p.shape[:2])
    _ik_legs_many(frames, ik_consts(spec.leg, knee), p, q, bad, miss, DLS_COLD_ITER)
    shape = p_in.shape[:-1]
    return q.reshape(p_in.shape), bad.reshape(shape), miss.reshape(shape)


def _reason(leg, p, knee) -> str:
    """Why the hip-frame target ``p (3,)`` is unreachable, in words."""
    if leg.topology == "generic":
        return "the nearest point the damped least-squares IK reaches within the joint limits"
    knee = _knee_of(leg, knee)
    c = ik_consts(leg, knee)
    lo, hi = c.lo, c.hi
    _, l2, l3 = _lengths(leg)
    x, y, z = (float(v) for v in p)
    q2, q3, r2 = _planar_ik(math.hypot(x, y) - c.lengths[0], z, l2, l3, c.knee_up)
    q = np.array([math.atan2(y, x), q2, q3])
    r = math.sqrt(r2)
    if r > l2 + l3 + REACH_TOL_M:
        return f"{1e3 * r:.1f} mm from the femur joint, beyond the full reach {1e3 * (l2 + l3):.1f} mm"
    if r < abs(l2 - l3) - REACH_TOL_M:
        return f"{1e3 * r:.1f} mm from the femur joint, inside the minimum reach {1e3 * abs(l2 - l3):.1f} mm"
    j = int(np.argmax(np.maximum(lo - q, q - hi)))
    return (f"{JOINTS[j]} would need {np.degrees(q[j]):.1f} deg, allowed "
            f"[{np.degrees(lo[j]):.1f}, {np.degrees(hi[j]):.1f}] deg (knee {knee})")


def _raise_first(leg, names, p_shown, p_hip, bad, miss, knee, frame: str, what: str):
    """Raise a WorkspaceError for the worst miss in ``bad`` (the last axis of ``bad`` is the leg)."""
    flat = np.where(bad, miss, -1.0)
    where = np.unravel_index(int(np.argmax(flat)), bad.shape)
    leg_name = names(where)
    target = p_shown[where]
    reason = _reason(leg, p_hip[where], knee)
    sample = where[:-1] if len(where) > 1 else ()
    at = f" at sample {tuple(int(i) for i in sample)}" if sample else ""
    n_bad = int(np.count_nonzero(bad))
    more = f" ({n_bad} targets out of reach in all)" if n_bad > 1 else ""
    msg = (f"leg {leg_name}: {what} ({', '.join(f'{1e3 * c:.1f}' for c in target)}) mm [{frame} frame]{at} "
           f"is outside the workspace by {1e3 * miss[where]:.1f} mm: {reason}{more}")
    raise WorkspaceError(msg, leg=leg_name, target_m=target, miss_m=miss[where], reason=reason, frame=frame)


def ik_hip(leg, p_hip, *, knee: str | None = None, clamp: bool = False, leg_name: str = "?"):
    """Joint angles ``q (..., 3)`` [rad] that put the foot at ``p_hip (..., 3)`` [m, hip frame].

    ``knee`` overrides ``leg.knee`` ('up' | 'down'). Joint limits are enforced: an unreachable target
    raises :class:`WorkspaceError` naming ``leg_name``, the target [mm] and the miss distance [mm].
    With ``clamp=True`` returns ``(q, clamped)`` instead, ``q`` reaching the nearest reachable point and
    ``clamped (...)`` a boolean mask of the targets that were moved.
    """
    p = np.asarray(p_hip, dtype=float)
    q, bad, miss = _solve(leg, p, knee)
    if clamp:
        return q, bad
    if bad.any():
        _raise_first(leg, lambda w: leg_name, p[..., None, :], p[..., None, :], bad[..., None], miss[..., None],
                     knee, "hip", "foot target")
    return q


def workspace_miss_hip(leg, p_hip, *, knee: str | None = None) -> np.ndarray:
    """Distance [m] from each target ``(..., 3)`` [hip frame] to the reachable workspace; 0 inside."""
    _, bad, miss = _solve(leg, p_hip, knee)
    return np.where(bad, miss, 0.0)


def q_from_foot_body(spec, p_body, *, clamp: bool = False, knee: str | None = None):
    """Joint angles ``(..., n_legs, 3)`` [rad] for body-frame foot targets ``(..., n_legs, 3)`` [m].

    Joint limits and reach are enforced per leg: an unreachable target raises :class:`WorkspaceError`
    naming the leg (e.g. ``leg RH``), the target [mm, body frame] and the miss [mm]. With ``clamp=True``
    (the control loop) returns ``(q, clamped)``: unreachable targets are replaced by their nearest
    reachable point and ``clamped (..., n_legs)`` marks them (count them as ``ik_clamped_steps``).
    """
    p = np.asarray(p_body, dtype=float)
    p_hip = hip_from_body(spec, p)
    q, bad, miss = _solve_legs(spec, p_hip, knee)
    if clamp:
        return q, bad
    if bad.any():
        names = spec.leg_names
        _raise_first(spec.leg, lambda w: names[w[-1]], p, p_hip, bad, miss, knee, "body", "foot target")
    return q


def workspace_miss_body(spec, p_body, *, knee: str | None = None) -> np.ndarray:
    """Distance [m] ``(..., n_legs)`` from each body-frame foot target to its leg's workspace; 0 inside."""
    _, bad, miss = _solve_legs(spec, hip_from_body(spec, p_body), knee)
    return np.where(bad, miss, 0.0)


def check_reachable(spec, p_body, *, what: str = "foot path", knee: str | None = None) -> None:
    """Validate a whole planned foot path ``(..., n_legs, 3)`` [m, body frame] up-front.

    Raises :class:`WorkspaceError` for the worst offending target: which leg, where [mm], by how much
    [mm] and why (beyond reach, or which joint limit), e.g. to reject a ``--stroke-mm`` /
    ``--step-height-mm`` that leaves a leg's workspace before a run starts.
    """
    p = np.asarray(p_body, dtype=float)
    p_hip = hip_from_body(spec, p)
    _, bad, miss = _solve_legs(spec, p_hip, knee)
    if bad.any():
        names = spec.leg_names
        _raise_first(spec.leg, lambda w: names[w[-1]], p, p_hip, bad, miss, knee, "body", what)
