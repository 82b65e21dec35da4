"""Every walk as a ROS 2 bag (issue 27): ``cpgait walk --rosbag`` read back by two readers cpgait did
not write (rosbags' ``AnyReader``, the ``mcap`` library's ROS 2 decoder), checked against the walk's
own ``trace.csv``, and its URDF checked by MuJoCo and by ``yourdfpy``'s forward kinematics.
"""

from __future__ import annotations

import json
import math
import os
import signal
import threading
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rosbags")
from rosbags.highlevel import AnyReader   # noqa: E402
from rosbags.typesys import Stores, get_typestore   # noqa: E402

from cpgait.cli import main   # noqa: E402
from cpgait.io import read_csv   # noqa: E402
from cpgait.robots import get_robot   # noqa: E402

import cpgait.backends.mujoco  # noqa: E402,F401  (picks the offscreen GL before mujoco loads)
mujoco = pytest.importorskip("mujoco")

MODELS = Path(__file__).resolve().parent / "models"
LEG_JOINTS = ("coxa", "femur", "tibia")


def _walk(tmp_path: Path, name: str, *args) -> Path:
    out = tmp_path / name
    assert main(["walk", *args, "--out", str(out), "--quiet", "--rosbag"]) == 0
    return out


def _read(bag: Path) -> dict:
    """{topic: [(bag time [ns], message), ...]} read by rosbags' AnyReader."""
    out: dict = {}
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        for conn, t, raw in reader.messages():
            out.setdefault(conn.topic, []).append((t, reader.deserialize(raw, conn.msgtype)))
    return out


def _read_mcap(bag: Path) -> dict:
    """{topic: [decoded message, ...]} read by the mcap library's ROS 2 decoder."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    out: dict = {}
    (file,) = bag.glob("*.mcap")
    with open(file, "rb") as f:
        for _schema, channel, _message, decoded in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
            out.setdefault(channel.topic, []).append(decoded)
    return out


def _movable_joints(urdf: str) -> list[str]:
    return [j.get("name") for j in ET.fromstring(urdf).iter("joint") if j.get("type") in ("revolute", "continuous")]


def _mapping(robot):
    """cpgait's q columns -> the URDF's: (joint names, sign, offset) in leg order."""
    if robot.model is None:
        names = [f"{leg}_{j}" for leg in robot.leg_names for j in LEG_JOINTS]
        return names, np.ones(len(names)), np.zeros(len(names))
    legs = robot.model.legs
    return ([j for leg in legs for j in leg.joints], np.array([s for leg in legs for s in leg.sign], float),
            np.array([o for leg in legs for o in leg.offset_rad], float))


def _euler(q) -> tuple[float, float, float]:
    """z-y-x Euler angles of a ROS quaternion (x, y, z, w), by MuJoCo's own conversion."""
    mat = np.zeros(9)
    mujoco.mju_quat2Mat(mat, np.array([q.w, q.x, q.y, q.z]))
    r = mat.reshape(3, 3)
    return math.atan2(r[2, 1], r[2, 2]), math.asin(-r[2, 0]), math.atan2(r[1, 0], r[0, 0])


def _check_bag(out: Path, physics: bool, tmp_path: Path) -> None:
    trace = read_csv(out / "trace.csv")
    metrics = json.loads((out / "metrics.json").read_text())
    n_steps = len(trace["t"])
    robot = get_robot(metrics["config"]["robot"]["robot"])
    legs = robot.leg_names
    bag = out / "rosbag"
    assert metrics["rosbag"] == str(bag)
    topics = _read(bag)
    # the URDF first, latched, loadable by MuJoCo (its shapes kept where their files exist)
    (t_desc, desc), = topics["/robot_description"]
    urdf = desc.data
    assert t_desc == min(t for msgs in topics.values() for t, _m in msgs)
    names, sign, offset = _mapping(robot)
    assert sorted(_movable_joints(urdf)) == sorted(names)
    from cpgait.backends.mujoco.urdf_kinematics import kinematic_tree
    mujoco.MjModel.from_xml_string(urdf if robot.model is None else kinematic_tree(urdf))
    per_step = ["/clock", "/joint_states", "/tf", "/markers", "/stability/ssm"]
    if physics:
        per_step += ["/measured/joint_states", "/stability/ssm_com"] + [f"/feet/{leg}/wrench" for leg in legs]
    for topic in per_step:
        assert len(topics[topic]) == n_steps, topic
    # stamps: the walk's time, at the control period
    dt_ns = round(1e9 / metrics["config"]["run"]["control_hz"])
    for topic, column in (("/stability/ssm", "ssm_m"), ("/stability/ssm_com", "ssm_com_m")):
        if topic in per_step:
            np.testing.assert_allclose([m.data for _t, m in topics[topic]], trace[column], atol=1e-9)
    for topic in per_step:
        stamps = np.array([t for t, _m in topics[topic]])
        assert np.all(np.abs(np.diff(stamps) - dt_ns) <= 1), topic
        np.testing.assert_allclose(stamps * 1e-9, trace["t"], atol=1e-9)
    # the joint references, as trace.csv has them, in the URDF's convention
    q_ref = np.column_stack([trace[f"q_{leg}_{j}"] for leg in legs for j in LEG_JOINTS])
    pos = np.array([m.position for _t, m in topics["/joint_states"]])
    assert [list(m.name) for _t, m in topics["/joint_states"][:1]] == [names]
    np.testing.assert_allclose(pos, (q_ref - offset) * sign, atol=1e-9, rtol=0)
    # the body pose on /tf
    for k, (_t, m) in enumerate(topics["/tf"]):
        (tf,) = m.transforms
        assert tf.header.frame_id == "odom" and tf.child_frame_id in (robot.model.base if robot.model else "body",)
        xyz = (tf.transform.translation.x, tf.transform.translation.y, tf.transform.translation.z)
        np.testing.assert_allclose(xyz, [trace[f"body_{c}"][k] for c in "xyz"], atol=1e-9)
        if k % 10 == 0:
            np.testing.assert_allclose(_euler(tf.transform.rotation),
                                       [trace[f"body_{c}"][k] for c in ("roll", "pitch", "yaw")], atol=1e-9)
    # the same bag through the mcap library's own decoder
    decoded = _read_mcap(bag)
    assert len(decoded["/joint_states"]) == n_steps
    np.testing.assert_allclose(np.array([m.position for m in decoded["/joint_states"]]), pos, atol=0)
    # yourdfpy's forward kinematics of the bag's joint states and pose puts the feet where the trace has them
    import yourdfpy

    (tmp_path / "robot.urdf").write_text(kinematic_tree(urdf))
    model = yourdfpy.URDF.load(str(tmp_path / "robot.urdf"), load_meshes=False, build_collision_scene_graph=False,
                               load_collision_meshes=False)
    angles = (np.array([m.position for _t, m in topics["/measured/joint_states"]]) if physics else pos)
    base = robot.model.base if robot.model else "body"
    worst = 0.0
    for k in range(0, n_steps, max(1, n_steps // 25)):
        model.update_cfg(dict(zip(names, angles[k])))
        tf = topics["/tf"][k][1].transforms[0].transform
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, np.array([tf.rotation.w, tf.rotation.x, tf.rotation.y, tf.rotation.z]))
        for leg in legs:
            foot = model.get_transform(frame_to=f"{leg}_foot", frame_from=base)[:3, 3]
            world = rot.reshape(3, 3) @ foot + [tf.translation.x, tf.translation.y, tf.translation.z]
            worst = max(worst, float(np.abs(world - [trace[f"foot_{leg}_{c}"][k] for c in "xyz"]).max()))
    assert worst < 1e-6, f"yourdfpy's feet differ from trace.csv's by {worst:.2e} m"
    if physics:   # measured angles and efforts; each foot's force in its own link's frame, of the trace's size
        meas = topics["/measured/joint_states"]
        q_meas = np.column_stack([trace[f"qm_{leg}_{j}"] for leg in legs for j in LEG_JOINTS])
        np.testing.assert_allclose([m.position for _t, m in meas], (q_meas - offset) * sign, atol=1e-9)
        effort = np.column_stack([trace[f"effort_{leg}_{j}"] for leg in legs for j in LEG_JOINTS])
        np.testing.assert_allclose([m.effort for _t, m in meas], effort * sign, atol=1e-9)
        assert np.abs(effort).max() > 0.01
        for leg in legs:
            msgs = topics[f"/feet/{leg}/wrench"]
            assert {m.header.frame_id for _t, m in msgs} == {f"{leg}_foot"}
            f = np.array([[m.wrench.force.x, m.wrench.force.y, m.wrench.force.z] for _t, m in msgs])
            np.testing.assert_allclose(np.linalg.norm(f, axis=1), trace[f"force_{leg}"], atol=1e-6)
        forces = topics["/feet/forces"]
        assert len(forces) == n_steps and forces[0][1].layout.dim[0].label == ",".join(legs)
        np.testing.assert_allclose([m.data for _t, m in forces],
                                   np.column_stack([trace[f"force_{leg}"] for leg in legs]), atol=1e-9)
    # the markers: the support polygon through the feet in contact, the COM (and the COP in physics)
    for k in range(0, n_steps, max(1, n_steps // 10)):
        markers = {m.ns: m for m in topics["/markers"][k][1].markers}
        assert {"support", "com"} <= set(markers) and ("cop" in markers) == physics
        ring = np.array([[p.x, p.y] for p in markers["support"].points])
        down = [i for i, leg in enumerate(legs) if trace[f"contact_{leg}"][k]]
        feet = np.array([[trace[f"foot_{legs[i]}_x"][k], trace[f"foot_{legs[i]}_y"][k]] for i in down])
        if len(down) >= 3:   # every polygon vertex is a foot in contact
            assert all(np.min(np.linalg.norm(feet - p, axis=1)) < 1e-9 for p in ring)
        com = markers["com"].pose.position
        np.testing.assert_allclose([com.x, com.y], [trace["cog_x"][k], trace["cog_y"][k]], atol=1e-9)


@pytest.mark.parametrize("robot", ["quadruped", "hexapod"])
def test_a_kinematic_walk_bag_reads_back_as_its_trace(robot, tmp_path):
    out = _walk(tmp_path, robot, "--robot", robot, "--duration", "2")
    _check_bag(out, physics=False, tmp_path=tmp_path)


@pytest.mark.parametrize("robot", ["quadruped", "hexapod"])
def test_a_mujoco_walk_bag_reads_back_as_its_trace(robot, tmp_path):
    out = _walk(tmp_path, robot, "--robot", robot, "--backend", "mujoco", "--duration", "1.5")
    _check_bag(out, physics=True, tmp_path=tmp_path)


@pytest.fixture(scope="module")
def imported_go2(tmp_path_factory) -> Path:
    toml = tmp_path_factory.mktemp("go2") / "go2.toml"
    assert main(["robots", "--import", str(MODELS / "corpus/menagerie_go2/go2.xml"), "--out", str(toml),
                 "--no-check-walk"]) == 0
    return toml


@pytest.mark.parametrize("backend", ["kinematic", "mujoco"])
def test_an_imported_robot_bag_has_its_model_joints_and_feet(backend, imported_go2, tmp_path):
    out = _walk(tmp_path, "go2", "--robot", str(imported_go2), "--backend", backend, "--duration", "1.5")
    _check_bag(out, physics=backend == "mujoco", tmp_path=tmp_path)


def test_an_interrupted_walk_leaves_a_bag_of_the_steps_that_ran(tmp_path, sigint_raises):
    from cpgait.pipeline.config import WalkConfig, resolve
    from cpgait.pipeline.walk import run_walk

    cfg = resolve(WalkConfig(duration_s=600.0, rosbag=str(tmp_path / "bag")))
    run_walk(cfg.replace(duration_s=0.2, rosbag=None))   # compiled outside the timed part
    done = threading.Event()

    def interrupt():
        time.sleep(0.3)
        if not done.is_set():
            os.kill(os.getpid(), signal.SIGINT)

    sender = threading.Thread(target=interrupt, daemon=True)
    sender.start()
    try:
        res = run_walk(cfg)
    finally:
        done.set()
        sender.join()
    assert res.metrics["stop_reason"] == "interrupted"
    n = len(res.arrays["t"])
    assert 1 < n < 600 * 50
    topics = _read(tmp_path / "bag")
    assert len(topics["/joint_states"]) == n
    np.testing.assert_allclose([m.position for _t, m in topics["/joint_states"]][-1],
                               res.arrays["q"][-1].ravel(), atol=1e-12)


def test_rosbag_without_the_extra_is_one_line_naming_it(tmp_path, monkeypatch, capsys):
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "rosbags" else real(name, *a))
    assert main(["walk", "--duration", "0.5", "--out", str(tmp_path / "w"), "--rosbag", "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "pip install 'cpgait[ros]'" in err[0] and "--rosbag" in err[0]
    assert not (tmp_path / "w").exists()


def test_a_bag_folder_that_exists_is_refused_before_the_walk(tmp_path, capsys):
    (tmp_path / "old").mkdir()
    assert main(["walk", "--duration", "0.5", "--out", str(tmp_path / "w"), "--rosbag", str(tmp_path / "old"),
                 "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "exists already" in err[0]
    assert not (tmp_path / "w").exists()


def test_export_ros2_trajectory_gives_the_run_as_a_joint_trajectory_and_its_controller(tmp_path, capsys):
    from ruamel.yaml import YAML

    run = tmp_path / "run"
    assert main(["walk", "--robot", "hexapod", "--duration", "1", "--out", str(run), "--quiet"]) == 0
    out = tmp_path / "exp" / "gait.yaml"
    assert main(["export", "--format", "ros2-trajectory", str(run), "--out", str(out), "--lead-in-s", "1.5"]) == 0
    trace = read_csv(run / "trace.csv")
    legs = get_robot("hexapod").leg_names
    names = [f"{leg}_{j}" for leg in legs for j in LEG_JOINTS]
    q = np.column_stack([trace[f"q_{n}"] for n in names])
    yaml = YAML(typ="safe")
    msg = yaml.load(out.read_text())
    assert msg["joint_names"] == names and len(msg["points"]) == len(trace["t"])
    np.testing.assert_allclose([p["positions"] for p in msg["points"]], q, atol=1e-9)
    t = np.array([p["time_from_start"]["sec"] + 1e-9 * p["time_from_start"]["nanosec"] for p in msg["points"]])
    np.testing.assert_allclose(t, trace["t"] - trace["t"][0] + 1.5, atol=1e-9)
    v = np.array([p["velocities"] for p in msg["points"]])
    np.testing.assert_allclose(v[1:-1], (q[2:] - q[:-2]) / (trace["t"][2:] - trace["t"][:-2])[:, None], atol=1e-6)
    params = yaml.load((tmp_path / "exp" / "gait.controllers.yaml").read_text())
    jtc = params["joint_trajectory_controller"]["ros__parameters"]
    assert jtc["joints"] == names and jtc["command_interfaces"] == ["position"]
    assert params["controller_manager"]["ros__parameters"]["joint_trajectory_controller"]["type"] == \
        "joint_trajectory_controller/JointTrajectoryController"
    (_t, traj), = _read(tmp_path / "exp" / "gait_bag")["/joint_trajectory_controller/joint_trajectory"]
    assert list(traj.joint_names) == names
    np.testing.assert_allclose([p.positions for p in traj.points], q, atol=1e-12)
    # again without --force: refused in one line, nothing changed
    capsys.readouterr()
    assert main(["export", "--format", "ros2-trajectory", str(run), "--out", str(out)]) == 2
    assert "--force" in capsys.readouterr().err


def test_a_sweep_asking_for_bags_gets_one_per_trial(tmp_path):
    from cpgait.experiments.sweep import sweep_rows

    # as cpgait reproduce --rosbag asks for them: the key added to every trial
    rows = sweep_rows("t", [{"duration_s": 0.5, "beta": b} for b in (0.75, 0.85)], tmp_path / "sw", rosbag=True,
                      workers=1, progress=False)
    assert len(rows) == 2
    bags = sorted((tmp_path / "sw" / "rosbags").glob("*/rosbag"))
    assert len(bags) == 2
    for bag in bags:
        assert len(_read(bag)["/joint_states"]) == 26


def test_the_shipped_message_definitions_are_rosbags_own():
    from cpgait.ros.messages import DEFINITIONS, TYPES, definitions_from_rosbags, typestore

    full = get_typestore(Stores.ROS2_JAZZY)
    ours = typestore()
    assert definitions_from_rosbags() == json.loads(DEFINITIONS.read_text())
    for name in TYPES:
        assert ours.generate_msgdef(name, ros_version=2) == full.generate_msgdef(name, ros_version=2)
        assert ours.hash_rihs01(name) == full.hash_rihs01(name)
