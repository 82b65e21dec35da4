"""Numba kernels of the CTRNN (Eq. 1.1-1.2, the errata form of docs/conventions.md) and its pacemaker read-outs.

These kernels *are* the CTRNN stage: :mod:`.ctrnn` wraps them (``ctrnn_derivative``, ``simulate``,
``measure_oscillation``, :class:`~.ctrnn.CTRNNPacemaker`'s ``step``, ``phase``, ``signal`` and
``state_at_phase``), and the walk's compiled step loop calls them directly. They allocate nothing:
the caller owns every output and scratch array.

Shapes. States ``y`` are ``(R, M)``: R rows (networks, or legs x robots flattened with
``y.reshape(-1, M)``), M neurons. Parameters are ``tau (P, M)``, ``weights (P, M, M)`` (``[p, i, j]``
from neuron j into neuron i), ``bias (P, M)``, ``inputs (P, M)`` with ``P = 1`` (every row shares one
network: a pacemaker per leg) or ``P = R`` (one network per row: a GA population). RK4 scratch is
``(SCRATCH_ROWS, R, M)`` float64. ``out`` may be ``y`` itself (rows are independent).

Arithmetic follows the numpy formulation the tests keep as an oracle (``-y + W s + I`` over ``tau``,
RK4 as ``y + dt/6 (k1 + 2 k2 + 2 k3 + k4)``), so results agree to the last bits. No ``fastmath``.
Compiled on first use and cached on disk; with ``NUMBA_DISABLE_JIT=1`` the same source runs as Python.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

TWO_PI = 2.0 * np.pi

#: leading size of the RK4 scratch ``(SCRATCH_ROWS, R, M)``: k1, k2, k3, k4, the stage state, the sigmoids.
SCRATCH_ROWS = 6


@njit(cache=True, inline="always")
def _field(src, tau, weights, bias, inputs, s, out):
    """Eq. 1.1 for every row: ``out[r] = dy/dt(src[r])``; parameter row r (P = R) or 0 (P = 1); ``s (M,)``.

    The sweep goes row by row within one stage (not stage by stage within one row), so the rows'
    independent exp/divide chains overlap in the CPU: ~2.5x the throughput of a row-at-a-time RK4.
    """
    m = src.shape[1]
    shared = tau.shape[0] == 1
    for r in range(src.shape[0]):
        p = 0 if shared else r
        for j in range(m):
            s[j] = 1.0 / (1.0 + math.exp(-(src[r, j] + bias[p, j])))    # Eq. 1.2: sigma(y_j + theta_j)
        for i in range(m):
            drive = 0.0
            for j in range(m):
                drive += weights[p, i, j] * s[j]
            out[r, i] = (-src[r, i] + drive + inputs[p, i]) / tau[p, i]


@njit(cache=True)
def derivative_into(y, tau, weights, bias, inputs, scratch, out):
    """Eq. 1.1: ``out (R, M)`` = dy/dt of states ``y (R, M)``; params ``(P, ...)``, P = 1 or R;
    ``scratch (M,)``."""
    _field(y, tau, weights, bias, inputs, scratch, out)


@njit(cache=True)
def rk4_step_into(y, dt, tau, weights, bias, inputs, scratch, out):
    """One RK4 step of Eq. 1.1: states ``y (R, M)`` -> ``out (R, M)`` (may be ``y``); params
    ``(P, ...)`` with P = 1 (shared) or R (per row); ``scratch (SCRATCH_ROWS, R, M)``; ``dt`` [s]."""
    n_rows, m = y.shape
    if n_rows == 0:
        return
    k1 = scratch[0]
    k2 = scratch[1]
    k3 = scratch[2]
    k4 = scratch[3]
    tmp = scratch[4]
    s = scratch[5, 0]
    half = 0.5 * dt
    _field(y, tau, weights, bias, inputs, s, k1)
    for r in range(n_rows):
        for i in range(m):
            tmp[r, i] = y[r, i] + half * k1[r, i]
    _field(tmp, tau, weights, bias, inputs, s, k2)
    for r in range(n_rows):
        for i in range(m):
            tmp[r, i] = y[r, i] + half * k2[r, i]
    _field(tmp, tau, weights, bias, inputs, s, k3)
    for r in range(n_rows):
        for i in range(m):
            tmp[r, i] = y[r, i] + dt * k3[r, i]
    _field(tmp, tau, weights, bias, inputs, s, k4)
    sixth = dt / 6.0
    for r in range(n_rows):
        for i in range(m):
            out[r, i] = y[r, i] + sixth * (k1[r, i] + 2.0 * k2[r, i] + 2.0 * k3[r, i] + k4[r, i])


@njit(cache=True)
def advance_into(y, dt, n_steps, tau, weights, bias, inputs, scratch, out):
    """``n_steps`` RK4 steps of ``y (R, M)`` -> ``out (R, M)`` (may be ``y``); the trajectory is not kept."""
    for r in range(y.shape[0]):
        for i in range(y.shape[1]):
            out[r, i] = y[r, i]
    for _ in range(n_steps):
        rk4_step_into(out, dt, tau, weights, bias, inputs, scratch, out)


@njit(cache=True)
def trajectory_into(y0, dt, tau, weights, bias, inputs, scratch, traj):
    """RK4 trajectory ``traj (T + 1, R, M)`` from ``y0 (R, M)``: ``traj[0] = y0``, T = ``traj.shape[0] - 1``."""
    for r in range(y0.shape[0]):
        for i in range(y0.shape[1]):
            traj[0, r, i] = y0[r, i]
    for k in range(traj.shape[0] - 1):
        rk4_step_into(traj[k], dt, tau, weights, bias, inputs, scratch, traj[k + 1])


@njit(cache=True)
def phase_into(y, center, direction, out):
    """Pacemaker phase read-out in [0, 1) of states ``y (R, 2)`` about ``center (2,)`` turning in
    ``direction`` (+1 counter-clockwise, -1 clockwise), as :func:`~.integrate.phase_of`; ``out (R,)``."""
    for r in range(y.shape[0]):
        ang = math.atan2(direction * (y[r, 1] - center[1]), y[r, 0] - center[0])
        out[r] = (ang / TWO_PI) % 1.0


@njit(cache=True)
def signal_into(y, bias, out):
    """The neurons' outputs sigma(y + theta) (Eq. 1.2): ``y (R, M)``, ``bias (P, M)`` (P = 1 or R) -> ``out (R, M)``."""
    shared = bias.shape[0] == 1
    for r in range(y.shape[0]):
        p = 0 if shared else r
        for j in range(y.shape[1]):
            out[r, j] = 1.0 / (1.0 + math.exp(-(y[r, j] + bias[p, j])))


@njit(cache=True, inline="always")
def cycle_index(phase, n_samples):
    """Index of the recorded-cycle sample nearest in time to ``phase`` [cycles] (half to even, as ``np.round``)."""
    k = int(np.rint((phase % 1.0) * n_samples))
    return k % n_samples


@njit(cache=True)
def state_at_phase_into(phases, cycle, out):
    """States ``out (R, M)`` on the recorded cycle ``cycle (K, M)`` at ``phases (R,)`` [cycles], nearest sample."""
    n = cycle.shape[0]
    for r in range(phases.shape[0]):
        k = cycle_index(phases[r], n)
        for j in range(cycle.shape[1]):
            out[r, j] = cycle[k, j]
