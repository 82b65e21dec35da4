"""PPO (Stable-Baselines3) on the environments, through the shipped example examples/rl/train_ppo.py:
it trains, its policy walks the environment, a saved model acts as the trained one, and the
example's run writes its learning curve. Skipped where stable-baselines3 is not installed (the
``rl-train`` extra; not in ``test``: it pulls PyTorch)."""

import importlib.util
import json
import math

import numpy as np
import pytest

pytest.importorskip("gymnasium", reason="gymnasium is not installed (pip install cpgait[rl])")
sb3 = pytest.importorskip("stable_baselines3", reason="stable-baselines3 is not installed (pip install "
                          "cpgait[rl-train], after torch's CPU build: docs/envs.md)")

import gymnasium  # noqa: E402
import torch  # noqa: E402

import cpgait.envs  # noqa: E402,F401  (registers the ids)
from cpgait.cli.examples import FOLDER  # noqa: E402

KIN = "cpgait/QuadrupedKinematic-v0"


@pytest.fixture(scope="module")
def ppo_example():
    spec = importlib.util.spec_from_file_location("train_ppo", FOLDER / "rl" / "train_ppo.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture
def torch_state(tmp_path, monkeypatch):
    """One torch thread (small networks, two cores), and torch's compile cache in the test's folder:
    torch sets ``TORCHINDUCTOR_CACHE_DIR`` for the process the first time it trains (put back after)."""
    monkeypatch.setenv("TORCHINDUCTOR_CACHE_DIR", str(tmp_path / "torchinductor"))
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


def _params(model) -> np.ndarray:
    return np.concatenate([p.detach().cpu().numpy().ravel() for p in model.policy.parameters()])


def test_ppo_trains_acts_in_the_env_and_a_saved_model_acts_the_same(ppo_example, tmp_path, torch_state):
    kw = ppo_example.env_kwargs((0.02, 0.06), episode_steps=40)
    vec = ppo_example.make_vec(KIN, 2, 3, kw)   # SB3's own vector of gymnasium.make(KIN)
    model = ppo_example.make_model(vec, seed=3, n_steps=64)
    before = _params(model)
    model.learn(256)                                           # 2 updates of 2 x 64 steps
    after = _params(model)
    assert model.num_timesteps == 256 and np.isfinite(after).all()
    assert not np.allclose(before, after)                      # the gradient steps changed the policy
    # the policy acts in a fresh env: actions in the space, finite rewards, every episode to its end
    env = gymnasium.make(KIN, **kw)
    episodes = ppo_example.episode_rewards(env, ppo_example.model_policy(model), [100, 101])
    assert [e["steps"] for e in episodes] == [40, 40]
    assert all(math.isfinite(e["reward"]) and 0 < e["track"] <= 1 and e["margin"] > 0 for e in episodes)
    obs, _ = env.reset(seed=5)
    action = model.predict(obs, deterministic=True)[0]
    assert env.action_space.contains(action) and not np.allclose(action, 0)
    # saved and loaded: the same deterministic actions on the same observations
    model.save(tmp_path / "ppo.zip")
    loaded = sb3.PPO.load(tmp_path / "ppo.zip", device="cpu")
    observations = np.stack([env.reset(seed=s)[0] for s in range(6)])
    np.testing.assert_array_equal(loaded.predict(observations, deterministic=True)[0],
                                  model.predict(observations, deterministic=True)[0])
    # and the same episode reward as the trained model, seed for seed
    again = ppo_example.episode_rewards(env, ppo_example.model_policy(loaded), [100, 101])
    assert [e["reward"] for e in again] == [e["reward"] for e in episodes]
    env.close()
    vec.close()


def test_the_zero_action_baselines_are_the_walk_and_differ_by_the_loop(ppo_example):
    kw = ppo_example.env_kwargs(None, episode_steps=30)
    base = ppo_example.baselines(KIN, kw, [7, 8])
    assert set(base) == set(ppo_example.BASELINES)
    bfp, open_loop = base["zero action, BFP loop"], base["zero action, open loop"]
    # the fixed command is the configured walk's own speed, which the open-loop walk keeps on the
    # kinematic walker step after step; the BFP loop moves the body to widen the stability margin
    assert 0.99 < open_loop["track_mean"] <= 1.0
    assert bfp["margin_mean"] > open_loop["margin_mean"] > 0
    assert bfp["reward_min"] <= bfp["reward_mean"] <= bfp["reward_max"]
    assert ppo_example.baselines(KIN, kw, [7, 8]) == base      # seeded: the same episodes again


def test_the_example_writes_its_learning_curve(ppo_example, tmp_path, torch_state):
    out = tmp_path / "ppo"
    result = ppo_example.main(["--steps", "256", "--n-envs", "2", "--n-steps", "64", "--eval-every", "128",
                               "--eval-episodes", "2", "--episode-steps", "20", "--seed", "1", "--out", str(out)])
    assert {p.name for p in out.iterdir()} == {"learning_curve.csv", "learning_curve.png", "result.json", "ppo.zip"}
    lines = (out / "learning_curve.csv").read_text().splitlines()
    header = lines[0].split(",")
    rows = [dict(zip(header, map(float, line.split(",")))) for line in lines[1:]]
    assert [r["steps"] for r in rows] == [0, 128, 256]         # before training, then every --eval-every
    assert all(math.isfinite(r["reward_mean"]) and r["reward_min"] <= r["reward_mean"] <= r["reward_max"]
               for r in rows)
    assert all(a["wall_s"] < b["wall_s"] for a, b in zip(rows, rows[1:]))
    saved = json.loads((out / "result.json").read_text())
    assert saved["steps"] == result["steps"] == 256 and saved["seed"] == 1
    assert saved["final"]["reward_mean"] == pytest.approx(rows[-1]["reward_mean"], rel=1e-5)
    assert saved["versions"]["stable-baselines3"] == sb3.__version__
    assert all(math.isfinite(b["reward_mean"]) for b in saved["baselines"].values())
    assert (out / "learning_curve.png").stat().st_size > 10_000


@pytest.mark.parametrize("flag, value, says", [("--steps", "0", "must be an integer >= 1"),
                                               ("--eval-every", "often", "must be an integer >= 1"),
                                               ("--command-range", "0.06,0.02", "0 <= LO <= HI"),
                                               ("--command-range", "fast", "expected LO,HI")])
def test_bad_arguments_are_refused_in_one_line(ppo_example, capsys, flag, value, says):
    with pytest.raises(SystemExit) as exc:
        ppo_example.parse_args([flag, value])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert flag in err and value in err and says in err


@pytest.mark.physics
def test_ppo_on_the_mujoco_env(ppo_example, torch_state):
    kw = ppo_example.env_kwargs(None, episode_steps=20)
    vec = ppo_example.make_vec("cpgait/Quadruped-v0", 1, 0, kw)
    model = ppo_example.make_model(vec, seed=0, n_steps=64)
    model.learn(64)
    env = gymnasium.make("cpgait/Quadruped-v0", **kw)
    (episode,) = ppo_example.episode_rewards(env, ppo_example.model_policy(model), [0])
    assert episode["steps"] == 20 and math.isfinite(episode["reward"]) and episode["margin"] > 0
    env.close()
    vec.close()
