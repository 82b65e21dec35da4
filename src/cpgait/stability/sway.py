"""The optimal sway: the displacement factor over a gait cycle that keeps the largest mean margin.

A statically walking robot's centre of mass stays where it is in the body; the displacement factor
DF moves every foot target by DF in the body frame, so over feet held by the ground it moves the
body, and with it the centre of mass, by -DF relative to the support. Which DF trajectory keeps the
centre of mass best inside the planned supports, when DF may move only within the loop's range and
no faster than its slew-rate limit (the body's speed limit)?

Over one cycle of ``K`` steps, with the planned feet ``F_k`` (DF = 0) and supports ``S_k``, the
centre of mass ``c_k`` and the DF ``d_k``, the margin of step ``k`` is the SSM of ``c_k - d_k`` in
the hull of ``F_k`` over ``S_k``: the least of the distances inside its edges,
``a_i . (c_k - d_k) + b_i``. So

    maximise   (1/K) sum_k r_k
    subject to r_k <= a_i . (c_k - d_k) + b_i    for every edge i of support k
               |d_k - df0| <= df_limit           per axis
               |d_{k+1} - d_k| <= slew           per axis, the cycle closed (d_K = d_0)

is a linear program (``scipy.optimize.linprog``, HiGHS): the **reachable bound** of any loop with
that range and speed on that plan (:func:`optimal_sway`). Its DF, as a point fixed to the feet
(``c_k - d_k``: where the centre of mass should stand relative to the DF = 0 feet), is the
``sway`` reference of :mod:`cpgait.stability.pcrg`: it anticipates every support change of the
cycle, since the program sees the whole cycle at once. A support of one or two feet has no area:
its margin is at most 0 (a segment: at most 0 on its line).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..errors import CpgaitError
from ._geometry_kernel import edge_lines_into, hull_into

#: The most steps of one cycle the program is set up over; a longer cycle is resampled to this many.
MAX_SWAY_STEPS = 400


class SwayPlan(NamedTuple):
    """The optimum of :func:`optimal_sway`."""

    df: np.ndarray        # (K, 2) [m] the DF of each step
    margin: np.ndarray    # (K,) [m] the margin of each step with that DF
    mean_margin: float    # [m] the mean of ``margin``: the reachable bound


def _edges(feet_xy: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Half-planes ``(a_x, a_y, b)`` (E, 3) of the support hull: ``a . p + b`` is the distance of p
    inside an edge (:func:`cpgait.stability._geometry_kernel.edge_lines_into`; a segment's line both
    ways); none for fewer than two feet."""
    pts = np.ascontiguousarray(feet_xy[mask], dtype=float)
    hull = np.empty((2 * len(pts) + 2, 2))
    h = hull_into(np.ascontiguousarray(pts[:, 0]), np.ascontiguousarray(pts[:, 1]), len(pts), hull) if len(pts) else 0
    ax, ay, b = np.empty(h + 2), np.empty(h + 2), np.empty(h + 2)
    k = edge_lines_into(np.ascontiguousarray(hull[:h, 0]), np.ascontiguousarray(hull[:h, 1]), h, ax, ay, b, 0)
    return np.column_stack([ax[:k], ay[:k], b[:k]])


def optimal_sway(feet_xy, stance, com_xy, df0, df_limit_m: float, slew_m: float) -> SwayPlan:
    """The reachable bound and its DF over one closed cycle (module docstring).

    feet_xy: (K, N, 2) [m, body] the planned feet at DF = 0; stance: (K, N) bool the planned
    supports; com_xy: (K, 2) or (2,) [m, body] the centre of mass; df0: (2,) [m] the centre of the
    DF range; df_limit_m [m] its half-width per axis; slew_m [m] the largest DF change per step per
    axis (0: none).
    """
    from scipy.optimize import linprog

    feet = np.asarray(feet_xy, dtype=float)
    st = np.asarray(stance, dtype=bool)
    k_steps = feet.shape[0]
    if feet.ndim != 3 or feet.shape[2] != 2 or st.shape != feet.shape[:2] or k_steps < 2:
        raise CpgaitError(f"optimal_sway: feet_xy {feet.shape} and stance {st.shape} must be (K, N, 2) and "
                          f"(K, N) with K >= 2")
    com = np.broadcast_to(np.asarray(com_xy, dtype=float), (k_steps, 2))
    df0 = np.asarray(df0, dtype=float)
    nv = 3 * k_steps                       # d_k (2 K), then r_k (K)
    rows, rhs = [], []
    for k in range(k_steps):
        edges = _edges(feet[k], st[k])
        if len(edges) == 0 or st[k].sum() < 3:   # no area: r_k <= 0
            row = np.zeros(nv)
            row[2 * k_steps + k] = 1.0
            rows.append(row)
            rhs.append(0.0)
        for ax, ay, b in edges:              # a . d_k + r_k <= a . c_k + b
            row = np.zeros(nv)
            row[2 * k], row[2 * k + 1], row[2 * k_steps + k] = ax, ay, 1.0
            rows.append(row)
            rhs.append(ax * com[k, 0] + ay * com[k, 1] + b)
    if slew_m > 0.0:
        for k in range(k_steps):
            j = (k + 1) % k_steps
            for a in range(2):
                for sign in (1.0, -1.0):
                    row = np.zeros(nv)
                    row[2 * j + a], row[2 * k + a] = sign, -sign
                    rows.append(row)
                    rhs.append(slew_m)
    bounds = [(df0[a] - df_limit_m, df0[a] + df_limit_m) for _k in range(k_steps) for a in range(2)]
    bounds += [(None, None)] * k_steps
    cost = np.zeros(nv)
    cost[2 * k_steps:] = -1.0 / k_steps
    res = linprog(cost, A_ub=np.asarray(rows), b_ub=np.asarray(rhs), bounds=bounds, method="highs")
    if res.status != 0:
        raise CpgaitError(f"optimal_sway: the linear program did not solve ({res.message})")
    d = res.x[:2 * k_steps].reshape(k_steps, 2)
    r = res.x[2 * k_steps:]
    return SwayPlan(d, r, float(np.mean(r)))


def resample_cycle(n_steps: int, max_steps: int = MAX_SWAY_STEPS) -> np.ndarray:
    """Indices (M,) of at most ``max_steps`` evenly spread steps of an ``n_steps`` cycle."""
    if n_steps <= max_steps:
        return np.arange(n_steps)
    return np.unique(np.round(np.linspace(0, n_steps, max_steps, endpoint=False)).astype(int))
