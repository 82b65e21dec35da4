"""The PI loop on the displacement factor (chapter section 5.1, Figure 13).

The force-based control scheme compares the measured centre of pressure (Eq. 5.1 with measured
foot forces) with the PCRG reference, one error signal per axis (x, y), and a
Proportional-Integral controller turns each error into the displacement factor DF, the 2-D offset
of every foot target. Which sign of DF moves the COP towards the reference is the pipeline's
business; this module only implements

    u = clip(kp * e + ki * I, out_min, out_max),   I <- I + e * dt   (with anti-windup)

with e the error [m] (the stability loop's: measured COP - reference), I the integral of the
error [m s] and u the DF [m].

Anti-windup is conditional integration plus clamping: while the error pushes the output into a
limit, the integral advances only as far as needed to reach that limit (and never past it or
backwards), and the integral term
``ki * I`` alone is kept within [min(out_min, 0), max(out_max, 0)]. So with an unreachable
reference the integral stays bounded and the loop leaves saturation as soon as the error changes
sign. With ``ki = 0``
on an axis the integral there is left unchanged.

The core is the compiled :func:`pi_axis` (one axis, one step), which the step loop calls;
:func:`pi_step` applies it over the last axis (x, y, or any number of axes) and any leading batch
axes; :class:`PIController` is a small stateful wrapper.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from ..errors import CpgaitError, check_positive

__all__ = ["PIParams", "pi_axis", "pi_step", "PIController"]

Scalars = float | tuple[float, ...]


def _per_axis(name: str, value, nonneg: bool = False) -> Scalars:
    """Validate a scalar or a 1-D sequence of finite numbers; return a float or a tuple of floats."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise CpgaitError(f"{name} = {value!r} is not a number or a sequence of numbers") from None
    if arr.ndim > 1 or arr.size == 0:
        raise CpgaitError(f"{name} = {value!r} must be a number or a 1-D sequence (one per axis)")
    if not np.isfinite(arr).all():
        raise CpgaitError(f"{name} = {value!r} is not finite; a finite number is required")
    if nonneg and (arr < 0).any():
        raise CpgaitError(f"{name} = {value!r} is negative; a value >= 0 is required")
    return float(arr) if arr.ndim == 0 else tuple(arr.tolist())


@dataclass(frozen=True)
class PIParams:
    """Gains and limits of the PI loop on the displacement factor (Figure 13).

    kp: proportional gain [1] (DF metres per metre of COP error), >= 0.
    ki: integral gain [1/s], >= 0.
    out_min, out_max: output limits [m], out_min < out_max.
    dt: control period [s], > 0.
    Each of kp, ki, out_min, out_max is a scalar or a tuple with one value per axis (x, y); they
    broadcast against the error's last axis.
    """

    kp: Scalars
    ki: Scalars
    out_min: Scalars
    out_max: Scalars
    dt: float

    def __post_init__(self):
        for name in ("kp", "ki"):
            object.__setattr__(self, name, _per_axis(name, getattr(self, name), nonneg=True))
        for name in ("out_min", "out_max"):
            object.__setattr__(self, name, _per_axis(name, getattr(self, name)))
        object.__setattr__(self, "dt", check_positive("dt", self.dt))
        try:
            lo, hi = np.broadcast_arrays(np.asarray(self.out_min), np.asarray(self.out_max))
            np.broadcast_shapes(np.shape(self.kp), np.shape(self.ki), lo.shape)
        except ValueError:
            raise CpgaitError(f"kp, ki, out_min, out_max have per-axis lengths that do not match: "
                              f"{self.kp!r}, {self.ki!r}, {self.out_min!r}, {self.out_max!r}") from None
        if not (lo < hi).all():
            raise CpgaitError(f"out_min = {self.out_min!r} must be below out_max = {self.out_max!r}")
        # derived arrays for pi_step (not fields: equality and hashing see only the parameters)
        kp, ki = np.asarray(self.kp), np.asarray(self.ki)
        has_i = ki > 0.0
        safe_ki = np.where(has_i, ki, 1.0)
        i_lo = np.where(has_i, np.minimum(lo, 0.0) / safe_ki, -np.inf)
        i_hi = np.where(has_i, np.maximum(hi, 0.0) / safe_ki, np.inf)
        object.__setattr__(self, "_arrays", (kp, ki, np.asarray(self.out_min), np.asarray(self.out_max),
                                             safe_ki, has_i, bool(has_i.all()), i_lo, i_hi))

    @property
    def derived(self) -> tuple:
        """``(kp, ki, out_min, out_max, safe_ki, has_i, all_i, i_lo, i_hi)`` as arrays: the gains and
        limits with ``safe_ki`` (ki where > 0, else 1) and the integral bounds ``i_lo``, ``i_hi``."""
        return self._arrays


@njit(cache=True)
def pi_axis(kp, ki, lo, hi, safe_ki, has_i, i_lo, i_hi, dt, e, i0):
    """One axis of one PI step (module docstring): error ``e`` [m], integral ``i0`` [m s] ->
    ``(u [m], new integral)``. ``safe_ki`` is ``ki`` where ``has_i`` else 1; ``i_lo``, ``i_hi``
    bound the integral (``ki * I`` within [min(lo, 0), max(hi, 0)]). The one implementation: the
    step loop's stability loop and :func:`pi_step` call it."""
    i1 = i0 + e * dt
    u1 = kp * e + ki * i1
    up = (u1 > hi) and (e > 0.0)
    if up or ((u1 < lo) and (e < 0.0)):   # integrate only as far as the limit (never past it, never back)
        i_lim = ((hi if up else lo) - kp * e) / safe_ki
        i1 = min(max(i_lim, min(i0, i1)), max(i0, i1))
    if not has_i:
        i1 = i0
    i_new = min(max(i1, i_lo), i_hi)
    return min(max(kp * e + ki * i_new, lo), hi), i_new


@njit(cache=True)
def _pi_rows(kp, ki, lo, hi, safe_ki, has_i, i_lo, i_hi, dt, e, i0, out, i_out):
    for r in range(e.shape[0]):
        out[r], i_out[r] = pi_axis(kp[r], ki[r], lo[r], hi[r], safe_ki[r], has_i[r], i_lo[r], i_hi[r], dt, e[r], i0[r])


def pi_step(params: PIParams, integral, error):
    """One step of the PI controller with anti-windup (see the module docstring).

    params: :class:`PIParams`. integral: (..., n_axes) integral of the error [m s] (start at zeros).
    error: (..., n_axes) the error [m], same shape as ``integral``.
    Returns (output (..., n_axes) [m], clamped to [out_min, out_max]; new_integral (..., n_axes)).
    Pure: the inputs are not modified.
    """
    e = np.asarray(error, dtype=float)
    i0 = np.asarray(integral, dtype=float)
    if e.shape != i0.shape:
        raise CpgaitError(f"error has shape {e.shape} but integral has shape {i0.shape}; "
                          "they must match")
    if not np.isfinite(e).all():
        raise CpgaitError("error holds NaN or inf; a finite error is required")
    kp, ki, lo, hi, safe_ki, has_i, _all, i_lo, i_hi = params.derived
    cols = [np.ascontiguousarray(np.broadcast_to(v, e.shape), dtype=np.bool_ if v is has_i else float).ravel()
            for v in (kp, ki, lo, hi, safe_ki, has_i, i_lo, i_hi)]
    out = np.empty(e.size)
    i_new = np.empty(e.size)
    _pi_rows(*cols, float(params.dt), np.ascontiguousarray(e).ravel(), np.ascontiguousarray(i0).ravel(), out, i_new)
    return out.reshape(e.shape), i_new.reshape(e.shape)


class PIController:
    """Stateful convenience wrapper around :func:`pi_step`.

    ``PIController(params, shape=(2,))``; ``step(error) -> output``; ``reset()`` zeroes the
    integral; ``integral`` is the current state (a copy is never needed: steps do not mutate it).
    ``shape`` may carry leading batch axes, e.g. ``(n_robots, 2)``.
    """

    def __init__(self, params: PIParams, shape: tuple[int, ...] = (2,)):
        if not isinstance(params, PIParams):
            raise CpgaitError(f"params = {params!r} is not a PIParams")
        self.params = params
        self.shape = tuple(int(s) for s in shape)
        self.integral = np.zeros(self.shape)

    def reset(self) -> None:
        self.integral = np.zeros(self.shape)

    def step(self, error) -> np.ndarray:
        out, self.integral = pi_step(self.params, self.integral, error)
        return out
