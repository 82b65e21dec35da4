"""The FFNN (cpgait.spatial.ffnn), its training, its weights files and ``cpgait train``."""

from __future__ import annotations

import numpy as np
import pytest

from cpgait.cli import main
from cpgait.errors import CpgaitError
from cpgait.spatial import ffnn as F
from cpgait.spatial import training as T
from cpgait.spatial._ffnn_kernel import sgd_points
from cpgait.spatial.ffnn_io import load_ffnn, save_ffnn
from cpgait.spatial.trajectories import FootPath


def _smooth_targets(c):
    """A closed joint-space loop standing in for IK targets (robot-independent)."""
    a = 2 * np.pi * np.asarray(c)
    return np.stack([0.3 * np.sin(a), 0.2 + 0.15 * np.cos(a) + 0.05 * np.sin(2 * a), -1.0 + 0.1 * np.sin(a + 1)], -1)


@pytest.fixture(scope="module")
def robot_targets():
    robots = pytest.importorskip("cpgait.robots")
    spec = robots.get_robot("quadruped")
    return spec, T.ik_joint_targets(spec, FootPath("rectangle", 0.06, 0.03), "LF")


# --------------------------------------------------------------------------- math
@pytest.mark.parametrize("sig", [True, False])
def test_gradient_matches_finite_differences(sig):
    rng = np.random.default_rng(1)
    w = list(F.init_weights(rng, 3, 5, 3))
    x = rng.normal(size=(7, 3))
    t = rng.uniform(0.1, 0.9, size=(7, 3))
    _, g = F.gradient(*w, x, t, sig)
    eps = 1e-6
    for wi, gi in zip(w, g):
        num = np.zeros_like(wi)
        for idx in np.ndindex(wi.shape):
            old = wi[idx]
            wi[idx] = old + eps
            lp = F.loss(*w, x, t, sig)
            wi[idx] = old - eps
            lm = F.loss(*w, x, t, sig)
            wi[idx] = old
            num[idx] = (lp - lm) / (2 * eps)
        np.testing.assert_allclose(gi, num, rtol=1e-6, atol=1e-9)


@pytest.mark.parametrize("sig", [True, False])
def test_numba_point_by_point_equals_numpy_reference(sig):
    rng = np.random.default_rng(2)
    w_nb = list(F.init_weights(rng, 2, 18, 3))
    w_np = [a.copy() for a in w_nb]
    x = rng.normal(size=(10, 2))
    t = rng.uniform(0.1, 0.9, size=(10, 3))
    order = rng.integers(0, 10, 300).astype(np.int64)
    lr = 0.3
    sgd_points(*w_nb, x, t, order, lr, sig)
    for p in order:
        _, g = F.gradient(*w_np, x[p:p + 1], t[p:p + 1], sig)
        w_np = [a - lr * gi for a, gi in zip(w_np, g)]
    for a, b in zip(w_nb, w_np):
        np.testing.assert_allclose(a, b, rtol=1e-10, atol=1e-12)
    assert not np.allclose(w_nb[0], F.init_weights(np.random.default_rng(2), 2, 18, 3)[0])


def test_lms_error_pct_definition():
    rng = np.random.default_rng(0)
    q_t = rng.normal(size=(200, 3)) * [0.1, 1.0, 3.0]
    assert T.lms_error_pct(q_t, q_t) == 0.0
    rngs = np.ptp(q_t, axis=0)
    # a constant error of 1 % of each joint's range is 1 %, whatever the joint's units
    assert T.lms_error_pct(q_t + 0.01 * rngs, q_t) == pytest.approx(1.0)
    # scaling every joint (changing units) does not change the metric
    noisy = q_t + rng.normal(size=q_t.shape) * 0.02
    assert T.lms_error_pct(noisy * 7, q_t * 7) == pytest.approx(T.lms_error_pct(noisy, q_t))


def test_reference_inputs_match_the_temporal_subsystem():
    c = np.linspace(0, 1, 50, endpoint=False)
    refs = pytest.importorskip("cpgait.temporal.references")
    np.testing.assert_allclose(T.reference_input("uv", c), refs.uv_circle(2 * np.pi * c), atol=1e-12)
    np.testing.assert_allclose(refs.uv_phase(T.reference_input("uv", c)), c, atol=1e-12)
    np.testing.assert_allclose(T.reference_input("ramp", c)[:, 0], c)
    acpo = pytest.importorskip("cpgait.temporal.acpo")
    np.testing.assert_allclose(T.reference_input("acpo", c, radius=1.3), acpo.state_from_phases(c, 1.3), atol=1e-12)


# --------------------------------------------------------------------------- training
def test_batch_training_reproduces_its_trajectory_within_2_percent():
    cfg = T.TrainConfig(method="batch", hidden=18, iterations=500, seed=0)
    ts = T.training_set(_smooth_targets, "uv", n_points=cfg.points)
    net = T.train(ts, cfg, input_kind="uv")
    lms = T.lms_error_pct(net.joint_angles(ts.ref), ts.q)
    assert lms < 2.0
    assert net.training["lms_pct"] == pytest.approx(lms)
    curve = net.training["loss_curve"]["lms_pct"]
    assert curve[-1] < curve[0] and len(curve) >= 2
    assert net.output == "sigmoid"


def test_online_training_on_ik_targets_within_2_percent(robot_targets):
    spec, jt = robot_targets
    cfg = T.TrainConfig(method="online", hidden=18, iterations=400_000, seed=0)
    ts = T.training_set(jt, "acpo", n_points=cfg.points, sampling="random", rng=np.random.default_rng(0))
    net = T.train(ts, cfg, input_kind="acpo", input_norm="unit", robot=spec.name, leg="LF")
    assert net.output == "linear"
    assert T.lms_error_pct(net.joint_angles(ts.ref), ts.q) < 2.0
    # and between the training points too
    assert T.ripple_pct(net, jt) < 2.5


def test_closed_2d_references_train_faster_than_the_ramp(robot_targets):
    """Fig. 5: the UV vector converges fastest, the ramp (discontinuous at the cycle's end) slowest."""
    _, jt = robot_targets
    lms = {}
    for kind in ("uv", "ramp"):
        cfg = T.TrainConfig(method="batch", hidden=18, iterations=300, target_lms_pct=0.0, seed=0)
        net = T.train(T.training_set(jt, kind, n_points=1000), cfg, input_kind=kind)
        lms[kind] = net.training["lms_pct"]
    assert lms["uv"] < lms["ramp"]


def test_ripple_for_k25_falls_with_iterations(robot_targets):
    """Table 1 / Fig. 8 at reduced size: NN4 (K = 25, 2M) vs NN5 (K = 25, 8M), here 50k vs 200k."""
    spec, jt = robot_targets
    ripple = {}
    for n in (50_000, 200_000):
        vals = []
        for seed in (0, 1):
            cfg = T.TrainConfig(method="online", hidden=25, iterations=n, seed=seed)
            ts = T.training_set(jt, "acpo", n_points=100, sampling="random", rng=np.random.default_rng(seed))
            vals.append(T.ripple_pct(T.train(ts, cfg, input_kind="acpo"), jt))
        ripple[n] = np.mean(vals)
    assert ripple[200_000] < ripple[50_000]


def test_training_is_deterministic_by_seed():
    def run(seed):
        cfg = T.TrainConfig(method="online", hidden=6, iterations=5000, seed=seed)
        ts = T.training_set(_smooth_targets, "uv", n_points=100, sampling="random", rng=np.random.default_rng(seed))
        return T.train(ts, cfg, input_kind="uv")
    a, b, c = run(3), run(3), run(4)
    np.testing.assert_array_equal(a.w1, b.w1)
    np.testing.assert_array_equal(a.w2, b.w2)
    assert not np.array_equal(a.w1, c.w1)


def test_adam_option_trains():
    cfg = T.TrainConfig(method="adam", hidden=12, iterations=1500, seed=0)
    ts = T.training_set(_smooth_targets, "uv", n_points=300)
    net = T.train(ts, cfg, input_kind="uv")
    assert net.training["lms_pct"] < 2.0


def test_mode_input_selects_the_shape_and_refuses_outside_range():
    shapes = [_smooth_targets, lambda c: _smooth_targets(c) * 0.5 + 0.1]
    cfg = T.TrainConfig(method="adam", hidden=18, iterations=2000, target_lms_pct=1.0, seed=0)
    ts = T.training_set(shapes, "uv", n_points=200, mode_values=[1.0, 3.0])
    net = T.train(ts, cfg, input_kind="uv")
    assert net.mode_range == (1.0, 3.0)
    c = np.linspace(0, 1, 200, endpoint=False)
    ref = T.reference_input("uv", c)
    for fn, m in zip(shapes, (1.0, 3.0)):
        assert T.lms_error_pct(net.joint_angles(ref, mode=m), fn(c)) < 3.0
    # each mode reproduces its own shape better than the other one
    assert T.lms_error_pct(net.joint_angles(ref, mode=1.0), shapes[1](c)) > 10.0
    with pytest.raises(CpgaitError, match="mode = 3.5 is outside the trained range"):
        net.joint_angles(ref, mode=3.5)
    with pytest.raises(CpgaitError, match="mode is required"):
        net.joint_angles(ref)


def test_mode_given_to_a_network_without_mode_input():
    ts = T.training_set(_smooth_targets, "ramp", n_points=50)
    net = T.initial_network(ts, T.TrainConfig(hidden=4), input_kind="ramp")
    with pytest.raises(CpgaitError, match="no mode input"):
        net.joint_angles(ts.ref, mode=1.0)


# --------------------------------------------------------------------------- files
def _small_net(**kw):
    cfg = T.TrainConfig(method="online", hidden=5, iterations=2000, seed=0)
    ts = T.training_set(_smooth_targets, "uv", n_points=100, sampling="random", rng=np.random.default_rng(0))
    return T.train(ts, cfg, input_kind="uv", robot="quadruped", leg="LF", **kw)


def test_save_load_is_exact(tmp_path):
    net = _small_net()
    path = save_ffnn(net, tmp_path / "w.npz")
    back = load_ffnn(path, n_hidden=5, input_kind="uv", robot="quadruped", leg="LF")
    for name in ("w1", "b1", "w2", "b2", "in_offset", "in_scale", "out_offset", "out_scale"):
        np.testing.assert_array_equal(getattr(back, name), getattr(net, name))
    assert back.architecture() == net.architecture()
    assert back.training == net.training
    ref = T.reference_input("uv", np.linspace(0, 1, 33))
    np.testing.assert_array_equal(back.joint_angles(ref), net.joint_angles(ref))


@pytest.mark.parametrize("expect, field", [
    (dict(n_hidden=18), "n_hidden"),
    (dict(input_kind="acpo"), "input_kind"),
    (dict(robot="hexapod"), "robot"),
    (dict(output="sigmoid"), "output"),
    (dict(leg="RH"), "leg"),
])
def test_load_refuses_another_architecture_input_or_robot(tmp_path, expect, field):
    path = save_ffnn(_small_net(), tmp_path / "w.npz")
    with pytest.raises(CpgaitError, match=field):
        load_ffnn(path, **expect)


def test_load_refuses_files_that_are_not_weights(tmp_path):
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a zip")
    with pytest.raises(CpgaitError, match="cannot be read"):
        load_ffnn(bad)
    other = tmp_path / "other.npz"
    np.savez(other, a=np.zeros(3))
    with pytest.raises(CpgaitError, match="not a cpgait FFNN file"):
        load_ffnn(other)
    with pytest.raises(CpgaitError, match="does not exist"):
        load_ffnn(tmp_path / "missing.npz")


@pytest.mark.parametrize("kwargs, field", [
    (dict(method="sgd"), "method"), (dict(hidden=0), "hidden"), (dict(iterations=1.5), "iterations"),
    (dict(learning_rate=-1.0), "learning_rate"), (dict(output="relu"), "output"), (dict(seed=-1), "seed"),
])
def test_config_validation(kwargs, field):
    with pytest.raises(CpgaitError, match=field):
        T.TrainConfig(**kwargs)


# --------------------------------------------------------------------------- CLI
def test_cli_train_writes_and_refuses_mismatched_resume(tmp_path, capsys, robot_targets):
    out = tmp_path / "m2.npz"
    rc = main(["train", "--input", "acpo", "--input-norm", "unit", "--shape", "rectangle", "--hidden", "8",
               "--iterations", "20000", "--method", "online", "--out", str(out), "--no-progress"])
    assert rc == 0 and out.exists()
    net = load_ffnn(out, robot="quadruped", input_kind="acpo", input_norm="unit", n_hidden=8)
    assert net.training["shapes"] == ["rectangle"]
    # existing file without --force
    assert main(["train", "--input", "uv", "--shape", "triangle", "--out", str(out), "--no-progress"]) == 2
    # resume from a file trained for another input / hidden size / robot
    for extra in (["--input", "uv", "--hidden", "8"], ["--input", "acpo", "--input-norm", "unit", "--hidden", "6"],
                  ["--input", "acpo", "--input-norm", "unit", "--hidden", "8", "--robot", "hexapod"]):
        rc = main(["train", *extra, "--shape", "rectangle", "--iterations", "100", "--resume", str(out),
                   "--out", str(tmp_path / "x.npz"), "--no-progress"])
        assert rc == 2
    err = capsys.readouterr().err
    assert "input_kind" in err and "n_hidden" in err and "robot" in err
    assert not (tmp_path / "x.npz").exists()
    # matching resume works
    rc = main(["train", "--input", "acpo", "--input-norm", "unit", "--shape", "rectangle", "--hidden", "8",
               "--iterations", "1000", "--resume", str(out), "--out", str(tmp_path / "y.npz"), "--no-progress"])
    assert rc == 0


def test_cli_train_bad_arguments(tmp_path, robot_targets):
    base = ["train", "--input", "uv", "--out", str(tmp_path / "z.npz"), "--no-progress", "--iterations", "10"]
    assert main(base) == 2                                                          # no shape
    assert main(base + ["--mode-shapes", "rectangle,oval"]) == 2                    # unknown shape
    assert main(base + ["--shape", "rectangle", "--hidden", "0"]) == 2
    assert main(base + ["--shape", "rectangle", "--stroke-mm", "400"]) == 2        # leaves the workspace
    assert not (tmp_path / "z.npz").exists()
