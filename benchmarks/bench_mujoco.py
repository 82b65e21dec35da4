"""MuJoCo backend speed: bare stepping vs the closed loop, and video rendering (prints figures).

For each robot: (1) the bare MuJoCo stepping speed of the same model (the default flat-ground model of
:mod:`cpgait.robots.mjcf`) holding constant controls (the home pose), (2) the closed-loop walk at the
default control rate (50 Hz, 10 physics steps per control step: controller, servo commands, sensing,
trace), as real-time factors (simulated s / wall s), and their ratio (target >= 0.8). Then the
frames per second of the offscreen video (640 x 480, EGL), rendering plus encoding.

    python benchmarks/bench_mujoco.py [--duration 20] [--video-seconds 4]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time

from cpgait.backends.mujoco import MujocoBackend, mujoco
from cpgait.robots import get_robot
from cpgait.walk import build_controller, make_backend, run_walk
from cpgait.walk_config import WalkConfig

GAITS = {"quadruped": 0.75, "hexapod": 0.5}


def bare_rtf(robot: str, seconds: float) -> float:
    be = MujocoBackend(get_robot(robot), 0.01)
    m, d = be.model, be.data
    mujoco.mj_resetDataKeyframe(m, d, 0)
    n = int(round(seconds / m.opt.timestep))
    mujoco.mj_step(m, d, nstep=100)   # warm-up
    t0 = time.perf_counter()
    mujoco.mj_step(m, d, nstep=n)
    return seconds / (time.perf_counter() - t0)


def loop_rtf(robot: str, seconds: float) -> tuple[float, float]:
    """Real-time factors of the closed-loop walk: (run with the model and the controller built
    beforehand, as the bare stepping's model is; the whole ``run_walk`` including building them)."""
    cfg = WalkConfig(robot=robot, beta=GAITS[robot], backend="mujoco", duration_s=seconds, extra={"settle_s": 0.0})
    run_walk(cfg.replace(duration_s=1.0))   # warm-up (numba compilation, caches)
    built = build_controller(cfg)
    backend = make_backend(cfg, built[0])
    t0 = time.perf_counter()
    res = run_walk(cfg, backend=backend, built=built)
    wall = time.perf_counter() - t0
    assert res.metrics["stop_reason"] == "completed", res.metrics.get("stop")
    t0 = time.perf_counter()
    run_walk(cfg)
    whole = time.perf_counter() - t0
    return seconds / wall, seconds / whole


def video_fps(robot: str, seconds: float) -> float:
    with tempfile.TemporaryDirectory() as tmp:
        cfg = WalkConfig(robot=robot, beta=GAITS[robot], backend="mujoco", duration_s=seconds,
                         extra={"video": os.path.join(tmp, "v.mp4")})
        m = run_walk(cfg).metrics
        return m["video_render_fps"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=20.0, help="simulated seconds per measurement")
    ap.add_argument("--video-seconds", type=float, default=4.0)
    args = ap.parse_args()
    print(f"MuJoCo {mujoco.__version__}, MUJOCO_GL={os.environ.get('MUJOCO_GL')}, timestep 2 ms, control 50 Hz")
    print(f"{'robot':<10} {'bare RTF':>9} {'loop RTF':>9} {'ratio':>6} {'whole-run RTF':>14} {'video fps':>10}")
    for robot in GAITS:
        bare = bare_rtf(robot, args.duration)
        loop, whole = loop_rtf(robot, args.duration)
        fps = video_fps(robot, args.video_seconds)
        print(f"{robot:<10} {bare:9.1f} {loop:9.1f} {loop / bare:6.2f} {whole:14.1f} {fps:10.1f}")


if __name__ == "__main__":
    main()
