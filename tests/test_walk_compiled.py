"""The compiled closed loop (cpgait.pipeline.compiled) against the Python step of run_walk."""

from __future__ import annotations

import os
import signal
import threading

import numpy as np
import pytest

from cpgait.pipeline.walk import build_controller, make_backend, run_walk
from cpgait.pipeline.config import WalkConfig

CASES = {
    "quadruped, no control": dict(robot="quadruped", beta=0.85),
    "hexapod, BFP, uneven": dict(robot="hexapod", beta=0.8, terrain="uneven", roughness_mm=10, pcrg="bfp"),
    "quadruped, AC, slope": dict(robot="quadruped", beta=0.8, terrain="slope", slope_rad=0.02, pcrg="ac"),
    "quadruped, CC, payload, fast PI, no preview": dict(robot="quadruped", beta=0.85, payload="0.3@40,30", pcrg="cc",
                                                         pi_kp=0.5, pi_ki=4.0, cop_filter_s=0.0, feedforward=0.0,
                                                         df_rate_mm_s=0.0, ref_window_s=0.0),
    "hexapod, AC, admittance on four feet": dict(robot="hexapod", beta=0.8, pcrg="ac", force_min_feet=4,
                                                  force_ki_mm_ns=2.0),
    "hexapod, gait switch with a soft transition": dict(robot="hexapod", gait="tripod", beta=0.5, switch_to="wave",
                                                        switch_at_s=1.0, switch_beta=0.8, transition_s=0.4,
                                                        pcrg="bfp"),
}


def _both(cfg, prepare=None):
    runs = []
    for compiled in (False, True):
        built = build_controller(cfg)
        if prepare is not None:
            prepare(built)
        runs.append(run_walk(cfg, backend=make_backend(cfg, built[0]), built=built, compiled=compiled))
    return runs


def _assert_same_trace(a, b, atol=1e-8):
    assert set(a.arrays) == set(b.arrays)
    for name in a.arrays:
        np.testing.assert_allclose(b.arrays[name].astype(float), a.arrays[name].astype(float), rtol=0, atol=atol,
                                   err_msg=name)


@pytest.mark.physics
@pytest.mark.parametrize("name", list(CASES))
def test_compiled_steps_give_the_python_trace(name):
    cfg = WalkConfig(backend="mujoco", duration_s=2.5, **CASES[name])
    py, fast = _both(cfg)
    if cfg.pcrg != "none":   # the leg admittance acted (on the hexapod) or was computed (quadruped)
        assert "foot_dz" in fast.arrays and (cfg.robot == "quadruped" or np.abs(fast.arrays["foot_dz"]).max() > 0)
    # the sums of Eq. 5.1 run in another order (BLAS in Python, a loop compiled): rounding-level
    # differences, which a fast PI (kp 0.5) amplifies to ~1e-7 in 2.5 s
    _assert_same_trace(py, fast, atol=1e-6 if cfg.pi_kp > 0 else 1e-8)
    n = len(fast.arrays["t"])
    assert "compiled_steps" not in py.metrics
    if cfg.transition_s > 0:   # the blending steps and the step crossing the switch run in Python
        assert n - 1 - fast.metrics["compiled_steps"] >= round(cfg.transition_s / cfg.dt)
    else:
        assert fast.metrics["compiled_steps"] == n - 1
    for key in ("energy_j", "cost_of_transport", "acc_rms_LF", "ssm_mean_mm", "speed_mps"):
        assert fast.metrics[key] == pytest.approx(py.metrics[key], rel=1e-6, abs=1e-12), key


@pytest.mark.physics
def test_a_fall_in_compiled_steps_is_reported_as_in_python():
    cfg = WalkConfig(backend="mujoco", duration_s=20.0, payload="3@100,80", pcrg="bfp")
    py, fast = _both(cfg)
    assert py.metrics["stop_reason"] == fast.metrics["stop_reason"] == "fell"
    assert fast.metrics["stop"] == py.metrics["stop"]
    _assert_same_trace(py, fast)
    assert fast.metrics["compiled_steps"] > 0


@pytest.mark.physics
def test_targets_outside_the_workspace_take_the_python_step_with_its_exact_clamp():
    def push_out(built):   # every path point 0.5 m outwards: no target is reachable
        sp = built[1].spatial
        sp.table_index(built[1].beta0)
        sp._tables = sp._tables + np.array([0.0, 0.5, 0.0])
    cfg = WalkConfig(backend="mujoco", duration_s=0.5)
    py, fast = _both(cfg, push_out)
    assert fast.metrics["compiled_steps"] == 0
    assert fast.arrays["clamped"][1:].all()
    _assert_same_trace(py, fast)


@pytest.mark.physics
def test_ctrl_c_during_compiled_steps_keeps_what_ran():
    cfg = WalkConfig(backend="mujoco", duration_s=600.0, robot="hexapod", pcrg="ac")
    built = build_controller(cfg)
    backend = make_backend(cfg, built[0])
    run_walk(cfg.replace(duration_s=0.2))   # compile outside the timed part
    timer = threading.Timer(1.0, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    try:
        res = run_walk(cfg, backend=backend, built=built)
    finally:
        timer.cancel()
    m, a = res.metrics, res.arrays
    assert m["stop_reason"] == "interrupted"
    n = len(a["t"])
    assert 10 < n < cfg.duration_s * cfg.control_hz
    assert backend._k == n - 1          # every physics period that ran has its row
    assert np.isfinite(a["body_pose"]).all() and np.isfinite(a["pcrg"][1:]).all()
    np.testing.assert_allclose(np.diff(a["t"]), cfg.dt, atol=1e-9)


def test_compiled_pcrg_matches_shapely_and_the_weighted_mean_on_random_and_degenerate_feet():
    from shapely.geometry import MultiPoint

    from cpgait.stability.pcrg import PCRG_CODES as KIND_CODES, pcrg_point
    rng = np.random.default_rng(7)
    cases = []
    for _ in range(300):
        n = int(rng.integers(2, 9))
        cases.append((rng.uniform(-0.2, 0.2, (n, 3)), rng.uniform(0, 5, n) * (rng.random(n) < 0.7)))
    line = np.array([[0.0, 0.0, 0], [0.1, 0.1, 0], [0.2, 0.2, 0], [0.05, 0.05, 0]])
    cases += [(line, np.ones(4)),                                   # collinear
              (np.zeros((4, 3)), np.ones(4)),                       # all feet on one point
              (np.array([[0.1, 0, 0], [0.1, 0, 0], [0, 0.1, 0]]), np.array([1.0, 1.0, 0.0])),  # a duplicate
              (rng.uniform(-0.2, 0.2, (6, 3)), np.zeros(6))]         # no reference force at all
    for feet, f in cases:
        loaded = feet[f > 0] if (f > 0).any() else feet
        hull = MultiPoint([tuple(p) for p in loaded[:, :2]]).convex_hull
        ac = hull.centroid
        cc = hull.exterior.centroid if hull.geom_type == "Polygon" else hull.centroid
        w = np.maximum(f, 0) / f.sum() if f.sum() > 0 else np.full(len(f), 1 / len(f))
        want = {"bfp": w @ feet[:, :2], "ac": (ac.x, ac.y), "cc": (cc.x, cc.y)}
        for kind in ("bfp", "ac", "cc"):
            got = pcrg_point(KIND_CODES[kind], np.ascontiguousarray(feet), f)
            np.testing.assert_allclose(got, want[kind], rtol=0, atol=1e-12, err_msg=(kind, feet, f))


def test_compiled_loop_step_equals_the_python_loop_step():
    from cpgait.pipeline._walk_kernel import loop_step
    from cpgait.stability.loop import StabilityLoop
    from cpgait.pipeline.compiled import CompiledSteps
    rng = np.random.default_rng(1)
    for kp, ki, ff, rate, filt in ((0.0, 0.05, 0.1, 0.08, 0.2), (0.5, 4.0, 0.0, 0.0, 0.0), (2.0, 0.0, 1.0, 0.02, 0.0)):
        loop = StabilityLoop.build("bfp", kp, ki, 0.03, 0.02, (0.004, -0.002), filt, ff, rate)
        lp = CompiledSteps._loop_params(loop)
        integral = loop.initial_integral((0.004, -0.002))
        ki_arr = integral.copy()
        df = np.array([0.004, -0.002])
        for _ in range(400):   # errors up to 0.2 m drive the PI into its limits and back
            cop, ref, com = rng.uniform(-0.2, 0.2, (3, 2))
            frac = float(rng.choice([0.5, 0.75, 1.0]))
            want, integral = loop.step(integral, cop, ref, df, com, frac)
            got = np.empty(2)
            loop_step(lp, ki_arr, cop, ref, df, com, frac, got)
            np.testing.assert_array_equal(got, want)
            np.testing.assert_array_equal(ki_arr, integral)
            df = want
