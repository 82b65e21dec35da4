"""Numba kernel of the FFNN's point-by-point back-propagation (the fast path of :mod:`.training`).

One iteration = one training point: forward pass, back-propagated deltas, plain gradient step
(no momentum), exactly the update of :func:`cpgait.spatial.ffnn.gradient` on a single point
(the tests compare the two). Why numba: a numpy iteration costs ~20-40 us (a dozen small-array
calls), so 2 million iterations would take about a minute; the compiled loop does one iteration in
well under a microsecond for K = 18 (``benchmarks/bench_ffnn.py``). Compiled on first use and cached
on disk (``cache=True``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, fastmath=False)
def sgd_points(w1, b1, w2, b2, x, t, order, lr, sigmoid_out):  # pragma: no cover - compiled
    """Point-by-point back-propagation, updating the weights in place.

    w1 (K, M), b1 (K,), w2 (N, K), b2 (N,): weights; x (P, M) normalised inputs; t (P, N) targets in
    the output layer's units (before the output scaling); order (I,) int64 point indices, one per
    iteration; lr the learning rate; sigmoid_out True for Model 1's sigmoid output layer.
    Loss per point: 0.5 * sum_n (y_n - t_n)^2.
    """
    k_hid, m_in = w1.shape
    n_out = w2.shape[0]
    h = np.empty(k_hid)
    dh = np.empty(k_hid)
    d = np.empty(n_out)
    for it in range(order.shape[0]):
        p = order[it]
        for k in range(k_hid):
            a = b1[k]
            for m in range(m_in):
                a += w1[k, m] * x[p, m]
            h[k] = 1.0 / (1.0 + math.exp(-a))
        for n in range(n_out):
            a = b2[n]
            for k in range(k_hid):
                a += w2[n, k] * h[k]
            if sigmoid_out:
                y = 1.0 / (1.0 + math.exp(-a))
                d[n] = (y - t[p, n]) * y * (1.0 - y)
            else:
                d[n] = a - t[p, n]
        for k in range(k_hid):
            s = 0.0
            for n in range(n_out):
                s += w2[n, k] * d[n]
            dh[k] = s * h[k] * (1.0 - h[k])
        for n in range(n_out):
            g = lr * d[n]
            b2[n] -= g
            for k in range(k_hid):
                w2[n, k] -= g * h[k]
        for k in range(k_hid):
            g = lr * dh[k]
            b1[k] -= g
            for m in range(m_in):
                w1[k, m] -= g * x[p, m]
