"""Speed of the FFNN's point-by-point back-propagation (the numba kernel) and of the numpy reference.

Prints iterations/s for K = 6, 18, 25 (M = 2 inputs, N = 3 outputs, Model 2's linear output) and
the wall time of 2 million iterations for K = 18 (target: <= 3 s). Run:

    /tmp/venv/bin/python benchmarks/bench_ffnn.py
"""

from __future__ import annotations

import time

import numpy as np

from cpgait.spatial import ffnn as F
from cpgait.spatial._ffnn_kernel import sgd_points


def _setup(k: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    w = list(F.init_weights(rng, 2, k, 3))
    c = rng.random(100)
    x = np.stack([np.cos(2 * np.pi * c), np.sin(2 * np.pi * c)], -1)
    t = np.stack([np.sin(2 * np.pi * c), np.cos(2 * np.pi * c), np.sin(4 * np.pi * c)], -1) * 0.5
    return w, x, t, rng


def bench_numba(k: int, iterations: int) -> float:
    w, x, t, rng = _setup(k)
    order = rng.integers(0, len(x), iterations).astype(np.int64)
    sgd_points(*w, x, t, order[:10], 0.1, False)          # compile / load the cache
    t0 = time.perf_counter()
    sgd_points(*w, x, t, order, 0.1, False)
    return time.perf_counter() - t0


def bench_numpy(k: int, iterations: int) -> float:
    w, x, t, rng = _setup(k)
    order = rng.integers(0, len(x), iterations)
    t0 = time.perf_counter()
    for p in order:
        _, g = F.gradient(*w, x[p:p + 1], t[p:p + 1], False)
        w = [a - 0.1 * gi for a, gi in zip(w, g)]
    return time.perf_counter() - t0


def main() -> None:
    print("point-by-point back-propagation, M = 2, N = 3, linear output")
    for k in (6, 18, 25):
        n = 1_000_000
        s = bench_numba(k, n)
        print(f"  numba  K = {k:2d}: {n / s / 1e6:6.2f} M it/s ({s * 1e9 / n:6.1f} ns/it)")
    n_np = 20_000
    s = bench_numpy(18, n_np)
    print(f"  numpy  K = 18: {n_np / s / 1e3:6.1f} k it/s ({s * 1e6 / n_np:6.1f} us/it)  [reference implementation]")
    s2 = bench_numba(18, 2_000_000)
    print(f"2 million iterations, K = 18: {s2:.2f} s (target <= 3 s); numpy would take ~{2e6 * s / n_np:.0f} s")
    # end to end, as `cpgait train --method online` runs it (chunks, loss curve, random draws)
    from cpgait.spatial import training as T
    cfg = T.TrainConfig(method="online", hidden=18, iterations=2_000_000, seed=0)
    ts = T.training_set(lambda c: _setup(18)[2][:1].repeat(len(c), 0) + 0.1 * np.sin(2 * np.pi * c)[:, None],
                        "uv", n_points=100, sampling="random", rng=np.random.default_rng(0))
    t0 = time.perf_counter()
    T.train(ts, cfg, input_kind="uv")
    print(f"training.train, online, 2 million iterations, K = 18: {time.perf_counter() - t0:.2f} s")


if __name__ == "__main__":
    main()
