"""Sensory feedback into the oscillators: the local load feedback (Tegotae) on each ACPO node's
phase, the step loop's ``_load_feedback`` stage (:mod:`cpgait.pipeline.step`).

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
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit


class FeedbackParams(NamedTuple):
    """The sensory feedback stages' parameters (``Params.feedback``)."""

    load_sigma: float         # [rad/s] the load feedback's gain, 0 = off
    load_ref_n: float         # [N] the load that counts 1: the robot's weight / legs


def feedback_params(load_feedback_rad_s: float, weight_n: float, n_legs: int) -> FeedbackParams:
    """The parameters for a gain [rad/s] (``load_feedback`` of the configuration) and a robot."""
    return FeedbackParams(float(load_feedback_rad_s), float(weight_n) / int(n_legs))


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
