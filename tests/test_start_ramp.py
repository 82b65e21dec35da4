"""The start ramp of the dynamic gaits (issue 25): which gaits get one, what it does to the foot
path, where the metrics start, and the compliant servo gains of an imported robot."""

from __future__ import annotations

import math

import numpy as np
import pytest

import cpgait
from cpgait.gaits import get_gait
from cpgait.pipeline.config import START_RAMP_CYCLES, WalkConfig, resolve


@pytest.mark.parametrize("gait, beta, legs, feet", [
    ("trot", 0.5, 4, 2), ("pace", 0.6, 4, 2), ("bound", 0.5, 4, 2), ("transverse_gallop", 0.4, 4, 1),
    ("wave", 0.85, 4, 3), ("wave", 0.75, 4, 3), ("wave", 0.85, 6, 5), ("tripod", 0.5, 6, 3), ("tetrapod", 0.667, 6, 4),
])
def test_min_feet_down_counts_the_support_over_a_cycle(gait, beta, legs, feet):
    assert get_gait(gait).min_feet_down(beta, legs) == feet


def test_the_start_ramp_defaults_to_two_cycles_for_a_gait_with_two_feet_down_only():
    trot = resolve(WalkConfig(gait="trot"))
    assert trot.start_ramp_s == pytest.approx(START_RAMP_CYCLES / trot.frequency_hz)
    assert resolve(WalkConfig(gait="wave")).start_ramp_s == 0.0                 # the crawl: as the chapter
    assert resolve(WalkConfig(robot="hexapod", gait="tripod")).start_ramp_s == 0.0
    assert resolve(WalkConfig(gait="trot", start_ramp_s=0.3)).start_ramp_s == 0.3   # given: kept
    with pytest.raises(cpgait.CpgaitError, match="start_ramp_s"):
        WalkConfig(gait="trot", start_ramp_s=-1.0)


def _walk(**kw):
    cfg = resolve(WalkConfig(gait="trot", duration_s=2.0, pcrg="none", **kw))
    w = cpgait.Walk(cpgait.build(cfg), None)
    w.start()
    return cfg, w


def test_the_ramp_starts_every_foot_down_and_grows_the_stroke_to_its_value():
    cfg, w = _walk()
    stance_z = w.built.spatial.neutral_body[:, 2]
    first = w.built.state.feet[0].copy()                 # the start pose: the ramp's first path
    assert np.allclose(first[:, 2], stance_z, atol=1e-3 * cfg.step_height_mm / 10)
    n_ramp = math.ceil(cfg.start_ramp_s / cfg.dt - 1e-9)
    w.run_to(n_ramp // 2)
    assert 0.0 < w.setpoints.stroke_mm < cfg.stroke_mm
    assert w.setpoints.step_height_mm == pytest.approx(cfg.step_height_mm * w.setpoints.stroke_mm / cfg.stroke_mm)
    w.run_to(w.n_steps)
    assert w.setpoints.stroke_mm == cfg.stroke_mm and w.setpoints.step_height_mm == cfg.step_height_mm
    x = w.arrays()["feet_body"][..., 0]
    t = w.arrays()["t"]
    early, late = t < 0.5 / cfg.frequency_hz, t > cfg.start_ramp_s + 1.0 / cfg.frequency_hz
    span = lambda rows: float(np.ptp(x[rows], axis=0).max())   # noqa: E731
    assert span(early) < 0.5 * span(late)                # short steps first
    _, full = _walk(start_ramp_s=0.0)                    # then the path of a walk without a ramp
    full.run_to(full.n_steps)
    x_full = full.arrays()["feet_body"][..., 0]
    assert span(late) == pytest.approx(float(np.ptp(x_full[late], axis=0).max()), rel=1e-3)


def test_a_foot_path_given_during_the_ramp_ends_it():
    cfg, w = _walk()
    w.run_to(3)
    w.set_foot_path(step_height_mm=20.0)
    assert w.setpoints.stroke_mm == cfg.stroke_mm and w.setpoints.step_height_mm == 20.0
    w.run_to(w.n_steps)
    assert w.setpoints.stroke_mm == cfg.stroke_mm and w.setpoints.step_height_mm == 20.0


def test_without_a_ramp_the_walk_starts_on_its_full_path():
    cfg, w = _walk(start_ramp_s=0.0)
    assert w.setpoints.stroke_mm == cfg.stroke_mm
    w.run_to(w.n_steps)
    x = w.arrays()["feet_body"][..., 0]
    assert float(np.ptp(x[: int(0.5 / cfg.frequency_hz / cfg.dt)], axis=0).max()) > 0.3 * cfg.stroke_mm * 1e-3


def test_the_metrics_start_after_the_ramp_and_one_cycle():
    r = cpgait.walk(gait="trot", duration_s=4.0, pcrg="none")
    c = r.config
    t0 = c.start_ramp_s + 1.0 / c.frequency_hz
    x = r.arrays["body_pose"][:, 0]
    t = r.arrays["t"]
    rows = t >= t0
    expect = (x[rows][-1] - x[rows][0]) / (t[rows][-1] - t[rows][0])
    assert r.metrics["speed_mps"] == pytest.approx(expect)


def test_servo_gains_stiffness_from_the_weight_capped_by_the_torque():
    pytest.importorskip("mujoco")
    from cpgait.backends.mujoco.scene import DAMPING_RATIO, GRAVITY, SAG_RAD, SATURATION_RAD, servo_gains
    weight, leg = 150.0, 0.4
    load = 0.5 * weight * 0.5 * leg
    kp, kv = servo_gains(np.array([100.0, 0.5]), weight, leg)
    assert kp[0] == pytest.approx(load / SAG_RAD)          # strong motor: the load rule
    assert kp[1] == pytest.approx(0.5 / SATURATION_RAD)     # weak motor: full torque at 3 deg
    m, r = 0.5 * weight / GRAVITY, 0.5 * leg
    assert kv == pytest.approx(2.0 * DAMPING_RATIO * np.sqrt(kp * m * r * r))


def _tall_quadruped(tmp_path):
    """The built-in quadruped with twice its leg, standing 180 mm high (a robot TOML)."""
    from cpgait.robots import get_robot, robot_to_toml
    q = get_robot("quadruped")
    big = q.replace(leg=q.leg.__class__(coxa_m=0.066, femur_m=0.140, tibia_m=0.226, lower_rad=q.leg.lower_rad,
                                        upper_rad=q.leg.upper_rad), stance_height_m=0.18, foot_reach_m=0.24)
    path = tmp_path / "tall.toml"
    path.write_text(robot_to_toml(big))
    return path


def test_the_foot_placement_is_on_by_default_for_a_dynamic_gait_where_the_velocity_is_sensed(tmp_path):
    # the capture point's time sqrt(h / g) of the robot's own stance height: 0.0958 s on the built-ins' 90 mm
    assert resolve(WalkConfig(gait="trot", backend="mujoco")).placement_gain_s == pytest.approx(0.0958, abs=1e-4)
    tall = resolve(WalkConfig(gait="trot", backend="mujoco", robot=str(_tall_quadruped(tmp_path))))
    assert tall.placement_gain_s == pytest.approx(np.sqrt(0.18 / 9.81), rel=1e-6)
    assert resolve(WalkConfig(gait="trot")).placement_gain_s == 0.0                      # kinematic: not sensed
    assert resolve(WalkConfig(gait="wave", backend="mujoco")).placement_gain_s == 0.0    # the crawl: off
    to_trot = resolve(WalkConfig(gait="wave", backend="mujoco", switch_to="trot", switch_at_s=5.0, switch_beta=0.5))
    assert to_trot.placement_gain_s == pytest.approx(0.0958, abs=1e-4) and to_trot.start_ramp_s == 0.0  # trots later
    assert resolve(WalkConfig(gait="wave", backend="mujoco", switch_to="wave", switch_at_s=5.0, switch_beta=0.8)).placement_gain_s == 0.0
    assert resolve(WalkConfig(gait="trot", backend="mujoco", placement_gain_s=0.0)).placement_gain_s == 0.0
    with pytest.raises(cpgait.CpgaitError, match="placement_gain_s"):
        WalkConfig(gait="trot", placement_gain_s=0.1)                                    # asked for, not sensed


def test_a_start_ramp_without_the_parametric_foot_path_is_refused():
    with pytest.raises(cpgait.CpgaitError, match="start_ramp_s 1 .* spatial parametric, not 'ffnn'"):
        WalkConfig(gait="trot", spatial="ffnn", weights_file="w.npz", start_ramp_s=1.0)
