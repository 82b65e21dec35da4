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
* **Topologies** (``LegSpec.topology``; the same joint angles, FK and IK in the hip frame, only the
  hip frame's orientation in the body frame differs, a topology code the compiled kernels dispatch
  on, :data:`TOPOLOGIES`):

  - ``yaw-pitch-pitch`` (code 0): the hip frame as above, z up; the coxa turns about the vertical.
  - ``roll-pitch-pitch`` (code 1, a mammal's leg): the coxa axis is the body's x (hip abduction),
    the femur and tibia pitch about the body's -y: hip frame ``x = -z_body`` (the leg straight down
    at ``q = 0``), ``y = y_body``, ``z = x_body``, origin at the mount (mount yaws are 0). Positive
    coxa angles swing the foot towards +y (out for a left leg); ``knee = "down"`` (``q3 > 0``) bends
    the knee back.

  - ``generic`` (code 2): any other 3-hinge chain of an imported model (a tilted coxa axis, a
    yaw-roll-pitch leg, a lateral hip offset). The hip frame is the yaw-pitch-pitch one (z up, x
    along the mount yaw); each leg's chain is its own, in ``LegFrames.axes`` / ``links`` (the joint
    axes and the offsets joint -> joint -> foot at ``q = 0``): FK by rotations about the axes
    (product of exponentials, :func:`_chain`), IK by damped least squares (:func:`dls_ik`, joint
    limits clamped every iteration), warm-started from the leg's previous angles in the step loop
    (:data:`DLS_MAX_ITER` iterations) and from its seed (the neutral stance) in the numpy API
    (:data:`DLS_COLD_ITER`). Its workspace clamp is the nearest point the solver converges to (a
    local nearest point: the chain's workspace has no closed form); the closed forms dispatch first.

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

**Compiled kernels** (numba, ``cache=True``; with ``NUMBA_DISABLE_JIT=1`` the same source runs as
plain Python). They are the one implementation: the numpy API below loops them.

* :func:`fk_hip_into` ``(l1, l2, l3, q (3,), out (3,))``: FK of one leg.
* :func:`ik_hip_into` ``(px, py, pz, c, q_out (3,)) -> (bad, miss_m)``: IK of one hip-frame target
  with the exact nearest-point clamp; ``c`` is the :class:`IKConsts` of ``ik_consts(leg, knee)``.
* :func:`hip_from_body_into` / :func:`body_from_hip_into` ``(frames, i, x, y, z, out (3,))`` and
  :func:`foot_body_into` ``(frames, i, q (3,), out (3,))``: the frames of leg ``i``, ``frames`` the
  :class:`LegFrames` of ``leg_frames(robot)``.
* :func:`q_from_feet_body_into` ``(frames, c, feet_body (N, 3), q_out (N, 3), bad_out (N,),
  miss_out (N,), max_iter)``: body-frame IK of every leg of one step.
* :func:`ik_leg_into` ``(frames, i, px, py, pz, c, q (3,), max_iter) -> (bad, miss_m)``: the IK of
  leg ``i`` dispatched on its topology (the generic leg starting from ``q``'s angles);
  :func:`dls_ik` the generic leg's damped least squares.
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import NamedTuple

import numpy as np
from numba import njit

from .errors import CpgaitError, check_shape
from .legs import JOINTS

LIMIT_TOL_RAD = 1e-9
"""Joint angles this far outside a limit still count as inside (round-off of IK)."""

REACH_TOL_M = 1e-12
"""Reach tolerance [m] before a target counts as beyond the femur-tibia reach."""

_MISS_TOL_M = 1e-9
_TWO_PI = 2.0 * np.pi
_AXIS_TOL_M = 1e-12   # a boundary candidate this far behind the coxa axis still counts (round-off)

TOPOLOGIES = ("yaw-pitch-pitch", "roll-pitch-pitch", "generic")
"""Leg topologies; the index is the code the compiled kernels dispatch on (``LegFrames.topology``)."""

GENERIC = 2
"""The code of the ``generic`` topology: any 3-hinge chain, FK by rotations, IK by damped least squares."""

DLS_MAX_ITER = 8
"""Iteration cap of the damped least-squares IK in the step loop (warm-started from the last step's angles)."""

DLS_COLD_ITER = 100
"""Iteration cap of the damped least-squares IK started from a leg's seed angles (the numpy API)."""

DLS_TOL_M = 1e-10
"""The damped least-squares IK stops once the foot is this close to its target [m]."""

DLS_DAMPING = 1e-3
"""Initial damping of the damped least-squares IK, relative to the diagonal of J^T J (Marquardt);
divided by 5 after every step that lowers the error, multiplied by 10 after one that does not."""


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
# constants of the compiled kernels, built once per (leg, knee) / robot
# --------------------------------------------------------------------------------------------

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


class LegFrames(NamedTuple):
    """The legs of a robot for the compiled kernels (build: :func:`leg_frames`): ``lengths (3,)``
    L1, L2, L3 [m], ``mount (N, 3)`` [m] hip origins in the body frame, ``yaw_c``, ``yaw_s (N,)``
    cosine and sine of the mount yaws, ``topology`` the leg's code in :data:`TOPOLOGIES`.

    Generic legs (:data:`GENERIC`) add their chains at ``q = 0``, in each leg's hip frame: ``axes
    (N, 3, 3)`` unit joint axes (rows: coxa, femur, tibia), ``links (N, 3, 3)`` [m] the offsets
    hip origin -> femur joint, femur -> tibia joint, tibia joint -> foot, and ``seed (N, 3)`` [rad]
    the angles the IK starts from without a previous solution (the neutral stance at import). For
    the closed-form topologies they are empty ``(0, 3, 3)``, ``(0, 3)``."""

    lengths: np.ndarray
    mount: np.ndarray
    yaw_c: np.ndarray
    yaw_s: np.ndarray
    topology: int
    axes: np.ndarray
    links: np.ndarray
    seed: np.ndarray


def _lengths(leg):
    return float(leg.coxa_m), float(leg.femur_m), float(leg.tibia_m)


def _limits(leg):
    return np.asarray(leg.lower_rad, dtype=float), np.asarray(leg.upper_rad, dtype=float)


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


def _knee_of(leg, knee):
    k = leg.knee if knee is None else knee
    if k not in ("up", "down"):
        raise CpgaitError(f"knee = {k!r} is not allowed; 'up' or 'down' is required")
    return k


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


def _arrays(*arrays):
    # not flagged read-only: numba types a read-only array through a slow path on every call
    return [np.ascontiguousarray(a) for a in arrays]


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


def _leg_frames(spec) -> LegFrames:
    xyz, yaw = _frames(spec)
    code = topology_code(spec.leg)
    if code == GENERIC:
        chains = generic_chains(spec)
        axes, links, seed = (np.array([ch[k] for ch in chains], dtype=float) for k in range(3))
    else:
        axes, links, seed = np.zeros((0, 3, 3)), np.zeros((0, 3, 3)), np.zeros((0, 3))
    return LegFrames(*_arrays(np.array(_lengths(spec.leg)), xyz, np.cos(yaw), np.sin(yaw)), code,
                     *_arrays(axes, links, seed))


def generic_chains(spec) -> list:
    """Per leg ``(axes (3, 3), links (3, 3) [m], seed (3,) [rad])`` of a generic-topology robot,
    from its :class:`~cpgait.robots.spec.ModelLeg` entries (:class:`LegFrames`)."""
    legs = getattr(getattr(spec, "model", None), "legs", None)
    if not legs or any(getattr(ml, "axes", None) is None for ml in legs):
        raise CpgaitError(f"robot {spec.name!r}: leg.topology = 'generic' needs every [[model.leg]] to give its "
                          f"chain (axes, links_m, seed_deg); none given")
    return [(np.reshape(ml.axes, (3, 3)), np.reshape(ml.links_m, (3, 3)), np.asarray(ml.seed_rad)) for ml in legs]


def topology_code(leg) -> int:
    """The code of ``leg``'s topology in :data:`TOPOLOGIES` (a leg without one: yaw-pitch-pitch)."""
    return TOPOLOGIES.index(getattr(leg, "topology", TOPOLOGIES[0]))


@lru_cache(maxsize=64)
def _leg_frames_cached(spec) -> LegFrames:
    return _leg_frames(spec)


def leg_frames(spec) -> LegFrames:
    """The :class:`LegFrames` of robot ``spec`` (cached per robot: do not modify its arrays)."""
    try:
        return _leg_frames_cached(spec)
    except TypeError:  # an unhashable robot description
        return _leg_frames(spec)


def _frames(spec):
    """``(mount xyz (n, 3) [m], mount yaw (n,) [rad])`` as arrays."""
    return np.asarray(spec.mount_xyz_m, dtype=float), np.asarray(spec.mount_yaw_rad, dtype=float)


# --------------------------------------------------------------------------------------------
# compiled kernels: one leg
# --------------------------------------------------------------------------------------------

# The per-leg functions that take the legs' constants (``frames``, ``c``: named tuples of arrays) are
# inlined into their callers (``inline="always"``): a call would cost the reference counts of every
# array, more than the arithmetic. The arithmetic on scalars is a plain compiled call, which LLVM
# inlines itself: numba's inlining types and lowers every copy again, and inlining those too cost a
# third more of the step loop's cold compile for no run-time gain (docs/benchmarks.md#cold-start-issue-23).
_INLINE = dict(cache=True, inline="always")
_LEG = dict(cache=True)


@njit(**_LEG)
def _fk(l1, l2, l3, q1, q2, q3):
    """Foot (x, y, z) [m, hip frame] of joint angles q1, q2, q3 [rad] (module docstring)."""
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
def hip_from_mount(topology, c, s, dx, dy, dz):
    """Hip-frame coordinates of the body-frame offset (dx, dy, dz) [m] from a mount of yaw cosine
    ``c`` and sine ``s``, for leg topology code ``topology`` (module docstring)."""
    if topology == 1:      # roll-pitch-pitch: hip x = -z, y = y, z = x
        return -dz, dy, dx
    return c * dx + s * dy, c * dy - s * dx, dz


@njit(**_INLINE)
def mount_from_hip(topology, c, s, x, y, z):
    """The inverse of :func:`hip_from_mount`: the body-frame offset from the mount of a hip-frame point."""
    if topology == 1:
        return z, y, -x
    return c * x - s * y, s * x + c * y, z


@njit(**_INLINE)
def _hip_from_body(frames, i, x, y, z):
    return hip_from_mount(frames.topology, frames.yaw_c[i], frames.yaw_s[i], x - frames.mount[i, 0],
                          y - frames.mount[i, 1], z - frames.mount[i, 2])


@njit(**_INLINE)
def hip_from_body_into(frames, i, x, y, z, out):
    """Hip-frame coordinates ``out (3,)`` of leg ``i`` of the body-frame point (x, y, z) [m]."""
    hx, hy, hz = _hip_from_body(frames, i, x, y, z)
    out[0] = hx
    out[1] = hy
    out[2] = hz


@njit(**_INLINE)
def _body_from_hip(frames, i, x, y, z):
    bx, by, bz = mount_from_hip(frames.topology, frames.yaw_c[i], frames.yaw_s[i], x, y, z)
    return bx + frames.mount[i, 0], by + frames.mount[i, 1], bz + frames.mount[i, 2]


@njit(**_INLINE)
def body_from_hip_into(frames, i, x, y, z, out):
    """Body-frame coordinates ``out (3,)`` of the point (x, y, z) [m] in the hip frame of leg ``i``."""
    bx, by, bz = _body_from_hip(frames, i, x, y, z)
    out[0] = bx
    out[1] = by
    out[2] = bz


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
def _fk_many(l1, l2, l3, q, out):
    for k in range(q.shape[0]):
        out[k, 0], out[k, 1], out[k, 2] = _fk(l1, l2, l3, q[k, 0], q[k, 1], q[k, 2])


@njit(cache=True)
def _ik_many(p, c, q_out, bad_out, miss_out):
    for k in range(p.shape[0]):
        q_out[k, 0], q_out[k, 1], q_out[k, 2], bad_out[k], miss_out[k] = _ik_hip(p[k, 0], p[k, 1], p[k, 2], c)


@njit(cache=True)
def _ik_legs_many(frames, c, p, q_out, bad_out, miss_out, max_iter):
    for k in range(p.shape[0]):
        for i in range(p.shape[1]):
            bad_out[k, i], miss_out[k, i] = ik_leg_into(frames, i, p[k, i, 0], p[k, i, 1], p[k, i, 2], c, q_out[k, i],
                                                        max_iter)


@njit(cache=True)
def _hip_from_body_many(frames, p, out):
    for k in range(p.shape[0]):
        for i in range(p.shape[1]):
            out[k, i, 0], out[k, i, 1], out[k, i, 2] = _hip_from_body(frames, i, p[k, i, 0], p[k, i, 1], p[k, i, 2])


@njit(cache=True)
def _body_from_hip_many(frames, p, out):
    for k in range(p.shape[0]):
        for i in range(p.shape[1]):
            out[k, i, 0], out[k, i, 1], out[k, i, 2] = _body_from_hip(frames, i, p[k, i, 0], p[k, i, 1], p[k, i, 2])


@njit(cache=True)
def _foot_body_many(frames, q, out):
    for k in range(q.shape[0]):
        for i in range(q.shape[1]):
            out[k, i, 0], out[k, i, 1], out[k, i, 2] = _foot_body(frames, i, q[k, i, 0], q[k, i, 1], q[k, i, 2])


def _rows(arr, width: int) -> np.ndarray:
    """``arr (..., width)`` as a C-contiguous float ``(m, width)`` array."""
    return np.ascontiguousarray(arr, dtype=float).reshape(-1, width)


# --------------------------------------------------------------------------------------------
# hip frame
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


def joint_margin_rad(leg, q) -> np.ndarray:
    """Distance [rad] of each joint angle ``q (..., 3)`` to its nearer limit (negative = outside)."""
    lo, hi = _limits(leg)
    q = np.asarray(q, dtype=float)
    return np.minimum(q - lo, hi - q)


# --------------------------------------------------------------------------------------------
# body frame
# --------------------------------------------------------------------------------------------

ROLL_HIP_ROTATION = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
"""Hip -> body rotation of a roll-pitch-pitch leg (columns: the hip x, y, z axes in the body frame)."""


def hip_quat(yaw_rad: float, topology: str = TOPOLOGIES[0]) -> tuple[float, float, float, float]:
    """The hip -> body rotation of a leg as a unit quaternion (w, x, y, z): a turn by the mount yaw
    about z, or for a roll-pitch-pitch leg :data:`ROLL_HIP_ROTATION` (a quarter turn about y)."""
    if topology == "roll-pitch-pitch":
        return (math.sqrt(0.5), 0.0, math.sqrt(0.5), 0.0)
    return (math.cos(yaw_rad / 2), 0.0, 0.0, math.sin(yaw_rad / 2))


def _transforms(mount_xyz_m, mount_yaw_rad, topology: str = TOPOLOGIES[0]) -> np.ndarray:
    """Homogeneous hip -> body transforms ``(n_legs, 4, 4)`` of mounts ``(n, 3)`` [m], yaws ``(n,)`` [rad]
    and the legs' ``topology``."""
    xyz = np.asarray(mount_xyz_m, dtype=float)
    yaw = np.asarray(mount_yaw_rad, dtype=float)
    t = np.zeros((len(yaw), 4, 4))
    c, s = np.cos(yaw), np.sin(yaw)
    t[:, 0, 0], t[:, 0, 1], t[:, 1, 0], t[:, 1, 1] = c, -s, s, c
    t[:, 2, 2] = t[:, 3, 3] = 1.0
    if topology == "roll-pitch-pitch":
        t[:, :3, :3] = ROLL_HIP_ROTATION
    t[:, :3, 3] = xyz
    return t


def _check_legs(spec, name, arr):
    check_shape(name, arr, (spec.n_legs, 3))


def _per_leg(kernel, spec, name, arr) -> np.ndarray:
    """Apply the per-leg kernel ``kernel(frames, (m, N, 3), out)`` to ``arr (..., N, 3)``."""
    a = np.asarray(arr, dtype=float)
    _check_legs(spec, name, a)
    flat = np.ascontiguousarray(a).reshape(-1, spec.n_legs, 3)
    out = np.empty(flat.shape)
    kernel(leg_frames(spec), flat, out)
    return out.reshape(a.shape)


def hip_from_body(spec, p_body) -> np.ndarray:
    """Per-leg hip-frame coordinates ``(..., n_legs, 3)`` of body-frame points ``(..., n_legs, 3)`` [m]."""
    return _per_leg(_hip_from_body_many, spec, "p_body", p_body)


def body_from_hip(spec, p_hip) -> np.ndarray:
    """Body-frame coordinates ``(..., n_legs, 3)`` of per-leg hip-frame points ``(..., n_legs, 3)`` [m]."""
    return _per_leg(_body_from_hip_many, spec, "p_hip", p_hip)


def foot_body_from_q(spec, q) -> np.ndarray:
    """Foot positions ``(..., n_legs, 3)`` [m, body frame] from joint angles ``(..., n_legs, 3)`` [rad]."""
    return _per_leg(_foot_body_many, spec, "q", q)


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
