"""URDF export of cpgait's robots (issue 16): MuJoCo compiles the file back, its link poses match
cpgait's FK for random joint angles, its masses and limits are the spec's."""

from __future__ import annotations

import numpy as np
import pytest

from cpgait import kinematics
from cpgait.legs import JOINTS
from cpgait.robots import get_robot
from cpgait.robots.urdf import build_urdf

mujoco = pytest.importorskip("mujoco")


def _load(robot, tmp_path):
    path = tmp_path / f"{robot.name}.urdf"
    path.write_text(build_urdf(robot))
    return mujoco.MjModel.from_xml_path(str(path))


def _link_origins_body(robot, q):
    """Independent FK: the origins of the coxa, femur, tibia and foot links ``(N, 4, 3)`` [m, body]."""
    xyz, yaw = robot.mounts()
    l1, l2, l3 = robot.leg.coxa_m, robot.leg.femur_m, robot.leg.tibia_m
    out = np.zeros((robot.n_legs, 4, 3))
    for i in range(robot.n_legs):
        q1, q2, q3 = q[i]
        a = yaw[i] + q1
        horiz = np.array([np.cos(a), np.sin(a), 0.0])
        up = np.array([0.0, 0.0, 1.0])
        out[i, 0] = xyz[i]
        out[i, 1] = out[i, 0] + l1 * horiz
        out[i, 2] = out[i, 1] + l2 * (np.cos(q2) * horiz + np.sin(q2) * up)
        out[i, 3] = out[i, 2] + l3 * (np.cos(q2 + q3) * horiz + np.sin(q2 + q3) * up)
    return out


@pytest.mark.parametrize("name", ["quadruped", "hexapod"])
def test_urdf_link_poses_match_fk(name, tmp_path):
    robot = get_robot(name)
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
