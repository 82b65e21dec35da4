"""The temporal subsystem run on its own: trajectories of a source under a gait schedule."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..companding import compand, in_stance
from ..errors import check_positive
from .schedule import GaitSchedule, beta_at_touchdown


@dataclass(frozen=True)
class CPGTrace:
    """Arrays of one run, time first.

    Attributes:
        t: ``(T,)`` [s].
        state: ``(T, N, d)`` source states (ACPO: x, y per node).
        signal: ``(T, N, d)`` what the spatial subsystem reads.
        phase: ``(T, N)`` raw phase in [0, 1).
        cphase: ``(T, N)`` companded phase (Eq. 4.1).
        stance: ``(T, N)`` bool, companded phase < 0.5.
        offsets: ``(T, N)`` the target offsets in force.
        beta: ``(T, N)`` the support factor each leg uses: a change reaches each leg at its next
            touch-down (:func:`~cpgait.temporal.schedule.beta_at_touchdown`, the walk's rule).
    """

    t: np.ndarray
    state: np.ndarray
    signal: np.ndarray
    phase: np.ndarray
    cphase: np.ndarray
    stance: np.ndarray
    offsets: np.ndarray
    beta: np.ndarray


#: Memory of one leg's row of a :class:`CPGTrace` and its CSV columns [bytes] (state x, y; offset,
#: phase, beta, companded phase, stance; their copies as columns), for the size check before a run.
BYTES_PER_LEG_STEP = 10 * 8


def run_cpg(source, schedule: GaitSchedule, beta: float, duration_s: float, dt: float,
            rng: np.random.Generator | None = None, progress=None) -> CPGTrace:
    """Step ``source`` for ``duration_s`` at ``dt`` following ``schedule``.

    Args:
        source: a temporal source (:mod:`.sources`).
        schedule: initial offsets and gait changes.
        beta: the initial support factor (changes may carry their own).
        rng: random initial states when given, else the locked state at the initial offsets.
        progress: optional callable ``progress(n_done)`` called every step (a progress bar).
    """
    check_positive("duration", duration_s)
    check_positive("dt", dt)
    n_steps = int(round(duration_s / dt))
    n = len(schedule.initial)
    state = source.init_state(np.asarray(schedule.initial), rng)
    shape_state = np.shape(state)
    states = np.empty((n_steps + 1,) + shape_state)
    offsets = np.empty((n_steps + 1, n))
    phase = np.empty((n_steps + 1, n))
    betas = np.empty((n_steps + 1, n))
    t = np.arange(n_steps + 1) * dt
    leg_beta = np.full(n, float(beta))
    for k in range(n_steps + 1):
        off = schedule.offsets_at(t[k])
        offsets[k] = off
        states[k] = state
        phase[k] = source.phase(state)
        if k > 0:
            beta_at_touchdown(phase[k - 1], phase[k], leg_beta, float(schedule.beta_at(t[k], beta)), leg_beta)
        betas[k] = leg_beta
        if k < n_steps:
            state = source.step(state, dt, off)
        if progress is not None:
            progress(1)
    cphase = compand(phase, betas)
    signal = source.signal(states)
    if states.ndim == 2:
        states = states[..., None]
    return CPGTrace(t, states, signal, phase, cphase, in_stance(cphase), offsets, betas)


def phase_errors(phase: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """Locking error ``(..., N)`` [cycles, in [-0.5, 0.5)]: measured lag behind leg 0 minus the target offset."""
    lag = np.mod(phase[..., :1] - phase, 1.0)
    return np.mod(lag - offsets + 0.5, 1.0) - 0.5
