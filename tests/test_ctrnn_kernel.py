"""The compiled CTRNN (Eq. 1.1-1.2) and pacemaker kernels against the numpy code they replaced.

The ``_old_*`` functions below are a verbatim copy of the numpy implementation of
``cpgait.temporal.ctrnn`` before it became a wrapper of ``cpgait.temporal._ctrnn_kernel``; they are
the oracle (agreement to 1e-12 per step).
"""

from __future__ import annotations

import numpy as np
import pytest

from cpgait.temporal import _ctrnn_kernel as K
from cpgait.temporal.ctrnn import (BEER_1995_OSCILLATOR, CTRNNParams, CTRNNPacemaker, advance, ctrnn_derivative,
                                   ctrnn_rk4_step, measure_oscillation, simulate, upward_crossings)


# --------------------------------------------------------------------------- the oracle (old numpy code)
def _old_sigmoid(x):
    return 1.0 / (1.0 + np.exp(-np.asarray(x, dtype=float)))


def _old_rk4_step(f, y, dt, *args):
    k1 = f(y, *args)
    k2 = f(y + 0.5 * dt * k1, *args)
    k3 = f(y + 0.5 * dt * k2, *args)
    k4 = f(y + dt * k3, *args)
    return y + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def _old_phase_of(xy, center=(0.0, 0.0), direction=1.0):
    xy = np.asarray(xy, dtype=float)
    ang = np.arctan2(direction * (xy[..., 1] - center[1]), xy[..., 0] - center[0])
    return np.mod(ang / (2.0 * np.pi), 1.0)


def _old_derivative(y, params):
    s = _old_sigmoid(y + params.bias)
    drive = np.einsum("...ij,...j->...i", params.weights, s)
    return (-y + drive + params.inputs) / params.tau


def _old_simulate(params, y0, dt, n_steps):
    out = np.empty((n_steps + 1,) + np.shape(y0))
    y = np.asarray(y0, dtype=float)
    out[0] = y
    for k in range(n_steps):
        y = _old_rk4_step(_old_derivative, y, dt, params)
        out[k + 1] = y
    return out


def _old_measure_oscillation(params, dt=0.02, settle_s=100.0, measure_s=150.0, y0=None):
    shape = params.tau.shape
    y = np.zeros(shape) if y0 is None else np.asarray(y0, dtype=float)
    n_settle = int(round(settle_s / dt))
    n_meas = int(round(measure_s / dt))
    for _ in range(n_settle):
        y = _old_rk4_step(_old_derivative, y, dt, params)
    traj = _old_simulate(params, y, dt, n_meas)
    out0 = _old_sigmoid(traj[..., 0] + params.bias[..., 0])
    amp = out0.max(axis=0) - out0.min(axis=0)
    mid = 0.5 * (out0.max(axis=0) + out0.min(axis=0))
    crossings = upward_crossings(out0, dt, mid)
    period = np.array([np.diff(c).mean() if len(c) >= 3 else np.nan for c in crossings])
    period = period.reshape(amp.shape)
    period = np.where(amp > 1e-3, period, np.nan)
    return period, amp


def _old_from_params(params, frequency_hz, samples=400):
    period, amp = _old_measure_oscillation(params)
    scaled = params.time_scaled((1.0 / frequency_hz) / float(period))
    dt = (1.0 / frequency_hz) / samples
    y = np.zeros(2)
    for _ in range(int(30 * samples)):
        y = _old_rk4_step(_old_derivative, y, dt, scaled)
    traj = _old_simulate(scaled, y, dt, 2 * samples)
    center = traj.mean(axis=0)
    d = traj[1:] - center
    cross = d[:-1, 0] * np.diff(d[:, 1]) - d[:-1, 1] * np.diff(d[:, 0])
    direction = 1.0 if cross.sum() > 0 else -1.0
    ph = _old_phase_of(traj, center, direction)
    start = int(np.nonzero(np.diff(ph) < -0.5)[0][0]) + 1
    return scaled, center, direction, traj[start:start + samples]


def _old_state_at_phase(cycle, phases):
    k = np.mod(np.round(np.mod(np.asarray(phases, dtype=float), 1.0) * len(cycle)), len(cycle))
    return cycle[k.astype(int)]


# --------------------------------------------------------------------------- helpers
def _random_params(rng, batch=(), m=2):
    return CTRNNParams(tau=rng.uniform(0.05, 2.0, batch + (m,)), weights=rng.uniform(-8, 8, batch + (m, m)),
                       bias=rng.uniform(-6, 6, batch + (m,)), inputs=rng.uniform(-1, 1, batch + (m,)))


def _close(a, b, tol=1e-12):
    np.testing.assert_allclose(a, b, rtol=tol, atol=tol)


@pytest.fixture(scope="module")
def beer_pm():
    return CTRNNPacemaker.from_params(BEER_1995_OSCILLATOR, 1.0)


# --------------------------------------------------------------------------- Eq. 1.1 and RK4
@pytest.mark.parametrize("m", [1, 2, 3])
def test_derivative_equals_the_numpy_oracle_shared_and_per_row(m):
    rng = np.random.default_rng(0)
    shared = _random_params(rng, (), m)
    y = rng.normal(0, 3, (4, 5, m))
    _close(ctrnn_derivative(y, shared), _old_derivative(y, shared))
    per_row = _random_params(rng, (4, 5), m)
    _close(ctrnn_derivative(y, per_row), _old_derivative(y, per_row))
    # broadcasting a state over a batch of networks, and one network over a batch of states
    _close(ctrnn_derivative(np.zeros(m), per_row), _old_derivative(np.zeros(m), per_row))
    _close(ctrnn_derivative(y[0, 0], shared), _old_derivative(y[0, 0], shared))


@pytest.mark.parametrize("m", [2, 3])
def test_rk4_step_equals_the_numpy_oracle_every_step(m):
    rng = np.random.default_rng(1)
    for params, y in ((_random_params(rng, (), m), rng.normal(0, 3, (7, m))),
                      (_random_params(rng, (50,), m), rng.normal(0, 3, (50, m)))):
        for dt in (1e-3, 0.01, 0.05):
            _close(ctrnn_rk4_step(y, dt, params), _old_rk4_step(_old_derivative, y, dt, params))


def test_kernel_writes_into_caller_arrays_and_may_run_in_place():
    rng = np.random.default_rng(2)
    params = _random_params(rng, (30,))
    a = params.kernel_arrays()
    y = rng.normal(0, 2, (30, 2))
    want = _old_rk4_step(_old_derivative, y, 0.01, params)
    out = np.full_like(y, np.nan)
    scratch = np.empty((K.SCRATCH_ROWS, 30, 2))
    K.rk4_step_into(y, 0.01, a.tau, a.weights, a.bias, a.inputs, scratch, out)
    _close(out, want)
    K.rk4_step_into(y, 0.01, a.tau, a.weights, a.bias, a.inputs, scratch, y)        # in place
    _close(y, want)


def test_trajectory_matches_the_oracle_per_step_and_overall():
    rng = np.random.default_rng(3)
    for params, y0 in ((BEER_1995_OSCILLATOR, np.array([0.3, -0.2])),
                       (_random_params(rng, (20,)), rng.normal(0, 2, (20, 2)))):
        traj = simulate(params, y0, 0.02, 400)
        old = _old_simulate(params, y0, 0.02, 400)
        assert traj.shape == old.shape
        for k in range(400):          # per step, from the kernel's own previous state
            _close(traj[k + 1], _old_rk4_step(_old_derivative, traj[k], 0.02, params))
        _close(traj, old, 1e-10)
        _close(advance(y0, 0.02, 400, params), traj[-1], 1e-14)


def test_measure_oscillation_equals_the_oracle():
    rng = np.random.default_rng(4)
    batch = _random_params(rng, (16,))
    for params in (BEER_1995_OSCILLATOR, batch):
        per, amp = measure_oscillation(params, settle_s=20.0, measure_s=60.0)
        per_o, amp_o = _old_measure_oscillation(params, settle_s=20.0, measure_s=60.0)
        np.testing.assert_allclose(per, per_o, rtol=1e-9, equal_nan=True)
        _close(amp, amp_o, 1e-9)


# --------------------------------------------------------------------------- the pacemaker
def test_pacemaker_build_equals_the_oracle(beer_pm):
    scaled, center, direction, cycle = _old_from_params(BEER_1995_OSCILLATOR, 1.0)
    _close(beer_pm.params.tau, scaled.tau, 1e-9)
    _close(beer_pm.center, center, 1e-9)
    assert beer_pm.direction == direction
    assert beer_pm.cycle.shape == cycle.shape
    _close(beer_pm.cycle, cycle, 1e-9)


def test_pacemaker_step_phase_signal_and_cycle_equal_the_oracle(beer_pm):
    pm = beer_pm
    rng = np.random.default_rng(5)
    y = pm.center + rng.normal(0, 2, (3, 4, 2))                     # (B, N, 2) as the controller holds
    for dt in (0.001, 0.01):
        _close(pm.step(y, dt), _old_rk4_step(_old_derivative, y, dt, pm.params))
    _close(pm.phase(y), _old_phase_of(y, pm.center, pm.direction))
    _close(pm.signal(y), _old_sigmoid(y + pm.params.bias))
    ph = np.concatenate([rng.uniform(-2, 2, 200), (np.arange(-3, 13) + 0.5) / len(pm.cycle), [0.0, -0.0, 1.0, -1e-18]])
    np.testing.assert_array_equal(pm.state_at_phase(ph), _old_state_at_phase(pm.cycle, ph))
    np.testing.assert_array_equal(pm.state_at_phase(ph.reshape(-1, 4)),
                                  _old_state_at_phase(pm.cycle, ph.reshape(-1, 4)))
    assert pm.state_at_phase(0.25).shape == (2,) and pm.phase(y[0, 0]).shape == ()


def test_pacemaker_kernel_container_drives_the_kernels(beer_pm):
    """The named container is all the compiled step loop needs: step, read-out, signal, start state."""
    k = beer_pm.kernel
    assert k.tau.shape == (1, 2) and k.weights.shape == (1, 2, 2) and k.cycle.shape == beer_pm.cycle.shape
    y = beer_pm.state_at_phase(np.array([0.0, 0.5, 0.25, 0.75]))
    out = np.empty_like(y)
    scratch = np.empty((K.SCRATCH_ROWS, 4, 2))
    K.rk4_step_into(y, 0.01, k.tau, k.weights, k.bias, k.inputs, scratch, out)
    _close(out, _old_rk4_step(_old_derivative, y, 0.01, beer_pm.params))
    ph = np.empty(4)
    K.phase_into(out, k.center, k.direction, ph)
    _close(ph, _old_phase_of(out, beer_pm.center, beer_pm.direction))
    sig = np.empty_like(out)
    K.signal_into(out, k.bias, sig)
    _close(sig, _old_sigmoid(out + beer_pm.params.bias))
    st = np.empty((4, 2))
    K.state_at_phase_into(np.array([0.1, 0.2, 0.3, 0.9]), k.cycle, st)
    np.testing.assert_array_equal(st, _old_state_at_phase(beer_pm.cycle, [0.1, 0.2, 0.3, 0.9]))


def test_bad_state_shape_is_refused(beer_pm):
    with pytest.raises(ValueError, match=r"\(\.\.\., 2\)"):
        ctrnn_derivative(np.zeros((4, 3)), BEER_1995_OSCILLATOR)
    with pytest.raises(ValueError, match=r"\(\.\.\., 2\)"):
        beer_pm.phase(np.zeros((4, 3)))
