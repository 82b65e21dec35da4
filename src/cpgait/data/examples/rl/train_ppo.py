"""Train PPO (Stable-Baselines3) on a cpgait environment, with its learning curve against the zero-action walks.

    pip install torch --index-url https://download.pytorch.org/whl/cpu   # first: stable-baselines3 pulls torch
    pip install 'cpgait[rl-train]'                                         # stable-baselines3 (and gymnasium)
    python examples/rl/train_ppo.py [--env cpgait/QuadrupedKinematic-v0] [--steps 24576] [--seed 0] [--out runs/ppo]

PPO's ``MlpPolicy`` sets the CPG's seven parameters (the environment's ``"cpg"`` action) from the
``"full"`` observation, on ``--n-envs`` copies of the environment in SB3's own vector
(``make_vec_env``: a ``DummyVecEnv`` of ``gymnasium.make(ENV)``, each in a ``Monitor``), the
registered environment as it is: its reward, its fixed command (the configured walk's own speed).
``--command-range 0.02,0.06`` draws the commanded speed per episode instead.

Every ``--eval-every`` steps (and before the first) the deterministic policy (the Gaussian's mean)
walks ``--eval-episodes`` episodes of ``--episode-steps`` policy steps on the seeds ``EVAL_SEED``,
``EVAL_SEED + 1``, ... (the training environments are seeded ``--seed``, ``--seed + 1``, ...); its
mean episode reward is one point of the curve.
The same episodes are walked by the two zero-action policies, the lines to beat: the configured
walk with the hand-tuned BFP stability loop (``pcrg="bfp"``, the environment's default; PPO trains
on top of it) and the same walk open loop (``pcrg="none"``).

Writes ``OUT/learning_curve.csv`` (steps, wall_s, the policy's mean / min / max episode reward and
its mean tracking and margin terms per step), ``OUT/learning_curve.png``, ``OUT/result.json`` (the
baselines, the settings, the versions, the wall time) and ``OUT/ppo.zip`` (the model:
``stable_baselines3.PPO.load``).
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import time
from pathlib import Path

import numpy as np

#: The first evaluation seed (training episodes are seeded from ``--seed``, far below it).
EVAL_SEED = 10_000
#: The zero-action policies evaluated alongside: name -> the environment keywords that make them.
BASELINES = {"zero action, BFP loop": {"pcrg": "bfp"}, "zero action, open loop": {"pcrg": "none"}}


def env_kwargs(command_range, episode_steps: int, **extra) -> dict:
    """The keywords of ``gymnasium.make`` for training and evaluation."""
    kw = {"max_episode_steps": episode_steps, **extra}
    if command_range is not None:
        kw["command_range_mps"] = tuple(command_range)
    return kw


def episode_rewards(env, act, seeds) -> list[dict]:
    """Walk one episode per seed with ``act(obs) -> action``; per episode its total reward and the
    mean tracking and margin terms per step."""
    out = []
    for seed in seeds:
        obs, _ = env.reset(seed=int(seed))
        total, track, margin, n = 0.0, 0.0, 0.0, 0
        while True:
            obs, reward, terminated, truncated, info = env.step(act(obs))
            total += float(reward)
            track += info["reward_track"]
            margin += info["reward_margin"]
            n += 1
            if terminated or truncated:
                break
        out.append({"reward": total, "track": track / n, "margin": margin / n, "steps": n})
    return out


def summary(episodes: list[dict]) -> dict:
    """The mean, min and max episode reward, and the mean terms, of :func:`episode_rewards`' episodes."""
    r = [e["reward"] for e in episodes]
    return {"reward_mean": float(np.mean(r)), "reward_min": float(np.min(r)), "reward_max": float(np.max(r)),
            "track_mean": float(np.mean([e["track"] for e in episodes])),
            "margin_mean": float(np.mean([e["margin"] for e in episodes]))}


def zero_action(space):
    """The policy that walks the configured walk (every parameter at its configured value)."""
    zero = np.zeros(space.shape, dtype=np.float32)
    return lambda obs: zero


def model_policy(model):
    """The deterministic policy of an SB3 model (the Gaussian's mean, clipped to the action space)."""
    return lambda obs: model.predict(obs, deterministic=True)[0]


def baselines(env_id: str, kw: dict, seeds) -> dict:
    """name -> :func:`summary` of each of :data:`BASELINES` on ``seeds``."""
    import gymnasium
    out = {}
    for name, extra in BASELINES.items():
        env = gymnasium.make(env_id, **{**kw, **extra})
        out[name] = summary(episode_rewards(env, zero_action(env.action_space), seeds))
        env.close()
    return out


def make_vec(env_id: str, n_envs: int, seed: int, kw: dict):
    """SB3's own vector (``make_vec_env``: a ``DummyVecEnv`` of ``gymnasium.make(env_id, **kw)``, each
    in a ``Monitor``; environment ``i`` seeded ``seed + i``). ``render_mode=None``: SB3 asks for
    ``"rgb_array"`` by default, which the kinematic ids do not offer (no scene)."""
    from stable_baselines3.common.env_util import make_vec_env
    return make_vec_env(env_id, n_envs=n_envs, seed=seed, env_kwargs={"render_mode": None, **kw})


def make_model(vec, seed: int, n_steps: int):
    """PPO with SB3's defaults but short rollouts (``n_steps`` per environment) for minutes of
    training, and an initial action std of exp(-1) = 0.37 (not 1: half the actions clipped at the
    range's ends would walk the extreme walks)."""
    from stable_baselines3 import PPO
    return PPO("MlpPolicy", vec, n_steps=n_steps, batch_size=64, seed=seed, device="cpu", verbose=0,
               policy_kwargs={"log_std_init": -1.0})


def make_callback(evaluate, every: int, rows: list):
    """An SB3 callback that appends ``{"steps", "wall_s", **evaluate(model)}`` to ``rows`` at the
    start of training and every ``every`` steps (at the first rollout's end past each multiple)."""
    from stable_baselines3.common.callbacks import BaseCallback

    class Evaluate(BaseCallback):
        def _on_training_start(self) -> None:
            self.t0, self.next = time.perf_counter(), every
            rows.append({"steps": 0, "wall_s": 0.0, **evaluate(self.model)})

        def _on_step(self) -> bool:
            if self.num_timesteps >= self.next:
                wall = time.perf_counter() - self.t0
                rows.append({"steps": int(self.num_timesteps), "wall_s": wall, **evaluate(self.model)})
                self.next += every
            return True

    return Evaluate()


def _positive(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text!r}: must be an integer >= 1")
    return value


def _command_range(text: str):
    if text.lower() == "none":
        return None
    try:
        lo, hi = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected LO,HI in m/s (e.g. 0.02,0.06) or none") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 <= lo <= hi):
        raise argparse.ArgumentTypeError(f"{text!r}: expected 0 <= LO <= HI, finite")
    return lo, hi


def parse_args(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--env", default="cpgait/QuadrupedKinematic-v0", help="a cpgait id (cpgait/Quadruped-v0: MuJoCo)")
    ap.add_argument("--steps", type=_positive, default=24_576,
                    help="PPO's training steps (policy steps; the default: 24 updates, about 4 minutes on 2 cores)")
    ap.add_argument("--seed", type=int, default=0, help="seed of PPO and of the training episodes")
    ap.add_argument("--out", default="runs/ppo", help="output folder")
    ap.add_argument("--n-envs", type=_positive, default=4, help="environments in SB3's vector")
    ap.add_argument("--n-steps", type=_positive, default=256, help="PPO's rollout per environment")
    ap.add_argument("--eval-every", type=_positive, default=2048, help="steps between two evaluations")
    ap.add_argument("--eval-episodes", type=_positive, default=4, help="episodes of an evaluation")
    ap.add_argument("--episode-steps", type=_positive, default=200, help="policy steps of an episode (10 Hz)")
    ap.add_argument("--command-range", type=_command_range, default=None, metavar="LO,HI",
                    help="commanded speeds [m/s] drawn per episode (e.g. 0.02,0.06); default none: the env's "
                         "fixed command")
    return ap.parse_args(argv)


def versions() -> dict:
    import importlib.metadata as md
    out = {"python": platform.python_version(), "machine": f"{platform.machine()}, {_cores()} cores"}
    for name in ("cpgait", "stable-baselines3", "torch", "gymnasium", "numpy"):
        try:
            out[name] = md.version(name)
        except md.PackageNotFoundError:
            out[name] = None
    return out


def _cores() -> int:
    import os
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()


def plot(path: Path, rows: list[dict], base: dict, title: str) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7, 4))
    steps = [r["steps"] for r in rows]
    ax.plot(steps, [r["reward_mean"] for r in rows], "o-", label="PPO (deterministic), mean")
    ax.fill_between(steps, [r["reward_min"] for r in rows], [r["reward_max"] for r in rows], alpha=0.2,
                    label="PPO, min .. max of the episodes")
    for (name, b), style in zip(base.items(), ("--", ":")):
        ax.axhline(b["reward_mean"], color="grey", ls=style, label=f"{name}: {b['reward_mean']:.1f}")
    ax.set_xlabel("training steps (policy steps)")
    ax.set_ylabel("episode reward")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None) -> dict:
    args = parse_args(argv)
    import gymnasium
    import torch
    import cpgait.envs  # noqa: F401  (registers the ids)

    torch.set_num_threads(1)   # small networks: threads cost more than they bring (and the env's cores)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    kw = env_kwargs(args.command_range, args.episode_steps)
    seeds = range(EVAL_SEED, EVAL_SEED + args.eval_episodes)
    t0 = time.perf_counter()
    base = baselines(args.env, kw, seeds)
    vec = make_vec(args.env, args.n_envs, args.seed, kw)
    model = make_model(vec, args.seed, args.n_steps)
    eval_env = gymnasium.make(args.env, **kw)
    rows: list[dict] = []
    evaluate = lambda m: summary(episode_rewards(eval_env, model_policy(m), seeds))  # noqa: E731
    t_train = time.perf_counter()
    model.learn(args.steps, callback=make_callback(evaluate, args.eval_every, rows))
    if rows[-1]["steps"] < model.num_timesteps:   # the last point: the trained model
        rows.append({"steps": int(model.num_timesteps), "wall_s": time.perf_counter() - t_train, **evaluate(model)})
    model.save(out / "ppo.zip")
    vec.close()
    eval_env.close()
    with open(out / "learning_curve.csv", "w") as f:
        keys = list(rows[0])
        f.write(",".join(keys) + "\n")
        for r in rows:
            f.write(",".join(f"{r[k]:.6g}" for k in keys) + "\n")
    result = {"env": args.env, "steps": int(model.num_timesteps), "seed": args.seed, "n_envs": args.n_envs,
              "n_steps": args.n_steps, "episode_steps": args.episode_steps,
              "command_range_mps": args.command_range, "eval_seeds": list(seeds), "baselines": base,
              "final": rows[-1], "best": max(rows, key=lambda r: r["reward_mean"]),
              "train_wall_s": rows[-1]["wall_s"], "total_wall_s": time.perf_counter() - t0, "versions": versions()}
    (out / "result.json").write_text(json.dumps(result, indent=2) + "\n")
    command = "fixed command" if args.command_range is None else \
        f"command {args.command_range[0]:g} .. {args.command_range[1]:g} m/s"
    plot(out / "learning_curve.png", rows, base,
         f"PPO on {args.env} ({command}, seed {args.seed}, {args.eval_episodes} evaluation episodes "
         f"of {args.episode_steps} steps)")
    b = base["zero action, BFP loop"]["reward_mean"]
    print(f"PPO after {result['steps']} steps ({result['train_wall_s']:.0f} s): episode reward "
          f"{rows[-1]['reward_mean']:.2f} (best {result['best']['reward_mean']:.2f} at {result['best']['steps']}); "
          f"zero action with the BFP loop {b:.2f} -> {out}")
    return result


if __name__ == "__main__":
    main()
