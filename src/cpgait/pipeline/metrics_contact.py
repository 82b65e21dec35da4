"""Does the physics robot walk the commanded gait? Contact metrics from a walk's trace (docs/physics-walk.md).

All functions are numpy (and scipy for the indeterminate statics) over the trace arrays, time first:

=====================  ==========  =====================================================================
argument               shape       meaning
=====================  ==========  =====================================================================
``stance``             (T, N) bool planned support (``stance_<leg>``: companded phase < 0.5)
``force``              (T, N) [N]  measured foot normal force (``force_<leg>``: MuJoCo touch sensors)
``threshold``          [N]         a foot carries load when ``force > threshold``
                                   (:data:`CONTACT_THRESHOLD_N`, the one threshold of the support
                                   polygon, the measured COP and these metrics)
=====================  ==========  =====================================================================

Definitions (each a share in [0, 1]; NaN when its denominator is empty):

* ``swing_contact_fraction``   = #{(t, i): not stance[t, i] and force[t, i] > thr} / #{(t, i): not stance[t, i]}
  the share of planned-transfer foot-time in which the foot carries load (drags / lands early);
* ``stance_unloaded_fraction`` = #{(t, i): stance[t, i] and force[t, i] <= thr} / #{(t, i): stance[t, i]}
  the share of planned-support foot-time in which the foot carries none;
* ``support_deficit_fraction`` (the issue's ``support_feet_min_fraction``)
  = #{t: sum_i (stance & loaded)[t, i] < sum_i stance[t, i]} / T
  the share of time fewer planned-support feet carry load than the gait plans (a loaded swing foot
  does not make up for an unloaded support foot);
* ``statics_unloaded_fraction``: the share of planned-support foot-time in which *statics itself*
  leaves a foot at or under ``thr``, from the planned centre of mass and the planned feet: with
  three feet down the loads are determinate (:func:`statics_loads`); with four or more, the fewest
  feet under ``thr`` over every non-negative load distribution that balances the weight
  (:func:`statics_min_unloaded`, a linear programme). The floor of ``stance_unloaded_fraction``:
  a robot whose planned COM sits on a diagonal leaves the third foot unloaded by physics, not by a
  defect.

Pass the rows to count with ``rows=`` (a (T,) bool mask, e.g. after the first gait cycle).

**The plan over the sensor's window.** A physics trace's force is the mean over the control period
that ends at its row (MuJoCo's touch sensor averaged over the period, the RC-filtered FlexiForce of
:func:`cpgait.backends.mujoco.kernel.control_period`), while ``stance`` is the plan at the row's
end. So :func:`physics_contact_metrics` counts a foot-time as planned support or transfer only when
the plan held over the whole window (``stance`` the same at the row and the one before,
:func:`held_plan`): the one row of each lift-off and touch-down, whose window averages the support's
load with the transfer's none, is neither (at 50 Hz, 20 ms of each transfer; a foot still loaded in
the next window counts).
"""

from __future__ import annotations

from itertools import combinations

import numpy as np

from ..errors import CpgaitError
from ..robots.mass import GRAVITY, com_body
from ..stability.geometry import CONTACT_THRESHOLD_N  # noqa: F401  (the one threshold, re-exported)


def _check(stance, force, rows=None):
    st = np.asarray(stance, dtype=bool)
    f = np.asarray(force, dtype=float)
    if st.ndim != 2:
        raise CpgaitError(f"stance has shape {st.shape}; expected (T, n_legs)")
    if f.shape != st.shape:
        raise CpgaitError(f"force has shape {f.shape}; expected {st.shape} (the shape of stance)")
    if rows is not None:
        r = np.asarray(rows, dtype=bool)
        if r.shape != st.shape[:1]:
            raise CpgaitError(f"rows has shape {r.shape}; expected ({st.shape[0]},)")
        st, f = st[r], f[r]
    return st, f


def _share(num: np.ndarray, den: np.ndarray) -> float:
    d = int(np.count_nonzero(den))
    return float(np.count_nonzero(num & den) / d) if d else float("nan")


def loaded(force, threshold: float = CONTACT_THRESHOLD_N) -> np.ndarray:
    """The feet that carry load, ``force > threshold``: (T, N) bool (any shape, element-wise)."""
    return np.asarray(force, dtype=float) > threshold


def held_plan(stance) -> np.ndarray:
    """(T, N) bool: the plan of each foot the same at a row and at the row before (the first row:
    True), the foot-times whose sensor window lies in one planned phase (module docstring)."""
    st = np.asarray(stance, dtype=bool)
    out = np.ones(st.shape, dtype=bool)
    out[1:] = st[1:] == st[:-1]
    return out


def _counted(st, held, rows):
    """``held`` (T, N) bool cut to ``rows`` as :func:`_check` cuts ``stance``; all True for None."""
    if held is None:
        return np.ones(st.shape, dtype=bool)
    h = np.asarray(held, dtype=bool)
    return h if rows is None else h[np.asarray(rows, dtype=bool)]


def swing_contact_fraction(stance, force, threshold: float = CONTACT_THRESHOLD_N, rows=None, held=None) -> float:
    """Share of planned-transfer foot-time with a loaded foot (module docstring); ``held`` (T, N)
    bool: only those foot-times count (:func:`held_plan`)."""
    st, f = _check(stance, force, rows)
    return _share(f > threshold, ~st & _counted(st, held, rows))


def stance_unloaded_fraction(stance, force, threshold: float = CONTACT_THRESHOLD_N, rows=None, held=None) -> float:
    """Share of planned-support foot-time with an unloaded foot (module docstring); ``held`` as
    :func:`swing_contact_fraction`."""
    st, f = _check(stance, force, rows)
    return _share(f <= threshold, st & _counted(st, held, rows))


def support_deficit_fraction(stance, force, threshold: float = CONTACT_THRESHOLD_N, rows=None) -> float:
    """Share of time fewer planned-support feet carry load than are planned (module docstring)."""
    st, f = _check(stance, force, rows)
    if not len(st):
        return float("nan")
    n_ok = np.count_nonzero(st & (f > threshold), axis=1)
    return float(np.mean(n_ok < np.count_nonzero(st, axis=1)))


def swing_contact_by_progress(stance, force, threshold: float = CONTACT_THRESHOLD_N, bins: int = 10,
                              rows=None) -> np.ndarray:
    """Swing-contact share per tenth (``bins``) of each transfer: (bins,) [0-1], NaN for empty bins.

    Where in the swing the foot touches: early bins = lift-off scuffing, late bins = early landing."""
    st, f = _check(stance, force, rows)
    num, den = np.zeros(bins), np.zeros(bins)
    for i in range(st.shape[1]):
        sw = ~st[:, i]
        edges = np.flatnonzero(np.diff(np.concatenate(([0], sw.astype(int), [0]))))
        for a, b in zip(edges[::2], edges[1::2]):
            if a == 0 or b == len(sw):   # a transfer cut by the window: its progress is unknown
                continue
            k = np.minimum(((np.arange(a, b) - a) * bins) // (b - a), bins - 1)
            np.add.at(den, k, 1)
            np.add.at(num, k, f[a:b, i] > threshold)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(den > 0, num / np.where(den > 0, den, 1), np.nan)


def loaded_feet_histogram(force, threshold: float = CONTACT_THRESHOLD_N, rows=None) -> np.ndarray:
    """Share of time with exactly k loaded feet, k = 0..N: (N + 1,)."""
    f = np.asarray(force, dtype=float)
    if rows is not None:
        f = f[np.asarray(rows, dtype=bool)]
    k = np.count_nonzero(f > threshold, axis=1)
    return np.bincount(k, minlength=f.shape[1] + 1) / max(len(k), 1)


# ---- statics of the plan ------------------------------------------------------------------------

def statics_loads(com_xy, feet_xy, weight_n: float = 1.0) -> np.ndarray:
    """Vertical loads [N] of three feet that balance ``weight_n`` at ``com_xy``: (..., 3).

    com_xy: (..., 2) [m]; feet_xy: (..., 3, 2) [m]. Solves sum f = W, sum f r = W r_com (the moment
    balance about x and y), i.e. W times the barycentric coordinates of the COM in the triangle; a
    negative load means the COM lies outside (the support tips). NaN for a degenerate triangle.
    """
    c = np.asarray(com_xy, dtype=float)
    p = np.asarray(feet_xy, dtype=float)
    if p.shape[-2:] != (3, 2) or c.shape != p.shape[:-2] + (2,):
        raise CpgaitError(f"feet_xy {p.shape} / com_xy {c.shape}; expected (..., 3, 2) and (..., 2)")
    a = np.ones(p.shape[:-2] + (3, 3))
    a[..., 1, :] = p[..., 0]
    a[..., 2, :] = p[..., 1]
    b = np.stack([np.ones(c.shape[:-1]), c[..., 0], c[..., 1]], axis=-1)
    det = np.linalg.det(a)
    scale = np.max(np.abs(p), axis=(-1, -2)) ** 2 + 1e-300
    ok = np.abs(det) > 1e-9 * scale
    a_safe = np.where(ok[..., None, None], a, np.eye(3))
    f = np.linalg.solve(a_safe, b[..., None])[..., 0] * weight_n
    return np.where(ok[..., None], f, np.nan)


def _min_unloaded_four(c, p, weight_n: float, threshold: float):
    """:func:`statics_min_unloaded` for rows of four feet, exactly and without an LP.

    c: (R, 2) [m]; p: (R, 4, 2) [m]. The balancing loads of a row form a line ``f0 + s v`` (``f0``
    the least-norm solution, ``v`` the null vector of the statics, from the signed 3 x 3 minors);
    the count of feet at or under ``threshold`` is piecewise constant in ``s`` and is evaluated at
    every breakpoint, end point and midpoint of the feasible (all loads >= 0) interval. Returns
    ``(under (R, 4) bool, ok (R,) bool)``; ``ok`` is False where no load distribution exists (the
    COM outside the support) or the feet are collinear."""
    c = np.asarray(c, dtype=float).reshape(-1, 2)
    p = np.asarray(p, dtype=float).reshape(-1, 4, 2)
    r = len(p)
    a = np.ones((r, 3, 4))
    a[:, 1], a[:, 2] = p[..., 0], p[..., 1]
    b = weight_n * np.stack([np.ones(r), c[:, 0], c[:, 1]], axis=1)
    aat = a @ np.swapaxes(a, 1, 2)
    scale = np.max(np.abs(p), axis=(1, 2)) ** 2 + 1e-300
    ok = np.abs(np.linalg.det(aat)) > 1e-12 * (scale ** 2) * 16
    aat = np.where(ok[:, None, None], aat, np.eye(3))
    f0 = (np.swapaxes(a, 1, 2) @ np.linalg.solve(aat, b[..., None]))[..., 0]          # (R, 4)
    cols = [[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]]
    v = np.stack([(-1) ** j * np.linalg.det(a[:, :, cols[j]]) for j in range(4)], axis=1)
    v = v / np.maximum(np.linalg.norm(v, axis=1, keepdims=True), 1e-300)
    with np.errstate(divide="ignore", invalid="ignore"):
        root = -f0 / v                                      # where each load crosses zero
        lo = np.max(np.where(v > 0, root, -np.inf), axis=1)
        hi = np.min(np.where(v < 0, root, np.inf), axis=1)
        flat_neg = np.any((np.abs(v) < 1e-15) & (f0 < -1e-9 * weight_n), axis=1)
        ok &= np.isfinite(lo) & np.isfinite(hi) & (lo <= hi + 1e-12) & ~flat_neg
        brk = (threshold - f0) / v
    lo_s, hi_s = np.where(ok, lo, 0.0), np.where(ok, hi, 0.0)
    brk = np.where(np.isfinite(brk), np.clip(brk, lo_s[:, None], hi_s[:, None]), lo_s[:, None])
    cand = np.sort(np.concatenate([lo_s[:, None], hi_s[:, None], brk], axis=1), axis=1)   # (R, 6)
    cand = np.concatenate([cand, 0.5 * (cand[:, 1:] + cand[:, :-1])], axis=1)            # (R, 11)
    f = f0[:, None, :] + cand[..., None] * v[:, None, :]
    under = f <= threshold + 1e-6 * weight_n
    k = np.argmin(under.sum(axis=2), axis=1)
    return under[np.arange(r), k], ok


def statics_min_unloaded(com_xy, feet_xy, weight_n: float, threshold: float = CONTACT_THRESHOLD_N) -> np.ndarray:
    """The feet statics leaves at or under ``threshold`` for a support of any size: (n,) bool.

    com_xy: (2,) [m]; feet_xy: (n, 2) [m] the support feet. The answer is the complement of the
    largest set of feet that can all carry more than ``threshold`` in one non-negative load
    distribution balancing ``weight_n`` at ``com_xy`` (a feasibility LP per candidate set, largest
    first). n = 3 is determinate (:func:`statics_loads`); with the COM outside the support no
    distribution exists and the feet with a negative least-squares load are returned.
    """
    c = np.asarray(com_xy, dtype=float)
    p = np.asarray(feet_xy, dtype=float)
    n = len(p)
    if n == 0:
        return np.zeros(0, dtype=bool)
    if n == 3:
        f = statics_loads(c, p, weight_n)
        if np.all(np.isfinite(f)):
            return f <= threshold
    if n == 4:
        under, ok = _min_unloaded_four(c[None], p[None], float(weight_n), float(threshold))
        if ok[0]:
            return under[0]
    a = np.vstack([np.ones(n), p[:, 0], p[:, 1]])
    b = weight_n * np.array([1.0, c[0], c[1]])
    margin = 1e-6 * weight_n   # "more than threshold" as ">= threshold + margin"
    try:   # the least-norm balancing loads: all above the threshold proves every foot can carry it,
        f = a.T @ np.linalg.solve(a @ a.T, b)   # the linear programme's first answer, without solving it
        if np.all(f >= threshold + margin):
            return np.zeros(n, dtype=bool)
    except np.linalg.LinAlgError:   # the feet on a line: the programme decides
        pass
    from scipy.optimize import linprog   # five or more feet (or a COM outside the support) only

    for k in range(n, -1, -1):
        for sub in combinations(range(n), k):
            lo = np.zeros(n)
            lo[list(sub)] = threshold + margin
            res = linprog(np.zeros(n), A_eq=a, b_eq=b, bounds=list(zip(lo, [None] * n)), method="highs")
            if res.status == 0:
                out = np.ones(n, dtype=bool)
                out[list(sub)] = False
                return out
    f = np.linalg.lstsq(a, b, rcond=None)[0]
    return f <= threshold


def statics_unloaded(stance, com_xy, feet_xy, weight_n: float, threshold: float = CONTACT_THRESHOLD_N) -> np.ndarray:
    """Planned-support feet that statics leaves unloaded, per step: (T, N) bool.

    stance: (T, N) bool; com_xy: (T, 2) [m] the planned COM; feet_xy: (T, N, 2) [m] the planned feet
    (one horizontal frame, e.g. the body frame of the plan). Three-foot rows are solved in one
    vectorised call; rows with four or more feet use :func:`statics_min_unloaded`."""
    st = np.asarray(stance, dtype=bool)
    c = np.asarray(com_xy, dtype=float)
    p = np.asarray(feet_xy, dtype=float)
    if c.shape != st.shape[:1] + (2,) or p.shape != st.shape + (2,):
        raise CpgaitError(f"stance {st.shape}, com_xy {c.shape}, feet_xy {p.shape}; "
                          f"expected (T, N), (T, 2), (T, N, 2)")
    out = np.zeros(st.shape, dtype=bool)
    k = np.count_nonzero(st, axis=1)
    three = np.flatnonzero(k == 3)
    if len(three):
        idx = np.array([np.flatnonzero(st[t]) for t in three])
        f = statics_loads(c[three], p[three[:, None], idx], weight_n)
        out[three[:, None], idx] = ~(f > threshold)
    four = np.flatnonzero(k == 4)
    if len(four):
        idx = np.array([np.flatnonzero(st[t]) for t in four])
        under, ok = _min_unloaded_four(c[four], p[four[:, None], idx], float(weight_n), float(threshold))
        out[four[ok][:, None], idx[ok]] = under[ok]
        k = k.copy()
        k[four[ok]] = 0                                   # done
    for t in np.flatnonzero((k != 3) & (k > 0)):
        idx = np.flatnonzero(st[t])
        if len(idx) < 3:   # a foot or a segment cannot hold a COM off it: all of them count as loaded
            continue
        out[t, idx] = statics_min_unloaded(c[t], p[t, idx], weight_n, threshold)
    return out


def statics_unloaded_fraction(stance, com_xy, feet_xy, weight_n: float, threshold: float = CONTACT_THRESHOLD_N,
                              rows=None, held=None) -> float:
    """Share of planned-support foot-time that statics leaves unloaded (module docstring); ``held``
    as :func:`swing_contact_fraction`."""
    st = np.asarray(stance, dtype=bool)
    un = statics_unloaded(st, com_xy, feet_xy, weight_n, threshold)
    if rows is not None:
        r = np.asarray(rows, dtype=bool)
        st, un = st[r], un[r]
    return _share(un, st & _counted(st, held, rows))


def contact_metrics(stance, force, threshold: float = CONTACT_THRESHOLD_N, rows=None, held=None) -> dict:
    """The ``metrics.json`` entries of this module that need only the trace's stance and force
    (``held``: the foot-times the swing and stance shares count, :func:`held_plan`)."""
    return {
        "swing_contact_fraction": swing_contact_fraction(stance, force, threshold, rows, held),
        "stance_unloaded_fraction": stance_unloaded_fraction(stance, force, threshold, rows, held),
        "support_deficit_fraction": support_deficit_fraction(stance, force, threshold, rows),
        "contact_threshold_n": float(threshold),
    }


def body_height_error_mm(body_z, planned_height_m: float, rows=None) -> float:
    """Mean body height minus the planned one [mm]: ``body_z`` (T,) [m] the body origin's height
    (``body_pose_z``), ``planned_height_m`` [m] the stance height plus the foot radius (the body
    origin over the ground when the feet stand where the plan puts them). Negative: the body sags."""
    z = np.asarray(body_z, dtype=float)
    if rows is not None:
        z = z[np.asarray(rows, dtype=bool)]
    return float((np.mean(z) - planned_height_m) * 1e3) if len(z) else float("nan")


def physics_contact_metrics(a: dict, robot, rows, planned_height_m: float,
                            threshold: float = CONTACT_THRESHOLD_N) -> dict:
    """The contact entries of a physics ``metrics.json`` over ``rows`` (T,) bool (after the first
    gait cycle), from a run's arrays ``a`` (``stance``, ``force``, ``q``, ``feet_body``,
    ``body_pose``): the swing / stance / support shares at the one threshold
    (:func:`contact_metrics`) over the foot-times whose sensor window the plan held
    (:func:`held_plan`), the share of planned-support time the statics of the plan (planned
    feet, planned COM from the planned joints) leaves unloaded (``statics_unloaded_fraction``),
    and the body's height error (``body_height_error_mm``, ``planned_body_height_m``)."""
    stance = np.asarray(a["stance"], dtype=bool)
    held = held_plan(stance)
    out = contact_metrics(stance, a["force"], threshold, rows, held)
    com = com_body(robot, a["q"])[..., :2]
    out["statics_unloaded_fraction"] = statics_unloaded_fraction(
        stance, com, a["feet_body"][..., :2], robot.total_mass_kg * GRAVITY, threshold, rows, held)
    out["planned_body_height_m"] = float(planned_height_m)
    out["body_height_error_mm"] = body_height_error_mm(a["body_pose"][:, 2], planned_height_m, rows)
    return out
