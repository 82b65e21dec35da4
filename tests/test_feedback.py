"""Sensory feedback into the oscillators (issue 25): the local load feedback (Tegotae) on each ACPO
node's phase, its rule, where it is refused, and that off it changes nothing (the goldens pin that)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from cpgait.cli import main
from cpgait.errors import CpgaitError
from cpgait.pipeline.config import WalkConfig
from cpgait.temporal.feedback import load_feedback_into, load_feedback_rates


def test_the_rule_turns_each_node_by_its_load_at_its_phase():
    """d theta / dt = sigma n cos(2 pi c): a loaded foot late in its support (c -> 0.5) slows its
    oscillator, one early in it (c -> 0) hastens it, an unloaded one is left alone; the node's
    radius is kept."""
    rng = np.random.default_rng(3)
    osc = rng.normal(size=(4, 2))
    cphase = np.array([0.05, 0.45, 0.3, 0.7])
    loads = np.array([20.0, 20.0, 0.0, 10.0])
    before = osc.copy()
    rates = np.zeros(4)
    load_feedback_into(osc, cphase, loads, 2.0, 10.0, 0.02, rates)
    expect = 2.0 * loads / 10.0 * np.cos(2 * np.pi * cphase)
    np.testing.assert_allclose(rates, expect, rtol=1e-12)
    np.testing.assert_allclose(rates, load_feedback_rates(cphase, loads, 2.0, 10.0), rtol=1e-12)
    turned = np.arctan2(osc[:, 1], osc[:, 0]) - np.arctan2(before[:, 1], before[:, 0])
    turned = (turned + np.pi) % (2 * np.pi) - np.pi
    np.testing.assert_allclose(turned, 0.02 * expect, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(osc, axis=1), np.linalg.norm(before, axis=1), rtol=1e-12)
    assert rates[0] > 0 > rates[1] and rates[2] == 0.0


FLAGS = {"load_feedback": "--load-feedback", "attitude_reflex": "--attitude-reflex",
         "placement_gain_s": "--foot-placement", "backend": "--backend", "temporal": "--temporal"}


@pytest.mark.parametrize("fields, match", [
    ({"load_feedback": 2.0}, r"--load-feedback 2 needs measured foot loads: --backend mujoco, not 'kinematic'"),
    ({"load_feedback": 2.0, "backend": "mujoco", "temporal": "uv"},
     r"--load-feedback acts on the ACPO oscillators' phases: --temporal acpo, not 'uv'"),
    ({"attitude_reflex": 1.0}, r"--attitude-reflex 1 needs the body's measured roll and pitch \(an IMU\): "
                               r"--backend mujoco, not 'kinematic'"),
    ({"placement_gain_s": 0.1}, r"--foot-placement 0.1 needs the body's measured velocity: --backend mujoco, "
                                r"not 'kinematic'"),
])
def test_each_feedback_kind_is_refused_where_it_cannot_sense_what_it_needs(fields, match):
    from cpgait.pipeline.config import labelled
    with labelled(FLAGS):
        with pytest.raises(CpgaitError, match=match):
            WalkConfig(**fields)


@pytest.mark.physics
def test_in_physics_the_loaded_feet_set_their_oscillators_pace(tmp_path):
    """A 4 s trot in MuJoCo with the load feedback on: ``load_fb_<leg>`` is in the trace and equals
    the rule of the trace's own companded phases and the previous row's measured forces; with it off
    the column is absent and the walk differs."""
    runs = {}
    for sigma in (0.0, 3.0):
        out = tmp_path / f"s{sigma:g}"
        assert main(["walk", "--backend", "mujoco", "--gait", "trot", "--beta", "0.5", "--frequency", "3",
                     "--duration", "4", "--load-feedback", str(sigma), "--out", str(out), "--quiet"]) == 0
        runs[sigma] = (np.genfromtxt(out / "trace.csv", delimiter=",", names=True),
                       json.loads((out / "metrics.json").read_text()))
    off, on = runs[0.0][0], runs[3.0][0]
    assert "load_fb_LF" not in off.dtype.names and "load_fb_LF" in on.dtype.names
    weight = runs[3.0][1]["mass_kg"] * 9.81
    for leg in ("LF", "RF", "LH", "RH"):
        rate = on[f"load_fb_{leg}"][2:]   # the rate of row k: row k-1's force and companded phase
        expect = 3.0 * on[f"force_{leg}"][1:-1] / (weight / 4) * np.cos(2 * math.pi * on[f"cphase_{leg}"][1:-1])
        np.testing.assert_allclose(rate, expect, rtol=2e-4, atol=1e-4)   # trace.csv: 6 digits
        assert np.any(rate < -1.0) and np.any(rate > 1.0)
    assert not np.allclose(off["phase_LF"], on["phase_LF"])


def test_the_attitude_reflex_extends_the_support_legs_on_the_falling_side():
    """dz = k (roll y - pitch x) on the planned-support feet: a roll to the right (roll > 0 lowers
    the right side) lowers the right feet (extends those legs) and raises the left; a nose-down
    pitch lowers the front feet; transfer feet are left on their paths."""
    from cpgait.temporal.feedback import attitude_offsets_into
    feet = np.array([[0.1, 0.08, -0.09], [0.1, -0.08, -0.09], [-0.1, 0.08, -0.09], [-0.1, -0.08, -0.09]])
    stance = np.array([True, True, True, False])
    dz = np.zeros(4)
    attitude_offsets_into(feet, stance, 0.05, 0.0, 1.0, dz)
    np.testing.assert_allclose(dz, [0.004, -0.004, 0.004, 0.0], atol=1e-15)
    attitude_offsets_into(feet, stance, 0.0, 0.02, 0.5, dz)
    np.testing.assert_allclose(dz, [-0.001, -0.001, 0.001, 0.0], atol=1e-15)


@pytest.mark.physics
def test_in_physics_the_reflex_offsets_follow_the_measured_attitude(tmp_path):
    """A 3 s trot with the reflex on: ``att_dz_<leg>`` is the rule of the previous row's roll, pitch
    and planned feet on the support feet (0 in transfer), and the walk differs from the one without."""
    out = tmp_path / "att"
    assert main(["walk", "--backend", "mujoco", "--gait", "trot", "--beta", "0.5", "--frequency", "3",
                 "--duration", "3", "--attitude-reflex", "1", "--out", str(out), "--quiet"]) == 0
    tr = np.genfromtxt(out / "trace.csv", delimiter=",", names=True)
    from cpgait.robots import get_robot
    robot = get_robot("quadruped")
    from cpgait.kinematics import foot_body_from_q
    q = np.stack([np.stack([tr[f"q_{leg}_{j}"] for j in ("coxa", "femur", "tibia")], -1) for leg in robot.leg_names], 1)
    feet = foot_body_from_q(robot, q)
    for i, leg in enumerate(robot.leg_names):
        st = tr[f"stance_{leg}"][1:-1].astype(bool)
        expect = np.where(st, tr["body_roll"][1:-1] * feet[1:-1, i, 1] - tr["body_pitch"][1:-1] * feet[1:-1, i, 0], 0.0)
        np.testing.assert_allclose(tr[f"att_dz_{leg}"][2:], expect, atol=2e-6)   # trace.csv: 6 digits
    assert np.abs(tr["att_dz_LF"]).max() > 1e-4


def test_an_atlas_cell_is_executed_only_when_no_repeat_fell_and_the_trot_targets_hold():
    from cpgait.experiments.gait_atlas import verdict
    good = {"fell": 0, "swing_contact_fraction": 0.01, "roll_abs_max_deg": 3.0, "pitch_abs_max_deg": 2.0,
            "speed_ratio": 1.1}
    assert verdict(good) == "executed"
    assert verdict({**good, "fell": 1}) == "fell"
    assert verdict({**good, "swing_contact_fraction": 0.06}) == "walked"
    assert verdict({**good, "pitch_abs_max_deg": 5.5}) == "walked"
    assert verdict({**good, "speed_ratio": 0.8}) == "walked"


@pytest.mark.physics
def test_reproduce_gaits_writes_the_atlas(tmp_path, capsys):
    """``cpgait reproduce gaits`` on one robot: every gait its legs allow x the six feedback
    settings, in atlas.csv / atlas.md / atlas.png; the crawl executed without feedback, with the
    attitude reflex and at the defaults (the load feedback slows its stepping below the nominal
    plan's speed)."""
    out = tmp_path / "atlas"
    assert main(["reproduce", "gaits", "--quick", "--robots", "quadruped", "--duration", "8", "--workers", "1",
                 "--out", str(out)]) == 0
    for f in ("atlas.csv", "atlas.md", "atlas.png", "summary.md", "summary.json"):
        assert (out / f).exists(), f
    rows = np.genfromtxt(out / "atlas.csv", delimiter=",", names=True, dtype=None, encoding="utf-8")
    assert len(rows) == 7 * 6   # the quadruped's 7 gaits x off, load, attitude, placement, all, defaults
    crawl = {fb: v for g, fb, v in zip(rows["gait"], rows["feedback"], rows["verdict"]) if g == "crawl"}
    assert crawl["off"] == crawl["attitude"] == crawl["defaults"] == "executed"
    assert set(crawl) == {"off", "load", "attitude", "placement", "all", "defaults"}
    assert main(["reproduce", "table2", "--robots", "quadruped", "--out", str(tmp_path / "t2")]) == 2
    assert "--robots is only for reproduce gaits" in capsys.readouterr().err


def test_the_foot_placement_moves_transfer_feet_by_the_drift_and_keeps_them_where_they_landed():
    from cpgait.temporal.feedback import latch_touchdowns, placement_offsets_into
    latched, dy = np.array([0.0, 0.01, 0.0, 0.0]), np.zeros(4)
    cphase = np.array([0.2, 0.2, 0.75, 1.0 - 1e-9])   # two in support, one mid-transfer, one landing
    placement_offsets_into(cphase, 0.1, 0.2, latched, dy)   # target 0.2 s x 0.1 m/s = 20 mm
    np.testing.assert_allclose(dy, [0.0, 0.01, 0.01, 0.02], atol=1e-9)
    latch_touchdowns(cphase, np.array([0.25, 0.25, 0.8, 0.01]), dy, latched)   # leg 4 touched down
    np.testing.assert_allclose(latched, [0.0, 0.01, 0.0, 0.02], atol=1e-9)


@pytest.mark.physics
def test_in_physics_a_placed_foot_stays_where_it_landed(tmp_path):
    """A 4 s trot with the foot placement on: ``place_dy_<leg>`` is constant through each support
    phase (the offset the foot landed with) and moves only in transfer."""
    out = tmp_path / "place"
    assert main(["walk", "--backend", "mujoco", "--gait", "trot", "--duration", "4", "--foot-placement", "0.2",
                 "--out", str(out), "--quiet"]) == 0
    tr = np.genfromtxt(out / "trace.csv", delimiter=",", names=True)
    moved = False
    for leg in ("LF", "RF", "LH", "RH"):
        dy, st = tr[f"place_dy_{leg}"], tr[f"stance_{leg}"].astype(bool)
        steps = np.abs(np.diff(dy))[st[1:] & st[:-1]]   # between two rows of one support phase
        assert steps.max() < 1e-6, leg
        moved = moved or np.abs(dy).max() > 1e-4
    assert moved


def test_switch_frequency_changes_the_stepping_frequency_at_the_switch():
    import cpgait
    r = cpgait.walk(duration_s=8, switch_to="trot", switch_at_s=4.0, switch_frequency_hz=2.0, switch_beta=0.55)
    t, ph = r.arrays["t"], r.arrays["phase"][:, 0]
    rate = np.diff(ph) % 1.0 / np.diff(t)
    k = int(round(4.0 / (t[1] - t[0])))
    assert rate[10:k - 1] == pytest.approx(0.5, abs=1e-6)       # the crawl's 0.5 Hz up to the switch
    assert rate[k + 100:] == pytest.approx(2.0, abs=1e-2)       # the trot's 2 Hz once the network has re-locked (2 s)
    assert rate[k + 1:k + 10].mean() > 1.4                      # and faster at once
    same = cpgait.walk(duration_s=8, switch_to="trot", switch_at_s=4.0, switch_beta=0.55)
    assert np.array_equal(same.arrays["phase"][:k], r.arrays["phase"][:k])   # nothing changes before it
    with pytest.raises(cpgait.CpgaitError, match="needs a gait switch"):
        cpgait.walk(duration_s=2, switch_frequency_hz=2.0)


@pytest.mark.parametrize("control_hz, frequency_hz", [(50.0, 3.0), (100.0, 1.0)])
def test_the_placement_velocity_is_low_passed_over_one_control_period_whatever_the_gait(control_hz, frequency_hz):
    """The velocity filter is the control period's (a filter of a quarter stepping cycle lagged the
    placement into a slow sway of the corpus robots, docs/gaits.md): the same at any frequency and
    after a frequency change."""
    import cpgait
    from cpgait.pipeline.config import resolve
    cfg = resolve(WalkConfig(gait="trot", backend="mujoco", control_hz=control_hz, frequency_hz=frequency_hz))
    built = cpgait.build(cfg)
    w = cpgait.Walk(built, None)
    assert w.params.feedback.velocity_filter_s == pytest.approx(1.0 / control_hz)
    w.set_frequency(2.0 * frequency_hz)
    assert w.params.feedback.velocity_filter_s == pytest.approx(1.0 / control_hz)
