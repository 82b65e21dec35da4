"""The controller and the kinematic walker: the chapter's Model 3 without physics."""

import json

import numpy as np
import pytest

from cpgait import kinematics
from cpgait.cli import main
from cpgait.robots import get_robot
from cpgait.spatial.parametric import ParametricSpatial
from cpgait.spatial.trajectories import FootPath, foot_targets_body
from cpgait.pipeline.walk import run_walk
from cpgait.pipeline.config import WalkConfig


def walk(**kw):
    """A kinematic walk, open loop unless ``pcrg`` is given (the tests of the walker itself)."""
    kw.setdefault("duration_s", 8.0)
    kw.setdefault("pcrg", "none")
    return run_walk(WalkConfig(**kw))


@pytest.mark.parametrize("beta,stable", [(0.70, False), (0.80, True)])
def test_quadruped_crawl_is_statically_stable_only_above_three_quarters(beta, stable):
    # McGhee & Frank (1968): the quadruped wave gait is statically stable only for beta >= 3/4
    m = walk(robot="quadruped", gait="wave", beta=beta).metrics
    assert (m["ssm_min_mm"] > 0) == stable, m["ssm_min_mm"]


@pytest.mark.parametrize("gait,beta", [("tripod", 0.5), ("wave", 0.5), ("wave", 0.75), ("wave", 0.9),
                                       ("tetrapod", None), ("ripple", None)])
def test_hexapod_gaits_are_stable(gait, beta):
    m = walk(robot="hexapod", gait=gait, beta=beta).metrics
    assert m["ssm_min_mm"] > 10.0


def test_margin_grows_with_beta():
    means = [walk(robot="quadruped", beta=b).metrics["ssm_mean_mm"] for b in (0.75, 0.85, 0.95)]
    assert means[0] < means[1] < means[2]


@pytest.mark.parametrize("robot,gait,beta,f,shape", [("quadruped", "wave", 0.75, 0.5, "bezier"),
                                                      ("quadruped", "wave", 0.85, 1.0, "rectangle"),
                                                      ("hexapod", "tripod", 0.5, 1.0, "triangle"),
                                                      ("hexapod", "wave", 0.8, 0.7, "rounded")])
def test_body_speed_is_stroke_times_frequency_over_beta(robot, gait, beta, f, shape):
    # at 100 Hz: the walker loses about half a control step of stroke per stance at each hand-over
    # (2 % for the 1 Hz tripod at 50 Hz, 1 % at 100 Hz)
    m = walk(robot=robot, gait=gait, beta=beta, frequency_hz=f, shape=shape, stroke_mm=50, control_hz=100.0).metrics
    assert m["speed_mps"] == pytest.approx(0.05 * f / beta, rel=0.01)
    assert abs(m["heading_drift_rad"]) < 1e-6


def test_support_feet_do_not_slip():
    r = walk(robot="hexapod", gait="tripod", beta=0.5)
    a = r.arrays
    both = a["contact"][1:] & a["contact"][:-1]
    slip = np.linalg.norm(np.diff(a["feet_world"][..., :2], axis=0), axis=-1)[both]
    assert slip.max() < 1e-6


def _max_joint_step(q):
    return np.abs(np.diff(q, axis=0)).max()


@pytest.mark.parametrize("switch", [dict(switch_to="trot", switch_at_s=6.0, switch_beta=0.75),
                                    dict(switch_to="wave", switch_at_s=6.0, switch_beta=0.9),
                                    dict(switch_to="wave", switch_at_s=6.0, switch_beta=0.8, transition_s=2.0)])
def test_gait_and_beta_changes_keep_joint_references_continuous(switch):
    before = walk(robot="quadruped", beta=0.75, duration_s=4.0)
    after = walk(robot="quadruped", gait=switch["switch_to"], beta=switch["switch_beta"], duration_s=4.0)
    changed = walk(robot="quadruped", beta=0.75, duration_s=14.0, **switch)
    base = max(_max_joint_step(before.arrays["q"]), _max_joint_step(after.arrays["q"]))
    # no step of the switching run moves a joint further than the faster of the two steady gaits does
    # (an abrupt switch re-locks the ACPO within ~0.2 s, briefly speeding the legs up by < 2x)
    assert _max_joint_step(changed.arrays["q"]) < 2.0 * base
    # the new beta is in force at the end: support fraction per leg over the last 4 s
    late = changed.arrays["t"] > 10.0
    frac = changed.arrays["stance"][late].mean(axis=0)
    np.testing.assert_allclose(frac, switch["switch_beta"], atol=0.03)


def test_run_time_frequency_change_keeps_phases_continuous():
    from cpgait.pipeline.build import build
    from cpgait.pipeline.config import resolve
    from cpgait.pipeline.walk import Walk
    w = Walk(build(resolve(WalkConfig(robot="quadruped", duration_s=8.0))))
    w.start()
    w.run_to(201)
    w.set_frequency(1.0)
    w.run_to(401)
    q = w.arrays()["q"]
    fast = walk(robot="quadruped", frequency_hz=1.0, duration_s=3.0)
    assert _max_joint_step(q) < 1.1 * _max_joint_step(fast.arrays["q"])
    # the phases advance twice as fast after the change
    slow_rate = np.diff(np.unwrap(2 * np.pi * w.arrays()["phase"][100:200, 0])).mean()
    fast_rate = np.diff(np.unwrap(2 * np.pi * w.arrays()["phase"][300:400, 0])).mean()
    assert fast_rate == pytest.approx(2 * slow_rate, rel=1e-3)


def test_run_time_foot_path_change_is_taken_at_lift_off_and_scales_the_speed():
    from cpgait.pipeline.build import build
    from cpgait.pipeline.config import resolve
    from cpgait.pipeline.walk import Walk
    cfg = resolve(WalkConfig(robot="quadruped", duration_s=14.0, pcrg="none"))
    w = Walk(build(cfg))
    w.start()
    k1 = int(6.0 * cfg.control_hz)
    w.run_to(k1)
    w.set_foot_path(stroke_mm=90.0, step_height_mm=40.0)
    w.run_to(w.n_steps)
    a = w.arrays()
    c, fw, st = a["contact"], a["feet_world"], a["stance"]
    # no stance foot moves on the ground: each leg finished its step on the old path
    held = c[1:] & c[:-1]
    assert 1e3 * np.linalg.norm(np.diff(fw[:, :, :2], axis=0), axis=2)[held].max() < 0.5
    # each leg's table changed once, in the step where it lifted off (planned support ends)
    for i in range(4):
        lift = np.flatnonzero(st[k1 - 1:-1, i] & ~st[k1:, i])[0] + k1
        z = fw[:, i, 2]
        assert z[k1:lift].max() < 0.0305 + 1e-3   # the old step height until then
    assert fw[~c][:, 2].max() == pytest.approx(0.040, abs=1e-3)
    x = a["body_pose"][:, 0]
    span = int(4.0 * cfg.control_hz)
    before = (x[k1] - x[k1 - span]) / 4.0
    after = (x[-1] - x[-1 - span]) / 4.0
    assert after / before == pytest.approx(90.0 / 60.0, rel=0.02)
    # the old path's tables are dropped once no leg uses them
    w.set_foot_path(turn_rate=0.0)   # unchanged: nothing happens
    w.set_foot_path(stroke_mm=80.0)
    assert set(w.params.spatial.table_path.tolist()) <= {1, 2}


def test_run_time_changes_are_the_walks_set_points_and_leave_its_build_as_built():
    import dataclasses

    from cpgait.pipeline.build import build
    from cpgait.pipeline.config import resolve
    from cpgait.pipeline.walk import Walk
    from cpgait.stability.loop import LoopParams
    cfg = resolve(WalkConfig(robot="quadruped", pcrg="cc", pi_ki=0.2, feedforward=0.5, df_rate_mm_s=40.0,
                             duration_s=2.0))
    b = build(cfg)
    params, source, schedule = b.params, b.source, b.schedule
    w = Walk(b)
    w.start()
    w.run_to(20)
    w.set_frequency(0.6)
    w.set_foot_path(stroke_mm=50.0)
    w.change_gait(beta=0.8)
    w.set_df((4.0, -2.0))
    w.set_joint_offsets(np.full((4, 3), 0.01))
    p = w.setpoints
    assert (p.frequency_hz, p.stroke_mm, p.beta) == (0.6, 50.0, 0.8) and p.df_mm == pytest.approx((4.0, -2.0))
    assert np.all(p.q_offset_rad == 0.01) and not p.q_offset_rad.flags.writeable
    assert w.source is not source and w.params.preview_hz == 0.6
    # the build is as it was built: its configuration, stages and tuples (only its state steps on)
    assert b.cfg == cfg and b.params is params and b.source is source and b.schedule is schedule
    with pytest.raises(dataclasses.FrozenInstanceError):
        b.cfg = cfg
    # set_df makes the loop as the build makes it, every term of the configuration included
    moved = build(cfg.replace(df_mm=(4.0, -2.0))).params.loop
    for name in LoopParams._fields:
        want = np.array([4e-3, -2e-3]) if name == "df_shift" else getattr(moved, name)
        np.testing.assert_allclose(getattr(w.params.loop, name), want, rtol=0, atol=1e-15, err_msg=name)


def test_foot_path_change_out_of_reach_is_refused_and_changes_nothing():
    from cpgait.errors import CpgaitError
    from cpgait.pipeline.build import build
    from cpgait.pipeline.config import resolve
    from cpgait.pipeline.walk import Walk
    w = Walk(build(resolve(WalkConfig(robot="quadruped", duration_s=2.0))))
    w.start()
    with pytest.raises(CpgaitError, match="stroke"):
        w.set_foot_path(stroke_mm=400.0)
    assert w.setpoints.stroke_mm == 60.0 and w.built.spatial.path_id == 0


@pytest.mark.parametrize("shape", ["triangle", "rectangle", "rounded", "bezier"])
def test_parametric_kernel_matches_the_exact_numpy_pipeline(shape):
    robot = get_robot("hexapod")
    path = FootPath(shape, 0.06, 0.03)
    sp = ParametricSpatial(robot, path, turn_rate=0.3)
    beta = 0.7
    tab = sp.table_index(beta)
    rng = np.random.default_rng(0)
    c = rng.uniform(0, 1, (200, robot.n_legs))
    df = rng.uniform(-0.01, 0.01, (200, 2))
    out = sp.solve(c, np.full(c.shape, tab), df)
    exact = foot_targets_body(path, c, robot.neutral_feet_body(), df, 0.3, beta)
    assert np.abs(out.feet_body - exact).max() < 2e-6  # table interpolation
    np.testing.assert_allclose(out.q, kinematics.q_from_foot_body(robot, out.feet_body), atol=1e-9)
    assert not out.clamped.any()


def test_unreachable_targets_are_clamped_and_counted():
    robot = get_robot("quadruped")
    sp = ParametricSpatial(robot, FootPath("bezier", 0.06, 0.03))
    tab = sp.table_index(0.75)
    c = np.full((1, 4), 0.25)
    out = sp.solve(c, np.full(c.shape, tab), np.array([[0.0, 0.2]]))  # 200 mm sideways: out of reach
    assert out.clamped.any()
    assert np.all(kinematics.workspace_miss_body(robot, out.feet_body) < 1e-9)


# --- command line ------------------------------------------------------------------------------

def test_walk_writes_the_output_contract(tmp_path):
    from cpgait.io import read_csv
    import json
    out = tmp_path / "w"
    assert main(["walk", "--robot", "hexapod", "--gait", "tripod", "--duration", "4", "--quiet", "--out", str(out)]) == 0
    cols = read_csv(out / "trace.csv")
    for leg in ("LF", "RF", "LM", "RM", "LH", "RH"):
        for name in (f"phase_{leg}", f"cphase_{leg}", f"stance_{leg}", f"q_{leg}_coxa", f"q_{leg}_femur",
                     f"q_{leg}_tibia", f"foot_{leg}_x", f"foot_{leg}_y", f"foot_{leg}_z"):
            assert name in cols
    for name in ("t", "cog_x", "cog_y", "ssm_m", "body_x", "body_yaw", "df_x", "df_y"):
        assert name in cols
    m = json.loads((out / "metrics.json").read_text())
    for key in ("ssm_mean_mm", "ssm_min_mm", "speed_mps", "distance_m", "duration_s", "fell", "robot", "gait",
                "beta", "backend", "config", "ik_clamped_steps"):
        assert key in m
    assert m["config"]["robot"]["robot"] == "hexapod" and m["ik_clamped_steps"] == 0
    assert m["config"]["gait"]["beta"] == 0.5   # resolved: the tripod's default
    for fig in ("gait.png", "feet.png", "ssm.png"):
        assert (out / fig).stat().st_size > 5000


@pytest.mark.parametrize("argv,needle", [
    (["--robot", "nope"], "unknown robot"),
    (["--gait", "nope"], "unknown gait"),
    (["--shape", "circle"], "unknown shape"),
    (["--stroke-mm", "250"], "outside the workspace by"),
    (["--step-height-mm", "0"], "--step-height-mm"),
    (["--step-height-mm", "-5"], "--step-height-mm"),
    (["--beta", "nan"], "not finite"),
    (["--df-mm", "0,inf"], "not finite"),
    (["--df-mm", "3"], "X,Y"),
    (["--robot", "hexapod", "--gait", "trot"], "4 legs"),
    (["--gait", "crawl", "--beta", "0.6"], "range"),
    (["--terrain", "slope", "--slope-rad", "0.02"], "--backend mujoco"),
    (["--backend", "mujoco", "--payload", "heavy"], "KG@X_MM,Y_MM"),
    (["--backend", "mujoco", "--payload=-1@0,0"], "payload"),
    (["--backend", "mujoco", "--roughness-mm", "5"], "--terrain uneven"),
    (["--video"], "--backend mujoco"),
    (["--backend", "mujoco", "--video", "x.avi"], ".mp4"),
    (["--backend", "mujoco", "--control-hz", "300"], "multiple"),
])
def test_walk_bad_input(tmp_path, capsys, argv, needle):
    out = tmp_path / "never"
    assert main(["walk", *argv, "--duration", "2", "--quiet", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and "\n" not in err and "Traceback" not in err
    assert not out.exists()


def test_walk_stroke_error_names_the_leg(tmp_path, capsys):
    assert main(["walk", "--stroke-mm", "250", "--duration", "2", "--quiet", "--out", str(tmp_path / "x")]) == 2
    assert "leg " in capsys.readouterr().err


def test_malformed_robot_toml(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\nn_legs = 5\n')
    assert main(["walk", "--robot", str(bad), "--duration", "2", "--quiet", "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert "bad.toml" in err and "\n" not in err.strip()


def test_octopod_walks_from_its_toml(tmp_path):
    from cpgait.robots import example_robot_path
    m = walk(robot=str(example_robot_path("octopod")), gait="wave", beta=0.75).metrics
    assert m["ssm_min_mm"] > 0 and m["speed_mps"] > 0


# --- the stability loop (PCRG + PI on DF) on the quasi-static walker ----------------------------

@pytest.mark.parametrize("robot,beta", [("quadruped", 0.75), ("quadruped", 0.85), ("hexapod", 0.5), ("hexapod", 0.8)])
def test_every_pcrg_raises_the_mean_margin(robot, beta):
    none = walk(robot=robot, beta=beta, duration_s=12.0).metrics["ssm_mean_mm"]
    for kind in ("bfp", "ac", "cc"):
        r = walk(robot=robot, beta=beta, duration_s=12.0, pcrg=kind)
        assert r.metrics["ssm_mean_mm"] > none + 1.0, kind
        df = r.arrays["df"]
        assert np.abs(df).max() <= 0.030 + 1e-12  # the PI output limit holds


def test_loop_columns_and_cli_flags(tmp_path):
    from cpgait.io import read_csv
    out = tmp_path / "loop"
    assert main(["walk", "--pcrg", "bfp", "--pi-gains", "0.5,3", "--duration", "4", "--quiet", "--out", str(out)]) == 0
    cols = read_csv(out / "trace.csv")
    for name in ("pcrg_x", "pcrg_y", "df_x", "df_y"):
        assert name in cols
    assert np.abs(cols["df_x"]).max() > 1e-4  # the loop moved DF


@pytest.mark.parametrize("argv,needle", [(["--pcrg", "xyz"], "--pcrg 'xyz': unknown pcrg; known: "),
                                         (["--pi-gains", "-1,2"], "--pi-gains KP -1: out of range; must be >= 0"),
                                         (["--pi-gains", "1,nan"], "not finite"), (["--pi-gains", "1"], "X,Y")])
def test_loop_bad_input(tmp_path, capsys, argv, needle):
    rc = main(["walk", *argv, "--duration", "2", "--quiet", "--out", str(tmp_path / "n")])
    assert rc == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and "\n" not in err
    assert not (tmp_path / "n").exists()


def test_negative_values_after_an_option_are_values(tmp_path):
    from cpgait.cli import join_negative_values
    assert join_negative_values(["walk", "--df-mm", "-10,5", "--payload", "0.3@-40,-30", "--slope-rad", "-0.02",
                                 "--pi-gains", "-.5,1", "--quiet", "--out", "-x"]) == [
        "walk", "--df-mm=-10,5", "--payload", "0.3@-40,-30", "--slope-rad=-0.02", "--pi-gains=-.5,1", "--quiet",
        "--out", "-x"]
    out = tmp_path / "neg"
    assert main(["walk", "--df-mm", "-10,5", "--duration", "2", "--quiet", "--out", str(out)]) == 0
    assert json.loads((out / "metrics.json").read_text())["config"]["spatial"]["df_mm"] == [-10.0, 5.0]


@pytest.mark.parametrize("temporal", ["uv", "ramp", "ctrnn"])
def test_model1_references_drive_the_parametric_walker(temporal):
    m = walk(robot="quadruped", gait="crawl", beta=0.75, temporal=temporal, duration_s=6.0).metrics
    assert m["speed_mps"] == pytest.approx(m["expected_speed_mps"], rel=0.01)
