"""The FFNN spatial stage: the per-leg mapping through foot space, DF in foot space, clamping, the
refusals (robot, input, mode), and Model 2 walking on the kinematic backend."""

from __future__ import annotations

import numpy as np
import pytest

from cpgait import kinematics
from cpgait.cli import main
from cpgait.errors import CpgaitError
from cpgait.robots import get_robot
from cpgait.spatial.ffnn_io import save_ffnn
from cpgait.spatial.neural import FFNNSpatial, build_ffnn_spatial
from cpgait.spatial.parametric import ParametricSpatial
from cpgait.spatial.training import TrainConfig, ik_joint_targets, train, training_set
from cpgait.spatial.trajectories import FootPath

PATH = FootPath("bezier", 0.06, 0.03)


def _net(robot, kind="acpo", norm="unit", iterations=300_000, modes=None, leg="LF"):
    if modes is None:
        jt = ik_joint_targets(robot, PATH, leg, beta=0.5)
        cfg = TrainConfig(method="online", hidden=18, iterations=iterations, seed=0)
        ts = training_set(jt, kind, n_points=100, sampling="random", rng=np.random.default_rng(0))
    else:
        jts = [ik_joint_targets(robot, FootPath(s, 0.06, 0.03), leg, beta=0.5) for s in ("rectangle", "triangle")]
        cfg = TrainConfig(method="batch", hidden=12, iterations=60, n_points=100, seed=0)
        ts = training_set(jts, kind, n_points=100, mode_values=modes)
    return train(ts, cfg, input_kind=kind, input_norm=norm, robot=robot.name, leg=leg)


@pytest.fixture(scope="module")
def quad():
    return get_robot("quadruped")


@pytest.fixture(scope="module")
def net2(quad):
    return _net(quad)


def test_every_leg_follows_the_learned_path(quad, net2):
    """Foot-space mapping: all legs (mounted at different yaws) follow the parametric targets."""
    stage = FFNNSpatial(quad, net2, "acpo")
    par = ParametricSpatial(quad, PATH)
    k = par.table_index(0.5)
    c = np.random.default_rng(1).random((50, 4))
    out = stage.solve(c, np.zeros((50, 4), int), np.zeros((50, 2)), np.ones((50, 4, 2)))
    ref = par.solve(c, np.full((50, 4), k), np.zeros((50, 2)))
    assert np.abs(out.feet_body - ref.feet_body).max() < 2e-3        # within the network's small error
    assert not out.clamped.any()
    # FK of the returned joints is the returned foot target, for every leg
    np.testing.assert_allclose(kinematics.foot_body_from_q(quad, out.q), out.feet_body, atol=1e-9)
    # the trained leg gets the network's own angles (DF = 0)
    np.testing.assert_allclose(out.q[:, 0], stage.network_q(c[:, 0]), atol=1e-9)
    # and the other legs do not (their mounts differ): the mapping is not a copy of the angles
    assert np.abs(out.q[:, 1] - stage.network_q(c[:, 1])).max() > 1e-2


def test_df_is_applied_in_foot_space(quad, net2):
    stage = FFNNSpatial(quad, net2, "acpo")
    c = np.random.default_rng(2).random((20, 4))
    sig = np.ones((20, 4, 2))
    base = stage.solve(c, None, np.zeros((20, 2)), sig)
    df = np.tile([0.01, -0.008], (20, 1))
    moved = stage.solve(c, None, df, sig)
    shift = moved.feet_body - base.feet_body
    np.testing.assert_allclose(shift[..., :2], np.broadcast_to(df[:, None, :], (20, 4, 2)), atol=1e-9)
    np.testing.assert_allclose(shift[..., 2], 0.0, atol=1e-9)


def test_unreachable_targets_are_clamped_and_flagged(quad, net2):
    stage = FFNNSpatial(quad, net2, "acpo")
    c = np.full((1, 4), 0.25)
    out = stage.solve(c, None, np.array([[0.5, 0.0]]), np.ones((1, 4, 2)))
    assert out.clamped.all()
    np.testing.assert_allclose(kinematics.foot_body_from_q(quad, out.q), out.feet_body, atol=1e-9)
    lo, hi = np.array(quad.leg.lower_rad), np.array(quad.leg.upper_rad)
    assert np.all(out.q >= lo - 1e-9) and np.all(out.q <= hi + 1e-9)


def test_model2_input_keeps_the_magnitude_and_unit_normalises(quad, net2):
    stage = FFNNSpatial(quad, net2, "acpo")
    c = np.array([[0.1, 0.4, 0.6, 0.9]])
    sig = 1.3 * np.stack([np.cos(2 * np.pi * c), np.sin(2 * np.pi * c)], -1)
    ref = stage.network_reference(c, sig)
    np.testing.assert_allclose(np.linalg.norm(ref, axis=-1), 1.3)
    # a unit network is blind to the magnitude (section 4.2 normalisation); a raw one is not
    np.testing.assert_allclose(stage.network_q(c, sig), stage.network_q(c, sig / 1.3), atol=1e-12)
    raw = FFNNSpatial(quad, _net(quad, norm="raw", iterations=20_000), "acpo")
    assert np.abs(raw.network_q(c, sig) - raw.network_q(c, sig / 1.3)).max() > 1e-3


def test_refuses_another_robot_input_or_mode(quad, net2, tmp_path):
    hexa = get_robot("hexapod")
    with pytest.raises(CpgaitError, match="robot"):
        FFNNSpatial(hexa, net2, "acpo")
    with pytest.raises(CpgaitError, match="input 'acpo'"):
        FFNNSpatial(quad, net2, "uv")
    with pytest.raises(CpgaitError, match="no mode input"):
        FFNNSpatial(quad, net2, "acpo", mode=2.0)
    m1 = _net(quad, kind="uv", norm="raw", modes=[1.0, 3.0])
    f = save_ffnn(m1, tmp_path / "m1.npz")
    with pytest.raises(CpgaitError, match="pass --mode"):
        build_ffnn_spatial(quad, f, "uv")
    with pytest.raises(CpgaitError, match="outside the trained range"):
        build_ffnn_spatial(quad, f, "uv", mode=3.5)
    stage = build_ffnn_spatial(quad, f, "uv", mode=2.0)
    assert stage.solve(np.full((1, 4), 0.3), None, np.zeros((1, 2)), np.ones((1, 4, 2))).q.shape == (1, 4, 3)
    with pytest.raises(CpgaitError, match="robot"):
        build_ffnn_spatial(hexa, f, "uv", mode=2.0)


def test_model2_walks_forward_on_the_kinematic_backend(quad, net2, tmp_path):
    from cpgait.pipeline.walk import run_walk
    from cpgait.pipeline.config import WalkConfig

    f = save_ffnn(net2, tmp_path / "m2.npz")
    res = run_walk(WalkConfig(robot="quadruped", temporal="acpo", spatial="ffnn", weights_file=str(f),
                              duration_s=6.0, frequency_hz=0.5))
    m = res.metrics
    assert m["speed_mps"] > 0.5 * m["expected_speed_mps"] > 0
    assert m["ik_clamped_steps"] == 0


def test_model1_uv_walks_with_fixed_crawl_offsets(quad, tmp_path):
    from cpgait.pipeline.walk import run_walk
    from cpgait.pipeline.config import WalkConfig

    f = save_ffnn(_net(quad, kind="uv", norm="raw", iterations=200_000), tmp_path / "uv.npz")
    res = run_walk(WalkConfig(robot="quadruped", gait="crawl", temporal="uv", spatial="ffnn",
                              weights_file=str(f), duration_s=4.0))
    assert res.metrics["speed_mps"] > 0.5 * res.metrics["expected_speed_mps"]
    assert res.metrics["ssm_mean_mm"] > 0  # support feet stay down despite the network's ripple


def test_cli_walk_ffnn_and_bad_input(quad, net2, tmp_path, capsys):
    f = save_ffnn(net2, tmp_path / "m2.npz")
    assert main(["walk", "--spatial", "ffnn", "--weights", str(f), "--duration", "2", "--quiet",
                 "--out", str(tmp_path / "run")]) == 0
    assert (tmp_path / "run" / "trace.csv").exists()
    assert main(["walk", "--spatial", "ffnn", "--weights", str(f), "--temporal", "uv", "--duration", "2",
                 "--quiet", "--out", str(tmp_path / "r2")]) == 2
    assert "cannot drive it" in capsys.readouterr().err
    assert main(["walk", "--spatial", "ffnn", "--weights", str(f), "--robot", "hexapod", "--gait", "tripod",
                 "--duration", "2", "--quiet", "--out", str(tmp_path / "r3")]) == 2
    assert "robot" in capsys.readouterr().err
    assert main(["walk", "--spatial", "ffnn", "--duration", "2", "--quiet", "--out", str(tmp_path / "r4")]) == 2
    assert main(["walk", "--mode", "2", "--duration", "2", "--quiet", "--out", str(tmp_path / "r5")]) == 2
