"""MuJoCo backend, MJCF generator, terrains and payloads (issue 4).

Tests that step MuJoCo carry ``@pytest.mark.physics``; the terrain / payload parsing tests are plain.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from cpgait import kinematics
from cpgait.errors import CpgaitError
from cpgait.legs import JOINTS
from cpgait.robots import get_robot
from cpgait.terrain import PayloadSpec, TerrainSpec, make_terrain, parse_payload

ROBOTS = ("quadruped", "hexapod", "octopod")


# ---- terrain and payload specs (numpy only) ----------------------------------------------------

def test_payload_parsing():
    p = parse_payload("0.3@40,-20")
    assert (p.mass_kg, p.x_m, p.y_m) == pytest.approx((0.3, 0.04, -0.02))
    assert parse_payload(" 1.5 ").x_m == 0.0
    for bad in ("", "abc", "0.3@40", "0.3@40,20,1", "0.3@a,b", "-1@0,0", "0@0,0", "nan@0,0", "0.3@inf,0"):
        with pytest.raises(CpgaitError, match="payload"):
            parse_payload(bad)


def test_terrain_choices_and_options():
    with pytest.raises(CpgaitError, match="terrain = 'ice': unknown terrain; known: flat"):
        make_terrain("ice")
    with pytest.raises(CpgaitError, match="--slope-rad"):
        make_terrain("flat", slope_rad=0.1)
    with pytest.raises(CpgaitError, match="--roughness-mm"):
        make_terrain("slope", roughness_mm=5)
    with pytest.raises(CpgaitError, match="slope_rad"):
        make_terrain("slope", slope_rad=2.0)
    with pytest.raises(CpgaitError, match="terrain_seed"):
        make_terrain("uneven", terrain_seed=-1)


def test_uneven_heights_by_seed():
    a = make_terrain("uneven", roughness_mm=12, terrain_seed=4)
    h = a.heights()
    assert np.array_equal(h, make_terrain("uneven", roughness_mm=12, terrain_seed=4).heights())
    assert not np.array_equal(h, make_terrain("uneven", roughness_mm=12, terrain_seed=5).heights())
    assert h.min() >= 0.0 and h.max() <= 0.012 and h.max() > 0.009
    c = a.grid_coords()
    xx, yy = np.meshgrid(c, c)
    assert np.all(h[np.hypot(xx, yy) <= a.start_flat_m] == 0.0)
    # grid points: height_at reproduces the samples (row = y, column = x)
    i, j = 7, 40
    assert a.height_at(np.array([c[j], c[i]])) == pytest.approx(h[i, j])


def test_slope_height():
    t = TerrainSpec("slope", slope_rad=0.1)
    assert t.height_at(np.array([[1.0, 3.0], [-2.0, 0.0]])) == pytest.approx([math.tan(0.1), -2 * math.tan(0.1)])


# ---- physics ------------------------------------------------------------------------------------



def _backend(robot="quadruped", dt=0.01, **kw):
    from cpgait.backends.mujoco.backend import MujocoBackend
    return MujocoBackend(get_robot(robot), dt, **kw)


def _period(be, q):
    """One control period of ``q`` ``(N, 3)`` [rad] on the backend's compiled plant, as the step loop
    runs it (:func:`cpgait.backends.plants.plant_period`, with the contract's ``pending_stop``,
    ``advanced``, ``stop_for`` and the video's ``next_frame_t`` / ``capture``); returns the
    backend's ``sense`` (:class:`cpgait.backends.plants.Sense`) after it."""
    from cpgait.backends.plants import OK, PAUSED, plant_period
    if be.pending_stop is not None:
        raise be.pending_stop
    t, resume = be._k * be.dt, np.zeros(1, dtype=np.int64)
    q_ref = np.array(q, dtype=float).ravel()
    while True:
        pause = be.next_frame_t
        status = plant_period(be.plant, q_ref, t, pause, resume, be.sense)
        if status != PAUSED:
            break
        be.capture(pause)
    be.advanced(1)
    if status != OK:
        be.stop_for(status)
    be.capture(be._k * be.dt)
    return be.sense


def _load(xml):
    import cpgait.backends.mujoco.backend  # noqa: F401  (GL selection before mujoco loads)
    import mujoco as mj
    m = mj.MjModel.from_xml_string(xml)
    return mj, m, mj.MjData(m)


@pytest.mark.physics
@pytest.mark.parametrize("robot", ROBOTS)
@pytest.mark.parametrize("terrain", ["flat", "uneven", "slope"])
def test_model_loads_and_steps_without_warnings(robot, terrain):
    from cpgait.robots.mjcf import build_mjcf
    spec = get_robot(robot)
    xml = build_mjcf(spec, terrain=make_terrain(terrain), payload=PayloadSpec(0.2, 0.03, -0.02))
    assert '<compiler angle="radian" autolimits="true"' in xml
    mj, m, d = _load(xml)
    assert m.nu == 3 * spec.n_legs and m.nkey == 1
    names = {mj.mj_id2name(m, mj.mjtObj.mjOBJ_ACTUATOR, i) for i in range(m.nu)}
    assert names == {f"{leg}_{j}" for leg in spec.leg_names for j in JOINTS}
    mj.mj_resetDataKeyframe(m, d, 0)
    rng = np.random.default_rng(1)
    lo, hi = m.actuator_ctrlrange[:, 0], m.actuator_ctrlrange[:, 1]
    for _ in range(50):   # 1 s: a new random command every 20 ms
        d.ctrl[:] = rng.uniform(lo, hi)
        mj.mj_step(m, d, nstep=int(round(0.02 / m.opt.timestep)))
    assert d.time == pytest.approx(1.0)
    assert np.isfinite(d.qpos).all()
    assert [w.number for w in d.warning] == [0] * len(d.warning)


@pytest.mark.physics
@pytest.mark.parametrize("robot", ROBOTS)
def test_fk_matches_mujoco_foot_sites(robot):
    from cpgait.robots.mjcf import build_mjcf
    spec = get_robot(robot)
    mj, m, d = _load(build_mjcf(spec))
    rng = np.random.default_rng(7)
    lo, hi = np.array(spec.leg.lower_rad), np.array(spec.leg.upper_rad)
    sites = [mj.mj_name2id(m, mj.mjtObj.mjOBJ_SITE, f"{leg}_foot") for leg in spec.leg_names]
    body = mj.mj_name2id(m, mj.mjtObj.mjOBJ_BODY, "body")
    worst = 0.0
    for _ in range(100):
        q = rng.uniform(lo, hi, size=(spec.n_legs, 3))
        d.qpos[:7] = [0.3, -0.2, 0.5, 1, 0, 0, 0]   # any body placement: compare in the body frame
        d.qpos[7:] = q.ravel()
        mj.mj_kinematics(m, d)
        rot = d.xmat[body].reshape(3, 3)
        sites_body = (d.site_xpos[sites] - d.xpos[body]) @ rot
        worst = max(worst, float(np.abs(sites_body - kinematics.foot_body_from_q(spec, q)).max()))
    assert worst < 1e-6


@pytest.mark.physics
@pytest.mark.parametrize("robot,payload", [("quadruped", None), ("hexapod", None),
                                           ("quadruped", PayloadSpec(0.4, 0.06, 0.04))])
def test_standing_cop_matches_com(robot, payload):
    from cpgait.stability.geometry import centre_of_pressure
    be = _backend(robot, payload=payload, settle_s=1.0)
    spec = be.robot
    be.start(spec.neutral_q())
    for _ in range(50):
        s = _period(be, spec.neutral_q())
    assert s.contact.all()
    cop = centre_of_pressure(s.feet[:, :2], s.forces)
    assert np.linalg.norm(cop - s.com[:2]) < 0.005
    assert s.forces.sum() == pytest.approx(be.mass_kg * 9.81, rel=0.02)
    assert np.abs(s.acc).max() < 0.05       # at rest: gravity removed
    if payload is not None:   # the payload moves the COM towards it
        assert s.com[0] > 0.005 and s.com[1] > 0.003


@pytest.mark.physics
def test_touch_sensor_equals_contact_normal_forces():
    import mujoco as mj
    be = _backend("hexapod", force_period_mean=False)   # the sample at the period's end
    from cpgait.pipeline.config import WalkConfig
    w = _stepped(WalkConfig(robot="hexapod", beta=0.5), be)
    m, d = be.model, be.data
    foot_geoms = [mj.mj_name2id(m, mj.mjtObj.mjOBJ_GEOM, f"{k}_foot") for k in be.robot.leg_names]
    f6 = np.zeros(6)
    for k in range(1, 121):
        w.run_to(k + 1)
        per_foot = np.zeros(be.robot.n_legs)
        for c in range(d.ncon):
            g = d.contact[c].geom
            hit = np.flatnonzero(np.isin(foot_geoms, g))
            if hit.size:
                mj.mj_contactForce(m, d, c, f6)
                per_foot[hit[0]] += f6[0]
        np.testing.assert_allclose(be.sense.forces, per_foot, atol=1e-6)


def _stepped(cfg, backend):
    """A walk of ``cfg`` on ``backend`` in its start pose, to step with ``run_to``."""
    from cpgait.pipeline.build import build
    from cpgait.pipeline.config import resolve
    from cpgait.pipeline.walk import Walk
    w = Walk(build(resolve(cfg)), backend)
    w.start()
    return w


def _walk(robot, beta, duration, **kw):
    from cpgait.backends.mujoco.backend import MujocoBackend
    from cpgait.pipeline.walk import run_walk
    from cpgait.pipeline.config import WalkConfig, resolve
    cfg = resolve(WalkConfig(robot=robot, beta=beta, duration_s=duration, backend="mujoco", **kw))
    return cfg, run_walk(cfg, backend=MujocoBackend.from_config(cfg, get_robot(robot)))


@pytest.mark.physics
@pytest.mark.parametrize("robot,beta", [("quadruped", 0.75), ("hexapod", 0.5)])
def test_walks_forward_without_falling(robot, beta):
    from cpgait.pipeline.walk import run_walk
    cfg, res = _walk(robot, beta, 20.0)
    kin = run_walk(cfg.replace(backend="kinematic"))
    pose = res.arrays["body_pose"]
    assert res.metrics["stop_reason"] == "completed" and len(pose) == len(kin.arrays["t"])
    spec = get_robot(robot)
    assert pose[:, 2].min() > 0.8 * spec.stance_height_m
    assert np.abs(pose[:, 3:5]).max() < 0.2
    assert res.metrics["speed_mps"] >= 0.5 * kin.metrics["speed_mps"] > 0
    # the bound holds step by step: no measured COP has a larger margin than the best point of its support
    assert res.metrics["ssm_mean_mm"] <= res.metrics["ssm_best_mean_mm"]
    assert res.metrics["ssm_com_mean_mm"] <= res.metrics["ssm_best_mean_mm"]
    # a COP on a two-foot segment reads 0 up to rounding (+-1e-17 m): not a negative margin
    from cpgait.pipeline.metrics import NEGATIVE_MARGIN_TOL_M
    t, ssm = res.arrays["t"], res.arrays["ssm_m"]
    settled = ssm[t >= 1.0 / cfg.frequency_hz]
    assert res.metrics["ssm_negative_fraction"] == pytest.approx(np.mean(settled < -NEGATIVE_MARGIN_TOL_M))
    if robot == "quadruped":   # it rests on diagonals: rounding would have counted many zeros as negative
        assert np.mean(settled < 0) > res.metrics["ssm_negative_fraction"] + 0.05


@pytest.mark.physics
def test_same_seed_same_trace_on_uneven_ground():
    a = _walk("quadruped", 0.75, 3.0, terrain="uneven", roughness_mm=15)[1].arrays
    b = _walk("quadruped", 0.75, 3.0, terrain="uneven", roughness_mm=15)[1].arrays
    c = _walk("quadruped", 0.75, 3.0, terrain="uneven", roughness_mm=15, terrain_seed=9)[1].arrays
    assert set(a) == set(b)
    for k in a:
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)
    assert not np.array_equal(a["body_pose"], c["body_pose"])


@pytest.mark.physics
def test_control_period_must_be_a_multiple_of_the_timestep():
    from cpgait.robots.mjcf import PhysicsOptions
    with pytest.raises(CpgaitError, match="integer multiple"):
        _backend(dt=1 / 30)
    be = _backend(dt=1 / 125, options=PhysicsOptions(timestep_s=0.001))
    assert be.n_substeps == 8


@pytest.mark.physics
def test_overload_ends_in_a_fall_not_a_hang():
    from cpgait.backends.events import BackendStop
    from cpgait.pipeline.config import WalkConfig
    be = _backend(payload=PayloadSpec(3.0, 0.1, 0.08))
    with pytest.raises(BackendStop) as info:
        w = _stepped(WalkConfig(duration_s=40.0), be)
        w.run_to(2001)
    assert info.value.reason == "fell" and 0.0 <= info.value.t_s < 20.0
    assert set(info.value.as_dict()) == {"reason", "t_s", "detail"}


@pytest.mark.physics
def test_divergence_is_detected(tmp_path, monkeypatch):
    from cpgait.backends.events import BackendStop
    monkeypatch.chdir(tmp_path)   # MuJoCo logs its warnings to MUJOCO_LOG.TXT in the working folder
    be = _backend()
    q = be.robot.neutral_q()
    be.start(q)
    _period(be, q)
    be.data.qvel[8] = np.nan
    with pytest.raises(BackendStop) as info:
        _period(be, q)
    assert info.value.reason == "diverged" and "MuJoCo warning" in info.value.detail
    assert info.value.t_s == pytest.approx(0.02)


@pytest.mark.physics
def test_bad_q_ref_shape():
    be = _backend()
    with pytest.raises(CpgaitError, match=r"expected \(4, 3\)"):
        be.start(np.zeros((3, 3)))


@pytest.mark.physics
def test_video_renders_30_fps(tmp_path):
    be = _backend(video=str(tmp_path / "walk.mp4"), video_size=(320, 240))
    q = be.robot.neutral_q()
    try:
        be.start(q)
    except CpgaitError as exc:   # no OpenGL on this machine: the message says what to install
        pytest.skip(str(exc))
    for _ in range(100):   # 1 s
        _period(be, q)
    be.close()
    import imageio.v2 as imageio
    frames = imageio.mimread(str(tmp_path / "walk.mp4"))
    from cpgait.backends.mujoco.video import GaitStrip
    strip_h = GaitStrip(be.robot.leg_names, 320, 120).height
    assert len(frames) == 31 and frames[0].shape == (240 + strip_h, 320, 3)
    assert np.ptp(np.asarray(frames[-1][:240], dtype=float)) > 50   # a picture, not a blank frame
    # the top view in the top-right corner: a light map, the standing support filled green, COP / COM dots
    n, m = 240 // 4, 6
    inset = np.asarray(frames[-1][m:m + n, 320 - m - n:320 - m], dtype=float)
    r, g, b = inset[..., 0], inset[..., 1], inset[..., 2]
    assert np.mean(inset.mean(axis=2) > 200) > 0.5                       # mostly light
    assert np.mean((g > r + 10) & (g > b + 10)) > 0.2                    # the four-foot support, filled
    assert np.any(((r > g + 80) & (r > b + 80)) | ((b > r + 80) & (b > g + 40)))   # the COP / COM dots
    # the gait diagram below it: a standing robot has every foot down, so each leg's row ends dark
    strip = np.asarray(frames[-1][240:], dtype=float).mean(axis=2)
    for i in range(be.robot.n_legs):
        row = strip[4 + i * GaitStrip.ROW_PX + 4]
        assert row[-20:-8].mean() < 100 and row[GaitStrip.LABEL_PX - 4] > 150   # bars dark, margin light


def test_model_command(tmp_path, capsys):
    from cpgait.cli import main
    out = tmp_path / "hex.xml"
    assert main(["model", "--robot", "hexapod", "--terrain", "slope", "--slope-rad", "0.05", "--out", str(out)]) == 0
    text = out.read_text()
    assert 'name="home"' in text and 'name="RM_femur"' in text and 'name="LH_touch"' in text
    assert main(["model", "--robot", "hexapod", "--out", str(out)]) == 2          # exists, no --force
    assert main(["model", "--payload", "1@x,y", "--out", str(tmp_path / "q.xml")]) == 2
    assert "KG@X_MM,Y_MM" in capsys.readouterr().err


@pytest.mark.physics
def test_quaternion_angles_are_z_y_x_euler():
    import mujoco as mj
    from cpgait.backends.mujoco.backend import quat_to_rpy
    rng = np.random.default_rng(3)
    for _ in range(50):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        rot = np.zeros(9)
        mj.mju_quat2Mat(rot, q)
        r, p, y = quat_to_rpy(q)   # R = Rz(yaw) Ry(pitch) Rx(roll)
        rz = np.array([[np.cos(y), -np.sin(y), 0], [np.sin(y), np.cos(y), 0], [0, 0, 1]])
        ry = np.array([[np.cos(p), 0, np.sin(p)], [0, 1, 0], [-np.sin(p), 0, np.cos(p)]])
        rx = np.array([[1, 0, 0], [0, np.cos(r), -np.sin(r)], [0, np.sin(r), np.cos(r)]])
        np.testing.assert_allclose(rz @ ry @ rx, rot.reshape(3, 3), atol=1e-9)


@pytest.mark.physics
def test_compiled_control_period_steps_and_senses_as_the_python_api_does():
    """The kernel (mj_step through ctypes from numba) against mujoco.mj_step and mjData read in Python."""
    import mujoco as mj
    from cpgait.backends.mujoco.backend import GRAVITY, MujocoBackend, quat_to_rpy
    robot = get_robot("hexapod")
    be = MujocoBackend(robot, 0.02, terrain=make_terrain("uneven", roughness_mm=15, terrain_seed=2), settle_s=0.2,
                       force_period_mean=False)
    m, d = be.model, be.data
    q0 = robot.neutral_q()
    be.start(q0)
    ref = mj.MjData(m)
    mj.mj_copyData(ref, m, d)
    rng = np.random.default_rng(0)
    body = be._body
    for _ in range(40):
        q = q0 + rng.uniform(-0.15, 0.15, q0.shape)
        s = _period(be, q)
        ref.ctrl[:] = q.ravel()
        mj.mj_step(m, ref, nstep=be.n_substeps)
        np.testing.assert_array_equal(d.qpos, ref.qpos)
        # the angles of the state the positions were computed from (before mj_step integrated them)
        np.testing.assert_array_equal(s.q, (ref.qpos[7:] - m.opt.timestep * ref.qvel[6:]).reshape(-1, 3))
        np.testing.assert_array_equal(s.feet, ref.site_xpos[be._foot_sites])
        np.testing.assert_allclose(s.pose[:3], ref.xpos[body], atol=0)
        np.testing.assert_allclose(s.pose[3:], quat_to_rpy(ref.xquat[body]), atol=1e-9)
        np.testing.assert_allclose(s.com, ref.subtree_com[body], atol=0)
        touch = [ref.sensor(f"{k}_touch").data[0] for k in robot.leg_names]
        np.testing.assert_array_equal(s.forces, touch)
        acc = np.array([ref.sensor(f"{k}_shoulder_acc").data for k in robot.leg_names])
        np.testing.assert_allclose(s.acc, acc @ ref.xmat[body].reshape(3, 3)[2] - GRAVITY, atol=1e-9)
    assert be.energy_j > 0


@pytest.mark.physics
def test_sensed_forces_are_the_mean_over_the_control_period():
    """The default force reading: the touch sensors averaged over the period's physics steps."""
    import mujoco as mj
    from cpgait.backends.mujoco.backend import MujocoBackend
    robot = get_robot("quadruped")
    be = MujocoBackend(robot, 0.02, settle_s=0.2)
    m, d = be.model, be.data
    q0 = robot.neutral_q()
    be.start(q0)
    ref = mj.MjData(m)
    mj.mj_copyData(ref, m, d)
    rng = np.random.default_rng(1)
    for _ in range(10):
        q = q0 + rng.uniform(-0.1, 0.1, q0.shape)
        s = _period(be, q)
        ref.ctrl[:] = q.ravel()
        acc = np.zeros(robot.n_legs)
        for _ in range(be.n_substeps):
            mj.mj_step(m, ref)
            acc += [ref.sensor(f"{k}_touch").data[0] for k in robot.leg_names]
        np.testing.assert_allclose(s.forces, acc / be.n_substeps, rtol=1e-12, atol=1e-12)
        np.testing.assert_array_equal(s.contact, s.forces > be.contact_threshold_n)


@pytest.mark.physics
def test_readme_main_command_writes_video_trace_metrics_and_figures(tmp_path):
    """The README's first command, shortened: ``cpgait walk --backend mujoco --video --out DIR``."""
    import json

    from cpgait.cli import main
    from cpgait.io import read_csv
    out = tmp_path / "walk"
    rc = main(["walk", "--backend", "mujoco", "--video", "--duration", "2", "--quiet", "--out", str(out)])
    if rc == 2 and not (out / "walk.mp4").exists():
        pytest.skip("no OpenGL for offscreen rendering on this machine")
    assert rc == 0
    for f in ("walk.mp4", "trace.csv", "metrics.json", "gait.png", "feet.png", "ssm.png"):
        assert (out / f).stat().st_size > 1000, f
    m = json.loads((out / "metrics.json").read_text())
    assert m["backend"] == "mujoco" and not m["fell"] and m["video_frames"] == 61
    cols = read_csv(out / "trace.csv")
    for name in ("force_LF", "cop_x", "cop_y", "acc_RH_z", "ssm_com_m", "body_pitch"):
        assert name in cols
