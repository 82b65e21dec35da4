"""The PI loop on the displacement factor against a fake first-order plant."""

from __future__ import annotations

import numpy as np
import pytest

from cpgait.errors import CpgaitError
from cpgait.stability.pi import PIController, PIParams, pi_step

DT = 0.01
TAU = 0.1


def _run(params: PIParams, refs: np.ndarray, pi=pi_step):
    """Close the loop on y' = (u - y) / tau (explicit Euler). refs: (T, ...) -> (y, u, integral) traces."""
    y = np.zeros(refs.shape[1:])
    integral = np.zeros_like(y)
    ys, us, ints = [], [], []
    for r in refs:
        u, integral = pi(params, integral, r - y)
        y = y + DT * (u - y) / TAU
        ys.append(y)
        us.append(u)
        ints.append(integral)
    return np.array(ys), np.array(us), np.array(ints)


def _naive_pi(params: PIParams, integral, error):
    """PI with an output clamp but no anti-windup: the comparison the anti-windup must beat."""
    integral = integral + error * params.dt
    u = np.clip(params.kp * error + params.ki * integral, params.out_min, params.out_max)
    return u, integral


def _settle_steps(y: np.ndarray, r: float, tol: float) -> int:
    """Index of the first step after which |r - y| stays below tol."""
    bad = np.flatnonzero(np.abs(r - y) >= tol)
    return 0 if bad.size == 0 else int(bad[-1]) + 1


def test_integral_action_drives_the_error_to_zero():
    params = PIParams(kp=0.5, ki=2.0, out_min=-1.0, out_max=1.0, dt=DT)
    refs = np.full((2000, 2), [0.3, -0.2])
    y, u, _ = _run(params, refs)
    np.testing.assert_allclose(y[-1], [0.3, -0.2], atol=1e-6)
    np.testing.assert_allclose(u[-1], y[-1], atol=1e-5)            # plant at equilibrium: u = y


def test_without_integral_a_steady_error_remains():
    kp = 0.5
    params = PIParams(kp=kp, ki=0.0, out_min=-1.0, out_max=1.0, dt=DT)
    refs = np.full((2000, 2), [0.3, -0.2])
    y, _, ints = _run(params, refs)
    err = refs[-1] - y[-1]
    assert np.all(np.abs(err) > 0.05)
    np.testing.assert_allclose(err, refs[-1] / (1.0 + kp), rtol=1e-6)   # P-only equilibrium
    assert np.all(ints == 0.0)                                          # ki = 0: integral untouched


def test_output_stays_within_per_axis_limits():
    params = PIParams(kp=3.0, ki=5.0, out_min=(-0.01, -0.02), out_max=(0.015, 0.03), dt=DT)
    rng = np.random.default_rng(0)
    integral = np.zeros((7, 2))
    for _ in range(300):
        u, integral = pi_step(params, integral, rng.normal(scale=0.05, size=(7, 2)))
        assert np.all(u >= [-0.01, -0.02]) and np.all(u <= [0.015, 0.03])
        assert np.all(np.abs(u) > 0)  # sanity: the loop does act


def test_anti_windup_bounds_the_integral_and_recovers_quickly():
    params = PIParams(kp=0.5, ki=2.0, out_min=-1.0, out_max=1.0, dt=DT)
    n_sat, n_back = 1500, 1500
    refs = np.concatenate([np.full((n_sat, 1), 2.0), np.full((n_back, 1), 0.3)])   # 2.0 is unreachable
    y, u, ints = _run(params, refs)
    assert np.all(u[n_sat // 2:n_sat] == 1.0)                          # saturated while unreachable
    assert np.max(np.abs(ints)) <= 1.0 / 2.0 + 1e-12                   # ki * I within the limits
    # conditional integration: while saturated the integral sits where the output just reaches the limit
    e_sat = refs[n_sat - 1, 0] - y[n_sat - 2, 0]
    assert 0.5 * e_sat + 2.0 * ints[n_sat - 1, 0] == pytest.approx(1.0, abs=1e-9)
    # recovery after the reference comes back, against the same loop started fresh and a naive PI
    rec = _settle_steps(y[n_sat:, 0], 0.3, 0.01)
    fresh = _settle_steps(_run(params, refs[n_sat:])[0][:, 0], 0.3, 0.01)
    y_naive, _, ints_naive = _run(params, refs, pi=_naive_pi)
    rec_naive = _settle_steps(y_naive[n_sat:, 0], 0.3, 0.01)
    assert np.max(np.abs(ints_naive)) > 10 * np.max(np.abs(ints))     # the naive integral winds up
    assert rec < rec_naive
    assert rec <= fresh + 100                                          # within 1 s of a fresh start
    np.testing.assert_allclose(y[-1], [0.3], atol=1e-4)


def test_batch_equals_single_and_step_is_pure():
    params = PIParams(kp=(0.8, 0.4), ki=(1.5, 3.0), out_min=(-0.02, -0.05), out_max=(0.03, 0.05), dt=DT)
    rng = np.random.default_rng(1)
    errors = rng.normal(scale=0.03, size=(200, 5, 2))
    integral_b = np.zeros((5, 2))
    integral_s = np.zeros((5, 2))
    for e in errors:
        e_copy, i_copy = e.copy(), integral_b.copy()
        out_b, new_b = pi_step(params, integral_b, e)
        np.testing.assert_array_equal(e, e_copy)
        np.testing.assert_array_equal(integral_b, i_copy)
        for k in range(5):
            out_k, integral_s[k] = pi_step(params, integral_s[k], e[k])
            np.testing.assert_allclose(out_b[k], out_k, rtol=0, atol=1e-15)
        integral_b = new_b
    np.testing.assert_allclose(integral_b, integral_s, atol=1e-15)


def test_stateful_wrapper_matches_pure_step():
    params = PIParams(kp=0.5, ki=2.0, out_min=-1.0, out_max=1.0, dt=DT)
    ctl = PIController(params, shape=(3, 2))
    integral = np.zeros((3, 2))
    rng = np.random.default_rng(2)
    for _ in range(50):
        e = rng.normal(size=(3, 2))
        out, integral = pi_step(params, integral, e)
        np.testing.assert_array_equal(ctl.step(e), out)
    assert np.any(ctl.integral != 0)
    ctl.reset()
    assert np.all(ctl.integral == 0)


@pytest.mark.parametrize("kwargs, field", [
    (dict(kp=-1.0), "kp"),
    (dict(ki=float("nan")), "ki"),
    (dict(ki=(1.0, -0.1)), "ki"),
    (dict(out_min=1.0, out_max=1.0), "out_min"),
    (dict(out_min=(-1.0, 2.0), out_max=(1.0, 1.0)), "out_min"),
    (dict(dt=0.0), "dt"),
    (dict(kp=(1.0, 2.0, 3.0), out_min=(-1.0, -1.0), out_max=(1.0, 1.0)), "kp"),
    (dict(out_max="big"), "out_max"),
])
def test_params_validation_names_the_field(kwargs, field):
    base = dict(kp=0.5, ki=1.0, out_min=-1.0, out_max=1.0, dt=DT)
    base.update(kwargs)
    with pytest.raises(CpgaitError, match=field):
        PIParams(**base)


def test_step_rejects_bad_error():
    params = PIParams(kp=0.5, ki=1.0, out_min=-1.0, out_max=1.0, dt=DT)
    with pytest.raises(CpgaitError, match="shape"):
        pi_step(params, np.zeros(2), np.zeros(3))
    with pytest.raises(CpgaitError, match="error"):
        pi_step(params, np.zeros(2), np.array([np.inf, 0.0]))


def test_integral_does_not_grow_while_saturated_in_the_direction_of_the_error():
    params = PIParams(kp=1.0, ki=4.0, out_min=(-0.1, -0.1), out_max=(0.1, 0.1), dt=DT)
    integral = np.array([0.01, -0.01])                     # ki * I = +-0.04, inside the limits
    error = np.array([0.1, -0.1])                          # kp * e alone saturates, pushing outwards
    out, new = pi_step(params, integral, error)
    np.testing.assert_array_equal(out, [0.1, -0.1])
    np.testing.assert_array_equal(new, integral)
    # an error of the other sign integrates immediately
    out, new = pi_step(params, integral, -error)
    np.testing.assert_allclose(new, integral + error * -DT)
    assert np.all(np.abs(out) < 0.1)


def test_an_integral_beyond_the_limits_is_pulled_back():
    params = PIParams(kp=0.0, ki=2.0, out_min=-0.5, out_max=0.5, dt=DT)
    out, new = pi_step(params, np.array([3.0, -3.0]), np.zeros(2))   # e.g. restored from elsewhere
    np.testing.assert_array_equal(new, [0.25, -0.25])                # ki * I within the limits
    np.testing.assert_array_equal(out, [0.5, -0.5])
