"""Controller speed: one full control step (oscillators + companding + foot path + IK) of the hexapod.

Prints the median microseconds per single-robot step and robot-steps per second with 10,000
robots batched in one call. Run: ``python benchmarks/bench_controller.py``.
"""

from __future__ import annotations

import os
import platform
import time

import numpy as np

from cpgait.pipeline.walk import build_controller
from cpgait.pipeline.config import WalkConfig


def main() -> None:
    cfg = WalkConfig(robot="hexapod", gait="tripod", beta=0.5, frequency_hz=1.0)
    _, ctl, df0 = build_controller(cfg)
    state = ctl.initial_state(df=df0)
    for _ in range(200):  # compile, warm up
        state, _ = ctl.step(state)
    times = np.empty(20000)
    for k in range(len(times)):
        t0 = time.perf_counter()
        state, out = ctl.step(state)
        times[k] = time.perf_counter() - t0
    single = np.median(times) * 1e6

    batch = 10_000
    _, ctl_b, _ = build_controller(cfg, batch=batch)
    sb = ctl_b.initial_state(df=df0)
    sb, _ = ctl_b.step(sb)
    reps = 30
    t0 = time.perf_counter()
    for _ in range(reps):
        sb, _ = ctl_b.step(sb)
    rate = reps * batch / (time.perf_counter() - t0)

    print(f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}")
    print(f"hexapod controller step, one robot:  {single:8.1f} us median   (target <= 30 us)")
    print(f"hexapod controller, {batch} robots:  {rate:10.3e} robot-steps/s (target >= 1e6)")


if __name__ == "__main__":
    main()
