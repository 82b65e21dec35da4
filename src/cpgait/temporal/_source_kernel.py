"""The temporal sources as the compiled step loop (:mod:`cpgait.pipeline.step`) runs them: their
parameters and the schedule (:class:`Temporal`), and per control step the three calls that branch
on the source's code (:data:`cpgait.temporal.sources.SOURCE_CODES`):

- :func:`readout`: the raw phase of each leg from the source state;
- :func:`advance`: the source state one control period on (the schedule's offsets in force);
- :func:`signal`: the output vector per leg that a neural spatial stage reads.

A source's own fields of :class:`Temporal` come from its class (``kernel_fields``); every other
field is the zero its annotation names (:func:`cpgait.layout.allocate`), so every run has one
compiled type. Numpy and numba only.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from .._control_kernel import _phase_serial
from .._stage import STAGE
from ._acpo_kernel import step_into as acpo_step_into
from ._ctrnn_kernel import phase_into as ctrnn_phase_into
from ._ctrnn_kernel import rk4_step_into as ctrnn_rk4_into
from .schedule import blend_into, schedule_index
from .sources import SOURCE_ACPO, SOURCE_CTRNN, SOURCE_RAMP, SOURCE_UV


class Temporal(NamedTuple):
    """The temporal source and the gait schedule; each annotation is the field's type and shape
    (:mod:`cpgait.layout`; ``N`` legs, ``C`` scheduled changes, ``S`` = C + 1 offset sets)."""

    kind: "i8"                # SOURCE_* code of cpgait.temporal.sources
    dt: "f8"                  # control period [s]
    omega: "f8"               # [rad/s]
    r0: "f8"                  # ACPO radius
    g: "f8"                   # ACPO convergence gain [1/s]
    normalise: "b1"           # ACPO: the signal at radius r0 (section 4.2)
    ctrnn_tau: "f8[1,2]"      # [s], the pacemaker at the run's frequency
    ctrnn_w: "f8[1,2,2]"
    ctrnn_bias: "f8[1,2]"
    ctrnn_input: "f8[1,2]"
    ctrnn_center: "f8[2]"     # limit-cycle centre of the phase read-out
    ctrnn_direction: "f8"     # +1 counter-clockwise
    change_t: "f8[C]"         # [s] change times
    change_transition: "f8[C]"  # [s] soft-transition times
    change_beta: "f8[C]"      # beta after each change, NaN = unchanged
    offsets: "f8[S,N]"        # phase offsets: initial, then after each change
    terms_c: "f8[S,N,N]"      # ACPO coupling w cos(theta) of each offset set
    terms_s: "f8[S,N,N]"      # w sin(theta)
    weights: "f8[N,N]"        # coupling weights w_ij [1/s] (blended offsets)
    beta0: "f8"               # initial support factor
    force_slope: "f8"         # reference-force ramp width [companded phase]
    weight_n: "f8"            # robot weight [N]


@njit(**STAGE)
def _blended_coupling(tp, j, s, wc, ws):
    """The ACPO coupling terms (N, N) into ``wc``, ``ws`` of the offsets a fraction ``s`` of the way
    from set ``j`` to set ``j + 1`` along the shorter arc (a soft transition)."""
    n = wc.shape[0]
    off = np.empty(n)
    blend_into(tp.offsets[j], tp.offsets[j + 1], s, off)
    for i in range(n):
        for m in range(n):
            th = 2.0 * np.pi * (off[m] - off[i])
            wc[i, m] = tp.weights[i, m] * np.cos(th)
            ws[i, m] = tp.weights[i, m] * np.sin(th)


@njit(**STAGE)
def readout(tp, osc, phase):
    """Raw phase (1, N) of the source state ``osc`` (1, N, 2)."""
    n = osc.shape[1]
    if tp.kind == SOURCE_ACPO:
        _phase_serial(osc, phase)
    elif tp.kind == SOURCE_UV or tp.kind == SOURCE_RAMP:
        for i in range(n):
            phase[0, i] = (osc[0, i, 0] / (2.0 * np.pi)) % 1.0
    elif tp.kind == SOURCE_CTRNN:
        ctrnn_phase_into(osc[0], tp.ctrnn_center, tp.ctrnn_direction, phase[0])
    else:
        raise ValueError("unknown temporal source code")


@njit(**STAGE)
def advance(tp, osc, t, scr):
    """The source state one control period after ``t`` into ``scr.new_osc`` (1, N, 2); ``scr`` the
    step loop's work arrays (``k``: the RK4 stages, ``wc``, ``ws``: blended coupling terms)."""
    n = osc.shape[1]
    dt = tp.dt
    out = scr.new_osc
    if tp.kind == SOURCE_ACPO:   # the coupling of the offsets in force at t
        k = scr.k
        j, s = schedule_index(tp.change_t, tp.change_transition, t)
        if s < 0.0:
            acpo_step_into(osc[0], dt, tp.r0, tp.omega, tp.g, tp.terms_c[j], tp.terms_s[j], out[0], k[0], k[1], k[2],
                           k[3], k[4])
        else:
            _blended_coupling(tp, j, s, scr.wc, scr.ws)
            acpo_step_into(osc[0], dt, tp.r0, tp.omega, tp.g, scr.wc, scr.ws, out[0], k[0], k[1], k[2], k[3], k[4])
    elif tp.kind == SOURCE_UV or tp.kind == SOURCE_RAMP:
        for i in range(n):
            out[0, i, 0] = osc[0, i, 0] + tp.omega * dt
            out[0, i, 1] = 0.0
    elif tp.kind == SOURCE_CTRNN:   # Eq. 1.1, RK4
        ctrnn_rk4_into(osc[0], dt, tp.ctrnn_tau, tp.ctrnn_w, tp.ctrnn_bias, tp.ctrnn_input, scr.k, out[0])
    else:
        raise ValueError("unknown temporal source code")


@njit(**STAGE)
def signal(tp, osc, out):
    """The source's output vector per leg (N, 2) that a neural spatial stage reads (its magnitude):
    the ACPO node (at radius r0 when normalised), the UV circle, for the ramp and the CTRNN unused."""
    for i in range(osc.shape[1]):
        if tp.kind == SOURCE_ACPO:
            x, y = osc[0, i, 0], osc[0, i, 1]
            if tp.normalise:
                r = max(math.sqrt(x * x + y * y), 1e-12)
                x, y = tp.r0 * x / r, tp.r0 * y / r
            out[i, 0], out[i, 1] = x, y
        elif tp.kind == SOURCE_UV:
            out[i, 0], out[i, 1] = math.sin(osc[0, i, 0]), math.cos(osc[0, i, 0])
        else:   # the ramp's and the CTRNN's references do not depend on it (the FFNN reads the phase)
            out[i, 0], out[i, 1] = 1.0, 0.0
