"""Step-loop speed without physics: the whole control step of the hexapod on the kinematic walker.

One step = oscillators, schedule, companding, foot path, IK, the kinematic plant, sensing, the
trace row (and with ``--pcrg bfp`` the stability loop with its reference preview). Prints the
mean microseconds per step inside one long chunk of :func:`cpgait.pipeline.step.run_chunk`, and
per step when Python calls it one step at a time (how the real-time SSC-32 loop drives it).

    python benchmarks/bench_controller.py [--pcrg none|bfp] [--steps 200000]
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import numpy as np

from cpgait.pipeline.build import build
from cpgait.pipeline.config import WalkConfig, resolve
from cpgait.pipeline.walk import Walk


def _walk(pcrg: str, steps: int) -> Walk:
    cfg = resolve(WalkConfig(robot="hexapod", gait="tripod", beta=0.5, frequency_hz=1.0, pcrg=pcrg,
                             duration_s=steps / 50.0))
    w = Walk(build(cfg))
    w.start()
    w.run_to(2)   # compile / load the step loop
    return w


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pcrg", default="none")
    ap.add_argument("--steps", type=int, default=200000)
    args = ap.parse_args()
    print(f"{platform.machine()}, {os.cpu_count()} cores, load average before {os.getloadavg()[0]:.2f}")
    best = np.inf
    for _ in range(3):
        w = _walk(args.pcrg, args.steps)
        t0 = time.perf_counter()
        w.run_to(w.n_steps)
        best = min(best, (time.perf_counter() - t0) / (w.n_steps - 2))
    print(f"hexapod step loop ({args.pcrg}), one chunk: {best * 1e6:.2f} us/step (best of 3)")
    w = _walk(args.pcrg, 20000)
    times = np.empty(w.n_steps - 2)
    for j, k in enumerate(range(2, w.n_steps)):
        t0 = time.perf_counter()
        w.run_to(k + 1)
        times[j] = time.perf_counter() - t0
    print(f"hexapod step loop ({args.pcrg}), one step per call from Python: {np.median(times) * 1e6:.2f} us median")


if __name__ == "__main__":
    main()
