"""Robots imported from model files (issue 16): leg detection, ordering, the conversion to cpgait's
leg convention checked against MuJoCo's own kinematics, the closed-form IK of both topologies, the
built-ins exported to URDF and imported back, and the refusals of bad files.

Test models (``tests/models/``): ``dog12.xml``, a 12 kg mammal-like quadruped (roll-pitch-pitch
legs, knees back, hip and knee axes +y, a ``home`` keyframe, legs in the file out of cpgait's
order); ``bug6.urdf``, an insect-like hexapod (yaw-pitch-pitch, femur and tibia axes +y, the tibia
straight down at 0, no keyframe).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from cpgait import kinematics
from cpgait.cli import main
from cpgait.errors import CpgaitError
from cpgait.robots import LegSpec, get_robot, load_robot_toml
from cpgait.robots.urdf import build_urdf

import cpgait.backends.mujoco  # noqa: E402,F401  (picks the offscreen GL before mujoco loads)
mujoco = pytest.importorskip("mujoco")
from cpgait.backends.mujoco.model_file import compile_spec, load_spec  # noqa: E402
from mujoco_feet import home_feet_body  # noqa: E402

MODELS = Path(__file__).resolve().parent / "models"


def _import(tmp_path, model, *flags, name="robot"):
    out = tmp_path / f"{name}.toml"
    assert main(["robots", "--import", str(model), "--out", str(out), "--no-check-walk", *flags]) == 0
    return load_robot_toml(out)


def _mujoco_feet_body(spec, model, rng, n=30):
    """Random model joint angles (within the legs' cpgait ranges), MuJoCo's feet in the base frame
    ``(n, N, 3)`` [m] and the cpgait angles ``(n, N, 3)`` [rad] of the same poses."""
    m = compile_spec(load_spec(model), model)
    d = mujoco.MjData(m)
    lo, hi = np.array(spec.leg.lower_rad), np.array(spec.leg.upper_rad)
    base = m.body(spec.model.base).id
    feet, qs = [], []
    for _ in range(n):
        q = rng.uniform(lo, hi, size=(spec.n_legs, 3))
        for i, leg in enumerate(spec.model.legs):
            for j, joint in enumerate(leg.joints):
                d.qpos[m.jnt_qposadr[m.joint(joint).id]] = (q[i, j] - leg.offset_rad[j]) / leg.sign[j]
        mujoco.mj_kinematics(m, d)
        rot, pos = d.xmat[base].reshape(3, 3), d.xpos[base]
        row = []
        for leg in spec.model.legs:
            sid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, leg.foot)
            p = d.site_xpos[sid] if sid >= 0 else d.xpos[m.body(leg.foot).id]
            row.append(rot.T @ (p - pos))
        feet.append(row)
        qs.append(q)
    return np.array(feet), np.array(qs)


@pytest.mark.parametrize("model", ["dog12.xml", "bug6.urdf"])
def test_imported_fk_matches_mujoco_and_ik_round_trips(model, tmp_path):
    spec = _import(tmp_path, MODELS / model)
    feet, q = _mujoco_feet_body(spec, MODELS / model, np.random.default_rng(16))
    np.testing.assert_allclose(kinematics.foot_body_from_q(spec, q), feet, atol=1e-9)
    knee_side = q[..., 2] < 0 if spec.leg.knee == "up" else q[..., 2] > 0
    q_back, clamped = kinematics.q_from_foot_body(spec, feet, clamp=True)
    ok = knee_side & ~clamped
    assert ok.mean() > 0.5
    np.testing.assert_allclose(q_back[ok], q[ok], atol=1e-8)


def test_dog12_legs_ordered_converted_and_standing_as_its_home_keyframe(tmp_path, capsys):
    spec = _import(tmp_path, MODELS / "dog12.xml")
    capsys.readouterr()
    assert main(["robots", "--show", str(tmp_path / "robot.toml")]) == 0
    shown = capsys.readouterr().out
    assert "LF    lf_abduct, lf_hip, lf_knee : lf_foot    +1 q +0.0, -1 q +0.0, -1 q +0.0" in shown
    assert spec.leg.topology == "roll-pitch-pitch" and spec.leg.knee == "down"   # knees back
    assert [leg.joints[0] for leg in spec.model.legs] == ["lf_abduct", "rf_abduct", "lh_abduct", "rh_abduct"]
    assert [leg.foot for leg in spec.model.legs] == ["lf_foot", "rf_foot", "lh_foot", "rh_foot"]
    assert spec.model.legs[0].sign == (1, -1, -1)                 # hip and knee turn about +y in the file
    assert (spec.leg.coxa_m, spec.leg.femur_m, spec.leg.tibia_m) == pytest.approx((0.04, 0.2, 0.2))
    assert spec.total_mass_kg == pytest.approx(12.0)
    assert spec.stance_height_m == pytest.approx(0.30, abs=1e-6) and spec.foot_reach_m == pytest.approx(0.0, abs=1e-6)
    assert spec.model.foot_radius_m == pytest.approx(0.02)
    # the neutral stance is the home keyframe: feet under the hips, 0.30 m below the base
    feet = home_feet_body(MODELS / "dog12.xml", "torso", [f"{k}_foot" for k in ("lf", "rf", "lh", "rh")])
    np.testing.assert_allclose(spec.neutral_feet_body(), feet, atol=1e-6)


def test_roll_pitch_pitch_closed_form_ik_both_knees():
    rng = np.random.default_rng(3)
    for knee, lo3, hi3 in (("down", 0.2, 2.8), ("up", -2.8, -0.2)):
        leg = LegSpec(coxa_m=0.04, femur_m=0.2, tibia_m=0.18, lower_rad=(-0.6, -1.5, lo3), upper_rad=(0.6, 1.5, hi3),
                      knee=knee, topology="roll-pitch-pitch")
        q = rng.uniform(leg.lower_rad, leg.upper_rad, size=(500, 3))
        q = q[0.04 + 0.2 * np.cos(q[:, 1]) + 0.18 * np.cos(q[:, 1] + q[:, 2]) > 0]   # the foot below the hip
        p = kinematics.fk_hip(leg, q)
        q_back, clamped = kinematics.ik_hip(leg, p, clamp=True)
        assert not clamped.any()
        np.testing.assert_allclose(q_back, q, atol=1e-9)


def test_bug6_urdf_signs_offsets_and_solved_stance(tmp_path):
    spec = _import(tmp_path, MODELS / "bug6.urdf")
    assert spec.leg.topology == "yaw-pitch-pitch" and spec.leg.knee == "up" and spec.n_legs == 6
    assert [leg.joints[0] for leg in spec.model.legs] == ["l1_yaw", "r1_yaw", "l2_yaw", "r2_yaw", "l3_yaw", "r3_yaw"]
    assert spec.model.legs[0].foot == "l1_tip"
    np.testing.assert_allclose(spec.model.legs[0].offset_rad, (0.0, 0.0, -math.pi / 2), atol=1e-9)
    assert spec.model.legs[0].sign == (1, -1, -1)
    np.testing.assert_allclose(np.degrees(spec.mount_yaw_rad), (45, -45, 90, -90, 135, -135), atol=1e-6)
    # no keyframe: the stance solved from the leg (0.8 tibia high, coxa + femur out), or from the flags
    assert (spec.stance_height_m, spec.foot_reach_m) == pytest.approx((0.8 * 0.12, 0.04 + 0.08))
    spec2 = _import(tmp_path, MODELS / "bug6.urdf", "--stance-height-mm", "80", "--foot-reach-mm", "110", name="b2")
    assert (spec2.stance_height_m, spec2.foot_reach_m) == pytest.approx((0.08, 0.11))


@pytest.mark.parametrize("name", ["quadruped", "hexapod"])
def test_builtins_exported_to_urdf_import_back_and_walk_alike(name, tmp_path):
    robot = get_robot(name)
    urdf = tmp_path / f"{name}.urdf"
    urdf.write_text(build_urdf(robot))
    back = _import(tmp_path, urdf, "--stance-height-mm", "90", "--foot-reach-mm", "120", name=name)
    for field in ("n_legs", "body_length_m", "body_width_m", "body_thickness_m", "stance_height_m",
                  "foot_reach_m", "body_mass_kg", "coxa_mass_kg", "femur_mass_kg", "tibia_mass_kg"):
        assert getattr(back, field) == pytest.approx(getattr(robot, field), abs=1e-9), field
    np.testing.assert_allclose(back.mount_xyz_m, robot.mount_xyz_m, atol=1e-9)
    np.testing.assert_allclose(back.mount_yaw_rad, robot.mount_yaw_rad, atol=1e-9)
    for f in ("coxa_m", "femur_m", "tibia_m", "lower_rad", "upper_rad"):
        np.testing.assert_allclose(getattr(back.leg, f), getattr(robot.leg, f), atol=1e-9)
    assert back.leg.knee == robot.leg.knee
    metrics = []
    for r in (name, str(tmp_path / f"{name}.toml")):
        out = tmp_path / f"walk_{len(metrics)}"
        assert main(["walk", "--robot", r, "--duration", "1", "--out", str(out), "--quiet"]) == 0
        metrics.append(json.loads((out / "metrics.json").read_text()))
    for key in ("ssm_mean_mm", "ssm_min_mm", "speed_mps", "distance_m", "ik_clamped_steps"):
        assert metrics[1][key] == pytest.approx(metrics[0][key], rel=1e-6, abs=1e-9), key


def _write(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text)
    return p


_TWO_JOINT_LEGS = """<mujoco><worldbody><body name="b"><freejoint/><geom type="box" size=".1 .05 .02"/>
""" + "".join(f"""<body pos="{x} {y} 0"><joint name="{n}1" axis="0 0 1"/><geom size=".01"/>
<body pos=".05 0 0"><joint name="{n}2" axis="0 1 0"/><geom size=".01" pos=".05 0 0"/></body></body>
""" for n, x, y in (("a", .1, .05), ("b", .1, -.05), ("c", -.1, .05), ("d", -.1, -.05))) + "</body></worldbody></mujoco>"


@pytest.mark.parametrize("case, pattern", [
    ("text", r"MuJoCo cannot read it as MJCF or URDF"),
    ("nolegs", r"no legs found: no chain of 3 hinge joints below base body 'b'"),
    ("twojoints", r"\(a1, a2\): 2 hinge joints, a leg needs 3; .*--legs LF=j1,j2,j3:foot"),
    ("mesh", r"collision mesh 'nowhere\.stl' \(a geom of body 'a'\) is absent"),
    ("zeromass", r"MuJoCo cannot compile it: mass and inertia of moving bodies must be larger than mjMINVAL"),
    ("missing", r"model file '.*absent\.xml' does not exist"),
])
def test_bad_model_files_are_refused_in_one_line_and_nothing_written(case, pattern, tmp_path, capsys):
    files = {
        "text": ("notes.xml", "this is not a model\n"),
        "nolegs": ("b.xml", '<mujoco><worldbody><body name="b"><freejoint/><geom size=".1"/></body></worldbody></mujoco>'),
        "twojoints": ("two.xml", _TWO_JOINT_LEGS),
        "mesh": ("m.urdf", '<robot name="m"><link name="a"><collision><geometry><mesh filename="nowhere.stl"/>'
                           '</geometry></collision></link></robot>'),
        "zeromass": ("z.urdf", '<robot name="z"><link name="a"><inertial><mass value="1"/><inertia ixx="1" ixy="0" '
                               'ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link><link name="b"><inertial>'
                               '<mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>'
                               '</inertial></link><joint name="j" type="revolute"><parent link="a"/><child link="b"/>'
                               '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>'),
        "missing": None,
    }
    model = tmp_path / "absent.xml" if files[case] is None else _write(tmp_path, *files[case])
    out = tmp_path / "out" / "r.toml"
    assert main(["robots", "--import", str(model), "--out", str(out), "--no-check-walk"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("cpgait robots: error: "), err
    import re
    assert re.search(pattern, err), err
    assert not out.exists() and not out.parent.exists()


def test_explicit_legs_flag_and_its_errors(tmp_path, capsys):
    model = MODELS / "dog12.xml"
    legs = ",".join(f"{k.upper()}={k}_abduct,{k}_hip,{k}_knee:{k}_toe" for k in ("lf", "rf", "lh", "rh"))
    spec = _import(tmp_path, model, "--legs", legs)
    assert [leg.foot for leg in spec.model.legs] == ["lf_toe", "rf_toe", "lh_toe", "rh_toe"]   # geoms as feet
    for bad, pattern in (("LF=lf_abduct,lf_hip:lf_foot", "names 2 joints"),
                         ("LF=lf_hip,lf_knee,lf_abduct:lf_foot", r"the joints from the base to 'lf_abduct' are \(lf_abduct\)"),
                         ("LF=lf_abduct,lf_hip,lf_knee:nothing", "foot 'nothing': no site, body or geom"),
                         ("LF=lf_abduct,lf_hip,lf_knee:lf_foot,RF=rf_abduct,rf_hip,rf_knee:rf_foot", "2 legs (LF, RF); an even number >= 4")):
        out = tmp_path / "bad.toml"
        assert main(["robots", "--import", str(model), "--out", str(out), "--no-check-walk", "--legs", bad]) == 2
        err = capsys.readouterr().err
        assert pattern in err or __import__("re").search(pattern, err), (bad, err)
        assert not out.exists()
    assert main(["robots", "--base", "torso"]) == 2
    assert "--base is only allowed with --import FILE" in capsys.readouterr().err


def test_more_than_three_joints_per_leg_refused(tmp_path, capsys):
    text = (MODELS / "dog12.xml").read_text().replace(
        '<site name="lf_foot"', '<body name="lf_ankle" pos="0 0 -0.2"><joint name="lf_ankle" axis="0 1 0"/>'
        '<geom size="0.01" mass="0.01"/></body><site name="lf_foot"')
    model = _write(tmp_path, "dog5.xml", text)
    assert main(["robots", "--import", str(model), "--out", str(tmp_path / "r.toml"), "--no-check-walk"]) == 2
    err = capsys.readouterr().err
    assert "lf_hip (lf_abduct, lf_hip, lf_knee, lf_ankle): 4 hinge joints, more than three joints per leg are refused" in err
    assert not (tmp_path / "r.toml").exists()


def test_imported_robot_toml_round_trip(tmp_path):
    from cpgait.robots import robot_to_toml
    spec = _import(tmp_path, MODELS / "dog12.xml")
    again = tmp_path / "again.toml"
    again.write_text(robot_to_toml(spec))
    back = load_robot_toml(again)
    assert back == spec
    with pytest.raises(CpgaitError, match=r"\[model.leg\] sign = \[1.0, 2.0, 1.0\]"):
        again.write_text(robot_to_toml(spec).replace("sign = [1, -1, -1]", "sign = [1, 2, 1]", 1))
        load_robot_toml(again)


# ---- MuJoCo: the imported model's own scene ------------------------------------------------------

@pytest.mark.physics
@pytest.mark.parametrize("gait, flags, duration", [
    ("crawl", ["--frequency", "0.5"], "6"),
    pytest.param("trot", ["--frequency", "1", "--beta", "0.8"], "4", marks=pytest.mark.xfail(
        strict=True, reason="a known regression of issue 25's compliant servos (docs/gaits.md, servo gains): "
        "dog12's slow trot walked with the stiff servos (kp = tau / 3 deg) and falls with kp = (W/2)(L/2) / 4 deg")),
])
def test_dog12_walks_in_mujoco_as_planned(gait, flags, duration, tmp_path):
    """The 12 kg mammal-like quadruped in its own model (the file's geometry, masses, limits; servos
    replacing its torque motors): no fall, swing feet clear, support feet loaded, the body at its
    planned height, the speed within 15 % of stroke x frequency / beta."""
    _import(tmp_path, MODELS / "dog12.xml", name="dog")
    out = tmp_path / gait
    assert main(["walk", "--robot", str(tmp_path / "dog.toml"), "--backend", "mujoco", "--gait", gait,
                 "--stroke-mm", "100", "--duration", duration, *flags, "--out", str(out), "--quiet"]) == 0
    m = json.loads((out / "metrics.json").read_text())
    assert not m["fell"] and m["stop"] is None
    assert m["mass_kg"] == pytest.approx(12.0)
    assert m["swing_contact_fraction"] <= 0.02                       # swing feet in the air
    assert m["stance_unloaded_fraction"] - m["statics_unloaded_fraction"] <= 0.10   # support feet bear
    assert abs(m["body_height_error_mm"]) < 2.0
    assert m["speed_mps"] == pytest.approx(m["expected_speed_mps"], rel=0.15)
    assert m["expected_speed_mps"] == pytest.approx(0.1 * float(m["frequency_hz"]) / m["beta"])


@pytest.mark.physics
def test_a_robot_that_cannot_stand_is_refused_at_import(tmp_path, capsys):
    weak = _write(tmp_path, "weak.xml", (MODELS / "dog12.xml").read_text().replace('ctrlrange="-30 30"',
                                                                                    'ctrlrange="-0.3 0.3"'))
    out = tmp_path / "weak.toml"
    assert main(["robots", "--import", str(weak), "--out", str(out), "--no-check-walk"]) == 2
    err = capsys.readouterr().err
    assert "robot 'weak' cannot stand in MuJoCo:" in err and "2 s after it was set down" in err, err
    assert not out.exists()


def test_imported_robot_drives_the_ssc32_with_its_starting_calibration(tmp_path, capsys):
    from cpgait.backends.ssc32.calibration import load_calibration, save_calibration, starting_calibration
    spec = _import(tmp_path, MODELS / "dog12.xml", name="dog")
    toml = str(tmp_path / "dog.toml")
    assert main(["walk", "--robot", toml, "--backend", "ssc32", "--dry-run", str(tmp_path / "m.txt"),
                 "--duration", "1", "--out", str(tmp_path / "no")]) == 2
    assert "robot 'dog' has no shipped calibration" in capsys.readouterr().err
    cal = starting_calibration(spec)
    np.testing.assert_allclose(cal.neutral_rad, spec.neutral_q())
    assert cal.channels.ravel().tolist() == list(range(12))
    np.testing.assert_allclose(cal.to_angles(cal.min_us)[0], spec.leg.lower_rad, atol=2e-3)
    save_calibration(cal, tmp_path / "cal.toml")
    assert load_calibration(tmp_path / "cal.toml").joints == cal.joints
    out = tmp_path / "ssc"
    assert main(["walk", "--robot", toml, "--backend", "ssc32", "--calibration", str(tmp_path / "cal.toml"),
                 "--dry-run", str(tmp_path / "m.txt"), "--duration", "1", "--out", str(out), "--quiet"]) == 0
    m = json.loads((out / "metrics.json").read_text())
    assert m["backend"] == "ssc32" and m["robot"] == "dog"
    assert "\t#0P1500#1P" in (tmp_path / "m.txt").read_text()          # LF.coxa on channel 0 at its neutral


def test_imported_robot_in_the_env_a_sweep_and_an_optimisation(tmp_path):
    """Everywhere a built-in robot goes (issue 16): the Gymnasium environment, a sweep and
    ``cpgait optimize`` take the imported robot's TOML, and walk it (kinematic: its own geometry)."""
    gymnasium = pytest.importorskip("gymnasium")
    import cpgait.envs  # noqa: F401
    from cpgait.experiments.store import Store
    _import(tmp_path, MODELS / "dog12.xml", name="dog")
    toml = str(tmp_path / "dog.toml")
    env = gymnasium.make("cpgait/QuadrupedKinematic-v0", robot=toml, stroke_mm=100.0)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (8 * 4 + 12,)
    speeds = [env.step(np.zeros(7, dtype=np.float32))[4]["speed_mps"] for _ in range(40)]
    expected = 0.1 * env.unwrapped._cfg0.frequency_hz / float(env.unwrapped._cfg0.beta)
    assert np.mean(speeds[10:]) == pytest.approx(expected, rel=0.1)
    env.close()
    grid = tmp_path / "grid.toml"
    grid.write_text(f'[base]\nrobot = "{toml}"\nduration_s = 2.0\nfrequency_hz = 0.5\nbackend = "kinematic"\n'
                    '[grid]\nstroke_mm = [60.0, 100.0]\n')
    assert main(["sweep", str(grid), "--out", str(tmp_path / "sweep"), "--workers", "1", "--quiet"]) == 0
    with Store.read(tmp_path / "sweep") as s:
        rows = {r["config"]["stroke_mm"]: r["metrics"] for r in s.rows()}
    assert all(m["speed_mps"] == pytest.approx(m["expected_speed_mps"], rel=0.1) for m in rows.values())
    assert rows[100.0]["speed_mps"] > 1.5 * rows[60.0]["speed_mps"]
    space = tmp_path / "space.toml"
    space.write_text(f'[base]\nrobot = "{toml}"\nbackend = "kinematic"\nduration_s = 2.0\n'
                     '[space]\nfrequency_hz = [0.3, 0.8]\nstroke_mm = [40.0, 100.0]\n'
                     '[objective]\nmaximize = "speed_mps"\n')
    out = tmp_path / "opt"
    assert main(["optimize", str(space), "--out", str(out), "--budget", "8", "--workers", "1", "--quiet"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["evaluations"] == 8 and summary["best"]["objective"] >= summary["start"]["objective"] > 0


@pytest.mark.physics
@pytest.mark.parametrize("ground", [["--terrain", "uneven", "--roughness-mm", "10"],
                                    ["--terrain", "slope", "--slope-rad", "0.05"],
                                    ["--payload", "1.5@20,0"]])
def test_imported_robot_walks_on_terrain_and_with_a_payload(ground, tmp_path):
    """An imported robot's scene takes the built-ins' ground (cpgait's height field or slope, the
    model's own floor removed) and payload box: the 12 kg dog crawls on each without falling,
    its feet clear in swing, at its planned speed."""
    _import(tmp_path, MODELS / "dog12.xml", name="dog")
    out = tmp_path / "walk"
    assert main(["walk", "--robot", str(tmp_path / "dog.toml"), "--backend", "mujoco", "--gait", "crawl",
                 "--stroke-mm", "100", "--frequency", "0.5", "--duration", "5", *ground, "--out", str(out),
                 "--quiet"]) == 0
    m = json.loads((out / "metrics.json").read_text())
    assert not m["fell"] and m["stop"] is None
    assert m["mass_kg"] == pytest.approx(13.5 if "--payload" in ground else 12.0)
    assert m["swing_contact_fraction"] <= 0.05
    assert m["speed_mps"] == pytest.approx(m["expected_speed_mps"], rel=0.2)
    if "slope" in ground:   # climbing: the body rises with the ground it walks up
        trace = np.genfromtxt(out / "trace.csv", delimiter=",", names=True)
        dz = trace["body_z"][-1] - trace["body_z"][0]
        dx = trace["body_x"][-1] - trace["body_x"][0]
        assert dz == pytest.approx(math.tan(0.05) * dx, abs=0.01)
