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


def _episode(env, action, n, seed=0):
    env.reset(seed=seed)
    out = [env.step(np.asarray(action, dtype=np.float32)) for _ in range(n)]
    return out


@pytest.mark.filterwarnings("ignore:.*Box observation space")
def test_check_env_kinematic():
    env = gymnasium.make(KIN)
    check_env(env.unwrapped)
    assert env.unwrapped.observation_space.shape == (8 * 4 + 9,)


def test_registered_ids():
    assert set(cpgait.envs.ENV_IDS) <= set(gymnasium.registry)
    env = gymnasium.make("cpgait/HexapodKinematic-v0", walk={"gait": "tripod"}, stroke_mm=50.0)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (8 * 6 + 9,)
    assert env.unwrapped._walk.built.cfg.stroke_mm == 50.0


def test_reset_is_deterministic_by_seed():
    env = gymnasium.make(KIN)
    a = [o for o, *_ in _episode(env, np.zeros(4), 5, seed=7)]
    b = [o for o, *_ in _episode(env, np.zeros(4), 5, seed=7)]
    c = [o for o, *_ in _episode(env, np.zeros(4), 5, seed=8)]
    np.testing.assert_array_equal(np.array(a), np.array(b))
    assert not np.array_equal(np.array(a), np.array(c))   # phase_jitter drawn from the seed


def test_zero_action_walks_the_default_walk():
    env = gymnasium.make(KIN)
    steps = _episode(env, np.zeros(4), 200)
    speeds = [s[4]["speed_mps"] for s in steps]
    walk = run_walk(WalkConfig(duration_s=20.0, phase_jitter=0.02)).metrics["speed_mps"]
    assert np.mean(speeds[20:]) == pytest.approx(walk, rel=0.03)
    for key in ("reward_track", "reward_energy", "reward_margin", "ssm_m", "energy_j"):
        assert np.isfinite(steps[-1][4][key])
    assert steps[-1][1] == pytest.approx(sum(steps[-1][4][k] for k in ("reward_track", "reward_energy",
                                                                       "reward_margin")))


def test_frequency_action_changes_the_speed():
    env = gymnasium.make(KIN)
    speed = {a: np.mean([s[4]["speed_mps"] for s in _episode(env, [a, 0, 0, 0], 100)[20:]]) for a in (-1.0, 1.0)}
    obs = _episode(env, [1.0, 0, 0, 0], 1)[0][0]
    assert obs[-5] == pytest.approx(0.75)   # 1.5 x the default 0.5 Hz
    assert speed[1.0] > 2.0 * speed[-1.0]


def test_df_action_sets_the_displacement_factor():
    env = gymnasium.make(KIN, pcrg="none")   # without a loop the DF is the action's set-point
    obs = _episode(env, [0, 0, 0.5, -1.0], 3)[-1][0]
    np.testing.assert_allclose(obs[-3:-1], [10.0, -20.0], atol=1e-4)
    df = env.unwrapped._walk.tr.df[: env.unwrapped._walk.k]
    np.testing.assert_allclose(df[-1], [0.010, -0.020])


def test_beta_action_takes_effect_at_touch_down():
    env = gymnasium.make(KIN)
    steps = _episode(env, [0, 1.0, 0, 0], 30)   # 3 s: every leg touched down
    assert steps[-1][0][-4] == pytest.approx(0.95)


def test_truncation_at_max_episode_steps():
    env = gymnasium.make(KIN, max_episode_steps=7)
    steps = _episode(env, np.zeros(4), 7)
    assert [s[3] for s in steps] == [False] * 6 + [True]
    assert not any(s[2] for s in steps)


@pytest.mark.parametrize("bad", [np.zeros(3), np.array([0, 0, 2.0, 0]), np.array([np.nan, 0, 0, 0])])
def test_bad_action_is_refused(bad):
    env = gymnasium.make(KIN)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        env.unwrapped.step(bad)


def test_bad_keyword_is_refused():
    with pytest.raises(ValueError, match="strok"):
        gymnasium.make(KIN, strok_mm=40.0)
    with pytest.raises(ValueError, match="render_mode"):
        gymnasium.make(KIN, render_mode="rgb_array")


@pytest.mark.filterwarnings("ignore:.*Box observation space")
def test_mujoco_steps_and_renders():
    os.environ.setdefault("MUJOCO_GL", "egl")
    env = gymnasium.make("cpgait/Quadruped-v0", render_mode="rgb_array", render_size=(96, 128))
    steps = _episode(env, np.zeros(4), 20)
    assert not any(s[2] for s in steps)
    assert all(s[4]["energy_j"] > 0 for s in steps)
    assert np.ptp(steps[-1][0][16:20]) > 0   # foot forces measured
    frame = env.render()
    assert frame.shape == (96, 128, 3) and frame.dtype == np.uint8 and frame.std() > 5
    check_env(env.unwrapped)
    env.close()
    assert env.unwrapped._backend is None


def test_stepping_past_the_horizon_is_refused_not_a_crash():
    env = gymnasium.make(KIN, horizon=3, max_episode_steps=10).unwrapped
    env.reset(seed=0)
    zero = np.zeros(env.action_space.shape, dtype=np.float32)
    results = [env.step(zero) for _ in range(3)]
    assert results[-1][3] and not any(r[3] for r in results[:-1])   # truncated at its own horizon
    with pytest.raises(RuntimeError, match="horizon of 3"):
        env.step(zero)
