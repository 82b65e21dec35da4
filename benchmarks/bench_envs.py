"""Speed of the Gymnasium environments (``cpgait.envs``) against the bare step loop (prints figures).

    python benchmarks/bench_envs.py [--steps 400] [--decimation 5]

For the kinematic and the MuJoCo quadruped: policy steps per second of ``env.step`` with the zero
action (``--decimation`` control steps each, the whole episode in one reset), the control steps per
second that makes, and the same control steps through ``Walk.run_to`` alone in chunks of
``--decimation`` (the env's fast path), best of 3; the env's overhead is the ratio less one.
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def env_rate(env_id: str, steps: int, decimation: int) -> float:
    import gymnasium
    import cpgait.envs  # noqa: F401  (registers the ids)
    env = gymnasium.make(env_id, decimation=decimation, max_episode_steps=steps)
    env.reset(seed=0)
    zero = np.zeros(env.action_space.shape, dtype=np.float32)
    t0 = time.perf_counter()
    for _ in range(steps):
        env.step(zero)
    rate = steps / (time.perf_counter() - t0)
    env.close()
    return rate


def walk_rate(backend: str, steps: int, decimation: int) -> float:
    from cpgait.pipeline.build import build
    from cpgait.pipeline.config import WalkConfig, resolve
    from cpgait.pipeline.walk import Walk, make_backend
    cfg = resolve(WalkConfig(backend=backend, duration_s=steps * decimation / 50.0, phase_jitter=0.02))
    b = build(cfg)
    w = Walk(b, make_backend(cfg, b.robot) if backend == "mujoco" else None)
    w.start()
    w.run_to(1)
    t0 = time.perf_counter()
    for k in range(1, steps * decimation, decimation):
        w.run_to(k + decimation)
    rate = (steps * decimation - 1) / (time.perf_counter() - t0)
    if w.backend is not None:
        w.backend.close()
    return rate


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=400)
    ap.add_argument("--decimation", type=int, default=5)
    args = ap.parse_args()
    for name, env_id, backend in (("kinematic", "cpgait/QuadrupedKinematic-v0", "kinematic"),
                                  ("mujoco", "cpgait/Quadruped-v0", "mujoco")):
        env_best = max(env_rate(env_id, args.steps, args.decimation) for _ in range(3))
        walk_best = max(walk_rate(backend, args.steps, args.decimation) for _ in range(3))
        ctl = env_best * args.decimation
        print(f"{name:9s} env: {env_best:7.0f} policy steps/s = {ctl:7.0f} control steps/s; Walk.run_to alone "
              f"{walk_best:7.0f} control steps/s; env overhead {walk_best / ctl - 1:+.0%}")


if __name__ == "__main__":
    main()
