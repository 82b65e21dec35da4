"""The support-polygon geometry, compiled: Andrew's monotone-chain hull, the SSM of a point, the
centroids of Eq. 5.2 / 5.3 and the PCRG references, on the few vertices of one support. The
public functions of :mod:`cpgait.stability.geometry` validate their inputs and call these, one step or a
batch of rows at a time; the step loop (:mod:`cpgait.pipeline.step`) calls them directly. The
tests compare them with shapely.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

_CROSS_TOL = 1e-10   # collinear: |cross| <= _CROSS_TOL * diag^2
_DUP_TOL2 = 1e-22    # coincident: |p - q|^2 <= _DUP_TOL2 * diag^2 (turns stay << _CROSS_TOL)

@njit(cache=True)
def _diag2(px, py, m):
    """Squared diagonal of the bounding box of the first ``m`` points (the scale of the tolerances)."""
    xmin, xmax, ymin, ymax = px[0], px[0], py[0], py[0]
    for i in range(m):
        xmin, xmax = min(xmin, px[i]), max(xmax, px[i])
        ymin, ymax = min(ymin, py[i]), max(ymax, py[i])
    return (xmax - xmin) ** 2 + (ymax - ymin) ** 2


@njit(cache=True)
def _chain(px, py, order, start, stop, step, tol):
    """One monotone chain over the sorted points ``order[start:stop:step]``: ``(cx, cy, count)``."""
    m = order.shape[0]
    cx = np.empty(m)
    cy = np.empty(m)
    c = 0
    for t in range(start, stop, step):
        x, y = px[order[t]], py[order[t]]
        while c >= 2:
            ox, oy, ax, ay = cx[c - 2], cy[c - 2], cx[c - 1], cy[c - 1]
            if (ax - ox) * (y - oy) - (ay - oy) * (x - ox) > tol:
                break
            c -= 1
        cx[c], cy[c] = x, y
        c += 1
    return cx, cy, c


@njit(cache=True)
def _hull(px, py, m):
    """CCW hull of the first ``m`` points without repeated or collinear vertices (Andrew's monotone
    chain; near-coincident points make a turn far below the collinearity tolerance, so the chain
    drops them like collinear ones): returns ``(hx, hy, h)``."""
    hx = np.empty(2 * m + 2)
    hy = np.empty(2 * m + 2)
    if m <= 1:
        for i in range(m):
            hx[i], hy[i] = px[i], py[i]
        return hx, hy, m
    order = np.arange(m)
    for i in range(1, m):   # insertion sort by (x, y), as sorted() on tuples
        j = i
        while j > 0 and (px[order[j - 1]] > px[order[j]] or
                         (px[order[j - 1]] == px[order[j]] and py[order[j - 1]] > py[order[j]])):
            order[j - 1], order[j] = order[j], order[j - 1]
            j -= 1
    diag2 = _diag2(px, py, m)
    tol, dup2 = _CROSS_TOL * diag2, _DUP_TOL2 * diag2
    # int64s, not literals: one compiled _chain for both calls (a literal argument compiles its own)
    lx, ly, nl = _chain(px, py, order, np.int64(0), m, np.int64(1), tol)
    ux, uy, nu = _chain(px, py, order, m - 1, np.int64(-1), np.int64(-1), tol)
    h = 0
    for i in range(nl - 1):
        hx[h], hy[h] = lx[i], ly[i]
        h += 1
    for i in range(nu - 1):
        hx[h], hy[h] = ux[i], uy[i]
        h += 1
    if h == 2 and (hx[0] - hx[1]) ** 2 + (hy[0] - hy[1]) ** 2 <= dup2:
        h = 1
    return hx, hy, h


@njit(cache=True)
def hull_into(px, py, m, out):
    """The hull of :func:`_hull` written to ``out`` (>= m, 2); returns its vertex count. For callers
    in Python: compiled functions here return no arrays to Python (numba's cache could hand back an
    overload compiled for a compiled caller, whose arrays it cannot box: "descr is NULL")."""
    hx, hy, h = _hull(px, py, m)
    for i in range(h):
        out[i, 0], out[i, 1] = hx[i], hy[i]
    return h


@njit(cache=True)
def _contour_centroid(hx, hy, m):
    x0, y0 = hx[0], hy[0]
    sl = sx = sy = 0.0
    for i in range(m if m > 1 else 0):
        ax, ay = hx[i], hy[i]
        bx, by = hx[(i + 1) % m], hy[(i + 1) % m]
        length = math.hypot(bx - ax, by - ay)
        sl += length
        sx += length * (0.5 * (ax + bx) - x0)
        sy += length * (0.5 * (ay + by) - y0)
    if sl == 0.0:
        mx = my = 0.0
        for i in range(m):
            mx += hx[i]
            my += hy[i]
        return mx / m, my / m
    return x0 + sx / sl, y0 + sy / sl


@njit(cache=True)
def _area_centroid(hx, hy, m):
    if m < 3:
        return _contour_centroid(hx, hy, m)
    x0, y0 = hx[0], hy[0]
    s = sx = sy = 0.0
    for i in range(1, m - 1):
        ax, ay = hx[i] - x0, hy[i] - y0
        bx, by = hx[i + 1] - x0, hy[i + 1] - y0
        c = ax * by - ay * bx
        s += c
        sx += c * (ax + bx)
        sy += c * (ay + by)
    if abs(s) <= _CROSS_TOL * _diag2(hx, hy, m):
        gx, gy, g = _hull(hx, hy, m)
        return _contour_centroid(gx, gy, g)
    return x0 + sx / (3.0 * s), y0 + sy / (3.0 * s)


@njit(cache=True)
def ssm_point(px, py, hx, hy, m, no_support):
    """SSM [m] of (px, py) for the convex polygon of the first ``m`` vertices of ``hx``, ``hy``
    (either orientation): the distance to the nearest edge inside, minus the distance to the
    polygon outside; ``no_support`` for an empty polygon."""
    if m == 0:
        return no_support
    if m == 1:
        return -math.hypot(px - hx[0], py - hy[0])
    if m >= 3:
        x0, y0 = hx[0], hy[0]
        area2 = 0.0
        lmin, lmax = math.inf, -math.inf
        ax, ay = hx[m - 1], hy[m - 1]
        for i in range(m):
            bx, by = hx[i], hy[i]
            ex, ey = bx - ax, by - ay
            d = (ex * (py - ay) - ey * (px - ax)) / math.hypot(ex, ey)
            lmin, lmax = min(lmin, d), max(lmax, d)
            area2 += (ax - x0) * (by - y0) - (ay - y0) * (bx - x0)
            ax, ay = bx, by
        if abs(area2) > _CROSS_TOL * _diag2(hx, hy, m):
            line_min = lmin if area2 > 0.0 else -lmax
            if line_min >= 0.0:
                return line_min
    seg_min = math.inf
    ax, ay = hx[m - 1], hy[m - 1]
    for i in range(m):
        bx, by = hx[i], hy[i]
        ex, ey = bx - ax, by - ay
        l2 = ex * ex + ey * ey
        t = 0.0 if l2 == 0.0 else min(1.0, max(0.0, ((px - ax) * ex + (py - ay) * ey) / l2))
        seg_min = min(seg_min, math.hypot(px - ax - t * ex, py - ay - t * ey))
        ax, ay = bx, by
    return -seg_min


@njit(cache=True)
def edge_lines_into(hx, hy, m, ax, ay, b, k0):
    """The edges of the convex polygon of the first ``m`` vertices of ``hx``, ``hy`` (CCW, as
    :func:`_hull` gives them) as half-planes ``d(p) = ax * px + ay * py + b >= 0`` (d the distance
    inside the edge) into rows ``k0 ..`` of ``ax``, ``ay``, ``b``; a segment (``m = 2``) as its line
    both ways. Returns the next free row."""
    if m == 2:
        ex, ey = hx[1] - hx[0], hy[1] - hy[0]
        norm = math.hypot(ex, ey)
        if norm == 0.0:
            return k0
        ax[k0], ay[k0], b[k0] = -ey / norm, ex / norm, (ey * hx[0] - ex * hy[0]) / norm
        ax[k0 + 1], ay[k0 + 1], b[k0 + 1] = -ax[k0], -ay[k0], -b[k0]
        return k0 + 2
    if m < 3:
        return k0
    for i in range(m):
        prev = m - 1 if i == 0 else i - 1   # not hx[i - 1]: the arrays may be longer than m
        x0, y0 = hx[prev], hy[prev]
        ex, ey = hx[i] - x0, hy[i] - y0
        norm = math.hypot(ex, ey)
        ax[k0 + i], ay[k0 + i], b[k0 + i] = -ey / norm, ex / norm, (ey * x0 - ex * y0) / norm
    return k0 + m


@njit(cache=True)
def chebyshev_centre(ax, ay, b, m, scale):
    """The point that maximises the smallest of the ``m`` half-plane distances
    ``d_i(p) = ax[i] px + ay[i] py + b[i]``: ``(r, cx, cy)`` with ``r`` that smallest distance [m]
    (the radius of the largest inscribed circle of the half-planes' intersection; negative where
    they do not intersect: the point least outside). ``scale`` [m]: the polygons' size (tolerance).

    The linear program max r s.t. d_i(p) >= r has an optimum with three active half-planes, so the
    triples are enumerated: a support has a few feet, so at most a few thousand 3 x 3 systems.
    ``r = -inf`` (centre NaN) when no triple bounds it (fewer than three independent directions).
    """
    tol = 1e-12 * scale
    best, cx, cy = -math.inf, math.nan, math.nan
    for i in range(m):
        for j in range(i + 1, m):
            for k in range(j + 1, m):
                # [a_i -1; a_j -1; a_k -1] (px, py, r) = -(b_i, b_j, b_k), by Cramer's rule
                det = (ax[i] * (ay[k] - ay[j]) - ay[i] * (ax[k] - ax[j]) - (ax[j] * ay[k] - ax[k] * ay[j]))
                if abs(det) < 1e-12:
                    continue
                bi, bj, bk = -b[i], -b[j], -b[k]
                px = (bi * (ay[k] - ay[j]) - ay[i] * (bk - bj) - (bj * ay[k] - bk * ay[j])) / det
                py = (ax[i] * (bk - bj) - bi * (ax[k] - ax[j]) - (ax[j] * bk - ax[k] * bj)) / det
                r = ax[i] * px + ay[i] * py + b[i]
                if r <= best:
                    continue
                feasible = True
                for q in range(m):
                    if ax[q] * px + ay[q] * py + b[q] < r - tol:
                        feasible = False
                        break
                if feasible:
                    best, cx, cy = r, px, py
    return best, cx, cy


@njit(cache=True)
def best_margin(hx, hy, m, no_support):
    """The largest SSM [m] any point can have in the convex polygon of the first ``m`` vertices of
    ``hx``, ``hy`` (counter-clockwise, without collinear vertices, as :func:`_hull` gives them):
    ``(r, cx, cy)``, the radius and centre of the polygon's largest inscribed circle (its Chebyshev
    centre, :func:`chebyshev_centre` of its edges). ``r = 0`` on a foot or a support segment
    (centre: their mean), ``no_support`` for none.
    """
    if m == 0:
        return no_support, math.nan, math.nan
    if m <= 2:
        return 0.0, 0.5 * (hx[0] + hx[m - 1]), 0.5 * (hy[0] + hy[m - 1])
    ax = np.empty(m)
    ay = np.empty(m)
    b = np.empty(m)
    edge_lines_into(hx, hy, m, ax, ay, b, 0)
    return chebyshev_centre(ax, ay, b, m, math.sqrt(_diag2(hx, hy, m)))


@njit(cache=True)
def _active_hull(feet, active, r, px, py):
    """The hull of the active feet of row ``r`` of feet (R, N, 2), active (R, N), using the
    scratch ``px``, ``py`` (N,): ``(hx, hy, h)``."""
    m = np.int64(0)   # not the literal 0, for which numba would compile a _hull of its own
    for i in range(active.shape[1]):
        if active[r, i]:
            px[m], py[m] = feet[r, i, 0], feet[r, i, 1]
            m += 1
    return _hull(px, py, m)


@njit(cache=True)
def ssm_rows(points, feet, active, no_support, out):
    """SSM ``out`` (R,) [m] of ``points`` (R, 2) for the hulls of the active feet of each row: feet
    (R, N, 2), active (R, N) bool."""
    px = np.empty(active.shape[1])
    py = np.empty(active.shape[1])
    for r in range(active.shape[0]):
        hx, hy, h = _active_hull(feet, active, r, px, py)
        out[r] = ssm_point(points[r, 0], points[r, 1], hx, hy, h, no_support)


@njit(cache=True)
def best_margin_rows(feet, active, no_support, out):
    """Largest SSM ``out`` (R, 3) [m] (radius, centre x, y of :func:`best_margin`) of the hulls of the
    active feet of each row: feet (R, N, 2), active (R, N) bool."""
    px = np.empty(active.shape[1])
    py = np.empty(active.shape[1])
    for r in range(active.shape[0]):
        hx, hy, h = _active_hull(feet, active, r, px, py)
        out[r, 0], out[r, 1], out[r, 2] = best_margin(hx, hy, h, no_support)
