"""URDF export of cpgait's robots (issue 16): MuJoCo compiles the file back, its link poses match
cpgait's FK for random joint angles, its masses and limits are the spec's."""

from __future__ import annotations

import numpy as np
import pytest

from cpgait import kinematics
from cpgait.legs import JOINTS
from cpgait.robots import LegSpec, get_robot
from cpgait.robots.mjcf import build_mjcf
from cpgait.robots.urdf import build_urdf

import cpgait.backends.mujoco  # noqa: E402,F401  (picks the offscreen GL before mujoco loads)
mujoco = pytest.importorskip("mujoco")


def _load(robot, tmp_path):
    path = tmp_path / f"{robot.name}.urdf"
    path.write_text(build_urdf(robot))
    return mujoco.MjModel.from_xml_path(str(path))


def _link_origins_body(robot, q):
    """Independent FK: the origins of the coxa, femur, tibia and foot links ``(N, 4, 3)`` [m, body],
    built in each hip frame and turned by the spec's hip rotation."""
    xyz, rot = robot.hip_frames
    l1, l2, l3 = robot.leg.coxa_m, robot.leg.femur_m, robot.leg.tibia_m
    out = np.zeros((robot.n_legs, 4, 3))
    for i in range(robot.n_legs):
        q1, q2, q3 = q[i]
        out_dir = np.array([np.cos(q1), np.sin(q1), 0.0])
        up = np.array([0.0, 0.0, 1.0])
        hip = [np.zeros(3)]
        hip.append(hip[0] + l1 * out_dir)
        hip.append(hip[1] + l2 * (np.cos(q2) * out_dir + np.sin(q2) * up))
        hip.append(hip[2] + l3 * (np.cos(q2 + q3) * out_dir + np.sin(q2 + q3) * up))
        out[i] = np.array(hip) @ rot[i].T + xyz[i]
    return out


def mammal():
    """A roll-pitch-pitch quadruped (knees back), the built-in quadruped's other fields."""
    leg = LegSpec(coxa_m=0.04, femur_m=0.2, tibia_m=0.2, lower_rad=(-0.6, -1.6, 0.3), upper_rad=(0.6, 1.6, 2.7),
                  knee="down", topology="roll-pitch-pitch")
    return get_robot("quadruped").replace(
        name="mammal", leg=leg, mount_xyz_m=((0.2, 0.1, 0), (0.2, -0.1, 0), (-0.2, 0.1, 0), (-0.2, -0.1, 0)),
        mount_yaw_rad=(0.0,) * 4, stance_height_m=0.3, foot_reach_m=0.0, body_thickness_m=0.1)


def _robot(name):
    return mammal() if name == "mammal" else get_robot(name)


@pytest.mark.parametrize("name", ["quadruped", "hexapod", "mammal"])
def test_urdf_link_poses_match_fk(name, tmp_path):
    robot = _robot(name)
    m = _load(robot, tmp_path)
    d = mujoco.MjData(m)
    assert m.nq == 3 * robot.n_legs                     # the root is fixed: body frame = world frame
    rng = np.random.default_rng(16)
    lo, hi = np.array(robot.leg.lower_rad), np.array(robot.leg.upper_rad)
    links = ("coxa", "femur", "tibia", "foot")
    for _ in range(20):
        q = rng.uniform(lo, hi, size=(robot.n_legs, 3))
        for i, leg in enumerate(robot.leg_names):
            for j, joint in enumerate(JOINTS):
                d.qpos[m.jnt_qposadr[m.joint(f"{leg}_{joint}").id]] = q[i, j]
        mujoco.mj_kinematics(m, d)
        expected = _link_origins_body(robot, q)
        got = np.array([[d.xpos[m.body(f"{leg}_{link}").id] for link in links] for leg in robot.leg_names])
        np.testing.assert_allclose(got, expected, atol=1e-7)
        np.testing.assert_allclose(got[:, 3], kinematics.foot_body_from_q(robot, q), atol=1e-7)
        # the link frames turn with the joints: the tibia's x axis points at the foot
        for i, leg in enumerate(robot.leg_names):
            xmat = d.xmat[m.body(f"{leg}_tibia").id].reshape(3, 3)
            along = (expected[i, 3] - expected[i, 2]) / robot.leg.tibia_m
            np.testing.assert_allclose(xmat[:, 0], along, atol=1e-7)


def test_urdf_masses_limits_and_shapes(tmp_path):
    robot = get_robot("quadruped")
    m = _load(robot, tmp_path)
    assert m.body_subtreemass[m.body("body").id] == pytest.approx(robot.total_mass_kg, rel=1e-9)
    assert m.body_mass[m.body("LF_foot").id] == 0.0
    for j, joint in enumerate(JOINTS):
        jid = m.joint(f"RH_{joint}").id
        assert m.jnt_limited[jid]
        np.testing.assert_allclose(m.jnt_range[jid], (robot.leg.lower_rad[j], robot.leg.upper_rad[j]), atol=1e-8)
    foot_geoms = [g for g in range(m.ngeom) if m.geom_bodyid[g] == m.body("LF_foot").id]
    assert len(foot_geoms) == 1 and m.geom_type[foot_geoms[0]] == mujoco.mjtGeom.mjGEOM_SPHERE
    assert m.ngeom == 2 + robot.n_legs * 5     # body visual + collision; per leg 3 visual, tibia, foot


def test_model_command_writes_urdf_and_refuses_scene_flags(tmp_path, capsys):
    from cpgait.cli import main
    out = tmp_path / "hex.urdf"
    assert main(["model", "--robot", "hexapod", "--format", "urdf", "--out", str(out)]) == 0
    assert mujoco.MjModel.from_xml_path(str(out)).nq == 18
    assert main(["model", "--format", "urdf", "--out", str(tmp_path / "q.xml")]) == 2
    assert "must end in .urdf" in capsys.readouterr().err
    assert main(["model", "--format", "urdf", "--payload", "0.3@0,0", "--out", str(tmp_path / "q.urdf")]) == 2
    assert "--payload is not allowed with --format urdf" in capsys.readouterr().err
    assert not (tmp_path / "q.urdf").exists()


def test_mjcf_of_a_roll_pitch_pitch_robot_matches_fk():
    robot = mammal()
    m = mujoco.MjModel.from_xml_string(build_mjcf(robot))
    d = mujoco.MjData(m)
    q = np.random.default_rng(5).uniform(robot.leg.lower_rad, robot.leg.upper_rad, size=(robot.n_legs, 3))
    d.qpos[7:] = q.ravel()
    mujoco.mj_kinematics(m, d)
    base = m.body("body").id
    feet = np.array([d.xmat[base].reshape(3, 3).T @ (d.site_xpos[m.site(f"{k}_foot").id] - d.xpos[base])
                     for k in robot.leg_names])
    np.testing.assert_allclose(feet, kinematics.foot_body_from_q(robot, q), atol=1e-7)
