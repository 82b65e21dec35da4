"""Temporal-subsystem speed: one 6-node ACPO network per control step, and 10,000 networks batched.

Prints the median microseconds per single-network RK4 step (the control step API, precomputed
and node-steps per second of 10,000 networks stepped together. Run: ``python benchmarks/bench_cpg.py``.
"""

from __future__ import annotations

import os
import platform
import time

import numpy as np

from cpgait.gaits import get_gait
from cpgait.temporal.acpo import ACPOParams, acpo_rk4_step, coupling_from_offsets, random_state


def median_us(fn, repeats: int = 20000) -> float:
    times = np.empty(repeats)
    for k in range(repeats):
        t0 = time.perf_counter()
        fn()
        times[k] = time.perf_counter() - t0
    return float(np.median(times) * 1e6)


def main() -> None:
    n = 6
    params = ACPOParams.from_frequency(1.0)
    graph = coupling_from_offsets(get_gait("tripod").offsets(None, n))
    terms = graph.rotation_terms()
    q = random_state(np.random.default_rng(0), n)
    acpo_rk4_step(q, 0.01, params, terms)  # compile / load from cache
    single = median_us(lambda: acpo_rk4_step(q, 0.01, params, terms))

    batch = 10_000
    qb = random_state(np.random.default_rng(1), n, (batch,))
    acpo_rk4_step(qb, 0.01, params, terms)
    reps = 50
    t0 = time.perf_counter()
    for _ in range(reps):
        qb = acpo_rk4_step(qb, 0.01, params, terms)
    dt = time.perf_counter() - t0
    rate = reps * batch * n / dt

    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}")
    print(f"single 6-node ACPO RK4 step (numba):      {single:8.2f} us median   (target <= 10 us)")
    print(f"batched, {batch} networks x {n} nodes:      {rate:10.3e} node-steps/s (target >= 3e7)")


if __name__ == "__main__":
    main()
