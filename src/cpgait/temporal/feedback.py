"""Sensory feedback into the oscillators and the legs, the step loop's feedback stages
(:mod:`cpgait.pipeline.step`): the local load feedback (Tegotae) on each ACPO node's phase
(``_load_feedback``), the vestibular (attitude) reflex on the support legs' lengths and the foot
placement from the body's velocity (``_attitude``, both foot offsets of the next step).

**Load feedback.**

Owaki and Ishiguro (Sci. Rep. 7, 277, 2017) close each leg's oscillator through the load its foot
carries, ``dphi_i/dt = omega - sigma N_i cos phi_i``, with the leg in stance for ``phi`` in
(pi, 2 pi): a foot still loaded at the end of its stance slows its oscillator (it lifts off only
once the other legs have taken the body), one loaded early in its stance speeds it on. In cpgait's
phase convention (the companded phase ``c`` in [0, 1), support ``c < 0.5``, the chapter's Eq. 4.1)
their phase is ``phi = 2 pi (c + 1/2)``, so the rule reads

    d theta_i / dt = omega + sigma n_i cos(2 pi c_i),    n_i = N_i / (W / legs),

with ``theta_i`` the angle of ACPO node ``i`` (its raw phase times 2 pi, :mod:`cpgait.temporal.acpo`),
``N_i`` the foot's measured normal force [N] (the touch sensor's period mean, the chapter's
FlexiForce), normalised by the foot's share of the weight so that ``sigma`` [rad/s] means the same
on every robot. The stage turns each node's new state by ``dt sigma n_i cos(2 pi c_i)`` after the
network's RK4 step; the coupling (Eq. 1.5) pulls the phases back towards the gait's offsets, so the
feedback and the coupling share the work as in Owaki and Ishiguro's (their phase differences come
from the feedback alone). ``sigma`` 0 is off: the stage does nothing and the walk is the chapter's.

**Attitude reflex.** Tekken (Fukuoka, Kimura and Cohen, IJRR 22, 2003) extends the legs on the side
the body falls to and shortens those on the other, from the body's roll and pitch (its vestibular
sense). Here each planned-support foot ``i`` at ``(x_i, y_i)`` [m, body frame] is commanded

    dz_i = k (roll y_i - pitch x_i)    [m, body frame, + up]

from the body's measured roll and pitch [rad] (x forward, y left, z up: a positive roll lowers the
right side, whose feet the rule lowers, extending those legs; a positive pitch lowers the front).
``k`` 1 moves each foot by the height its point of the body has dropped, which levels the body over
its feet; 0 is off. The offsets act as the leg admittance's do (on top of the path and the
servo-compliance lowering, :func:`cpgait.pipeline.step._references`); a foot they would push out
of reach keeps its target. Transfer feet keep their paths.

**Foot placement.** Raibert's hopping and trotting machines (Legged Robots That Balance, 1986)
balance by where they put the next foot: a body drifting sideways at ``v`` puts it ``k v`` further
that way, and the support then pushes the drift back. Here the body's lateral velocity ``v`` [m/s,
body frame] is the measured body position's change over each control period, low-passed with the
time constant of one control period (the least smoothing of a differentiated position: a filter of a
quarter stepping cycle lagged enough to let the heavier corpus robots sway at a third of their
stride frequency, docs/gaits.md), and each foot's lateral offset is

    dy_i = L_i + s_i (k v - L_i)   in transfer (s_i in [0, 1] its progress),   dy_i = L_i in support,

with ``L_i`` the offset it touched down with (so a placed foot stays where it was placed until it
lifts again) and ``k`` [s] the gain; 0 is off. The gain a gait with two feet or fewer down gets in
MuJoCo when none is given is the body's pendulum time ``sqrt(h / g)`` (:func:`capture_time_s`,
``h`` the stance height): a linear inverted pendulum of height ``h`` drifting at ``v`` comes to rest
over a foot put ``v sqrt(h / g)`` ahead of it, its capture point (Pratt, Carff, Drakunov and
Goswami, Humanoids 2006); the built-in quadruped's 0.096 s, Go2's 0.165 s. Placing the feet forward by the excess over the
plan's speed as well made the A1's trot fall sooner (docs/gaits.md), so the rule is the lateral one
the issue asks for.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from ..companding import SUPPORT_END
from ..robots.mass import GRAVITY


def capture_time_s(stance_height_m: float) -> float:
    """``sqrt(h / g)`` [s] of a body ``stance_height_m`` [m] above the ground: the foot placement
    gain that puts a foot at the capture point of the body's lateral drift (module docstring)."""
    return math.sqrt(float(stance_height_m) / GRAVITY)


class FeedbackParams(NamedTuple):
    """The sensory feedback stages' parameters (``Params.feedback``)."""

    load_sigma: float         # [rad/s] the load feedback's gain, 0 = off
    load_ref_n: float         # [N] the load that counts 1: the robot's weight / legs
    attitude_gain: float      # [1] the attitude reflex's gain, 0 = off
    placement_gain_s: float   # [s] the foot placement's gain, 0 = off
    velocity_filter_s: float  # [s] its velocity's low-pass time constant: one control period


#: The built-ins' load feedback [rad/s] of a gait with 2 feet or fewer down in MuJoCo (the walk's
#: default; an imported robot's is scaled by its size, ``1/s`` in :mod:`cpgait.robots.similarity`:
#: about 1 on the A1-sized corpus robots). Measured in docs/gaits.md.
DYNAMIC_LOAD_FEEDBACK_RAD_S = 1.5


def feedback_params(load_feedback_rad_s: float, weight_n: float, n_legs: int, attitude_reflex: float = 0.0,
                    placement_gain_s: float = 0.0, control_period_s: float = 0.02) -> FeedbackParams:
    """The parameters for the configuration's ``load_feedback`` [rad/s], ``attitude_reflex`` [1] and
    ``placement_gain_s`` [s] on a robot of this weight [N] and leg count controlled every
    ``control_period_s`` [s]."""
    return FeedbackParams(float(load_feedback_rad_s), float(weight_n) / int(n_legs), float(attitude_reflex),
                          float(placement_gain_s), float(control_period_s))


@njit(cache=True)
def placement_offsets_into(cphase, v_lateral, gain_s, latched, dy_out):
    """The foot placement's lateral offsets ``dy_out`` (N,) [m] (module docstring) of the companded
    phases ``cphase`` (N,) for the body's lateral velocity ``v_lateral`` [m/s]; ``latched`` (N,) [m]
    the offsets the feet touched down with (:func:`latch_touchdowns`)."""
    target = gain_s * v_lateral
    for i in range(cphase.shape[0]):
        c = cphase[i]
        if c < 0.5:   # support: where it was placed (latched at its touch-down, below)
            dy_out[i] = latched[i]
        else:         # transfer: from where it was to the target, by its progress
            s = (c - 0.5) / 0.5
            dy_out[i] = latched[i] + s * (target - latched[i])


@njit(cache=True)
def latch_touchdowns(cphase_before, cphase_now, dy, latched):
    """Keep each foot's offset ``dy`` (N,) [m] in ``latched`` (N,) when it touches down (in transfer
    at ``cphase_before``, in support at ``cphase_now``)."""
    for i in range(dy.shape[0]):
        if cphase_before[i] >= SUPPORT_END and cphase_now[i] < SUPPORT_END:
            latched[i] = dy[i]


@njit(cache=True)
def attitude_offsets_into(feet, stance, roll, pitch, gain, dz_out):
    """The attitude reflex's foot height offsets ``dz_out`` (N,) [m] (module docstring) of the feet
    ``feet`` (N, >= 2) [m, body frame], planned support ``stance`` (N,) bool, the body's ``roll``
    and ``pitch`` [rad]; transfer feet 0."""
    for i in range(feet.shape[0]):
        dz_out[i] = gain * (roll * feet[i, 1] - pitch * feet[i, 0]) if stance[i] else 0.0


@njit(cache=True)
def load_feedback_into(osc, cphase, loads, sigma, load_ref_n, dt, rate_out):
    """Turn each node of ``osc`` (N, 2) (the network's new state) by ``dt * rate`` [rad] with
    ``rate = sigma * loads / load_ref_n * cos(2 pi cphase)`` [rad/s] (module docstring) of the
    companded phases ``cphase`` (N,) and the measured loads ``loads`` (N,) [N]; the rates into
    ``rate_out`` (N,)."""
    for i in range(osc.shape[0]):
        rate = sigma * loads[i] / load_ref_n * math.cos(2.0 * math.pi * cphase[i])
        rate_out[i] = rate
        c, s = math.cos(rate * dt), math.sin(rate * dt)
        x, y = osc[i, 0], osc[i, 1]
        osc[i, 0] = c * x - s * y
        osc[i, 1] = s * x + c * y


def load_feedback_rates(cphase, force, sigma: float, load_ref_n: float) -> np.ndarray:
    """The rates [rad/s] (..., N) of :func:`load_feedback_into` for companded phases and forces (..., N)."""
    return sigma * np.asarray(force, dtype=float) / load_ref_n * np.cos(2.0 * np.pi * np.asarray(cphase, dtype=float))
