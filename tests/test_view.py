"""``cpgait view`` without a browser: the live session (controls through the walk's own calls, the
rolling window, the TOML it writes), the step view (links by FK against the trace's feet), the
robot drawn with its MuJoCo model's geometry (against MuJoCo's own geom poses and cpgait's FK), the
replay source (trace.csv read back, a results-store trial walked again) and the CLI's errors.
The page itself: tests/test_view_browser.py (marker ``browser``)."""

from __future__ import annotations

import socket

import numpy as np
import pytest

from cpgait.cli import main
from cpgait.pipeline.config import WalkConfig, from_dict, read_config_file, resolve
from cpgait.pipeline.trace import arrays_from_columns, trace_columns
from cpgait.pipeline.walk import run_walk
from cpgait.stability.geometry import support_polygon
from cpgait.viewer.frame import link_points_body, plot_window, step_view, to_world
from cpgait.viewer.replay import load, load_folder
from cpgait.viewer.session import LiveSession, Pacer


def _session(**kw) -> LiveSession:
    return LiveSession(WalkConfig(robot=kw.pop("robot", "quadruped"), **kw), window_s=20.0)


def _speed(s: LiveSession, steps: int) -> float:
    """Body speed along x [m/s] over the next ``steps`` steps."""
    x0, t0 = s.walk.built.params.plant.kin_state.xy[0], s.t
    s.advance(steps)
    return (s.walk.built.params.plant.kin_state.xy[0] - x0) / (s.t - t0)


# ---- pacing ----------------------------------------------------------------------------------------

def test_pacer_runs_the_steps_of_the_wall_time_at_the_real_time_factor():
    p = Pacer(0.02, rtf=2.0, max_lag_s=1.0)
    assert p.due(10.0) == 0
    assert p.due(10.1) == 10                      # 0.1 s wall x 2 = 0.2 s = 10 steps of 20 ms
    assert p.due(10.105) + p.due(10.11) == 1     # fractions carried over, not lost
    assert p.due(20.0) == 100                     # a stall owes at most max_lag_s x rtf: 2 s, not 20 s


def test_pacer_achieved_factor():
    p = Pacer(0.02)
    for i in range(11):
        p.ran(i * 0.1, 5)   # 5 steps of 20 ms every 100 ms: real time
    assert p.achieved == pytest.approx(1.0)


# ---- the live session ----------------------------------------------------------------------------------

def test_frequency_control_lands_at_the_next_chunk_and_speeds_the_walk_up():
    s = _session()
    s.advance(100)
    v_before = _speed(s, 100)
    s.request("frequency_hz", 1.0)
    assert s.walk.setpoints.frequency_hz == 0.5      # queued, not yet applied
    s.advance(1)
    assert s.walk.setpoints.frequency_hz == 1.0 and s.controls()["frequency_hz"] == 1.0
    s.advance(50)
    v_after = _speed(s, 100)
    # the kinematic walker's speed is stroke x frequency / beta: doubled
    assert v_after == pytest.approx(2.0 * v_before, rel=0.05)
    assert v_before == pytest.approx(0.06 * 0.5 / s.cfg.beta, rel=0.05)


def test_beta_change_reaches_every_leg_at_its_touch_down_and_gait_change_keeps_the_phases():
    s = _session()
    s.advance(20)
    s.request("beta", 0.85)
    s.advance(1)
    assert s.cfg.beta == 0.85
    s.advance(int(2 / s.cfg.frequency_hz / s.cfg.dt))   # two cycles: every leg touched down
    assert np.allclose(s.walk.built.state.beta, 0.85)
    t = s.t
    s.request("gait", "trot")   # the trot's range excludes 0.85 on 4 legs: its default beta
    s.advance(1)
    p = s.walk.setpoints
    assert s.cfg.gait == "trot" and s.cfg.beta == p.schedule.beta_at(s.t, p.beta0) != 0.85 and p.gait == "trot"
    assert s.walk.built.cfg.gait == "wave"   # the configuration the walk was built from stays
    assert s.t == pytest.approx(t + s.cfg.dt)


def test_df_control_moves_the_set_point():
    s = _session(pcrg="none")
    s.request("df_mm", (12.0, -5.0))
    s.advance(2)
    assert np.allclose(s.walk.built.state.df[0], [0.012, -0.005])
    assert s.cfg.df_mm == (12.0, -5.0)


def test_pcrg_change_rebuilds_at_the_current_time_without_a_jump():
    s = _session(pcrg="none")
    s.advance(80)
    k, t = s.walk.k, s.t
    xy = s.walk.built.params.plant.kin_state.xy.copy()
    history = s.arrays()["body_pose"][:k].copy()
    s.request("pcrg", "cc")
    s.request("pi_ki", 0.1)
    s.advance(1)
    assert s.cfg.pcrg == "cc" and s.cfg.pi_ki == 0.1 and s.walk.built.params.loop.kind > 0
    assert s.t == pytest.approx(t + s.cfg.dt)
    step = np.linalg.norm(s.walk.built.params.plant.kin_state.xy - xy)
    assert step < 0.01            # one step of walking, not a jump back to the start
    a = s.arrays()
    assert np.array_equal(a["body_pose"][:k], history)   # the window so far is kept
    assert "pcrg" in a and len(a["pcrg"]) == k + 1


def test_foot_path_control_changes_the_stroke():
    s = _session()
    s.advance(50)
    v0 = _speed(s, 100)
    walk = s.walk
    s.request("stroke_mm", 30.0)
    s.advance(int(2 / s.cfg.frequency_hz / s.cfg.dt))
    assert s.cfg.stroke_mm == 30.0 and s.walk.setpoints.stroke_mm == 30.0
    assert s.walk is walk   # Walk.set_foot_path on the running walk, not a rebuild
    assert _speed(s, 100) == pytest.approx(0.5 * v0, rel=0.08)


def test_a_control_out_of_reach_is_refused_and_the_walk_goes_on():
    s = _session()
    s.advance(10)
    s.request("stroke_mm", 900.0)
    s.advance(5)
    assert "stroke_mm" in s.status and s.cfg.stroke_mm == 60.0
    assert s.walk.k == 16
    s.request("frequency_hz", 0.7)
    s.advance(1)
    assert s.status == "" and s.cfg.frequency_hz == 0.7


def test_pause_step_reset():
    s = _session()
    s.request("pause")
    assert s.advance(10) == 0
    s.request("step")
    assert s.advance(10) == 1
    s.request("resume")
    s.request("frequency_hz", 0.8)
    assert s.advance(10) == 10
    s.request("reset")
    s.advance(0)
    assert s.t == 0.0 and s.walk.k == 1 and s.cfg.frequency_hz == 0.8   # a fresh walk of the controls in force


def test_rolling_window_keeps_the_walk_going_with_bounded_memory():
    s = LiveSession(WalkConfig(), window_s=2.0, keep_s=0.5)
    s.advance(400)   # 8 s of walking in a 2 s window
    a = s.arrays()
    assert s.t == pytest.approx(8.0)
    assert len(a["t"]) <= 101 and a["t"][-1] == pytest.approx(8.0)
    assert np.all(np.diff(a["t"]) > 0)
    assert np.all(np.isfinite(a["ssm_m"])) and np.all(a["ssm_best_m"] >= a["ssm_m"] - 1e-9)


def test_config_toml_runs_as_cpgait_walk_config(tmp_path):
    s = _session(robot="hexapod", gait="tripod")
    for name, value in (("frequency_hz", 0.8), ("beta", 0.55), ("df_mm", (5.0, 2.0)), ("pcrg", "cc")):
        s.request(name, value)
    s.advance(3)
    path = tmp_path / "view.toml"
    path.write_text(s.config_toml())
    back = resolve(from_dict(read_config_file(path)))
    assert back == s.cfg
    assert main(["walk", "--config", str(path), "--duration", "1", "--out", str(tmp_path / "run"), "--quiet"]) == 0


def test_live_view_refuses_what_it_cannot_drive():
    from cpgait.errors import CpgaitError
    with pytest.raises(CpgaitError, match="--switch-to"):
        LiveSession(WalkConfig(switch_to="trot", switch_at_s=1.0))


# ---- the step view ----------------------------------------------------------------------------------

def test_step_view_feet_are_the_traces_feet_and_the_support_its_polygon():
    s = _session(robot="hexapod", gait="tripod")
    s.advance(37)
    a = s.arrays()
    k = len(a["t"]) - 1
    v = step_view(s.robot, a, k, 20)
    # FK of the recorded joint angles placed by the recorded body pose = the recorded feet (world)
    assert np.allclose(v.links[:, -1], a["feet_world"][k], atol=1e-9)
    # the coxa joints are the mounts
    assert np.allclose(v.links[:, 0], to_world(np.array(s.robot.mount_xyz_m), a["body_pose"][k]))
    hull = support_polygon(a["feet_world"][k][:, :2], a["contact"][k])
    assert np.allclose(v.support[:, :2], hull) and v.trails.shape == (6, 20, 3)
    w = plot_window(a, k, 30)
    assert w["stance"].shape == (6, 30) and not w["measured"]


def test_link_points_lie_on_the_leg_lengths():
    s = _session()
    q = s.arrays()["q"][0]
    p = link_points_body(s.robot, q)
    leg = s.robot.leg
    seg = np.linalg.norm(np.diff(p, axis=1), axis=2)
    assert np.allclose(seg, [leg.coxa_m, leg.femur_m, leg.tibia_m])


# ---- replay ----------------------------------------------------------------------------------------------

def test_trace_columns_read_back_as_the_arrays():
    r = run_walk(WalkConfig(duration_s=1.0))
    cols = trace_columns(r.arrays, r.robot.leg_names)
    back = arrays_from_columns(cols, r.robot.leg_names)
    for name, v in back.items():
        want = r.arrays[name]
        if name == "com_world":
            want = want[:, :2]
        assert np.array_equal(v, want), name


def test_replay_of_a_run_folder(tmp_path):
    out = tmp_path / "run"
    assert main(["walk", "--robot", "hexapod", "--gait", "tripod", "--duration", "2", "--out", str(out), "--quiet"]) == 0
    r = load_folder(out)
    assert r.robot.name == "hexapod" and r.metrics["gait"] == "tripod"
    k = r.index_at(1.234)
    assert r.t[k] <= 1.234 < r.t[k + 1]
    v = step_view(r.robot, r.arrays, k, 10)
    # the pose from trace.csv (6 digits) agrees with the feet it recorded
    assert np.allclose(v.links[:, -1], r.arrays["feet_world"][k], atol=1e-5)


@pytest.mark.parametrize("backend", ["ssc32", pytest.param("mujoco", marks=pytest.mark.physics)])
def test_replay_of_ssc32_and_mujoco_run_folders(tmp_path, backend):
    out = tmp_path / "run"
    extra = ["--dry-run", str(tmp_path / "ssc.bin")] if backend == "ssc32" else []
    assert main(["walk", "--backend", backend, *extra, "--duration", "1.5", "--out", str(out), "--quiet"]) == 0
    r = load_folder(out)
    assert r.config.backend == backend
    assert ("pulses" in r.arrays) == (backend == "ssc32") and ("force" in r.arrays) == (backend == "mujoco")
    k = r.index_at(1.0)
    v = step_view(r.robot, r.arrays, k, 10)
    assert np.allclose(v.body_xyz, r.arrays["body_pose"][k, :3])
    if backend == "mujoco":   # the measured COP on the ground; the FK feet within the foot's servo error
        assert v.cop is not None and plot_window(r.arrays, k, 20)["measured"]
        assert np.abs(v.links[:, -1] - r.arrays["feet_world"][k]).max() < 0.01


def test_replay_of_a_store_trial_walks_it_again(tmp_path):
    from cpgait.experiments.store import Store
    cfg = resolve(WalkConfig(duration_s=1.0, beta=0.8))
    stored = run_walk(cfg).metrics
    with Store.open_for_sweep(tmp_path, "s1", 1, {"trials": []}) as store:
        store.write("t0", 0, cfg.to_flat_dict(), {"status": "ok", "metrics": stored, "wall_s": 0.1})
    r = load(tmp_path, "t0")
    assert r.metrics["ssm_mean_mm"] == pytest.approx(stored["ssm_mean_mm"])   # the same deterministic run
    assert r.config == cfg
    from cpgait.errors import CpgaitError
    with pytest.raises(CpgaitError, match="--trial"):
        load(tmp_path)
    with pytest.raises(CpgaitError, match="not in the results store"):
        load(tmp_path, "nope")


# ---- the command line --------------------------------------------------------------------------------

def _one_line_error(capsys, argv, *words):
    try:
        status = main(argv)
    except SystemExit as exc:   # argparse's own errors exit from the parser
        status = exc.code
    assert status == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("cpgait view: error:") and "Traceback" not in err
    for w in words:
        assert w in err
    return err


def test_view_flag_errors_are_one_line(capsys, tmp_path):
    pytest.importorskip("viser")
    _one_line_error(capsys, ["view", "--frequency", "x"], "--frequency")
    _one_line_error(capsys, ["view", "--bogus"], "--bogus")
    _one_line_error(capsys, ["view", "--port", "70000"], "--port 70000")
    _one_line_error(capsys, ["view", "--trial", "a"], "--trial", "--replay")
    _one_line_error(capsys, ["view", "--replay", str(tmp_path / "none")], "--replay")
    _one_line_error(capsys, ["view", "--backend", "ssc32", "--port", "0"], "--backend")
    _one_line_error(capsys, ["view", "--host", "no.such.host.invalid"], "--host")
    _one_line_error(capsys, ["view", "--draw", "boxes"], "--draw", "model", "links")


def test_view_busy_port_is_one_line(capsys):
    pytest.importorskip("viser")
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        sock.listen(1)
        port = sock.getsockname()[1]
        _one_line_error(capsys, ["view", "--port", str(port)], f"--port {port}", "in use")


# ---- the apps without a browser (the server, its loop, what it would show) -----------------------------

def test_live_app_steps_in_real_time_draws_and_saves_its_config(tmp_path):
    pytest.importorskip("viser")
    import time

    from cpgait.viewer.app import LiveApp
    app = LiveApp(LiveSession(WalkConfig()), host="127.0.0.1", port=0, save_dir=tmp_path).start()
    try:
        assert app.url.startswith("http://127.0.0.1:") and app.port > 0
        t0 = time.monotonic()
        time.sleep(1.5)
        st = app.state()
        assert st["t"] == pytest.approx(time.monotonic() - t0, abs=0.5)   # real time
        assert st["fps"] > 10 and st["shown_t"] > 0.5
        assert np.allclose(st["feet"], app.session.arrays()["feet_world"][-1], atol=0.05)
        app.session.request("frequency_hz", 0.9)
        time.sleep(0.2)
        assert app.state()["controls"]["frequency_hz"] == 0.9
        app.session.request("gait", "trot")   # the trot takes its own beta: the beta slider follows
        time.sleep(0.3)
        assert app.session.cfg.gait == "trot" and app.panel.beta.value == pytest.approx(app.session.cfg.beta)
        app._save(None)
        assert app.saved.parent == tmp_path
        assert resolve(from_dict(read_config_file(app.saved))).frequency_hz == 0.9
    finally:
        app.stop()


def test_replay_app_shows_the_row_of_a_time(tmp_path):
    pytest.importorskip("viser")
    from cpgait.viewer.app import ReplayApp
    out = tmp_path / "run"
    assert main(["walk", "--duration", "2", "--out", str(out), "--quiet"]) == 0
    r = load_folder(out)
    app = ReplayApp(r, host="127.0.0.1", port=0)
    try:
        app.show(1.5)
        k = r.index_at(1.5)
        assert app.state()["row"] == k and np.allclose(app.state()["body"], r.arrays["body_pose"][k, :3])
    finally:
        app.stop()


def test_scene_ground_of_each_terrain():
    viser = pytest.importorskip("viser")
    from cpgait.robots import get_robot
    from cpgait.terrain import make_terrain
    from cpgait.viewer.scene import SceneView
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        uneven = make_terrain("uneven", roughness_mm=10.0, terrain_seed=3)
        g = SceneView(server, get_robot("hexapod"), uneven).ground
        assert np.allclose(np.asarray(g.vertices)[:, 2], uneven.heights().ravel(), atol=1e-8)   # float32 on the page
        slope = make_terrain("slope", slope_rad=0.05)
        w = np.asarray(SceneView(server, get_robot("quadruped"), slope).ground.wxyz)
        # the grid's +x axis turned up by the slope: rotating (1, 0, 0) by the quaternion gives z = sin(slope)
        x_up = 2.0 * (w[1] * w[3] - w[0] * w[2])
        assert x_up == pytest.approx(np.sin(0.05))
    finally:
        server.stop()


def test_the_core_and_the_viewer_state_never_import_viser():
    import subprocess
    import sys
    code = ("import sys, cpgait.cli, cpgait.pipeline.walk, cpgait.viewer.session, cpgait.viewer.replay, "
            "cpgait.viewer.frame; cpgait.cli.build_parser(); print('viser' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


# ---- the robot drawn with the MuJoCo model's geometry ------------------------------------------------------

def _drawn_geom_poses(drawing):
    """World positions ``(G, 3)`` and rotations ``(G, 3, 3)`` of a ModelDrawing's geoms, as the page
    was sent them: each batch's instance poses."""
    def rot(w):
        w0, x, y, z = np.asarray(w, dtype=float) / np.linalg.norm(w)
        return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w0 * z), 2 * (x * z + w0 * y)],
                         [2 * (x * y + w0 * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w0 * x)],
                         [2 * (x * z - w0 * y), 2 * (y * z + w0 * x), 1 - 2 * (x * x + y * y)]])
    n = len(drawing.geometry.geoms)
    pos, mat = np.zeros((n, 3)), np.zeros((n, 3, 3))
    for batch, idx in zip(drawing.batches, drawing.members):
        pos[idx] = np.asarray(batch.batched_positions, dtype=float)
        mat[idx] = [rot(w) for w in np.asarray(batch.batched_wxyzs)]
    return pos, mat


@pytest.mark.physics
def test_model_drawing_is_mujocos_geometry_at_a_walk_step():
    """The drawn geoms at a MuJoCo walk's measured pose are where MuJoCo puts them, and the feet are
    where cpgait's FK puts them."""
    viser = pytest.importorskip("viser")
    import mujoco

    from cpgait.backends.mujoco.backend import quat_to_rpy
    from cpgait.viewer.scene import AIR_RGB, CONTACT_RGB, SceneView
    s = _session(robot="hexapod", gait="tripod", backend="mujoco", frequency_hz=0.8)
    s.advance(45)   # mid-walk: legs in transfer, the body rolled and pitched a little
    be = s.walk.backend
    m, d = be.model, be.data
    # mjData's positions (geom_xpos, xpos) are of the state the sensing read: mj_step computes them
    # before it integrates, and the measured angles are that state's (cpgait.backends.mujoco.kernel)
    body = be._body
    a = {k: np.array(v) for k, v in s.arrays().items()}
    k = len(a["t"]) - 1
    a["q"][k] = be.sense.q                                     # the measured joint angles (cpgait's)
    a["body_pose"][k] = [*d.xpos[body], *quat_to_rpy(d.xquat[body])]
    assert not np.allclose(a["contact"][k], True) and np.abs(a["body_pose"][k][3:5]).max() > 1e-4
    v = step_view(s.robot, a, k, 10)
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        scene = SceneView(server, s.robot, drawing="model")
        scene.draw(v)
        dr = scene.robot_drawing
        pos, mat = _drawn_geom_poses(dr)
        ids = [m.geom(g.name).id for g in dr.geometry.geoms]
        assert np.allclose(pos, d.geom_xpos[ids], atol=1e-6)   # float32 on the page
        assert np.allclose(mat, d.geom_xmat[ids].reshape(-1, 3, 3), atol=1e-6)
        assert {g.name for g in dr.geometry.geoms} >= {"body_visual", "LF_tibia_visual", "RH_foot"}
        feet = np.array([pos[j] for j, g in enumerate(dr.geometry.geoms) if g.foot >= 0])
        assert len(feet) == 6
        assert np.abs(feet - v.links[:, -1]).max() < 1e-6 < be.foot_radius_m   # cpgait's FK of the same angles
        assert np.abs(feet - be.sense.feet).max() < be.foot_radius_m           # the measured foot sites
        # the feet coloured by contact: green down, orange in the air
        colours = {g.foot: tuple(int(c) for c in batch.batched_colors[i]) for batch, idx in zip(dr.batches, dr.members)
                   for i, g in enumerate(dr.geometry.geoms[j] for j in idx) if g.foot >= 0}
        assert [colours[i] for i in range(6)] == [CONTACT_RGB if c else AIR_RGB for c in v.contact]
    finally:
        server.stop()
        s.close()


def test_model_drawing_batches_each_shape_and_links_stay_an_option():
    viser = pytest.importorskip("viser")
    pytest.importorskip("mujoco")
    from cpgait.viewer.scene import LinkDrawing, ModelDrawing, SceneView
    s = _session(robot="quadruped")
    s.advance(30)
    a = s.arrays()
    v = step_view(s.robot, a, len(a["t"]) - 1, 10)
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        model = SceneView(server, s.robot)   # the default with mujoco installed
        assert isinstance(model.robot_drawing, ModelDrawing)
        dr = model.robot_drawing
        # body box, coxa, femur, tibia, foot: 5 shapes, each leg's link an instance of its shape
        assert len(dr.batches) == 5 and sorted(len(i) for i in dr.members) == [1, 4, 4, 4, 4]
        model.draw(v)
        pos, _ = _drawn_geom_poses(dr)
        feet = np.array([pos[j] for j, g in enumerate(dr.geometry.geoms) if g.foot >= 0])
        assert np.allclose(feet, v.links[:, -1], atol=1e-6)   # cpgait's FK feet (float32 on the page)
        body = [j for j, g in enumerate(dr.geometry.geoms) if g.name == "body_visual"]
        assert np.allclose(pos[body], v.body_xyz, atol=1e-6)
        links = SceneView(server, s.robot, drawing="links")
        assert isinstance(links.robot_drawing, LinkDrawing)
        links.draw(v)
        assert np.allclose(links.robot_drawing.feet.points, v.links[:, -1], atol=1e-3)   # float16 on the page
        with pytest.raises(Exception, match="--draw boxes"):
            SceneView(server, s.robot, drawing="boxes")
    finally:
        server.stop()


def test_model_geometry_of_an_imported_robot_has_its_feet_at_the_fk_feet(tmp_path):
    pytest.importorskip("mujoco")
    from pathlib import Path

    from cpgait.backends.mujoco.geometry import ModelGeometry
    from cpgait.robots import get_robot
    from cpgait.viewer.frame import quat_wxyz_rpy
    out = tmp_path / "dog.toml"
    assert main(["robots", "--import", str(Path(__file__).parent / "models" / "dog12.xml"), "--out", str(out), "--no-check-walk"]) == 0
    robot = get_robot(str(out))
    g = ModelGeometry(robot)
    feet = {x.foot: j for j, x in enumerate(g.geoms) if x.foot >= 0}
    assert sorted(feet) == [0, 1, 2, 3] and len(g.geoms) > 4   # the model's own links drawn beside its toes
    rng = np.random.default_rng(5)
    lo, hi = np.array(robot.leg.lower_rad), np.array(robot.leg.upper_rad)
    q = robot.neutral_q() + rng.uniform(-0.15, 0.15, (4, 3))
    q = np.clip(q, lo, hi)
    pose = np.array([0.3, -0.1, 0.32, 0.1, -0.08, 0.7])
    pos, _ = g.pose(pose[:3], quat_wxyz_rpy(pose[3:]), q)
    fk = to_world(link_points_body(robot, q)[:, -1], pose)
    assert np.abs(pos[[feet[i] for i in range(4)]] - fk).max() < 1e-6


@pytest.mark.physics
def test_the_push_moves_the_mujoco_body_sideways_and_is_refused_on_the_kinematic_walker():
    from cpgait.viewer.session import PUSH_MPS
    ends = []
    for push in (False, True):
        s = _session(backend="mujoco")
        s.advance(60)
        if push:
            s.request("push")
            s.apply_pending()
            assert s.status.startswith(f"pushed: {PUSH_MPS:g} m/s to the left")
        s.advance(25)
        ends.append(s.walk.tr.body_pose[s.walk.k - 1].copy())
        assert s.stopped is None   # the loop recovers: no fall
        s.close()
    assert ends[1][1] - ends[0][1] > 0.02   # 20 mm further left after 0.5 s
    k = _session()
    k.request("push")
    k.apply_pending()
    assert "kinematic walker cannot" in k.status
    k.close()


def test_force_arrows_rise_from_the_feet_by_the_measured_forces_and_switch_off():
    viser = pytest.importorskip("viser")
    from cpgait.viewer.scene import FORCE_ARROW_M, SceneView, robot_mass_kg
    s = _session(backend="mujoco")
    s.advance(30)
    a = {k: np.array(v) for k, v in s.arrays().items()}
    k = len(a["t"]) - 1
    v = step_view(s.robot, a, k, 10)
    assert v.forces is not None and np.allclose(v.forces, a["force"][k])
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        scene = SceneView(server, s.robot)
        scene.draw(v)
        seg = np.asarray(scene.forces.points)
        share = robot_mass_kg(s.robot) * 9.81 / s.robot.n_legs
        assert scene.forces.visible
        assert np.allclose(seg[:, 0], a["feet_world"][k], atol=1e-6)
        assert np.allclose(seg[:, 1, 2] - seg[:, 0, 2], FORCE_ARROW_M * np.maximum(a["force"][k], 0) / share, atol=1e-6)
        scene.show_forces = False
        scene.draw(v)
        assert not scene.forces.visible
        kin = _session()
        scene.show_forces = True
        scene.draw(step_view(kin.robot, {kk: np.array(vv) for kk, vv in kin.arrays().items()}, 0, 10))
        assert not scene.forces.visible   # nothing measured: no arrows
        kin.close()
    finally:
        server.stop()
        s.close()
