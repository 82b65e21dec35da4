"""The force-feedback stability loop of Model 3 (section 5.1, Fig. 11 and 13).

    PCRG (BFP | AC | CC) reference from the planned feet and their reference forces
    measured COP (Eq. 5.1 with the measured foot forces and foot positions)
    error e = COP - reference, in the body frame           [m]
    PI with anti-windup and output limits, one per axis    -> displacement factor DF [m]

Why DF = +PI(COP - reference): DF shifts every foot target by DF in the body frame. With the feet
held by the ground the body, and with it the centre of mass and the COP, moves by -DF relative
to the feet, while the reference (a weighted point of the feet) moves with them by +DF in the
body frame. So e = COP - ref falls by DF: the loop converges with e -> 0, the COP at the PCRG
reference, well inside the support polygon.

Backends without force sensors (the kinematic walker) are quasi-static: their COP is the centre
of mass projection. The measured COP passes a first-order low-pass filter of time constant
``cop_filter_s`` before the PI. A planned-COM feedforward (the DF that would put the centre of
mass on the reference, scaled by ``feedforward`` and by :data:`FEEDFORWARD_SCHEDULE` of the planned
support fraction) is added to the PI output, and ``df_rate_m_s`` > 0 limits how fast DF may change.

**Reference preview** (``ref_window_s`` > 0): the loop tracks the mean of the planned PCRG
reference over a window of ``ref_window_s`` centred ``ref_lead_s`` ahead (the CPG's plan, computed
in the step loop at :func:`preview_horizons`): the raw reference jumps at every lift-off and
touch-down, faster than a slowed-down loop can follow. How the defaults were chosen, with the
measurements: ``docs/tuning.md``.

:func:`loop_step` is the loop's one implementation; :func:`loop_params` builds its parameters.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from ..errors import CpgaitError, check_choice, check_range
from .pcrg import PCRG_CODES, PCRG_KINDS
from .pi import PIParams, pi_axis

#: Feedforward schedule by the planned support fraction (support legs / legs): pairs of
#: ``(upper bound of the fraction, multiplier of the feedforward gain)``, first match wins: a
#: minimal support (half the legs or fewer: the hexapod's tripod) gets 3x, any larger support 1x.
FEEDFORWARD_SCHEDULE = ((0.5, 3.0), (1.0, 1.0))

#: Planned references averaged over the preview window.
PREVIEW_SAMPLES = 11



class LoopParams(NamedTuple):
    """The loop's parameters as the step loop reads them (per axis x, y where shaped (2,))."""

    kind: int              # PCRG code (cpgait.stability.pcrg.PCRG_CODES); 0: no loop
    kp: np.ndarray         # (2,) proportional gain [1]
    ki: np.ndarray         # (2,) integral gain [1/s]
    lo: np.ndarray         # (2,) [m] DF limits
    hi: np.ndarray         # (2,)
    safe_ki: np.ndarray    # (2,) ki where > 0, else 1
    has_i: np.ndarray      # (2,) bool
    i_lo: np.ndarray       # (2,) [m s] integral bounds
    i_hi: np.ndarray       # (2,)
    dt: float              # control period [s]
    filter_a: float        # COP low-pass factor per step, 1 = no filter
    feedforward: float     # planned-COM feedforward gain
    ff_low_frac: float     # FEEDFORWARD_SCHEDULE: support fraction bound of the first entry
    ff_low_mult: float
    ff_high_mult: float
    slew_m: float          # [m] largest DF change per step, 0 = none
    sway: np.ndarray       # (M, 2) [m, body] the sway reference over one cycle (kind sway), else (0, 2)
    df_shift: np.ndarray   # (2,) [m] the DF set-point's move since the start: the reference moves back by it


def loop_params(kind: str, kp: float, ki: float, df_limit_m: float, dt: float, df0=(0.0, 0.0),
                cop_filter_s: float = 0.0, feedforward: float = 0.0, df_rate_m_s: float = 0.0,
                sway=None, df_shift=(0.0, 0.0)) -> LoopParams:
    """The loop of PCRG ``kind`` whose DF stays within ``df0 +- df_limit_m`` [m] on each axis.
    ``sway``: the table (M, 2) of kind ``sway`` (:func:`cpgait.pipeline.build.sway_table`), whose
    planned DF the feedforward applies in full (gain 1 on every support, whatever ``feedforward``).
    ``df_shift`` (2,) [m]: how far a run-time set-point (:func:`cpgait.pipeline.setpoints.set_df`) moved
    ``df0`` from the run's start; the reference is held that far the other way in the feet's frame,
    so the loop settles with the DF moved by it."""
    check_choice("pcrg", kind, PCRG_KINDS)
    check_range("df limit", df_limit_m, lo=0.0, lo_open=True)
    df0 = np.asarray(df0, dtype=float)
    pi = PIParams(kp, ki, tuple(df0 - df_limit_m), tuple(df0 + df_limit_m), dt)
    kp_a, ki_a, lo, hi, safe_ki, has_i, _all, i_lo, i_hi = pi.derived

    def two(v, dtype=float):
        return np.ascontiguousarray(np.broadcast_to(np.asarray(v), (2,)), dtype=dtype)

    (low_frac, low_mult), (high_frac, high_mult) = FEEDFORWARD_SCHEDULE
    if kind == "sway":
        if sway is None:
            raise CpgaitError("the sway reference needs its table (cpgait.pipeline.build.sway_table)")
        feedforward, low_mult, high_mult = 1.0, 1.0, 1.0
    table = np.zeros((0, 2)) if sway is None else np.ascontiguousarray(sway, dtype=float)
    filter_a = 1.0 - np.exp(-dt / cop_filter_s) if cop_filter_s > 0.0 else 1.0
    return LoopParams(PCRG_CODES[kind], two(kp_a), two(ki_a), two(lo), two(hi), two(safe_ki),
                      two(has_i, np.bool_), two(i_lo), two(i_hi), float(dt), float(filter_a), float(feedforward),
                      float(low_frac), float(low_mult), float(high_mult), float(df_rate_m_s * dt), table,
                      two(df_shift))


def initial_integral(lp: LoopParams, df0) -> np.ndarray:
    """The integral ``(2,)`` [m s] that makes the PI output start at ``df0`` (bumpless start)."""
    return np.where(lp.has_i, np.asarray(df0, dtype=float) / lp.safe_ki, 0.0)


def preview_horizons(kind: str, ref_window_s: float, ref_lead_s: float) -> np.ndarray:
    """Times ahead [s] at which the step loop plans the reference, averaged: :data:`PREVIEW_SAMPLES`
    samples over a window of ``ref_window_s`` centred ``ref_lead_s`` ahead; empty when
    ``ref_window_s`` is 0 (the loop tracks the current reference), without a loop and for ``sway``
    (planned over the whole cycle already)."""
    if kind in ("none", "sway") or ref_window_s <= 0.0:
        return np.zeros(0)
    return ref_lead_s + ref_window_s * np.linspace(-0.5, 0.5, PREVIEW_SAMPLES)


@njit(cache=True)
def loop_step(lp, integral, cop_f, cop_x, cop_y, v, df, support_fraction, df_out):
    """One loop step. ``cop_x``, ``cop_y`` [m, body]: the measured COP; ``v`` (3, 2): row 1 the
    reference, row 2 the centre of mass [m, body] (row 0 is written: the filtered COP); ``df`` (2,)
    the current DF [m]. Updates ``integral`` (2,) and the COP filter state ``cop_f`` (3,) (x, y,
    started flag) and writes the next DF to ``df_out`` (2,)."""
    if cop_f[2] == 0.0 or lp.filter_a >= 1.0:
        fx, fy = cop_x, cop_y
    else:
        a = lp.filter_a
        fx, fy = cop_f[0] + a * (cop_x - cop_f[0]), cop_f[1] + a * (cop_y - cop_f[1])
    cop_f[0], cop_f[1], cop_f[2] = fx, fy, 1.0
    v[0, 0], v[0, 1] = fx, fy
    mult = lp.ff_low_mult if support_fraction <= lp.ff_low_frac + 1e-9 else lp.ff_high_mult
    gain = mult * lp.feedforward
    for a in range(2):
        lo, hi = lp.lo[a], lp.hi[a]
        u, integral[a] = pi_axis(lp.kp[a], lp.ki[a], lo, hi, lp.safe_ki[a], lp.has_i[a], lp.i_lo[a], lp.i_hi[a],
                                 lp.dt, v[0, a] - v[1, a], integral[a])
        if gain > 0.0:
            ff = gain * (v[2, a] - (v[1, a] - df[a]))
            u = min(max(u + ff - 0.5 * (lo + hi), lo), hi)
        if lp.slew_m > 0.0:
            u = min(max(u, df[a] - lp.slew_m), df[a] + lp.slew_m)
        df_out[a] = u
