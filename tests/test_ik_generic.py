"""The generic leg topology (issue 16): any 3-hinge chain that is neither closed-form topology, FK
by rotations about its axes, IK by damped least squares (:func:`cpgait.kinematics.dls_ik`).

Test model ``tests/models/tilt6.xml``: a hexapod whose coxa axes are tilted 25 deg outwards from the
vertical (femur and tibia about the leg frames' +y, a ``home`` keyframe, torque motors). Checked:
FK against MuJoCo's own kinematics, IK round trips warm-started (the step loop's iteration cap) and
from the neutral stance, the DLS on the closed-form topologies' chains against their closed forms,
unreachable targets, and walks on the kinematic and MuJoCo backends.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from cpgait import kinematics as K
from cpgait.cli import main
from cpgait.errors import CpgaitError
from cpgait.kinematics.generic import _chain
from cpgait.robots import get_robot, load_robot_toml

import cpgait.backends.mujoco  # noqa: F401  (picks the offscreen GL before mujoco loads)
mujoco = pytest.importorskip("mujoco")
from mujoco_feet import home_feet_body  # noqa: E402

MODELS = Path(__file__).resolve().parent / "models"


@pytest.fixture(scope="module")
def tilt6(tmp_path_factory):
    out = tmp_path_factory.mktemp("tilt6") / "tilt6.toml"
    assert main(["robots", "--import", str(MODELS / "tilt6.xml"), "--out", str(out), "--no-check-walk"]) == 0
    return load_robot_toml(out), out


def _random_q(spec, rng, n):
    return rng.uniform(spec.leg.lower_rad, spec.leg.upper_rad, size=(n, spec.n_legs, 3))


def _mujoco_feet_body(spec, q):
    """MuJoCo's foot sites [m, base frame] ``(n, N, 3)`` at cpgait angles ``q (n, N, 3)``."""
    m = mujoco.MjModel.from_xml_path(spec.model.file)
    d = mujoco.MjData(m)
    base = m.body(spec.model.base).id
    out = np.empty(q.shape)
    for k in range(q.shape[0]):
        for i, leg in enumerate(spec.model.legs):
            for j, joint in enumerate(leg.joints):
                d.qpos[m.jnt_qposadr[m.joint(joint).id]] = (q[k, i, j] - leg.offset_rad[j]) / leg.sign[j]
        mujoco.mj_kinematics(m, d)
        rot, pos = d.xmat[base].reshape(3, 3), d.xpos[base]
        for i, leg in enumerate(spec.model.legs):
            out[k, i] = rot.T @ (d.site_xpos[m.site(leg.foot).id] - pos)
    return out


def test_tilted_coxa_imports_as_generic_and_its_fk_is_mujocos(tilt6):
    spec, path = tilt6
    assert spec.leg.topology == "generic" and K.leg_frames(spec).topology == K.GENERIC
    assert 'topology = "generic"' in path.read_text() and "axes = [" in path.read_text()
    frames = K.leg_frames(spec)
    assert frames.axes[0, 0] == pytest.approx([math.sin(math.radians(25)), 0.0, math.cos(math.radians(25))], abs=1e-6)
    q = _random_q(spec, np.random.default_rng(16), 40)
    np.testing.assert_allclose(K.foot_body_from_q(spec, q), _mujoco_feet_body(spec, q), rtol=0, atol=1e-7)
    # the neutral stance is the home keyframe's (femurs 0.15 rad down, tibias vertical)
    home = np.tile([0.0, -0.15, 0.15], (6, 1))        # cpgait signs: the femur and tibia axes are -y
    np.testing.assert_allclose(spec.neutral_q(), home, atol=1e-9)
    np.testing.assert_allclose(K.foot_body_from_q(spec, spec.neutral_q()), spec.neutral_feet_body(), atol=1e-9)
    # hip-frame functions need one leg's chain: refused in one line
    with pytest.raises(CpgaitError, match="the body-frame functions"):
        K.ik_hip(spec.leg, np.zeros(3))


def _round_trip_errors(frames, c, q_true, q_start, max_iter):
    """Foot errors [m] ``(n, N)`` of the DLS from ``q_start`` to the feet of ``q_true`` (hip frames)."""
    n, legs = q_true.shape[:2]
    err = np.empty((n, legs))
    for k in range(n):
        for i in range(legs):
            target = _chain(frames.axes[i], frames.links[i], *q_true[k, i])[0]
            q1, q2, q3, bad, miss = K.dls_ik(frames.axes[i], frames.links[i], *target, c.lo, c.hi, *q_start[k, i],
                                             max_iter)
            err[k, i] = np.linalg.norm(np.subtract(_chain(frames.axes[i], frames.links[i], q1, q2, q3)[0], target))
            assert bad == (miss > 0.0) and (not bad or miss == pytest.approx(err[k, i]))
    return err


def test_dls_round_trips_warm_started_and_from_neutral(tilt6):
    spec, _ = tilt6
    frames, c = K.leg_frames(spec), K.ik_consts(spec.leg)
    rng = np.random.default_rng(7)
    q = _random_q(spec, rng, 300)
    # warm: the start a control step's motion away (up to 0.05 rad a joint), the step loop's cap
    start = np.clip(q + rng.uniform(-0.05, 0.05, q.shape), spec.leg.lower_rad, spec.leg.upper_rad)
    warm = _round_trip_errors(frames, c, q, start, K.DLS_MAX_ITER)
    assert warm.max() < 1e-6, warm.max()
    # from the neutral stance: the numpy API (DLS_COLD_ITER), any reachable point of the joint box
    feet = K.foot_body_from_q(spec, q)
    q_back, clamped = K.q_from_foot_body(spec, feet, clamp=True)
    cold = np.linalg.norm(K.foot_body_from_q(spec, q_back) - feet, axis=-1)
    assert not clamped.any() and cold.max() < 1e-6, (clamped.mean(), cold.max())


def _closed_form_chain(spec, i):
    """Leg ``i`` of a closed-form robot as a generic chain: its hip-frame chain (coxa about z, femur
    and tibia about -y, links along x) turned into the leg's generic frame (the body's axes for a
    roll leg, mount yaw 0) and the offset of that frame's origin."""
    l1, l2, l3 = spec.leg.coxa_m, spec.leg.femur_m, spec.leg.tibia_m
    rot = spec.hip_frames[1][i]
    if spec.leg.topology == "yaw-pitch-pitch":
        rot = np.eye(3)                        # the generic hip frame is the yaw-turned one, as here
    axes = np.array([[0, 0, 1], [0, -1, 0], [0, -1, 0]], dtype=float) @ rot.T
    links = np.array([[l1, 0, 0], [l2, 0, 0], [l3, 0, 0]], dtype=float) @ rot.T
    return np.ascontiguousarray(axes), np.ascontiguousarray(links), rot


@pytest.mark.parametrize("name", ["hexapod", "dog12"])
def test_dls_on_closed_form_chains_agrees_with_the_closed_form(name, tmp_path):
    if name == "dog12":
        out = tmp_path / "dog.toml"
        assert main(["robots", "--import", str(MODELS / "dog12.xml"), "--out", str(out), "--no-check-walk"]) == 0
        spec = load_robot_toml(out)
    else:
        spec = get_robot(name)
    assert spec.leg.topology != "generic"
    rng = np.random.default_rng(5)
    c = K.ik_consts(spec.leg)
    q = rng.uniform(c.lo, c.hi, size=(200, spec.n_legs, 3))
    feet = K.foot_body_from_q(spec, q)
    q_closed, clamped = K.q_from_foot_body(spec, feet, clamp=True)
    mount = np.array(spec.mount_xyz_m)
    checked = 0
    for i in range(spec.n_legs):
        axes, links, rot = _closed_form_chain(spec, i)
        yaw = spec.mount_yaw_rad[i] if spec.leg.topology == "yaw-pitch-pitch" else 0.0
        to_hip = np.array([[math.cos(yaw), math.sin(yaw), 0], [-math.sin(yaw), math.cos(yaw), 0], [0, 0, 1]])
        for k in range(q.shape[0]):
            target = to_hip @ (feet[k, i] - mount[i])
            np.testing.assert_allclose(_chain(axes, links, *q[k, i])[0], target, atol=1e-12)   # FK
            if clamped[k, i]:
                continue
            start = np.clip(q_closed[k, i] + rng.uniform(-0.05, 0.05, 3), c.lo, c.hi)
            q1, q2, q3, bad, _ = K.dls_ik(axes, links, *target, c.lo, c.hi, *start, K.DLS_MAX_ITER)
            assert not bad
            np.testing.assert_allclose([q1, q2, q3], q_closed[k, i], atol=1e-7)
            checked += 1
    assert checked > 0.5 * q[..., 0].size


def test_unreachable_target_is_clamped_with_its_miss_and_refused_up_front(tilt6, capsys):
    spec, path = tilt6
    far = spec.neutral_feet_body()
    far[0] += (0.3, 0.3, 0.0)                          # LF 420 mm out: beyond its 220 mm reach
    q, clamped = K.q_from_foot_body(spec, far, clamp=True)
    assert clamped[0] and not clamped[1:].any()
    miss = K.workspace_miss_body(spec, far)
    reached = K.foot_body_from_q(spec, q)
    assert miss[0] > 0.15 and miss[0] == pytest.approx(np.linalg.norm(reached[0] - far[0]), abs=1e-9)
    assert np.all(miss[1:] == 0.0)
    with pytest.raises(K.WorkspaceError, match=r"leg LF: .* outside the workspace by \d+\.\d mm"):
        K.check_reachable(spec, far)
    assert main(["walk", "--robot", str(path), "--stroke-mm", "400", "--duration", "1", "--quiet",
                 "--out", str(path.parent / "no")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "outside the workspace by" in err, err


def test_imported_generic_robot_walks_kinematic_with_its_feet_where_planned(tilt6, tmp_path):
    spec, path = tilt6
    out = tmp_path / "kin"
    assert main(["walk", "--robot", str(path), "--duration", "2", "--out", str(out), "--quiet"]) == 0
    m = json.loads((out / "metrics.json").read_text())
    assert not m["fell"] and m["ik_clamped_steps"] == 0 and m["speed_mps"] > 0.5 * m["expected_speed_mps"]
    from cpgait.pipeline.config import WalkConfig, resolve
    from cpgait.pipeline.walk import run_walk
    a = run_walk(resolve(WalkConfig(robot=str(path), duration_s=2.0))).arrays
    assert np.abs(K.foot_body_from_q(spec, a["q"]) - a["feet_body"]).max() < 1e-8   # every step's plan reached
    assert np.ptp(a["feet_body"][..., 0], axis=0).min() > 0.04                        # and the feet did step


@pytest.mark.physics
def test_imported_generic_robot_walks_in_mujoco(tilt6, tmp_path):
    _, path = tilt6
    out = tmp_path / "mj"
    assert main(["walk", "--robot", str(path), "--backend", "mujoco", "--duration", "4", "--out", str(out),
                 "--quiet"]) == 0
    m = json.loads((out / "metrics.json").read_text())
    assert not m["fell"] and m["stop"] is None and m["ik_clamped_steps"] == 0
    assert m["swing_contact_fraction"] <= 0.02
    assert abs(m["body_height_error_mm"]) < 2.0
    assert m["speed_mps"] == pytest.approx(m["expected_speed_mps"], rel=0.15)


def test_without_a_keyframe_the_generic_stance_is_solved_by_the_dls(tmp_path):
    model = tmp_path / "tilt6.xml"
    text = (MODELS / "tilt6.xml").read_text()
    model.write_text(text[:text.index("<keyframe>")] + "</mujoco>\n")
    out = tmp_path / "r.toml"
    assert main(["robots", "--import", str(model), "--out", str(out), "--no-check-walk", "--stance-height-mm", "100",
                 "--foot-reach-mm", "120"]) == 0
    spec = load_robot_toml(out)
    assert (spec.stance_height_m, spec.foot_reach_m) == pytest.approx((0.1, 0.12))
    q = spec.neutral_q()
    np.testing.assert_allclose(np.radians([leg for leg in _seeds(out)]), q, atol=1e-9)   # written = solved
    np.testing.assert_allclose(K.foot_body_from_q(spec, q), spec.neutral_feet_body(), atol=1e-9)


def _seeds(toml_path):
    import tomllib
    return [t["seed_deg"] for t in tomllib.loads(Path(toml_path).read_text())["model"]["leg"]]


def test_an_imported_robots_urdf_is_its_models_tree_and_imports_back_alike(tilt6, capsys):
    """``cpgait model --format urdf`` of an imported (generic) robot writes its model's own tree
    (cpgait.backends.mujoco.urdf_export); imported again, the legs, chains, masses and stance FK are
    the same. Its MJCF is its own file: refused in one line, nothing written."""
    spec, path = tilt6
    urdf = path.parent / "tilt6_export.urdf"
    assert main(["model", "--robot", str(path), "--format", "urdf", "--out", str(urdf)]) == 0
    again = path.parent / "again.toml"
    height, reach = f"{1e3 * spec.stance_height_m:.6f}", f"{1e3 * spec.foot_reach_m:.6f}"
    assert main(["robots", "--import", str(urdf), "--out", str(again), "--no-check-walk", "--stance-height-mm", height,
                 "--foot-reach-mm", reach]) == 0
    back = load_robot_toml(again)
    assert back.leg.topology == "generic" and back.leg_names == spec.leg_names
    assert [leg.joints for leg in back.model.legs] == [leg.joints for leg in spec.model.legs]
    assert back.total_mass_kg == pytest.approx(spec.total_mass_kg, rel=1e-9)
    np.testing.assert_allclose(back.mount_xyz_m, spec.mount_xyz_m, atol=1e-9)
    q = spec.neutral_q()
    np.testing.assert_allclose(K.foot_body_from_q(back, q), K.foot_body_from_q(spec, q), atol=1e-6)
    mjcf = path.parent / "tilt6.xml"
    capsys.readouterr()
    assert main(["model", "--robot", str(path), "--out", str(mjcf)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "which is its model" in err and "--format urdf writes its URDF" in err, err
    assert not mjcf.exists()


def test_a_lateral_hip_offset_imports_as_generic_with_mujocos_kinematics(tmp_path):
    """dog12 with each thigh 30 mm sideways (outwards) from its abduction axis (a Go1-style offset):
    refused before the generic topology, now generic, its FK MuJoCo's and its stance the home pose."""
    text = (MODELS / "dog12.xml").read_text()
    for k, s in (("lf", 1), ("rf", -1), ("lh", 1), ("rh", -1)):
        text = text.replace(f'<body name="{k}_thigh" pos="0 0 -0.04">', f'<body name="{k}_thigh" pos="0 {0.03 * s} -0.04">')
    model = tmp_path / "dogoff.xml"
    model.write_text(text)
    out = tmp_path / "dogoff.toml"
    assert main(["robots", "--import", str(model), "--out", str(out), "--no-check-walk"]) == 0
    spec = load_robot_toml(out)
    assert spec.leg.topology == "generic" and spec.n_legs == 4
    assert all(leg.sign == (1, 1, 1) for leg in spec.model.legs)     # mirrored legs, one sign convention
    q = _random_q(spec, np.random.default_rng(3), 30)
    np.testing.assert_allclose(K.foot_body_from_q(spec, q), _mujoco_feet_body(spec, q), rtol=0, atol=1e-7)
    home = home_feet_body(model, "torso", [f"{k}_foot" for k in ("lf", "rf", "lh", "rh")])
    np.testing.assert_allclose(K.foot_body_from_q(spec, spec.neutral_q()), home, atol=1e-6)
