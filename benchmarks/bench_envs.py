"""Speed of the Gymnasium environments (``cpgait.envs``) against the bare step loop (prints figures).

    python benchmarks/bench_envs.py [--steps 400] [--decimation 5] [--repeats 3]

For each registered robot and backend: policy steps per second of ``env.step`` with the zero
action (the whole episode in one reset) and with uniform random actions (best of ``--repeats``),
and the env's own overhead over the walk's fast path for the same control steps: a second walk of
the same configuration stepped by ``Walk.run_to`` in chunks of ``--decimation`` in the same loop,
one chunk after each ``env.step`` (so a machine that slows down slows both alike), the env's time
over the walk's less one, each of ``--repeats`` runs. On the kinematic walker the env runs the
batched controller (:mod:`cpgait.envs.batch`), which also observes; in MuJoCo the walk's own
``run_to``. Then the kinematic quadruped vectorised: one walk alone, and ``gymnasium.make_vec(...,
num_envs=n)`` (cpgait's vector, :mod:`cpgait.envs.vector`: each thread's robots in one call of the
batched controller) for ``n`` = 2, 8 and 32 on one thread and on two, against ``n`` single
environments stepped in the same loop (a vector step, then a step of each); and
``vectorization_mode="async"`` with 2 worker processes: robot policy steps per second summed over
the robots, with the zero action.
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def env_rate(env_id: str, steps: int, decimation: int, random: bool) -> tuple[float, float]:
    """``(policy steps/s, own overhead)``. The overhead is measured against the same walk alone:
    a second walk of the env's configuration (its own simulator in MuJoCo) stepped by
    ``Walk.run_to`` in chunks of ``decimation`` in the same loop, a chunk after each ``env.step``,
    so that a machine that slows down slows both alike: the env's time over the walk's, less one
    (zero action only; NaN with random actions, which change the walk)."""
    import gymnasium
    import cpgait.envs  # noqa: F401  (registers the ids)
    from cpgait.pipeline.build import build
    from cpgait.pipeline.walk import Walk, make_backend
    env = gymnasium.make(env_id, decimation=decimation, max_episode_steps=steps)
    env.reset(seed=0)
    env.action_space.seed(0)
    actions = [env.action_space.sample() if random else np.zeros(env.action_space.shape, dtype=np.float32)
               for _ in range(steps)]
    bare = None
    if not random:
        cfg = env.unwrapped._walk.built.cfg
        cfg = cfg.replace(duration_s=(steps * decimation + 1) * cfg.dt)
        b = build(cfg)
        bare = Walk(b, make_backend(cfg, b.robot) if cfg.backend == "mujoco" else None)
        bare.start()
        bare.run_to(1)
    t_env = t_walk = 0.0
    for i, a in enumerate(actions):
        t0 = time.perf_counter()
        _, _, terminated, _, _ = env.step(a)
        t1 = time.perf_counter()
        t_env += t1 - t0
        if bare is not None:
            bare.run_to(1 + (i + 1) * decimation)
            t_walk += time.perf_counter() - t1
        if terminated:
            raise SystemExit(f"{env_id}: the robot fell at policy step {i}; the figures would not compare")
    env.close()
    if bare is not None and bare.backend is not None:
        bare.backend.close()
    return steps / t_env, (t_env / t_walk - 1.0) if bare is not None else float("nan")


def walk_rate(robot: str, backend: str, steps: int, decimation: int) -> float:
    """Control steps per second of one walk stepped by ``Walk.run_to`` in chunks of ``decimation``."""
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
    """Robot policy steps per second of ``gymnasium.make_vec`` with the zero action."""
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


def vec_against_singles(env_id: str, steps: int, decimation: int, num_envs: int, threads: int) -> tuple[float, float]:
    """``(vector, singles)``: robot policy steps per second of cpgait's vector of ``num_envs``
    robots on ``threads`` threads, and of as many single environments, stepped in the same loop
    (a vector step, then each single env's step), zero action."""
    import gymnasium
    import cpgait.envs  # noqa: F401
    vec = gymnasium.make_vec(env_id, num_envs=num_envs, decimation=decimation, max_episode_steps=steps,
                             threads=threads)
    singles = [gymnasium.make(env_id, decimation=decimation, max_episode_steps=steps) for _ in range(num_envs)]
    vec.reset(seed=0)
    for i, env in enumerate(singles):
        env.reset(seed=i)
    zeros = np.zeros((num_envs,) + vec.single_action_space.shape, dtype=np.float32)
    t_vec = t_one = 0.0
    for _ in range(steps - 1):
        t0 = time.perf_counter()
        vec.step(zeros)
        t1 = time.perf_counter()
        for env, z in zip(singles, zeros):
            env.step(z)
        t_one += time.perf_counter() - t1
        t_vec += t1 - t0
    vec.close()
    for env in singles:
        env.close()
    n = num_envs * (steps - 1)
    return n / t_vec, n / t_one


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
            # untimed: what the first env of a process loads from numba's cache, the batch's put of a
            # robot too (first used when the trace grows, past DEFAULT_HORIZON policy steps)
            env_rate(env_id, 300, d, False)
            runs = [env_rate(env_id, n, d, False) for _ in range(r)]
            zero, own = max(x[0] for x in runs), sorted(x[1] for x in runs)
            rand, _ = max(env_rate(env_id, n, d, True) for _ in range(r))
            print(f"{env_id:30s} zero action {zero:6.0f} policy steps/s = {zero * d:6.0f} control steps/s; "
                  f"own overhead over the same walk's Walk.run_to, interleaved: {' '.join(f'{x:+.1%}' for x in own)}; "
                  f"random actions {rand:6.0f} policy steps/s", flush=True)
    kin = "cpgait/QuadrupedKinematic-v0"
    alone = max(walk_rate("quadruped", "kinematic", n, d) for _ in range(r)) / d
    print(f"one kinematic quadruped's walk alone (Walk.run_to in chunks of {d}): {alone:6.0f} policy steps/s")
    vec_against_singles(kin, 10, d, 2, 1)   # untimed: loads the vector's kernels
    for m in (2, 8, 32):
        for threads in (1, 2):
            runs = [vec_against_singles(kin, n, d, m, threads) for _ in range(r)]
            print(f"make_vec({kin}, num_envs={m}, threads={threads}): "
                  + ", ".join(f"{v:5.0f} robot policy steps/s against {o:5.0f} of {m} single envs ({v / o - 1:+.0%})"
                              for v, o in runs), flush=True)
    vec = max(vec_rate(kin, n, d, 2, vectorization_mode="async") for _ in range(r))
    print(f"make_vec({kin}, num_envs=2, vectorization_mode='async'): {vec:6.0f} robot policy steps/s (both workers)")


if __name__ == "__main__":
    main()
