"""Forward and inverse kinematics of the 3-DOF leg (coxa yaw, femur pitch, tibia pitch).

Convention (the MuJoCo model is built to match it; a physics test compares :func:`fk_hip` with
MuJoCo's foot sites to 1e-6):

* **Hip frame** of a leg: origin on the coxa (yaw) axis at the mount point, ``x`` along the mount
  direction (where the leg points at coxa angle 0), ``z`` up, ``y = z × x``. It is the body frame
  translated to ``mount_xyz_m[i]`` and rotated about ``z`` by ``mount_yaw_rad[i]``.
* **Joint angles** ``q = (q1, q2, q3)`` [rad]: ``q1`` coxa yaw about ``z`` (positive turns the leg
  counter-clockwise seen from above), ``q2`` femur pitch (positive raises the femur, the foot goes up),
  ``q3`` tibia pitch *relative to the femur* (positive = up as well). ``q = 0`` is the leg stretched
  straight out horizontally along the hip ``x`` axis. The femur joint sits ``L1`` out along the coxa
  link at the hip's height (no vertical offset).
* **FK**, with ``L1, L2, L3`` the coxa, femur and tibia lengths::

      rho = L1 + L2 cos q2 + L3 cos(q2 + q3)      (horizontal distance coxa axis -> foot)
      z   =      L2 sin q2 + L3 sin(q2 + q3)
      foot_hip = (rho cos q1, rho sin q1, z)

* **MJCF recipe** matching this: per leg a body at ``mount_xyz_m[i]`` turned by ``mount_yaw_rad[i]``
  about z; the coxa hinge there, axis ``(0, 0, 1)``; a child body at ``(L1, 0, 0)`` with the femur
  hinge, axis ``(0, -1, 0)`` (so a positive angle raises the link); a child at ``(L2, 0, 0)`` with the
  tibia hinge, axis ``(0, -1, 0)``; the foot site at ``(L3, 0, 0)``. At ``q = 0`` every link lies along
  the hip ``x`` axis.
* **Knee branch**: ``knee="up"`` (the chapter's reptile-like sprawled posture, Fig. 3) puts the knee
  above the line femur-joint -> foot, i.e. ``q3 < 0``; ``knee="down"`` is the mirror, ``q3 > 0``.
  The coxa angle is always ``atan2(y, x)`` (the foot in front of the coxa axis, femur not flipped over).
* **Workspace**: the points reached with the knee branch of the leg, every joint inside
  ``[lower_rad, upper_rad]`` (inclusive, up to ``LIMIT_TOL_RAD``) and the foot outboard of the coxa
  axis (``rho >= 0``: a foot behind the coxa axis would be under the body). A target outside raises
  :class:`WorkspaceError`, or with ``clamp=True`` is replaced by the exact nearest reachable point: the
  workspace is the planar region bounded by four circle arcs (femur or tibia at a limit) swept about
  the coxa axis over the coxa range, so the nearest point is found in closed form.

All functions are vectorised over leading axes; lengths are metres, angles radians. Body-frame
functions take ``(..., n_legs, 3)`` arrays, legs in the order of :func:`cpgait.legs.leg_names`.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from .errors import CpgaitError, check_shape
from .legs import JOINTS

LIMIT_TOL_RAD = 1e-9
"""Joint angles this far outside a limit still count as inside (round-off of IK)."""

REACH_TOL_M = 1e-12
"""Reach tolerance [m] before a target counts as beyond the femur-tibia reach."""

_MISS_TOL_M = 1e-9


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


# --------------------------------------------------------------------------------------------
# hip frame
# --------------------------------------------------------------------------------------------

def _lengths(leg):
    return float(leg.coxa_m), float(leg.femur_m), float(leg.tibia_m)


def _limits(leg):
    return np.asarray(leg.lower_rad, dtype=float), np.asarray(leg.upper_rad, dtype=float)


@lru_cache(maxsize=64)
def _consts(leg, knee: str):
    """Per (leg, knee branch): branch limits and the tolerance-widened bounds of the fast check."""
    lo, hi = _branch_limits(leg, knee)
    _, l2, l3 = _lengths(leg)
    lo.flags.writeable = False
    hi.flags.writeable = False
    return (lo, hi, lo - LIMIT_TOL_RAD, hi + LIMIT_TOL_RAD,
            (abs(l2 - l3) - REACH_TOL_M) ** 2, (l2 + l3 + REACH_TOL_M) ** 2)


def fk_hip(leg, q) -> np.ndarray:
    """Foot position in the hip frame [m], shape ``(..., 3)``, from joint angles ``q`` ``(..., 3)`` [rad].

    ``leg`` is a :class:`~cpgait.robots.spec.LegSpec` (only its lengths are used; limits are not checked).
    """
    q = np.asarray(q, dtype=float)
    check_shape("q", q, (3,))
    l1, l2, l3 = _lengths(leg)
    q1, q2, q3 = q[..., 0], q[..., 1], q[..., 2]
    rho = l1 + l2 * np.cos(q2) + l3 * np.cos(q2 + q3)
    z = l2 * np.sin(q2) + l3 * np.sin(q2 + q3)
    return np.stack([rho * np.cos(q1), rho * np.sin(q1), z], axis=-1)


def jacobian_hip(leg, q) -> np.ndarray:
    """Jacobian ``d foot_hip / d q`` [m/rad], shape ``(..., 3, 3)`` (row = x, y, z; column = joint)."""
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


def _branch_limits(leg, knee: str):
    """Joint limits ``lo (3,)``, ``hi (3,)`` of the knee branch: the tibia range cut at 0."""
    lo, hi = _limits(leg)
    if knee == "up":
        hi = np.array([hi[0], hi[1], min(hi[2], 0.0)])
    else:
        lo = np.array([lo[0], lo[1], max(lo[2], 0.0)])
    if lo[2] > hi[2]:
        raise CpgaitError(f"knee = {knee!r} needs tibia angles {'< 0' if knee == 'up' else '> 0'}, but the "
                          f"tibia limits are [{np.degrees(leg.lower_rad[2]):g}, "
                          f"{np.degrees(leg.upper_rad[2]):g}] deg")
    return lo, hi


def _analytic_ik(leg, p, knee: str):
    """Unchecked analytic IK: ``q (..., 3)`` and ``r (...)``, the femur-joint -> foot distance [m]."""
    q, r2 = _analytic_ik_r2(leg, p, knee)
    return q, np.sqrt(r2)


def _analytic_ik_r2(leg, p, knee: str):
    """As :func:`_analytic_ik`, returning the squared distance ``r2``."""
    l1, l2, l3 = _lengths(leg)
    x, y, z = p[..., 0], p[..., 1], p[..., 2]
    q = np.empty(p.shape)
    np.arctan2(y, x, out=q[..., 0])
    d = np.hypot(x, y)
    d -= l1
    r2 = d * d + z * z
    c3 = np.clip((r2 - (l2 * l2 + l3 * l3)) * (1.0 / (2.0 * l2 * l3)), -1.0, 1.0)
    q3 = q[..., 2]
    np.arccos(c3, out=q3)
    if knee == "up":
        np.negative(q3, out=q3)
    q2 = np.arctan2(z, d) - np.arctan2(l3 * np.sin(q3), l2 + l3 * c3)
    q[..., 1] = np.remainder(q2 + np.pi, 2.0 * np.pi) - np.pi
    return q, r2


def _knee_of(leg, knee):
    k = leg.knee if knee is None else knee
    if k not in ("up", "down"):
        raise CpgaitError(f"knee = {k!r} is not allowed; 'up' or 'down' is required")
    return k


def _wrap(a):
    return (a + np.pi) % (2.0 * np.pi) - np.pi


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


def _planar_fk(leg, a, b):
    l1, l2, l3 = _lengths(leg)
    return l1 + l2 * np.cos(a) + l3 * np.cos(a + b), l2 * np.sin(a) + l3 * np.sin(a + b)


@lru_cache(maxsize=64)
def _planar_consts(leg, knee: str):
    """Cached boundary data of the planar workspace of (leg, knee): per arc (4,) the centre (4, 2),
    radius, start angle, span, femur-angle offset and fixed-joint masks, and the constant candidate
    points (arc end points and crossings of the coxa axis) as joint angles ``(k,)``, ``(k,)``."""
    lo, hi = _consts(leg, knee)[:2]
    l2, l3 = leg.femur_m, leg.tibia_m
    arcs = _arcs(leg, lo, hi)
    centre = np.array([c for c, *_ in arcs])
    radius = np.array([r for _, r, *_ in arcs])
    t0 = np.array([t for _, _, t, *_ in arcs])
    span = np.array([t1 - t0_ for _, _, t0_, t1, *_ in arcs])
    is_b = np.array([kind == "b" for *_, kind, _ in arcs])
    fixed = np.array([f for *_, f in arcs])
    offset = np.where(is_b, np.angle(l2 + l3 * np.exp(1j * fixed)), 0.0)
    const_a, const_b = [], []
    for k in range(4):
        ts = [t0[k], t0[k] + span[k]]                               # arc end points (box corners)
        if radius[k] >= abs(centre[k, 0]):                          # crossings of the axis rho = 0
            h = np.sqrt(radius[k] ** 2 - centre[k, 0] ** 2)
            for zc in (centre[k, 1] + h, centre[k, 1] - h):
                dc = (np.arctan2(zc - centre[k, 1], -centre[k, 0]) - t0[k]) % (2.0 * np.pi)
                if dc <= span[k] + 1e-12:
                    ts.append(t0[k] + min(dc, span[k]))
        for t in ts:
            const_a.append(t - offset[k] if is_b[k] else fixed[k])
            const_b.append(fixed[k] if is_b[k] else t - fixed[k])
    return centre, radius, t0, span, is_b, fixed, offset, np.array(const_a), np.array(const_b)


def _nearest_planar(leg, u, z, lo, hi, knee):
    """Nearest point of the planar workspace {(rho, z) : limits, rho >= 0} to ``(u, z)`` ``(m,)``.

    Exact: the candidates are the target itself and its projection on the coxa axis rho = 0 (each
    when reachable), the nearest points of the four boundary arcs (when at rho >= 0), the arcs' end
    points and their crossings of the axis rho = 0. Returns femur and tibia angles ``(m,)`` each.
    """
    centre, radius, t0, span, is_b, fixed, offset, const_a, const_b = _planar_consts(leg, knee)
    m = u.shape[0]
    # nearest point of each arc: the radial projection if within the arc, else the nearer end
    theta = np.arctan2(z[:, None] - centre[:, 1], u[:, None] - centre[:, 0])        # (m, 4)
    delta = (theta - t0) % (2.0 * np.pi)
    t = np.where(delta <= span, t0 + delta, np.where(2.0 * np.pi - delta < delta - span, t0, t0 + span))
    arc_a = np.where(is_b, t - offset, fixed)
    arc_b = np.where(is_b, fixed, t - fixed)
    # the target itself (inside the planar region when only the coxa limit is violated) and its
    # projection on the coxa axis, each if reachable
    _, _, lo_tol, hi_tol, r2_min, r2_max = _consts(leg, knee)
    pts = np.zeros((2, m, 3))
    pts[0, :, 0] = np.maximum(u, 0.0)
    pts[:, :, 2] = z
    q_x, r2_x = _analytic_ik_r2(leg, pts, knee)                                      # (2, m, 3)
    ok_x = np.all((q_x[..., 1:] >= lo_tol[1:]) & (q_x[..., 1:] <= hi_tol[1:]), axis=-1)
    ok_x &= (r2_x <= r2_max) & (r2_x >= r2_min)
    a_all = np.concatenate([arc_a, np.broadcast_to(const_a, (m, const_a.size)), q_x[..., 1].T], axis=1)
    b_all = np.concatenate([arc_b, np.broadcast_to(const_b, (m, const_b.size)), q_x[..., 2].T], axis=1)
    cu, cz = _planar_fk(leg, a_all, b_all)
    dist2 = (cu - u[:, None]) ** 2 + (cz - z[:, None]) ** 2
    valid = cu >= -1e-12
    valid[:, -2:] = ok_x.T
    dist2[~valid] = np.inf
    k = np.argmin(dist2, axis=1)
    rows = np.arange(m)
    return np.clip(a_all[rows, k], lo[1], hi[1]), np.clip(b_all[rows, k], lo[2], hi[2])


def _nearest_reachable(leg, p, knee: str, lo, hi):
    """Joint angles ``(m, 3)`` inside the limits whose foot is nearest to ``p`` ``(m, 3)`` [hip frame].

    The workspace is a solid of revolution of the planar region about the coxa axis over the coxa
    range: the nearest point lies in the half-plane of the target's azimuth, or of the nearer coxa limit.
    """
    phi = np.arctan2(p[:, 1], p[:, 0])
    rho = np.hypot(p[:, 0], p[:, 1])
    d_lo = np.abs(_wrap(phi - lo[0]))
    d_hi = np.abs(_wrap(phi - hi[0]))
    in_range = (phi >= lo[0]) & (phi <= hi[0])
    q1 = np.where(in_range, phi, np.where(d_lo <= d_hi, lo[0], hi[0]))
    u = rho * np.cos(phi - q1)
    a, b = _nearest_planar(leg, u, p[:, 2], lo, hi, knee)
    return np.stack([q1, a, b], axis=-1)


def _solve(leg, p_hip, knee):
    """Analytic IK plus, for unreachable targets, the nearest reachable solution.

    Returns ``q (..., 3)`` (nearest reachable where unreachable), ``bad (...)`` and ``miss_m (...)``.
    """
    p_in = np.asarray(p_hip, dtype=float)
    check_shape("p_hip", p_in, (3,))
    if not np.isfinite(p_in).all():
        raise CpgaitError("foot target is not finite (NaN or inf)")
    shape = p_in.shape[:-1]
    p = p_in.reshape(-1, 3)
    knee = _knee_of(leg, knee)
    lo, hi, lo_tol, hi_tol, r2_min, r2_max = _consts(leg, knee)
    q, r2 = _analytic_ik_r2(leg, p, knee)
    ok = (q >= lo_tol) & (q <= hi_tol)
    bad = ~(ok[:, 0] & ok[:, 1] & ok[:, 2] & (r2 <= r2_max) & (r2 >= r2_min))
    miss = np.zeros(bad.shape)
    if bad.any():
        idx = np.nonzero(bad)
        q_n = _nearest_reachable(leg, p[idx], knee, lo, hi)
        q[idx] = q_n
        miss[idx] = np.linalg.norm(fk_hip(leg, q_n) - p[idx], axis=-1)
        # a target the nearest-point search reaches to round-off is not a miss
        tiny = bad & (miss <= _MISS_TOL_M)
        miss[tiny] = 0.0
        bad &= ~tiny
    return q.reshape(shape + (3,)), bad.reshape(shape), miss.reshape(shape)


def _reason(leg, p, knee) -> str:
    """Why the hip-frame target ``p (3,)`` is unreachable, in words."""
    knee = _knee_of(leg, knee)
    lo, hi = _consts(leg, knee)[:2]
    _, l2, l3 = _lengths(leg)
    q, r = _analytic_ik(leg, np.asarray(p, dtype=float), knee)
    r = float(r)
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


def joint_margin_rad(leg, q) -> np.ndarray:
    """Distance [rad] of each joint angle ``q (..., 3)`` to its nearer limit (negative = outside)."""
    lo, hi = _limits(leg)
    q = np.asarray(q, dtype=float)
    return np.minimum(q - lo, hi - q)


# --------------------------------------------------------------------------------------------
# body frame
# --------------------------------------------------------------------------------------------

def _frames(spec):
    """``(xyz (n, 3), rot (n, 3, 3))``: mount points and hip -> body rotations (cached on the spec)."""
    frames = getattr(spec, "hip_frames", None)
    if frames is not None:
        return frames
    t = _transforms(spec.mount_xyz_m, spec.mount_yaw_rad)
    return t[:, :3, 3].copy(), t[:, :3, :3].copy()


def _transforms(mount_xyz_m, mount_yaw_rad) -> np.ndarray:
    """Homogeneous hip -> body transforms ``(n_legs, 4, 4)`` of mounts ``(n, 3)`` [m], yaws ``(n,)`` [rad]."""
    xyz = np.asarray(mount_xyz_m, dtype=float)
    yaw = np.asarray(mount_yaw_rad, dtype=float)
    t = np.zeros((len(yaw), 4, 4))
    c, s = np.cos(yaw), np.sin(yaw)
    t[:, 0, 0], t[:, 0, 1], t[:, 1, 0], t[:, 1, 1] = c, -s, s, c
    t[:, 2, 2] = t[:, 3, 3] = 1.0
    t[:, :3, 3] = xyz
    return t


def _check_legs(spec, name, arr):
    check_shape(name, arr, (spec.n_legs, 3))


def hip_from_body(spec, p_body) -> np.ndarray:
    """Per-leg hip-frame coordinates ``(..., n_legs, 3)`` of body-frame points ``(..., n_legs, 3)`` [m]."""
    p = np.asarray(p_body, dtype=float)
    _check_legs(spec, "p_body", p)
    xyz, rot = _frames(spec)
    # p_hip = R^T (p - mount), as row vectors: (p - mount) @ R
    return np.matmul((p - xyz)[..., None, :], rot)[..., 0, :]


def body_from_hip(spec, p_hip) -> np.ndarray:
    """Body-frame coordinates ``(..., n_legs, 3)`` of per-leg hip-frame points ``(..., n_legs, 3)`` [m]."""
    p = np.asarray(p_hip, dtype=float)
    _check_legs(spec, "p_hip", p)
    xyz, rot = _frames(spec)
    return np.matmul(rot, p[..., None])[..., 0] + xyz


def foot_body_from_q(spec, q) -> np.ndarray:
    """Foot positions ``(..., n_legs, 3)`` [m, body frame] from joint angles ``(..., n_legs, 3)`` [rad]."""
    q = np.asarray(q, dtype=float)
    _check_legs(spec, "q", q)
    return body_from_hip(spec, fk_hip(spec.leg, q))


def q_from_foot_body(spec, p_body, *, clamp: bool = False, knee: str | None = None):
    """Joint angles ``(..., n_legs, 3)`` [rad] for body-frame foot targets ``(..., n_legs, 3)`` [m].

    Joint limits and reach are enforced per leg: an unreachable target raises :class:`WorkspaceError`
    naming the leg (e.g. ``leg RH``), the target [mm, body frame] and the miss [mm]. With ``clamp=True``
    (the control loop) returns ``(q, clamped)``: unreachable targets are replaced by their nearest
    reachable point and ``clamped (..., n_legs)`` marks them (count them as ``ik_clamped_steps``).
    """
    p = np.asarray(p_body, dtype=float)
    p_hip = hip_from_body(spec, p)
    q, bad, miss = _solve(spec.leg, p_hip, knee)
    if clamp:
        return q, bad
    if bad.any():
        names = spec.leg_names
        _raise_first(spec.leg, lambda w: names[w[-1]], p, p_hip, bad, miss, knee, "body", "foot target")
    return q


def workspace_miss_body(spec, p_body, *, knee: str | None = None) -> np.ndarray:
    """Distance [m] ``(..., n_legs)`` from each body-frame foot target to its leg's workspace; 0 inside."""
    return workspace_miss_hip(spec.leg, hip_from_body(spec, p_body), knee=knee)


def check_reachable(spec, p_body, *, what: str = "foot path", knee: str | None = None) -> None:
    """Validate a whole planned foot path ``(..., n_legs, 3)`` [m, body frame] up-front.

    Raises :class:`WorkspaceError` for the worst offending target: which leg, where [mm], by how much
    [mm] and why (beyond reach, or which joint limit), e.g. to reject a ``--stroke-mm`` /
    ``--step-height-mm`` that leaves a leg's workspace before a run starts.
    """
    p = np.asarray(p_body, dtype=float)
    p_hip = hip_from_body(spec, p)
    _, bad, miss = _solve(spec.leg, p_hip, knee)
    if bad.any():
        names = spec.leg_names
        _raise_first(spec.leg, lambda w: names[w[-1]], p, p_hip, bad, miss, knee, "body", what)
