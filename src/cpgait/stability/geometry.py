"""Static stability geometry and the pressure-centre reference generators (chapter section 5.1).

Everything here is a pure function of foot positions on the ground plane, ``xy`` in metres in
one common frame (world or body; the functions do not care, as long as the point and the feet
share it).

Support polygon and margins
    :func:`support_polygon`           convex hull of the feet in support, counter-clockwise
    :func:`static_stability_margin`   McGhee & Frank (1968) static stability margin (SSM)
    :func:`longitudinal_stability_margin`  McGhee & Frank's longitudinal margin (along x)
    :func:`ssm_series`                the SSM over a time series / batch (compiled)
    :func:`best_margin`, :func:`best_margin_series`  the largest SSM any point can have on a
                                      support (its largest inscribed circle): what a perfect
                                      COP controller would reach, the bound of a stability loop

Pressure-centre reference generators (PCRG), chapter section 5.1
    :func:`balanced_forces_point`     Eq. 5.1, force-weighted mean of the feet (BFP);
                                      also the measured centre of pressure (COP), see
                                      :func:`centre_of_pressure`
    :func:`area_centroid`             Eq. 5.2, centroid of the polygon's area (AC)
    :func:`contour_centroid`          Eq. 5.3 (with the erratum of docs/conventions.md), centroid of the
                                      polygon's perimeter (CC)
    :func:`pcrg_reference`, :func:`pcrg_reference_batch`  the reference of a PCRG kind

Sign convention of the margins: positive when the point is inside the support polygon, negative
outside, zero on the boundary. With fewer than three feet down (or all of them on one line) the
"polygon" has no interior, so the margin is minus the distance from the point to the support
segment (two feet, or collinear feet) or to the single foot; it is never positive. With no foot
down the margin is the constant :data:`NO_SUPPORT_SSM_M` (-1 m): finite, so the mean over a run
stays finite, and more negative than any margin of a robot whose feet span less than a metre, so a
run that loses all support shows it in both the mean and the minimum. Every margin function takes
``no_support=`` to pick another value.

Degenerate geometry is decided with a tolerance relative to the size of the foot set: two feet
closer than 1e-11 times the bounding-box diagonal are one foot, three feet whose cross product is
below 1e-10 times the squared diagonal are collinear (``_geometry_kernel._CROSS_TOL``, ``_DUP_TOL2``).

The geometry itself (Andrew's monotone-chain hull, the margins, the centroids, the PCRG points)
is compiled once in :mod:`cpgait.stability._geometry_kernel`; the functions here validate their inputs and
call it, one step at a time or looped over any leading axes (:func:`ssm_series`,
:func:`pcrg_reference_batch`: a time series or a batch of robots, about 0.5 us a row). The
step loop (:mod:`cpgait.pipeline.step`) calls the same kernels.
"""

from __future__ import annotations

import math

import numpy as np

from . import _geometry_kernel
from .pcrg import PCRG_CODES, PCRG_KINDS, pcrg_point, pcrg_rows
from ..errors import CpgaitError, check_choice, check_shape

__all__ = [
    "CONTACT_THRESHOLD_N", "NO_SUPPORT_SSM_M", "PCRG_KINDS", "loaded_centre_of_pressure",
    "support_polygon", "static_stability_margin",
    "longitudinal_stability_margin", "ssm_series", "best_margin", "best_margin_series", "balanced_forces_point", "centre_of_pressure",
    "area_centroid", "contour_centroid", "pcrg_reference", "pcrg_reference_batch",
]

CONTACT_THRESHOLD_N: float = 0.5
"""The one definition of support [N]: a foot whose measured normal force exceeds it carries load.
The support polygon, the measured centre of pressure (Eq. 5.1 over the loaded feet only, see
:func:`loaded_centre_of_pressure`) and the contact metrics (:mod:`cpgait.pipeline.metrics_contact`)
all use it. 0.5 N is ~3 % of a quadruped foot's share of the 16 N weight, above MuJoCo's contact
noise and about a FlexiForce A201's resolution on a 10-bit ADC."""

NO_SUPPORT_SSM_M: float = -1.0
"""Margin [m] reported when no foot is in support (see the module docstring)."""


#: The kinds with a reference of the feet of one step (``sway`` needs the planned cycle: the step loop).
_REFERENCE_KINDS = tuple(k for k in PCRG_KINDS if k not in ("none", "sway"))



def _finite(name: str, arr: np.ndarray) -> None:
    # np.isfinite(...).all() is ~4x cheaper than errors.check_finite on the per-step hot path
    if not np.isfinite(arr).all():
        raise CpgaitError(f"{name} holds NaN or inf; finite values are required")


def _as_polygon(polygon) -> tuple[np.ndarray, np.ndarray]:
    """Validate an (m, 2) vertex array; return its x and y columns as contiguous arrays (order kept)."""
    arr = np.asarray(polygon, dtype=float)
    if arr.size == 0:
        return np.zeros(0), np.zeros(0)
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise CpgaitError(f"polygon has shape {arr.shape}; expected (m, 2)")
    _finite("polygon", arr)
    return np.ascontiguousarray(arr[:, 0]), np.ascontiguousarray(arr[:, 1])


def _as_point(name: str, point_xy) -> tuple[float, float]:
    arr = np.asarray(point_xy, dtype=float)
    if arr.shape != (2,):
        raise CpgaitError(f"{name} has shape {arr.shape}; expected (2,)")
    _finite(name, arr)
    x, y = arr.tolist()
    return x, y


def _feet_and_mask(feet_xy, in_support):
    feet = np.asarray(feet_xy, dtype=float)
    if feet.ndim != 2 or feet.shape[1] != 2:
        raise CpgaitError(f"feet_xy has shape {feet.shape}; expected (n_legs, 2)")
    _finite("feet_xy", feet)
    mask = np.asarray(in_support, dtype=bool)
    if mask.shape != feet.shape[:1]:
        raise CpgaitError(f"in_support has shape {mask.shape}; expected ({feet.shape[0]},)")
    return feet, mask


# ----------------------------------------------------------------------------------------------
# public single-step API

def support_polygon(feet_xy, in_support) -> np.ndarray:
    """Convex support polygon of the feet in support.

    feet_xy: (n_legs, 2) foot positions [m]; in_support: (n_legs,) bool.
    Returns the hull vertices (m, 2) [m], counter-clockwise, without repeated or collinear
    vertices: m = 0 with no foot down, 1 for one foot (or coincident feet), 2 for two feet or any
    number of collinear feet (the two end points of the support segment), otherwise >= 3.
    """
    feet, mask = _feet_and_mask(feet_xy, in_support)
    sel = feet[mask]
    out = np.empty((len(sel), 2))
    h = _geometry_kernel.hull_into(np.ascontiguousarray(sel[:, 0]), np.ascontiguousarray(sel[:, 1]), len(sel), out)
    return out[:h].copy()


def static_stability_margin(point_xy, polygon, no_support: float = NO_SUPPORT_SSM_M) -> float:
    """Static stability margin (McGhee & Frank, 1968) of a point for a convex support polygon.

    point_xy: (2,) [m], the vertical projection of the COG or a measured COP.
    polygon: (m, 2) [m] convex polygon vertices in order (either orientation), e.g. the output of
    :func:`support_polygon`. Returns [m]: the smallest distance to the polygon's edges when the
    point is inside, minus the distance to the polygon when outside; for m = 1 or 2 (or collinear
    vertices) minus the distance to the foot / support segment; ``no_support`` for m = 0.
    """
    px, py = _as_point("point_xy", point_xy)
    xs, ys = _as_polygon(polygon)
    return _geometry_kernel.ssm_point(px, py, xs, ys, len(xs), float(no_support))


def best_margin(polygon, no_support: float = NO_SUPPORT_SSM_M) -> tuple[float, np.ndarray]:
    """The largest static stability margin any point can have on a convex support polygon.

    polygon: (m, 2) [m], convex, either orientation (e.g. :func:`support_polygon`). Returns
    ``(r, centre)``: r [m] the radius of the polygon's largest inscribed circle and centre (2,) [m]
    its centre (the Chebyshev centre), so ``static_stability_margin(centre, polygon) == r`` and no
    point has a larger margin. r = 0 for a foot or a support segment (centre: its middle),
    ``no_support`` for m = 0 (centre NaN).
    """
    xs, ys = _as_polygon(polygon)
    out = np.empty((len(xs), 2))
    h = _geometry_kernel.hull_into(xs, ys, len(xs), out)   # counter-clockwise, no collinear vertices
    r, cx, cy = _geometry_kernel.best_margin(np.ascontiguousarray(out[:h, 0]), np.ascontiguousarray(out[:h, 1]),
                                             h, float(no_support))
    return float(r), np.array([cx, cy])


def longitudinal_stability_margin(point_xy, polygon, no_support: float = NO_SUPPORT_SSM_M) -> float:
    """Longitudinal stability margin (McGhee & Frank, 1968): the margin along the x axis.

    point_xy: (2,) [m]; polygon: (m, 2) [m] convex, either orientation.
    The line through the point parallel to x cuts the polygon in an interval [x_rear, x_front];
    the margin is min(x_front - x, x - x_rear) [m]: positive inside, negative (minus the distance
    along x to the nearest end) outside. When that line misses the polygon there is no
    longitudinal distance, and the margin falls back to minus the Euclidean distance to the
    polygon (so it is finite and negative). ``no_support`` for m = 0.
    """
    px, py = _as_point("point_xy", point_xy)
    vx, vy = _as_polygon(polygon)
    m = len(vx)
    if m == 0:
        return float(no_support)
    poly = list(zip(vx.tolist(), vy.tolist()))
    xs = [p[0] for p in poly if p[1] == py]
    for i in range(m if m > 1 else 0):
        (ax, ay), (bx, by) = poly[i], poly[(i + 1) % m]
        if (ay - py) * (by - py) < 0.0:
            xs.append(ax + (py - ay) * (bx - ax) / (by - ay))
    if not xs:   # the point is outside: minus its distance to the polygon
        return _geometry_kernel.ssm_point(px, py, vx, vy, m, float(no_support))
    return min(px - min(xs), max(xs) - px)


def balanced_forces_point(feet_xy, forces) -> np.ndarray:
    """Balanced forces point, Eq. 5.1: r = sum_i f_i r_i / sum_i f_i.

    feet_xy: (..., n_legs, 2) foot positions [m]; forces: (..., n_legs) normal forces [N] (any
    consistent unit; only ratios matter). Returns (..., 2) [m]. Negative forces (sensor noise) count
    as zero, so legs in transfer, with zero force, drop out and the point lies in the convex hull of
    the loaded feet. When every force is zero there is no weighting to apply: the documented
    fallback is the plain mean of all the feet (no error, so a control loop survives a moment
    without contact). With reference forces this is the BFP reference; with measured forces it is
    the measured centre of pressure (:func:`centre_of_pressure` is the same function).
    """
    feet = np.asarray(feet_xy, dtype=float)
    f = np.asarray(forces, dtype=float)
    if feet.ndim < 2 or feet.shape[-1] != 2:
        raise CpgaitError(f"feet_xy has shape {feet.shape}; expected (..., n_legs, 2)")
    if f.shape[-1:] != feet.shape[-2:-1]:
        raise CpgaitError(f"forces has shape {f.shape}; expected (..., {feet.shape[-2]})")
    _finite("feet_xy", feet)
    _finite("forces", f)
    f = np.maximum(f, 0.0)
    total = f.sum(axis=-1, keepdims=True)
    if total.min(initial=1.0) > 0.0:
        w = f / total
    else:
        w = np.where(total > 0.0, f / np.where(total > 0.0, total, 1.0), 1.0 / f.shape[-1])
    return np.matmul(w[..., None, :], feet)[..., 0, :]


centre_of_pressure = balanced_forces_point
"""Measured centre of pressure: Eq. 5.1 with measured foot forces (the same function as the BFP)."""


def loaded_centre_of_pressure(feet_xy, forces, fallback_xy, threshold: float = CONTACT_THRESHOLD_N) -> np.ndarray:
    """Measured centre of pressure over the loaded feet only: Eq. 5.1 with the forces of the feet
    that carry more than ``threshold`` (the feet of the support polygon), so the point lies in
    the polygon's hull by construction.

    feet_xy: (..., n_legs, 2) [m]; forces: (..., n_legs) [N]; fallback_xy: (..., 2) [m], returned
    where no foot is loaded (the COM projection). Returns (..., 2) [m].
    """
    feet = np.asarray(feet_xy, dtype=float)
    f = np.asarray(forces, dtype=float)
    if feet.ndim < 2 or feet.shape[-1] != 2 or f.shape != feet.shape[:-1]:
        raise CpgaitError(f"feet_xy {feet.shape} / forces {f.shape}; expected (..., n_legs, 2) and (..., n_legs)")
    fb = np.asarray(fallback_xy, dtype=float)
    if fb.shape != feet.shape[:-2] + (2,):
        raise CpgaitError(f"fallback_xy has shape {fb.shape}; expected {feet.shape[:-2] + (2,)}")
    w = np.where(f > threshold, f, 0.0)
    total = w.sum(axis=-1, keepdims=True)
    cop = np.matmul(w[..., None, :], feet)[..., 0, :] / np.where(total > 0.0, total, 1.0)
    return np.where(total > 0.0, cop, fb)


def area_centroid(polygon) -> np.ndarray:
    """Area centroid of a polygon, Eq. 5.2 (shoelace formula).

    polygon: (m, 2) [m] vertices in order, m >= 1. Returns (2,) [m]. Degenerate polygons: a segment
    (m = 2, or collinear vertices) gives its midpoint, a single point itself.
    """
    xs, ys = _as_polygon(polygon)
    if not len(xs):
        raise CpgaitError("polygon has no vertices; area_centroid needs at least one")
    return np.array(_geometry_kernel._area_centroid(xs, ys, len(xs)))


def contour_centroid(polygon) -> np.ndarray:
    """Contour centroid, Eq. 5.3 as corrected in docs/conventions.md: (contour integral of r dl) / (of dl).

    The centroid of the polygon's perimeter: each edge's midpoint weighted by its length.
    polygon: (m, 2) [m] vertices in order, m >= 1. Returns (2,) [m]. A segment (m = 2; its contour
    runs there and back) gives its midpoint, a single point itself.
    """
    xs, ys = _as_polygon(polygon)
    if not len(xs):
        raise CpgaitError("polygon has no vertices; contour_centroid needs at least one")
    return np.array(_geometry_kernel._contour_centroid(xs, ys, len(xs)))


def _check_kind(kind: str) -> str:
    if kind == "none":
        raise CpgaitError("pcrg kind 'none' means no force control and has no reference; "
                          f"known reference kinds: {', '.join(_REFERENCE_KINDS)}")
    return check_choice("pcrg kind", kind, _REFERENCE_KINDS)


def _pcrg_inputs(kind: str, feet: np.ndarray, ref_forces, in_support):
    """Validate a PCRG call: feet ``(..., n, 2)``, forces ``(..., n)`` (legs outside ``in_support``
    count as zero force); returns ``(feet, forces)``. AC and CC also need finite inputs (BFP checks its own)."""
    _check_kind(kind)
    f = np.asarray(ref_forces, dtype=float)
    if f.shape != feet.shape[:-1]:
        raise CpgaitError(f"ref_forces has shape {f.shape}; expected {feet.shape[:-1]}")
    if in_support is not None:
        mask = np.asarray(in_support, dtype=bool)
        if mask.shape != f.shape:
            raise CpgaitError(f"in_support has shape {mask.shape}; expected {f.shape}")
        f = np.where(mask, f, 0.0)
    if kind != "bfp":
        _finite("feet_xy", feet)
        _finite("ref_forces", f)
    return feet, f


def pcrg_reference(kind: str, feet_xy, ref_forces, in_support=None) -> np.ndarray:
    """Pressure-centre reference of one PCRG (chapter section 5.1) for one robot at one step.

    kind: "bfp" (Eq. 5.1), "ac" (Eq. 5.2) or "cc" (Eq. 5.3).
    feet_xy: (n_legs, 2) [m]; ref_forces: (n_legs,) referential leg forces [N];
    in_support: optional (n_legs,) bool, legs outside it count as zero force.
    Returns the reference point (2,) [m].

    BFP weighs the feet by their reference forces. AC and CC use the support polygon "identified
    by the referential leg forces": the hull of the legs whose reference force is > 0. With no
    such leg both fall back, like the BFP, to all the feet (their hull). "none" (no control) has no
    reference and raises :class:`CpgaitError`, as does an unknown kind.
    """
    feet = np.asarray(feet_xy, dtype=float)
    if feet.ndim != 2 or feet.shape[1] != 2:
        raise CpgaitError(f"feet_xy has shape {feet.shape}; expected (n_legs, 2)")
    feet, f = _pcrg_inputs(kind, feet, ref_forces, in_support)
    if kind == "bfp":
        _finite("feet_xy", feet)
        _finite("ref_forces", f)
    return np.array(pcrg_point(PCRG_CODES[kind], np.ascontiguousarray(feet), f))


# ----------------------------------------------------------------------------------------------
# batched geometry: the same algorithms compiled (cpgait.stability._geometry_kernel), looped over the rows

def ssm_series(point_xy, feet_xy, in_support, no_support: float = NO_SUPPORT_SSM_M) -> np.ndarray:
    """Static stability margin over a time series or a batch, vectorised.

    point_xy: (..., 2) [m]; feet_xy: (..., n_legs, 2) [m]; in_support: (..., n_legs) bool, with the
    same leading shape (typically (T,)). Returns (...) [m], element-wise equal to
    ``static_stability_margin(point_xy[t], support_polygon(feet_xy[t], in_support[t]))``.
    """
    q = np.asarray(point_xy, dtype=float)
    feet = np.asarray(feet_xy, dtype=float)
    mask = np.asarray(in_support, dtype=bool)
    check_shape("feet_xy", feet, (None, 2))
    lead = feet.shape[:-2]
    n = feet.shape[-2]
    if q.shape != lead + (2,):
        raise CpgaitError(f"point_xy has shape {q.shape}; expected {lead + (2,)}")
    if mask.shape != lead + (n,):
        raise CpgaitError(f"in_support has shape {mask.shape}; expected {lead + (n,)}")
    _finite("point_xy", q)
    _finite("feet_xy", feet)
    rows = math.prod(lead)
    out = np.empty(rows)
    _geometry_kernel.ssm_rows(np.ascontiguousarray(q.reshape(rows, 2)), np.ascontiguousarray(feet.reshape(rows, n, 2)),
                              np.ascontiguousarray(mask.reshape(rows, n)), float(no_support), out)
    return out.reshape(lead)


def best_margin_series(feet_xy, in_support, no_support: float = NO_SUPPORT_SSM_M) -> tuple[np.ndarray, np.ndarray]:
    """:func:`best_margin` of the support of every row, vectorised.

    feet_xy: (..., n_legs, 2) [m]; in_support: (..., n_legs) bool. Returns ``(r, centre)``: r (...) [m]
    and centre (..., 2) [m], row-wise equal to ``best_margin(support_polygon(feet_xy[t], in_support[t]))``.
    """
    feet = np.asarray(feet_xy, dtype=float)
    mask = np.asarray(in_support, dtype=bool)
    check_shape("feet_xy", feet, (None, 2))
    lead, n = feet.shape[:-2], feet.shape[-2]
    if mask.shape != lead + (n,):
        raise CpgaitError(f"in_support has shape {mask.shape}; expected {lead + (n,)}")
    _finite("feet_xy", feet)
    rows = math.prod(lead)
    out = np.empty((rows, 3))
    _geometry_kernel.best_margin_rows(np.ascontiguousarray(feet.reshape(rows, n, 2)),
                                      np.ascontiguousarray(mask.reshape(rows, n)), float(no_support), out)
    return out[:, 0].reshape(lead), out[:, 1:].reshape(lead + (2,))


def pcrg_reference_batch(kind: str, feet_xy, ref_forces, in_support=None) -> np.ndarray:
    """:func:`pcrg_reference` over any leading axes (a batch of robots or time), vectorised.

    feet_xy: (..., n_legs, 2) [m]; ref_forces: (..., n_legs); in_support: optional (..., n_legs)
    bool. Returns (..., 2) [m], row-wise equal to :func:`pcrg_reference`.
    """
    feet = np.asarray(feet_xy, dtype=float)
    check_shape("feet_xy", feet, (None, 2))
    feet, f = _pcrg_inputs(kind, feet, ref_forces, in_support)
    if kind == "bfp":
        return balanced_forces_point(feet, f)
    lead, n = feet.shape[:-2], feet.shape[-2]
    rows = math.prod(lead)
    out = np.empty((rows, 2))   # (no loaded leg in a row: the hull of all its feet, as pcrg_reference)
    pcrg_rows(PCRG_CODES[kind], np.ascontiguousarray(feet.reshape(rows, n, 2)),
                               np.ascontiguousarray(f.reshape(rows, n)), out)
    return out.reshape(lead + (2,))
