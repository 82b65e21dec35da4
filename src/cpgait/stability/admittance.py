"""Per-leg force distribution of the stability loop's force control: an integral leg admittance.

A support of four or more feet is statically indeterminate: the COP (which the DF loop controls)
does not fix how the weight is shared among the feet. The MuJoCo legs are position servos that sag
about a millimetre per newton, so a foot that lands on a bump carries too much and its neighbours
too little, or lose contact (a foot below the contact threshold drops out of the measured support
polygon). The DF loop cannot fix this: moving the body changes the COP, not the internal forces.

Each planned-support foot's vertical target [m, body frame, + up] is offset by ``dz``:

    e      = F_measured - F_reference                      [N], the planned-support feet
    e_null = e minus its least-squares fit by [1, x, y]    the part that changes neither the total
                                                            force nor the COP (the internal forces)
    dz    <- clip(dz + ki * e_null * dt, +-limit)          an overloaded foot retracts, an unloaded
                                                            one extends
    dz    <- dz * exp(-dt / decay_s)                       a foot in planned transfer returns to its path

Only the internal part of the error is used: the rest (total force, COP) is the body height's and
the DF loop's business, and acting on it too would tilt the body against the DF loop.

It acts only with at least ``min_feet`` feet in planned support (default 5): with four feet the
only internal mode is the diagonal see-saw. The measurements behind the defaults: ``docs/tuning.md``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import njit

from ..errors import CpgaitError, check_range


@njit(cache=True)
def _remove_fit(err, x, y, out):
    """``out`` = ``err`` minus its least-squares fit by ``[1, x, y]`` (the normal equations, 3 x 3,
    solved by Cramer's rule); zeros for fewer than 4 points or a degenerate (collinear) support."""
    n = err.shape[0]
    for i in range(n):
        out[i] = 0.0
    if n < 4:
        return
    sx = sy = sxx = sxy = syy = se = sxe = sye = 0.0
    for i in range(n):
        sx += x[i]
        sy += y[i]
        sxx += x[i] * x[i]
        sxy += x[i] * y[i]
        syy += y[i] * y[i]
        se += err[i]
        sxe += x[i] * err[i]
        sye += y[i] * err[i]
    m = np.array([[n, sx, sy], [sx, sxx, sxy], [sy, sxy, syy]], dtype=np.float64)
    b = np.array([se, sxe, sye])
    det = (m[0, 0] * (m[1, 1] * m[2, 2] - m[1, 2] * m[2, 1]) - m[0, 1] * (m[1, 0] * m[2, 2] - m[1, 2] * m[2, 0])
           + m[0, 2] * (m[1, 0] * m[2, 1] - m[1, 1] * m[2, 0]))
    scale = (sxx + syy) ** 2 + 1e-300
    if abs(det) <= 1e-12 * n * scale:
        return
    c = np.empty(3)
    for j in range(3):
        mj = m.copy()
        for r in range(3):
            mj[r, j] = b[r]
        c[j] = (mj[0, 0] * (mj[1, 1] * mj[2, 2] - mj[1, 2] * mj[2, 1])
                - mj[0, 1] * (mj[1, 0] * mj[2, 2] - mj[1, 2] * mj[2, 0])
                + mj[0, 2] * (mj[1, 0] * mj[2, 1] - mj[1, 1] * mj[2, 0])) / det
    for i in range(n):
        out[i] = err[i] - (c[0] + c[1] * x[i] + c[2] * y[i])


def internal_forces(err: np.ndarray, feet_xy: np.ndarray) -> np.ndarray:
    """The part ``(n,)`` of the force errors ``(n,)`` [N] at feet ``(n, 2)`` [m] that changes neither
    the total force nor the centre of pressure: ``err`` minus its least-squares fit by ``[1, x, y]``
    (the projection onto the null space of the support's statics); zeros for fewer than 4 feet."""
    err = np.ascontiguousarray(err, dtype=float)
    feet = np.asarray(feet_xy, dtype=float)
    out = np.empty_like(err)
    _remove_fit(err, np.ascontiguousarray(feet[:, 0]), np.ascontiguousarray(feet[:, 1]), out)
    return out


class AdmittanceParams(NamedTuple):
    """The admittance's parameters as the step loop reads them."""

    active: bool          # acts at all (a gain and a limit > 0)
    ki: float             # integral gain [m / (N s)]
    limit: float          # bound of each foot's offset [m]
    decay_factor: float   # exp(-dt / decay_s): a transfer foot's offset shrinks by this per period
    min_feet: int         # fewest planned-support feet at which it acts


@njit(cache=True)
def admittance_step(dz, stance, forces, ref_force, feet, ap, dt, out):
    """One step of the admittance (module docstring) on arrays: offsets ``dz`` (N,) [m], planned
    support ``stance`` (N,) bool, measured / reference forces (N,) [N], feet (N, >= 2) [m] (x, y
    used), parameters ``ap`` (:class:`AdmittanceParams`). Writes the new offsets to ``out`` (N,)."""
    n = dz.shape[0]
    m = 0
    for i in range(n):
        out[i] = dz[i] * (1.0 if stance[i] else ap.decay_factor)
        if stance[i]:
            m += 1
    if m >= ap.min_feet:
        err = np.empty(m)
        x = np.empty(m)
        y = np.empty(m)
        j = 0
        for i in range(n):
            if stance[i]:
                err[j], x[j], y[j] = forces[i] - ref_force[i], feet[i, 0], feet[i, 1]
                j += 1
        e = np.empty(m)
        _remove_fit(err, x, y, e)
        j = 0
        for i in range(n):
            if stance[i]:
                out[i] += ap.ki * e[j] * dt
                j += 1
    for i in range(n):
        out[i] = min(max(out[i], -ap.limit), ap.limit)


@dataclass(frozen=True)
class ForceDistribution:
    """Integral leg admittance on the internal force error (module docstring).

    Attributes:
        ki_m_per_ns: integral gain [m / (N s)]; 0 = off.
        limit_m: bound of each foot's offset [m].
        decay_s: time constant [s] with which a foot's offset returns to 0 in planned transfer.
        dt: control period [s].
        min_feet: fewest planned-support feet at which it acts (>= 4).
    """

    ki_m_per_ns: float
    limit_m: float
    decay_s: float
    dt: float
    min_feet: int = 5

    def __post_init__(self):
        check_range("force_ki", self.ki_m_per_ns, lo=0.0)
        check_range("force_limit", self.limit_m, lo=0.0)
        check_range("force_decay_s", self.decay_s, lo=0.0, lo_open=True)
        if int(self.min_feet) != self.min_feet or self.min_feet < 4:
            raise CpgaitError(f"force_min_feet = {self.min_feet!r} must be an integer >= 4")

    @property
    def active(self) -> bool:
        return self.ki_m_per_ns > 0.0 and self.limit_m > 0.0

    @property
    def decay_factor(self) -> float:
        """exp(-dt / decay_s): a transfer foot's offset shrinks by this factor per period."""
        return float(np.exp(-self.dt / self.decay_s))

    def params(self) -> AdmittanceParams:
        """The parameters the step loop reads."""
        return AdmittanceParams(bool(self.active), float(self.ki_m_per_ns), float(self.limit_m), self.decay_factor,
                                int(self.min_feet))

    def step(self, dz: np.ndarray, stance: np.ndarray, forces: np.ndarray, ref_force: np.ndarray,
             feet_xy: np.ndarray) -> np.ndarray:
        """New offsets ``(N,)`` [m] from the current ``dz``, the planned support ``stance`` ``(N,)``
        bool, measured and reference forces ``(N,)`` [N] and the feet's positions ``(N, 2)`` [m]."""
        out = np.empty(len(dz))
        admittance_step(np.asarray(dz, dtype=float), np.asarray(stance, dtype=np.bool_),
                        np.asarray(forces, dtype=float), np.asarray(ref_force, dtype=float),
                        np.asarray(feet_xy, dtype=float), self.params(), self.dt, out)
        return out
