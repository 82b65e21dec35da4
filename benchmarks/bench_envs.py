"""Speed of the Gymnasium environments (``cpgait.envs``) against the bare step loop (prints figures).

    python benchmarks/bench_envs.py [--steps 400] [--decimation 5] [--repeats 3]

For each registered robot and backend: policy steps per second of ``env.step`` with the zero
action (the whole episode in one reset) and with uniform random actions, the control steps per
second the zero action makes, and the same control steps through ``Walk.run_to`` alone in chunks
of ``--decimation`` (the env's fast path), best of ``--repeats``, and their ratio less one; and the
env's own overhead measured inside the same calls (less sensitive to a busy machine): the time of
``env.step`` (Gymnasium's wrappers included) outside the walk's ``run_to`` over the time inside it,
least of ``--repeats``. Then the kinematic quadruped vectorised: ``gymnasium.make_vec(..., num_envs=n)``
(cpgait's thread-pool vector, :mod:`cpgait.envs.vector`) for ``n`` = 2 and 8 with one thread and
with the default (the cores), and ``vectorization_mode="async"`` with 2 worker processes: robot
policy steps per second summed over the robots, with the zero action.
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def env_rate(env_id: str, steps: int, decimation: int, random: bool) -> tuple[float, float]:
    """``(policy steps/s, own overhead)``: the overhead is the time of ``env.step`` outside the
    walk's ``run_to`` (timed inside the same calls) over the time inside it."""
    import gymnasium
    import cpgait.envs  # noqa: F401  (registers the ids)
    env = gymnasium.make(env_id, decimation=decimation, max_episode_steps=steps)
    env.reset(seed=0)
    env.action_space.seed(0)
    actions = [env.action_space.sample() if random else np.zeros(env.action_space.shape, dtype=np.float32)
               for _ in range(steps)]
    inside = [0.0]

    def timed(run_to):
        def run(k_end):
            t = time.perf_counter()
            try:
                run_to(k_end)
            finally:
                inside[0] += time.perf_counter() - t
        return run
    walk = env.unwrapped._walk
    walk.run_to = timed(walk.run_to)
    t0 = time.perf_counter()
    for a in actions:
        _, _, terminated, _, _ = env.step(a)
        if terminated:
            env.reset()
            walk = env.unwrapped._walk
            walk.run_to = timed(walk.run_to)
    total = time.perf_counter() - t0
    env.close()
    return steps / total, (total - inside[0]) / inside[0]


def walk_rate(robot: str, backend: str, steps: int, decimation: int) -> float:
    from cpgait.pipeline.build import build
    from cpgait.pipeline.config import WalkConfig, resolve
    from cpgait.pipeline.walk import Walk, make_backend
    cfg = resolve(WalkConfig(robot=robot, backend=backend, phase_jitter=0.02))
    cfg = resolve(cfg.replace(duration_s=steps * decimation / cfg.control_hz))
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


def vec_rate(env_id: str, steps: int, decimation: int, num_envs: int = 2, **how) -> float:
    import gymnasium
    import cpgait.envs  # noqa: F401
    envs = gymnasium.make_vec(env_id, num_envs=num_envs, decimation=decimation, max_episode_steps=steps, **how)
    envs.reset(seed=0)
    zero = np.zeros((num_envs,) + envs.single_action_space.shape, dtype=np.float32)
    envs.step(zero)
    t0 = time.perf_counter()
    for _ in range(steps - 2):
        envs.step(zero)
    rate = num_envs * (steps - 2) / (time.perf_counter() - t0)
    envs.close()
    return rate


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=400)
    ap.add_argument("--decimation", type=int, default=5)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    n, d, r = args.steps, args.decimation, args.repeats
    for robot in ("quadruped", "hexapod"):
        for backend in ("kinematic", "mujoco"):
            env_id = f"cpgait/{robot.capitalize()}{'Kinematic' if backend == 'kinematic' else ''}-v0"
            runs = [env_rate(env_id, n, d, False) for _ in range(r)]
            zero, own = max(x[0] for x in runs), min(x[1] for x in runs)
            rand, _ = max(env_rate(env_id, n, d, True) for _ in range(r))
            bare = max(walk_rate(robot, backend, n, d) for _ in range(r))
            print(f"{env_id:30s} zero action {zero:6.0f} policy steps/s = {zero * d:6.0f} control steps/s; "
                  f"Walk.run_to alone {bare:6.0f} (ratio {bare / (zero * d) - 1:+.0%}); own overhead in the "
                  f"same calls {own:+.1%}; random actions {rand:6.0f} policy steps/s", flush=True)
    kin = "cpgait/QuadrupedKinematic-v0"
    for m in (2, 8):
        one = max(vec_rate(kin, n, d, m, threads=1) for _ in range(r))
        pool = max(vec_rate(kin, n, d, m) for _ in range(r))
        print(f"make_vec({kin}, num_envs={m}): {one:6.0f} robot policy steps/s on 1 thread, {pool:6.0f} on the "
              f"default threads", flush=True)
    vec = max(vec_rate(kin, n, d, 2, vectorization_mode="async") for _ in range(r))
    print(f"make_vec({kin}, num_envs=2, vectorization_mode='async'): {vec:6.0f} robot policy steps/s (both workers)")


if __name__ == "__main__":
    main()
