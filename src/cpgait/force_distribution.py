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

It acts only with at least ``min_feet`` feet in planned support (default 5). With four feet the
only internal mode is the diagonal see-saw, and in the quadruped's crawl the four-foot phases are
0.2-0.4 s transitions in which the ramped reference forces ask for the see-saw the wrong way for
the next triangle: in MuJoCo Table 2 the admittance then costs the quadruped at beta 0.85 4-6 %
(ki 0.5 mm/(N s)) to 14 % (ki 2-10) of its margin, while on the hexapod (five or six feet down) it
raises the uneven-terrain margin by 13-25 %.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import CpgaitError, check_range


def internal_forces(err: np.ndarray, feet_xy: np.ndarray) -> np.ndarray:
    """The part ``(n,)`` of the force errors ``(n,)`` [N] at feet ``(n, 2)`` [m] that changes neither
    the total force nor the centre of pressure: ``err`` minus its least-squares fit by ``[1, x, y]``
    (the projection onto the null space of the support's statics); zeros for fewer than 4 feet."""
    n = len(err)
    if n < 4:
        return np.zeros(n)
    a = np.column_stack([np.ones(n), feet_xy[:, 0], feet_xy[:, 1]])
    coef, *_ = np.linalg.lstsq(a, err, rcond=None)
    return err - a @ coef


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

    def step(self, dz: np.ndarray, stance: np.ndarray, forces: np.ndarray, ref_force: np.ndarray,
             feet_xy: np.ndarray) -> np.ndarray:
        """New offsets ``(N,)`` [m] from the current ``dz``, the planned support ``stance`` ``(N,)``
        bool, measured and reference forces ``(N,)`` [N] and the feet's positions ``(N, 2)`` [m]."""
        dz = dz * np.where(stance, 1.0, np.exp(-self.dt / self.decay_s))
        idx = np.flatnonzero(stance)
        if len(idx) >= self.min_feet:
            e = internal_forces(forces[idx] - ref_force[idx], feet_xy[idx])
            dz[idx] += self.ki_m_per_ns * e * self.dt
        return np.clip(dz, -self.limit_m, self.limit_m)
