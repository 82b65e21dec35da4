"""Temporal subsystem: ACPO locking, period, RK4 accuracy, CTRNN, gait switches, batch == single."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from cpgait.gaits import gait_names, get_gait
from cpgait.temporal.acpo import (ACPOParams, acpo_derivative, acpo_rk4_step, coupling_from_offsets,
                                  locked_radius, random_state)
from cpgait.temporal.ctrnn import (BEER_1995_OSCILLATOR, CTRNNPacemaker, ctrnn_derivative,
                                   measure_oscillation, upward_crossings)
from cpgait.temporal.integrate import phase_of, rk4_step
from cpgait.temporal.run import phase_errors, run_cpg
from cpgait.temporal.schedule import GaitChange, GaitSchedule, blend_offsets
from cpgait.temporal.sources import make_source

DT = 0.01
F_HZ = 1.0


def _gait_cases():
    for name in gait_names():
        g = get_gait(name)
        for n in (g.legs or (4, 6, 8)):
            for topology in ("all", "ladder"):
                yield name, n, topology


@pytest.mark.parametrize("name,n_legs,topology", list(_gait_cases()))
def test_every_gait_locks_from_random_states(name, n_legs, topology):
    gait = get_gait(name)
    offsets = gait.offsets(None, n_legs)
    params = ACPOParams.from_frequency(F_HZ)
    graph = coupling_from_offsets(offsets, topology)
    q = random_state(np.random.default_rng(1), n_legs, (20,))
    terms = graph.rotation_terms()
    for _ in range(int(10 / F_HZ / DT)):  # 10 cycles
        q = acpo_rk4_step(q, DT, params, terms)
    err_deg = 360.0 * np.abs(phase_errors(phase_of(q), offsets))
    assert err_deg.max() < 1.0, f"{name} {n_legs} legs {topology}: {err_deg.max():.3f} deg"


def test_locked_period_and_radius():
    offsets = get_gait("wave").offsets(0.75, 4)
    params = ACPOParams.from_frequency(0.8)
    graph = coupling_from_offsets(offsets)
    q = random_state(np.random.default_rng(2), 4)
    dt = 0.002
    for _ in range(5000):
        q = acpo_rk4_step(q, dt, params, graph)
    xs = np.empty((5000, 4))
    for k in range(5000):
        q = acpo_rk4_step(q, dt, params, graph)
        xs[k] = q[:, 0]
    for c in upward_crossings(xs, dt, 0.0):
        period = np.diff(c).mean()
        assert period == pytest.approx(2 * np.pi / params.omega, rel=0.005)
    np.testing.assert_allclose(np.hypot(q[:, 0], q[:, 1]), locked_radius(params, graph), rtol=1e-4)


def test_rk4_agrees_with_solve_ivp():
    offsets = get_gait("tripod").offsets(None, 6)
    params = ACPOParams.from_frequency(1.3)
    graph = coupling_from_offsets(offsets, "ladder")
    q0 = random_state(np.random.default_rng(3), 6)
    dt, n = 0.001, 1000

    def f(t, y):
        return acpo_derivative(y.reshape(6, 2), params, graph).ravel()

    ref = solve_ivp(f, (0, dt * n), q0.ravel(), method="DOP853", rtol=1e-12, atol=1e-12).y[:, -1]
    q = q0
    for _ in range(n):
        q = acpo_rk4_step(q, dt, params, graph)
    assert np.abs(q.ravel() - ref).max() < 1e-6


def test_numba_fast_path_equals_numpy_reference():
    rng = np.random.default_rng(4)
    offsets = get_gait("wave").offsets(0.8, 8)
    params = ACPOParams.from_frequency(1.0)
    graph = coupling_from_offsets(offsets)
    q = random_state(rng, 8, (3,))
    fast = acpo_rk4_step(q, 0.01, params, graph)
    ref = rk4_step(acpo_derivative, q, 0.01, params, graph)
    np.testing.assert_allclose(fast, ref, rtol=1e-12, atol=1e-13)


def test_batch_equals_single_and_per_network_graphs():
    rng = np.random.default_rng(5)
    params = ACPOParams.from_frequency(1.0)
    offs = [get_gait("wave").offsets(b, 6) for b in (0.5, 0.7, 0.9)]
    graphs = [coupling_from_offsets(o).rotation_terms() for o in offs]
    q = random_state(rng, 6, (3,))
    wc = np.stack([g[0] for g in graphs])
    ws = np.stack([g[1] for g in graphs])
    batch = q
    singles = [q[i] for i in range(3)]
    for _ in range(50):
        batch = acpo_rk4_step(batch, 0.01, params, (wc, ws))
        singles = [acpo_rk4_step(s, 0.01, params, g) for s, g in zip(singles, graphs)]
    np.testing.assert_array_equal(batch, np.stack(singles))
    # a large batch goes through the vectorised (structure-of-arrays) kernel: the same numbers up to
    # rounding (SIMD code may fuse multiply-adds differently), over many steps
    big = random_state(rng, 6, (600,))
    one = big[123]
    for _ in range(200):
        big = acpo_rk4_step(big, 0.01, params, graphs[0])
        one = acpo_rk4_step(one, 0.01, params, graphs[0])
    np.testing.assert_allclose(big[123], one, rtol=1e-12, atol=1e-12)
    # and per-network graphs in a large batch take the threaded array-of-structures kernel
    wc_big = np.broadcast_to(wc[:1], (600, 6, 6)).copy()
    ws_big = np.broadcast_to(ws[:1], (600, 6, 6)).copy()
    start = random_state(rng, 6, (600,))
    np.testing.assert_allclose(acpo_rk4_step(start, 0.01, params, (wc_big, ws_big)),
                               acpo_rk4_step(start, 0.01, params, graphs[0]), rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("transition", [0.0, 1.5])
def test_trot_to_wave_switch_keeps_phases_continuous(transition):
    trot = get_gait("trot").offsets(0.5, 4)
    wave = get_gait("wave").offsets(0.75, 4)
    schedule = GaitSchedule(tuple(trot), (GaitChange(5.0, tuple(wave), transition, 0.75, "wave"),))
    src = make_source("acpo", F_HZ)
    trace = run_cpg(src, schedule, 0.5, 15.0, DT)
    dphi = np.mod(np.diff(trace.phase, axis=0) + 0.5, 1.0) - 0.5
    nominal = F_HZ * DT
    assert dphi.min() > 0.0  # phases never step backwards
    assert dphi.max() < 3 * nominal  # and never jump
    assert np.abs(phase_errors(trace.phase[-1], wave)).max() < 1 / 360
    assert np.abs(phase_errors(trace.phase[400], trot)).max() < 1 / 360


def test_soft_transition_blends_targets():
    old = np.array([0.0, 0.5, 0.5, 0.0])
    new = np.array([0.0, 0.5, 0.75, 0.25])
    sched = GaitSchedule(tuple(old), (GaitChange(2.0, tuple(new), 1.0),))
    np.testing.assert_allclose(sched.offsets_at(1.9), old)
    np.testing.assert_allclose(sched.offsets_at(2.5), blend_offsets(old, new, 0.5))
    np.testing.assert_allclose(sched.offsets_at(3.1), new)
    # the shorter arc: 0.9 -> 0.1 passes through 0
    assert blend_offsets(np.array([0.9]), np.array([0.1]), 0.5)[0] == pytest.approx(0.0, abs=1e-12)


def _ivp_period(params, y0, t_settle=200.0, t_meas=200.0):
    def f(t, y):
        return ctrnn_derivative(y, params)

    sol = solve_ivp(f, (0, t_settle + t_meas), y0, method="DOP853", rtol=1e-10, atol=1e-10,
                    dense_output=True)
    t = np.arange(t_settle, t_settle + t_meas, 0.005)
    y0s = 1 / (1 + np.exp(-(sol.sol(t)[0] + params.bias[0])))
    mid = 0.5 * (y0s.max() + y0s.min())
    c = upward_crossings(y0s[:, None], 0.005, mid)[0]
    return np.diff(c).mean()


def test_beer_ctrnn_oscillates_with_the_solve_ivp_period():
    period, amp = measure_oscillation(BEER_1995_OSCILLATOR)
    assert amp > 0.3
    assert period == pytest.approx(_ivp_period(BEER_1995_OSCILLATOR, np.zeros(2)), rel=0.005)


def test_ctrnn_pacemaker_runs_at_requested_frequency_and_phase_increases():
    pm = CTRNNPacemaker.from_params(BEER_1995_OSCILLATOR, 2.0)
    period, _ = measure_oscillation(pm.params, dt=0.0005, settle_s=3, measure_s=5)
    assert 1 / period == pytest.approx(2.0, rel=0.005)
    src = make_source("ctrnn", 2.0, ctrnn=pm)
    offsets = get_gait("crawl").offsets(0.75, 4)
    y = src.init_state(offsets)
    err = phase_errors(src.phase(y), offsets)
    assert np.abs(err).max() < 0.01
    ph = [src.phase(y)]
    for _ in range(200):
        y = src.step(y, 0.001)
        ph.append(src.phase(y))
    d = np.mod(np.diff(np.array(ph), axis=0) + 0.5, 1.0) - 0.5
    assert d.min() > 0.0


def test_non_oscillating_ctrnn_is_refused():
    from cpgait.errors import CpgaitError
    from cpgait.temporal.ctrnn import CTRNNParams
    still = CTRNNParams(tau=[1, 1], weights=[[0.5, 0], [0, 0.5]], bias=[0, 0])
    with pytest.raises(CpgaitError, match="do not oscillate"):
        CTRNNPacemaker.from_params(still, 1.0)


@pytest.mark.parametrize("kind", ["uv", "ramp"])
def test_free_running_references_keep_their_offsets(kind):
    src = make_source(kind, 1.5)
    offsets = get_gait("crawl").offsets(0.75, 4)
    trace = run_cpg(src, GaitSchedule(tuple(offsets)), 0.75, 3.0, 0.01)
    assert np.abs(phase_errors(trace.phase, offsets)).max() < 1e-9
    assert trace.signal.shape == (301, 4, src.dim)


def test_beta_at_touchdown_is_the_one_rule():
    """A leg takes the target beta exactly when its raw phase wraps (touch-down), else keeps its own."""
    from cpgait.temporal.schedule import beta_at_touchdown
    prev = np.array([0.95, 0.40, 0.99, 0.10])
    now = np.array([0.02, 0.45, 0.01, 0.15])
    beta = np.array([0.5, 0.5, 0.8, 0.5])
    out = np.empty(4)
    assert beta_at_touchdown(prev, now, beta, 0.8, out) == 1    # leg 2 already uses 0.8: not a change
    np.testing.assert_array_equal(out, [0.8, 0.5, 0.8, 0.5])
    assert beta_at_touchdown(prev, now, beta, 0.8, beta) == 1    # in place
    np.testing.assert_array_equal(beta, out)


def test_run_cpg_beta_is_per_leg():
    trot = get_gait("trot").offsets(0.5, 4)
    wave = get_gait("wave").offsets(0.75, 4)
    schedule = GaitSchedule(tuple(trot), (GaitChange(2.0, tuple(wave), 0.0, 0.75, "wave"),))
    trace = run_cpg(make_source("acpo", F_HZ), schedule, 0.5, 6.0, DT)
    assert trace.beta.shape == trace.phase.shape
    assert np.all(trace.beta[trace.t < 2.0] == 0.5) and np.all(trace.beta[-1] == 0.75)
    for i in range(4):
        k = int(np.argmax(trace.beta[:, i] == 0.75))
        assert trace.phase[k, i] < trace.phase[k - 1, i] - 0.5 and trace.t[k] >= 2.0
