"""``cpgait view`` and the video of imported robots (issue 24): the drawn links are the robot's own
FK for every leg topology, and a model without visual geoms is drawn by its collision geoms.

Test models (``tests/models/``): ``bug6.urdf`` (imports as yaw-pitch-pitch legs, the tibia straight
down at 0: joint offsets), ``dog12.xml`` (roll-pitch-pitch), ``tilt6.xml`` (generic: tilted coxa
axes, FK by the leg's own chain). Checked: the link points against cpgait's FK (the foot), the leg
lengths and MuJoCo's joint anchors and foot sites (the joints), the trace of a walk, and the drawn
geoms and a rendered frame of a model whose geoms are all collision geoms in a hidden group.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from cpgait import kinematics
from cpgait.cli import main
from cpgait.pipeline.config import WalkConfig
from cpgait.pipeline.walk import run_walk
from cpgait.robots import get_robot, load_robot_toml
from cpgait.viewer.frame import link_points_body, quat_wxyz_rpy, step_view, to_world

MODELS = Path(__file__).resolve().parent / "models"
IMPORTED = {"bug6": "bug6.urdf", "dog12": "dog12.xml", "tilt6": "tilt6.xml"}
TOPOLOGY = {"bug6": "yaw-pitch-pitch", "dog12": "roll-pitch-pitch", "tilt6": "generic"}


def _import(path: Path, out: Path):
    assert main(["robots", "--import", str(path), "--out", str(out), "--no-check-walk"]) == 0
    return load_robot_toml(out)


@pytest.fixture(scope="module")
def imported(tmp_path_factory):
    """The test models imported: name -> (RobotSpec, its TOML path)."""
    pytest.importorskip("mujoco")
    d = tmp_path_factory.mktemp("imported")
    return {name: (_import(MODELS / f, d / f"{name}.toml"), d / f"{name}.toml") for name, f in IMPORTED.items()}


def _robot(imported, name):
    return get_robot(name) if name not in IMPORTED else imported[name][0]


def _random_q(robot, rng, n):
    """``(n, N, 3)`` [rad] joint angles inside the limits, the neutral stance first."""
    lo, hi = np.array(robot.leg.lower_rad), np.array(robot.leg.upper_rad)
    q = rng.uniform(lo, hi, size=(n, robot.n_legs, 3))
    q[0] = robot.neutral_q()
    return q


# ---- the link points are the robot's FK --------------------------------------------------------------

@pytest.mark.parametrize("name", [*IMPORTED, "hexapod"])
def test_link_points_are_the_legs_chain_ending_at_the_fk_foot(imported, name):
    robot = _robot(imported, name)
    if name in TOPOLOGY:
        assert robot.leg.topology == TOPOLOGY[name]
    leg = robot.leg
    for q in _random_q(robot, np.random.default_rng(24), 20):
        p = link_points_body(robot, q)
        assert p.shape == (robot.n_legs, 4, 3)
        assert np.abs(p[:, 3] - kinematics.foot_body_from_q(robot, q)).max() < 1e-12   # the FK foot
        assert np.allclose(p[:, 0], robot.mount_xyz_m, atol=1e-12)                      # the mounts
        # coxa, femur, tibia links of the leg's lengths (a generic leg's: its chain's link norms)
        seg = np.linalg.norm(np.diff(p, axis=1), axis=2)
        assert np.allclose(seg, [leg.coxa_m, leg.femur_m, leg.tibia_m], atol=1e-9)


@pytest.mark.parametrize("name", [*IMPORTED, "hexapod"])
def test_neutral_stance_feet_stand_below_the_body_and_the_knees(imported, name):
    robot = _robot(imported, name)
    p = link_points_body(robot, robot.neutral_q())
    assert np.allclose(p[:, 3], robot.neutral_feet_body(), atol=1e-9)
    assert np.allclose(p[:, 3, 2], -robot.stance_height_m, atol=1e-9)
    assert (p[:, 3, 2] < -robot.body_thickness_m / 2).all()      # under the body, not at its height
    assert (p[:, 3, 2] < p[:, :3, 2].min(axis=1)).all()          # the lowest point of each leg


def test_link_points_are_mujocos_joints(imported):
    """Femur and tibia joints at MuJoCo's joint anchors, the foot at its foot site, the mount on its
    coxa axis, for every topology at random angles and a tilted, turned body."""
    mujoco = pytest.importorskip("mujoco")
    from cpgait.backends.mujoco.geometry import ModelGeometry
    rng = np.random.default_rng(7)
    pose = np.array([0.3, -0.1, 0.32, 0.1, -0.08, 0.7])
    for name in IMPORTED:
        robot = _robot(imported, name)
        g = ModelGeometry(robot)
        m, d = g.model, g.data
        joints = np.array([m.actuator_trnid[m.actuator(f"{leg}_{j}").id, 0] for leg in robot.leg_names
                           for j in ("coxa", "femur", "tibia")]).reshape(robot.n_legs, 3)
        sites = [m.site(f"{leg}_foot").id for leg in robot.leg_names]
        for q in _random_q(robot, rng, 10):
            g.pose(pose[:3], quat_wxyz_rpy(pose[3:]), q)
            p = to_world(link_points_body(robot, q), pose)
            assert np.abs(p[:, 1:3] - d.xanchor[joints[:, 1:]]).max() < 1e-9, name
            assert np.abs(p[:, 3] - d.site_xpos[sites]).max() < 1e-9, name
            off = p[:, 0] - d.xanchor[joints[:, 0]]
            assert np.abs(np.cross(off, d.xaxis[joints[:, 0]])).max() < 1e-9, name


@pytest.mark.parametrize("name", ["bug6", "tilt6"])
def test_step_view_of_a_walk_draws_the_traces_feet(imported, name):
    robot, path = imported[name]
    r = run_walk(WalkConfig(robot=str(path), duration_s=1.0))
    a = r.arrays
    feet = np.array([link_points_body(robot, q)[:, 3] for q in a["q"]])
    assert np.abs(feet - a["feet_body"]).max() < 1e-8      # FK of the recorded angles = the planned feet
    assert (feet[..., 2] < -robot.body_thickness_m / 2).all()
    for k in (0, len(a["t"]) // 2, len(a["t"]) - 1):
        v = step_view(robot, a, k, 10)
        assert np.abs(v.links[:, 3] - a["feet_world"][k]).max() < 1e-8


# ---- a model of collision geoms only ----------------------------------------------------------------

def _dog12_variant(tmp_path, visual: bool) -> Path:
    """dog12 with every geom in group 3 (hidden by MuJoCo's default drawing); ``visual``: plus one
    visual box on the torso (no contacts, no mass, group 2)."""
    text = (MODELS / "dog12.xml").read_text().replace("<geom ", '<geom group="3" ')
    if visual:
        text = text.replace('<freejoint name="root"/>', '<freejoint name="root"/><geom name="torso_visual" type="box" '
                            'size="0.25 0.11 0.05" contype="0" conaffinity="0" group="2" density="0"/>')
    path = tmp_path / f"dog12_{'visual' if visual else 'hidden'}.xml"
    path.write_text(text)
    return path


def test_a_model_of_hidden_collision_geoms_is_drawn_by_them(imported, tmp_path):
    from cpgait.backends.mujoco.geometry import VISIBLE_GROUPS, ModelGeometry
    hidden = ModelGeometry(_import(_dog12_variant(tmp_path, False), tmp_path / "hidden.toml"))
    shown = ModelGeometry(imported["dog12"][0])            # the same geoms in group 0
    assert len(hidden.geoms) == len(shown.geoms) == 17     # torso, 3 links and a toe per leg: not the toes only
    assert [g.shape for g in hidden.geoms] == [g.shape for g in shown.geoms]
    assert set(hidden.model.geom_group[hidden.geom_ids]) <= set(VISIBLE_GROUPS)
    q = shown.robot.neutral_q()
    pose = (np.array([0.0, 0.0, 0.3]), np.array([1.0, 0.0, 0.0, 0.0]))
    assert np.allclose(hidden.pose(*pose, q)[0], shown.pose(*pose, q)[0])


def test_a_model_with_visual_geoms_keeps_its_collision_geoms_hidden(tmp_path):
    pytest.importorskip("mujoco")
    from cpgait.backends.mujoco.geometry import ModelGeometry
    g = ModelGeometry(_import(_dog12_variant(tmp_path, True), tmp_path / "visual.toml"))
    names = sorted(x.name for x in g.geoms)
    assert names == sorted(["torso_visual", "lf_toe", "rf_toe", "lh_toe", "rh_toe"])   # the visual, the feet
    robot_geoms = [k for k in range(g.model.ngeom) if g.model.geom_contype[k] and k not in g.geom_ids]
    assert len(robot_geoms) == 13 and set(g.model.geom_group[robot_geoms]) == {3}
    builtin = ModelGeometry(get_robot("quadruped"))          # a built-in: its collision geoms stay hidden
    assert all(x.name.endswith("_visual") or x.foot >= 0 for x in builtin.geoms)


def test_video_frame_of_hidden_collision_geoms_is_the_shown_models(imported, tmp_path):
    mujoco = pytest.importorskip("mujoco")
    from cpgait.backends.mujoco.geometry import robot_model
    from cpgait.backends.mujoco.video import FrameRenderer
    from cpgait.errors import CpgaitError
    frames = []
    for robot in (imported["dog12"][0], _import(_dog12_variant(tmp_path, False), tmp_path / "hidden.toml")):
        rm = robot_model(robot)
        d = mujoco.MjData(rm.model)
        mujoco.mj_resetDataKeyframe(rm.model, d, rm.model.key(rm.home).id)
        mujoco.mj_forward(rm.model, d)
        try:
            r = FrameRenderer(rm.model, size=(320, 240))
        except CpgaitError as exc:   # no OpenGL on this machine: the message says what to install
            pytest.skip(str(exc))
        try:
            frames.append(r.frame(d).astype(float))
        finally:
            r.close()
    assert np.abs(frames[0] - frames[1]).mean() < 0.5        # the same picture: the robot, not its toes
    assert np.ptp(frames[1]) > 50
