"""Train a linear policy on ``cpgait/QuadrupedKinematic-v0`` to track a commanded speed, by CMA-ES
(no extra beyond the ``rl`` extra: ``cma`` is a core dependency of cpgait).

    python examples/rl/train_cma_linear.py [--generations 25] [--popsize 8] [--out runs/rl_cma]

The policy: ``action = tanh(W x)``, ``x = (1, v_cmd / 0.04 m/s - 1, cos 2 pi phi_0, sin 2 pi phi_0)``
(a bias, the command, and leg 0's companded phase, read from the ``cpg`` observation), ``W``
``(7, 4)``: the CPG's frequency, stroke, step height, beta, DF and turn rate as functions of the
command and of the gait cycle. A candidate's loss is the mean, over the commands
:data:`COMMANDS`, of the squared relative speed error over the episode's last
:data:`MEASURE_S` seconds (an episode of :data:`EPISODE_STEPS` policy steps, 10 Hz), less
:data:`MARGIN_WEIGHT` times the mean stability margin [m] (so that it stays stable).

Writes ``OUT/learning_curve.png`` (best and mean loss per generation), ``OUT/policy.npy`` (W) and
``OUT/result.json`` (per command: the speed the zero policy and the trained policy walk).
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

#: Commanded speeds trained and evaluated [m/s].
COMMANDS = (0.02, 0.04, 0.06)
#: Policy steps of an episode (10 s at 10 Hz).
EPISODE_STEPS = 100
#: The last seconds of an episode over which its speed is measured [s].
MEASURE_S = 5.0
#: Weight of the mean stability margin [1/m] in the loss (10 % speed error = 0.01 = 50 mm of margin).
MARGIN_WEIGHT = 0.2


def features(obs: np.ndarray, command: float) -> np.ndarray:
    """The policy's input ``(4,)`` from a ``cpg`` observation (leg 0's phase is its entries 0 and N)."""
    n = (obs.shape[0] - 8) // 3
    return np.array([1.0, command / 0.04 - 1.0, obs[0], obs[n]])


def episode(env, w: np.ndarray, command: float, seed: int) -> tuple[float, float]:
    """Walk one episode with policy ``w``; returns (speed over the last MEASURE_S [m/s], mean SSM [m])."""
    obs, _ = env.reset(seed=seed, options={"command_speed_mps": command})
    speeds, margins = [], []
    for _ in range(EPISODE_STEPS):
        obs, _, terminated, truncated, info = env.step(np.tanh(w @ features(obs, command)).astype(np.float32))
        speeds.append(info["speed_mps"])
        margins.append(info["ssm_m"])
        if terminated or truncated:
            break
    k = int(MEASURE_S * 10)
    return float(np.mean(speeds[-k:])), float(np.mean(margins))


def loss(env, flat: np.ndarray, seed: int) -> tuple[float, float]:
    """(the loss, the mean absolute relative speed error [%]) of policy ``flat`` ``(28,)``."""
    w = flat.reshape(7, 4)
    total = err = 0.0
    for c in COMMANDS:
        v, ssm = episode(env, w, c, seed)
        total += ((v - c) / c) ** 2 - MARGIN_WEIGHT * ssm
        err += 100.0 * abs(v - c) / c
    return total / len(COMMANDS), err / len(COMMANDS)


def main() -> None:
    import cma
    import gymnasium
    import cpgait.envs  # noqa: F401  (registers the ids)
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--generations", type=int, default=25)
    ap.add_argument("--popsize", type=int, default=8)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default="runs/rl_cma")
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    env = gymnasium.make("cpgait/QuadrupedKinematic-v0", obs_mode="cpg", max_episode_steps=EPISODE_STEPS)
    es = cma.CMAEvolutionStrategy(np.zeros(28), 0.3, {"popsize": args.popsize, "seed": args.seed + 1,
                                                       "verbose": -9})
    best_curve, mean_curve, error_curve = [], [], []
    for g in range(args.generations):
        xs = es.ask()
        evals = [loss(env, np.asarray(x), seed=g) for x in xs]
        fs = [f for f, _ in evals]
        es.tell(xs, fs)
        best = int(np.argmin(fs))
        best_curve.append(fs[best])
        mean_curve.append(float(np.mean(fs)))
        error_curve.append(evals[best][1])
        print(f"generation {g + 1:3d}/{args.generations}: best loss {fs[best]:.4f} (speed error "
              f"{evals[best][1]:.1f} %), mean {np.mean(fs):.4f}", flush=True)
    w = np.asarray(es.result.xbest).reshape(7, 4)
    np.save(out / "policy.npy", w)
    result = {"commands_mps": list(COMMANDS), "generations": args.generations, "popsize": args.popsize,
              "best_loss": best_curve, "best_speed_error_pct": error_curve,
              "zero_policy_mps": [], "trained_mps": [], "trained_ssm_mm": [], "eval_seed": 1000}
    for c in COMMANDS:
        result["zero_policy_mps"].append(episode(env, np.zeros((7, 4)), c, seed=1000)[0])
        v, ssm = episode(env, w, c, seed=1000)   # a seed no generation trained on
        result["trained_mps"].append(v)
        result["trained_ssm_mm"].append(1e3 * ssm)
    result["trained_error_pct"] = [100.0 * (v - c) / c for v, c in zip(result["trained_mps"], COMMANDS)]
    result["zero_error_pct"] = [100.0 * (v - c) / c for v, c in zip(result["zero_policy_mps"], COMMANDS)]
    (out / "result.json").write_text(json.dumps(result, indent=2) + "\n")
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(9, 3.5))
    gens = np.arange(1, len(best_curve) + 1)
    ax.plot(gens, best_curve, label="best of generation")
    ax.plot(gens, mean_curve, label="mean of generation", alpha=0.7)
    ax.set_xlabel("generation")
    ax.set_ylabel("loss: rel. speed error^2 - 0.2 SSM [m]")
    ax.set_ylim(min(best_curve) - 0.02, min(max(mean_curve), 0.5))
    ax.legend()
    ax2.plot(gens, error_curve, color="C2")
    ax2.axhline(float(np.mean(np.abs(result["zero_error_pct"]))), color="grey", ls="--", label="zero policy")
    ax2.set_xlabel("generation")
    ax2.set_ylabel("best's mean |speed error| [%]")
    ax2.set_ylim(0, None)
    ax2.legend()
    fig.suptitle("CMA-ES on a linear CPG policy, cpgait/QuadrupedKinematic-v0: tracking 0.02 / 0.04 / 0.06 m/s")
    fig.tight_layout()
    fig.savefig(out / "learning_curve.png", dpi=120)
    print(json.dumps(result, indent=2))
    env.close()


if __name__ == "__main__":
    main()
