"""The Gymnasium environments (cpgait.envs): API conformance, seeding, the action's effect, truncation
and the MuJoCo variant's frames."""

import os

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium", reason="gymnasium is not installed (pip install cpgait[rl])")

import cpgait.envs  # noqa: E402,F401  (registers the ids)
from gymnasium.utils.env_checker import check_env  # noqa: E402

from cpgait.pipeline.config import WalkConfig  # noqa: E402
from cpgait.pipeline.walk import run_walk  # noqa: E402

KIN = "cpgait/QuadrupedKinematic-v0"


A = {name: i for i, (name, _) in enumerate(cpgait.envs.walker.PARAMETERS)}


def _act(**kw):
    a = np.zeros(len(A), dtype=np.float32)
    for k, v in kw.items():
        a[A[k]] = v
    return a


def _episode(env, action, n, seed=0):
    env.reset(seed=seed)
    out = [env.step(np.asarray(action, dtype=np.float32)) for _ in range(n)]
    return out


def _mean_speed(steps, skip=20):
    return float(np.mean([s[4]["speed_mps"] for s in steps[skip:]]))


@pytest.mark.filterwarnings("ignore:.*Box observation space")
@pytest.mark.parametrize("env_id", sorted(cpgait.envs.ENV_IDS))
def test_check_env_and_a_random_policy_for_1000_steps(env_id):
    if "Kinematic" not in env_id:
        os.environ.setdefault("MUJOCO_GL", "egl")
    env = gymnasium.make(env_id)
    check_env(env.unwrapped)
    n = env.unwrapped.n_legs
    assert env.observation_space.shape == (8 * n + 12,) and env.action_space.shape == (7,)
    env.action_space.seed(0)
    obs, _ = env.reset(seed=0)
    episodes = steps = 0
    for _ in range(1000):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        steps += 1
        assert env.observation_space.contains(obs) and np.isfinite(obs).all() and np.isfinite(reward)
        if terminated or truncated:
            episodes += 1
            obs, _ = env.reset()
    assert steps == 1000 and episodes >= 1000 // cpgait.envs.MAX_EPISODE_STEPS - 1
    env.close()


def test_a_robot_toml_file_and_walk_sections_are_taken(tmp_path):
    from importlib.resources import files
    text = (files("cpgait") / "data" / "robots" / "octopod.toml").read_text()
    path = tmp_path / "my_octopod.toml"
    path.write_text(text)
    env = gymnasium.make("cpgait/QuadrupedKinematic-v0", robot=str(path),
                         walk={"gait": {"gait": "wave", "beta": 0.8}, "spatial": {"stroke_mm": 40.0}})
    obs, _ = env.reset(seed=0)
    assert env.unwrapped.n_legs == 8 and obs.shape == (8 * 8 + 12,)
    cfg = env.unwrapped._walk.built.cfg
    assert (cfg.gait, cfg.beta, cfg.stroke_mm) == ("wave", 0.8, 40.0)
    assert np.isfinite(env.step(env.action_space.sample())[1])


def test_reset_is_deterministic_by_seed():
    env = gymnasium.make(KIN)
    a = [o for o, *_ in _episode(env, _act(), 5, seed=7)]
    b = [o for o, *_ in _episode(env, _act(), 5, seed=7)]
    c = [o for o, *_ in _episode(env, _act(), 5, seed=8)]
    np.testing.assert_array_equal(np.array(a), np.array(b))
    assert not np.array_equal(np.array(a), np.array(c))   # phase_jitter drawn from the seed


def test_zero_action_walks_the_default_walk():
    env = gymnasium.make(KIN)
    steps = _episode(env, _act(), 200)
    walk = run_walk(WalkConfig(duration_s=20.0, phase_jitter=0.02)).metrics["speed_mps"]
    assert _mean_speed(steps) == pytest.approx(walk, rel=0.03)
    for key in ("reward_track", "reward_energy", "reward_margin", "ssm_m", "energy_j"):
        assert np.isfinite(steps[-1][4][key])
    assert steps[-1][1] == pytest.approx(sum(steps[-1][4][k] for k in ("reward_track", "reward_energy",
                                                                       "reward_margin")))


def test_frequency_and_stroke_actions_scale_the_speed():
    env = gymnasium.make(KIN)
    base = _mean_speed(_episode(env, _act(), 100))
    fast = _episode(env, _act(frequency=1.0), 100)
    assert fast[-1][0][-8] == pytest.approx(0.75)   # 1.5 x the default 0.5 Hz
    assert _mean_speed(fast) == pytest.approx(1.5 * base, rel=0.05)
    long = _episode(env, _act(stroke=1.0), 100)
    assert long[-1][0][-7] == pytest.approx(90.0)   # 1.5 x the default 60 mm
    assert _mean_speed(long, 40) == pytest.approx(1.5 * base, rel=0.05)


def test_step_height_action_lifts_the_swing_feet_higher():
    env = gymnasium.make(KIN).unwrapped
    _episode(env, _act(step_height=1.0), 60)
    tr, k = env._walk.tr, env._walk.k
    late = slice(k // 2, k)
    swing = ~tr.contact[late]
    assert tr.feet_world[late][swing][:, 2].max() == pytest.approx(0.045, abs=1e-3)


def test_turn_action_turns_the_robot_its_way():
    env = gymnasium.make(KIN).unwrapped
    yaw = {}
    for a in (-1.0, 1.0):
        _episode(env, _act(turn_rate=a), 100)
        yaw[a] = env._walk.tr.body_pose[env._walk.k - 1, 5]
    assert yaw[1.0] > 0.3 and yaw[-1.0] < -0.3


def test_df_action_sets_the_displacement_factor():
    env = gymnasium.make(KIN, pcrg="none")   # without a loop the DF is the action's set-point
    obs = _episode(env, _act(df_x=0.5, df_y=-1.0), 3)[-1][0]
    np.testing.assert_allclose(obs[-4:-2], [10.0, -20.0], atol=1e-4)
    df = env.unwrapped._walk.tr.df[: env.unwrapped._walk.k]
    np.testing.assert_allclose(df[-1], [0.010, -0.020])


def test_df_action_moves_the_df_with_the_stability_loop_on():
    # the loop (default BFP) settles with its DF moved by the set-point's move, not pulled back
    env = gymnasium.make(KIN).unwrapped
    mean = {}
    for a in (-1.0, 0.0, 1.0):
        _episode(env, _act(df_y=a), 100)
        w = env._walk
        mean[a] = 1e3 * w.tr.df[w.k // 2:w.k, 1].mean()
    assert mean[1.0] - mean[0.0] > 12.0 and mean[0.0] - mean[-1.0] > 12.0   # of the +-20 mm asked


def test_beta_action_takes_effect_at_touch_down():
    env = gymnasium.make(KIN)
    steps = _episode(env, _act(beta=1.0), 30)   # 3 s: every leg touched down
    assert steps[-1][0][-5] == pytest.approx(0.95)


def test_residual_mode_adds_joint_offsets_to_the_references():
    env = gymnasium.make(KIN, action_mode="residual", pcrg="none").unwrapped
    assert env.action_space.shape == (12,)
    zero = _episode(env, np.zeros(12), 5)[-1][0]
    a = np.zeros(12, dtype=np.float32)
    a[1] = 0.5   # leg 0's femur +0.1 rad
    env.reset(seed=0)
    got = [env.step(a) for _ in range(5)][-1][0]
    q = slice(5 * 4 + 4, 8 * 4 + 4)
    diff = got[q] - zero[q]
    assert diff[1] == pytest.approx(0.1, abs=1e-6) and np.abs(np.delete(diff, 1)).max() < 1e-6


@pytest.mark.parametrize("mode,size", [("full", 8 * 4 + 12), ("blind", 6 * 4 + 12), ("cpg", 3 * 4 + 8)])
def test_observation_modes(mode, size):
    env = gymnasium.make(KIN, obs_mode=mode).unwrapped
    obs, _ = env.reset(seed=0)
    full = gymnasium.make(KIN).unwrapped
    ref, _ = full.reset(seed=0)
    assert obs.shape == (size,) == env.observation_space.shape
    names = env.obs_names
    assert names == [full.obs_names[i] for i in env._obs_rows]
    np.testing.assert_array_equal(obs, ref[env._obs_rows])
    assert names[-1] == "command_speed" and ("contact_leg0" in names) == (mode == "full")


def test_command_speed_is_sampled_per_episode_from_its_range():
    env = gymnasium.make(KIN, command_range_mps=(0.01, 0.05))
    cmds = {env.reset(seed=s)[1]["command_speed_mps"] for s in range(5)}
    assert len(cmds) == 5 and all(0.01 <= c <= 0.05 for c in cmds)
    assert env.reset(seed=0, options={"command_speed_mps": 0.02})[1]["command_speed_mps"] == 0.02


def test_truncation_at_max_episode_steps():
    env = gymnasium.make(KIN, max_episode_steps=7)
    steps = _episode(env, _act(), 7)
    assert [s[3] for s in steps] == [False] * 6 + [True]
    assert not any(s[2] for s in steps)


@pytest.mark.parametrize("bad", [np.zeros(3), _act(beta=2.0), _act(frequency=np.nan)])
def test_bad_action_is_refused(bad):
    env = gymnasium.make(KIN)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"^action .*expected 7 finite numbers in \[-1, 1\]$"):
        env.unwrapped.step(bad)


@pytest.mark.parametrize("kw,match", [
    ({"strok_mm": 40.0}, "strok"),
    ({"render_mode": "rgb_array"}, "render_mode"),
    ({"action_mode": "joints"}, "action_mode='joints'"),
    ({"obs_mode": "vision"}, "obs_mode='vision'"),
    ({"decimation": 0}, "decimation=0"),
    ({"stroke_span": 1.5}, "stroke_span=1.5"),
    ({"df_span_mm": 150.0}, "leaves the workspace"),
    ({"frequency_hz": -1.0}, "frequency"),
    ({"horizon": 10**6}, r"horizon=1000000: must be an integer in \[1, 199999\]"),
])
def test_bad_keyword_is_refused_in_one_line(kw, match):
    with pytest.raises(ValueError, match=match) as exc:
        gymnasium.make(KIN, **kw)
    assert "\n" not in str(exc.value)


@pytest.mark.physics
@pytest.mark.filterwarnings("ignore:.*Box observation space")
def test_mujoco_steps_and_renders_with_the_video_overlays():
    os.environ.setdefault("MUJOCO_GL", "egl")
    env = gymnasium.make("cpgait/Quadruped-v0", render_mode="rgb_array", render_size=(96, 128))
    steps = _episode(env, _act(), 20)
    assert not any(s[2] for s in steps)
    assert all(s[4]["energy_j"] > 0 for s in steps)
    assert np.ptp(steps[-1][0][16:20]) > 0   # foot forces measured
    frame = env.render()
    assert frame.shape[1:] == (128, 3) and frame.shape[0] > 96 and frame.dtype == np.uint8
    scene, strip = frame[:96], frame[96:]
    assert scene.std() > 5
    assert (strip.reshape(-1, 3) == (30, 30, 30)).all(axis=1).any()   # the gait strip's contact cells
    env.close()
    assert env.unwrapped._backend is None


def test_make_vec_async_with_two_workers():
    envs = gymnasium.make_vec(KIN, num_envs=2, vectorization_mode="async")
    try:
        obs, _ = envs.reset(seed=0)
        assert obs.shape == (2, 8 * 4 + 12)
        for _ in range(5):
            obs, reward, term, trunc, info = envs.step(np.zeros((2, 7), dtype=np.float32))
        assert reward.shape == (2,) and np.isfinite(reward).all()
        assert not np.array_equal(obs[0], obs[1])   # seeds 0 and 1
    finally:
        envs.close()


def test_an_episode_longer_than_the_default_trace_runs_on():
    env = gymnasium.make(KIN, max_episode_steps=600, decimation=1)
    steps = _episode(env, _act(), 600)
    assert [s[3] for s in steps].index(True) == 599 and env.unwrapped._walk.k == 601


def test_stepping_past_the_horizon_is_refused_not_a_crash():
    env = gymnasium.make(KIN, horizon=3, max_episode_steps=10).unwrapped
    env.reset(seed=0)
    zero = np.zeros(env.action_space.shape, dtype=np.float32)
    results = [env.step(zero) for _ in range(3)]
    assert results[-1][3] and not any(r[3] for r in results[:-1])   # truncated at its own horizon
    with pytest.raises(RuntimeError, match="horizon of 3"):
        env.step(zero)


def test_make_vec_steps_robots_on_threads_exactly_as_single_envs():
    """The registered vector entry point: each robot walks as a CpgaitEnv of seed s + i would,
    with the same actions, whatever the threads' order; its episodes end and autoreset."""
    from cpgait.envs.vector import CpgaitVectorEnv
    rng = np.random.default_rng(3)
    actions = rng.uniform(-1, 1, (12, 3, 7)).astype(np.float32)
    vec = gymnasium.make_vec(KIN, num_envs=3, max_episode_steps=10, decimation=3, threads=2)
    assert isinstance(vec, CpgaitVectorEnv) and vec.threads == 2 and len(vec._groups) == 2
    got = [vec.reset(seed=7)[0]] + [vec.step(a) for a in actions]
    vec.close()
    for i in range(3):
        env = gymnasium.make(KIN, max_episode_steps=10, decimation=3)
        obs, _ = env.reset(seed=7 + i)
        np.testing.assert_array_equal(got[0][i], obs)
        for j in range(10):
            obs, reward, term, trunc, info = env.step(actions[j, i])
            o, r, te, tr, inf = got[j + 1]
            np.testing.assert_array_equal(o[i], obs)
            assert r[i] == reward and te[i] == term and tr[i] == trunc and inf["speed_mps"][i] == info["speed_mps"]
        assert trunc   # the 10th step truncates ...
        o, r, te, tr, _ = got[11]   # ... the 11th resets, ignoring its action: reward 0, a reset observation
        assert r[i] == 0.0 and not te[i] and not tr[i] and o[i][-1] == obs[-1]
        assert not np.array_equal(got[12][0][i], got[11][0][i])   # and the 12th walks on
        env.close()


def test_the_batched_controller_steps_as_the_walks_own_run_to():
    """The kinematic env's policy step (one call of the batched controller, observation included)
    gives what the walk's run_to and the observation kernel called from Python give, action for
    action (a new action changes the stages: new Params, so the robot is put in again), over an
    episode that outgrows its first trace, and a second episode."""
    rng = np.random.default_rng(5)
    held = rng.uniform(-1, 1, (29, 7)).astype(np.float32)
    held[::3] = 0.0
    actions = np.repeat(held, 10, axis=0)   # 290 policy steps, a new action every 10
    envs = [gymnasium.make("cpgait/HexapodKinematic-v0", decimation=1).unwrapped for _ in range(2)]
    envs[1].batched = False   # the walk's own path
    assert envs[0].batched and envs[0]._batch is not None
    for episode, n in enumerate((290, 30)):
        first = [env.reset(seed=11 + episode)[0] for env in envs]
        np.testing.assert_array_equal(*first)
        for a in actions[:n]:
            (o0, r0, te0, tr0, i0), (o1, r1, te1, tr1, i1) = (env.step(a) for env in envs)
            np.testing.assert_array_equal(o0, o1)
            assert (r0, te0, tr0) == (r1, te1, tr1) and i0 == i1
        assert envs[0]._walk.k == envs[1]._walk.k == 1 + n
        if episode == 0:
            assert envs[0]._walk.n_steps > 251   # the trace grew: the batch took the new one


@pytest.mark.parametrize("kw, match", [({"num_envs": 0}, "num_envs=0"), ({"num_envs": 10**6}, "num_envs=1000000"),
                                       ({"num_envs": 2, "threads": 0}, "threads=0"),
                                       ({"num_envs": 2, "max_episode_steps": 10**6}, "max_episode_steps=1000000"),
                                       ({"num_envs": 2, "render_mode": "rgb_array"}, "render_mode")])
def test_vector_bad_keywords_are_refused(kw, match):
    from cpgait.envs.vector import CpgaitVectorEnv
    with pytest.raises(ValueError, match=match):
        CpgaitVectorEnv(robot="quadruped", backend="kinematic", **kw)


def test_vector_bad_actions_are_refused_in_one_line():
    vec = gymnasium.make_vec(KIN, num_envs=2)
    vec.reset(seed=0)
    with pytest.raises(ValueError, match=r"expected shape \(2, 7\)"):
        vec.step(np.zeros((3, 7), dtype=np.float32))
    bad = np.zeros((2, 7), dtype=np.float32)
    bad[1, 2] = np.nan
    with pytest.raises(ValueError, match="expected 7 finite numbers"):
        vec.step(bad)
    vec.close()


def test_dt_render_fps_and_finite_observation_bounds_as_gymnasium_s_mujoco_envs():
    env = gymnasium.make(KIN)
    try:
        u = env.unwrapped
        assert u.dt == pytest.approx(u.decimation / u._cfg0.control_hz) and env.metadata["render_fps"] == pytest.approx(1 / u.dt)
        space = env.observation_space
        names = u.obs_names
        bounded = {n for n, lo, hi in zip(names, space.low, space.high) if np.isfinite(lo) and np.isfinite(hi)}
        assert {"cos_phase_leg0", "sin_phase_leg0", "planned_leg0", "contact_leg0", "roll", "pitch",
                "frequency", "stroke", "beta"} <= bounded
        assert space.low[names.index("force_leg0")] == 0.0 and not np.isfinite(space.high[names.index("force_leg0")])
        env.reset(seed=3)
        for _ in range(60):
            obs, _r, term, trunc, _i = env.step(env.action_space.sample())
            assert space.contains(obs), [(n, v) for n, v, lo, hi in zip(names, obs, space.low, space.high)
                                         if not lo <= v <= hi]
            if term or trunc:
                env.reset()
    finally:
        env.close()


def test_a_mistyped_keyword_names_the_environment_s_own_keywords():
    with pytest.raises(ValueError) as exc:
        gymnasium.make(KIN, obs_mod="full")
    text = str(exc.value)
    assert "unknown keyword 'obs_mod'" in text and "did you mean obs_mode" in text
    assert "the environment's keywords: robot, backend, walk, action_mode, obs_mode" in text and "stroke_mm" in text
    assert "\n" not in text


def test_human_render_mode_is_refused_in_one_line_without_a_display(monkeypatch):
    import sys
    if sys.platform in ("darwin", "win32"):
        pytest.skip("a display is assumed on macOS and Windows")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.raises(ValueError, match=r"render_mode='human': opens MuJoCo's own viewer, which needs a display") as exc:
        gymnasium.make("cpgait/Quadruped-v0", render_mode="human")
    assert "\n" not in str(exc.value)
    with pytest.raises(ValueError, match="with backend 'mujoco'"):
        gymnasium.make(KIN, render_mode="human")
