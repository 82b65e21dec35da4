"""Numba kernels for the ACPO RK4 step (the fast path of :mod:`.acpo`).

Compiled on first use and cached on disk (``cache=True``), so later imports cost a few tens of
milliseconds. A single network runs through the serial kernel (no threading overhead, ~1-3 us). A large
batch sharing one coupling graph runs through a structure-of-arrays kernel whose innermost loops
go across networks, so the compiler vectorises them (SIMD) and threads split the chunks; a batch
with one graph per network runs through the ``parallel=True`` array-of-structures kernel.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

#: batch size from which the threaded kernel is used.
PARALLEL_MIN_BATCH = 256


@njit(cache=True, fastmath=True, inline="always")
def _deriv(q, r0, om, g, wc, ws, out):
    n = q.shape[0]
    for i in range(n):
        x = q[i, 0]
        y = q[i, 1]
        r = np.sqrt(x * x + y * y)
        if r < 1e-12:
            r = 1e-12
        a = g * (r0 / r - 1.0)
        px = 0.0
        py = 0.0
        for j in range(n):
            c = wc[i, j]
            s = ws[i, j]
            xj = q[j, 0]
            yj = q[j, 1]
            px += c * xj - s * yj
            py += s * xj + c * yj
        out[i, 0] = a * x - om * y + px
        out[i, 1] = a * y + om * x + py


@njit(cache=True, fastmath=True, inline="always")
def _rk4_one(q, dt, r0, om, g, wc, ws, out, k1, k2, k3, k4, tmp):
    n = q.shape[0]
    _deriv(q, r0, om, g, wc, ws, k1)
    for i in range(n):
        for d in range(2):
            tmp[i, d] = q[i, d] + 0.5 * dt * k1[i, d]
    _deriv(tmp, r0, om, g, wc, ws, k2)
    for i in range(n):
        for d in range(2):
            tmp[i, d] = q[i, d] + 0.5 * dt * k2[i, d]
    _deriv(tmp, r0, om, g, wc, ws, k3)
    for i in range(n):
        for d in range(2):
            tmp[i, d] = q[i, d] + dt * k3[i, d]
    _deriv(tmp, r0, om, g, wc, ws, k4)
    for i in range(n):
        for d in range(2):
            out[i, d] = q[i, d] + dt / 6.0 * (k1[i, d] + 2.0 * k2[i, d] + 2.0 * k3[i, d] + k4[i, d])


@njit(cache=True)
def step_into(q, dt, r0, om, g, wc, ws, out, k1, k2, k3, k4, tmp):
    """One RK4 step of one network, ``q`` (N, 2) -> ``out`` (N, 2), with caller-owned scratch
    ``k1`` .. ``tmp`` (N, 2): for compiled callers (the step loop, :mod:`cpgait.pipeline.step`), which so run the
    arithmetic of :func:`_step_single` and of the serial batch kernel (the same inlined step, the
    same flags) and pass no array across into Python."""
    _rk4_one(q, dt, r0, om, g, wc, ws, out, k1, k2, k3, k4, tmp)


@njit(cache=True)
def _step_single(q, dt, r0, om, g, wc, ws):
    n = q.shape[0]
    out = np.empty_like(q)
    k1 = np.empty((n, 2))
    k2 = np.empty((n, 2))
    k3 = np.empty((n, 2))
    k4 = np.empty((n, 2))
    tmp = np.empty((n, 2))
    step_into(q, dt, r0, om, g, wc, ws, out, k1, k2, k3, k4, tmp)
    return out


def _batch_body(q, dt, r0, om, g, wc, ws):
    b_n, n = q.shape[0], q.shape[1]
    out = np.empty_like(q)
    shared = wc.shape[0] == 1
    n_chunks = min(b_n, 64)
    for c in prange(n_chunks):  # scratch allocated once per chunk, not once per network
        k1 = np.empty((n, 2))
        k2 = np.empty((n, 2))
        k3 = np.empty((n, 2))
        k4 = np.empty((n, 2))
        tmp = np.empty((n, 2))
        for b in range(c * b_n // n_chunks, (c + 1) * b_n // n_chunks):
            gb = 0 if shared else b
            _rk4_one(q[b], dt, r0, om, g, wc[gb], ws[gb], out[b], k1, k2, k3, k4, tmp)
    return out


_step_batch_serial = njit(cache=True)(_batch_body)
_step_batch_parallel = njit(cache=True, parallel=True)(_batch_body)

#: networks per chunk of the structure-of-arrays kernel (its scratch stays in the L1/L2 cache).
SOA_CHUNK = 128


@njit(cache=True, fastmath=True, inline="always")
def _deriv_soa(tx, ty, r0, om, g, wc, ws, kx, ky):
    """dq/dt of a chunk stored as (N, m) x and y arrays; the innermost loop runs over networks."""
    n, m = tx.shape
    for i in range(n):
        for b in range(m):
            kx[i, b] = 0.0
            ky[i, b] = 0.0
        for j in range(n):
            c = wc[i, j]
            s = ws[i, j]
            if c == 0.0 and s == 0.0:
                continue
            for b in range(m):
                kx[i, b] += c * tx[j, b] - s * ty[j, b]
                ky[i, b] += s * tx[j, b] + c * ty[j, b]
        for b in range(m):
            x = tx[i, b]
            y = ty[i, b]
            r = np.sqrt(x * x + y * y)
            if r < 1e-12:
                r = 1e-12
            a = g * (r0 / r - 1.0)
            kx[i, b] += a * x - om * y
            ky[i, b] += a * y + om * x


@njit(cache=True, parallel=True, fastmath=True)
def _step_batch_soa(q, dt, r0, om, g, wc, ws):
    """The batch step with one graph shared by every network, vectorised across networks (SIMD)."""
    b_n, n = q.shape[0], q.shape[1]
    out = np.empty_like(q)
    n_chunks = (b_n + SOA_CHUNK - 1) // SOA_CHUNK
    for ch in prange(n_chunks):
        b0 = ch * SOA_CHUNK
        m = min(b_n, b0 + SOA_CHUNK) - b0
        x = np.empty((n, m))
        y = np.empty((n, m))
        for i in range(n):
            for b in range(m):
                x[i, b] = q[b0 + b, i, 0]
                y[i, b] = q[b0 + b, i, 1]
        ax = np.zeros((n, m))
        ay = np.zeros((n, m))
        kx = np.empty((n, m))
        ky = np.empty((n, m))
        tx = np.empty((n, m))
        ty = np.empty((n, m))
        tx[:] = x
        ty[:] = y
        for stage in range(4):
            _deriv_soa(tx, ty, r0, om, g, wc, ws, kx, ky)
            w = 1.0 if stage == 0 or stage == 3 else 2.0
            h = 0.5 * dt if stage < 2 else dt
            for i in range(n):
                for b in range(m):
                    ax[i, b] += w * kx[i, b]
                    ay[i, b] += w * ky[i, b]
                    if stage < 3:
                        tx[i, b] = x[i, b] + h * kx[i, b]
                        ty[i, b] = y[i, b] + h * ky[i, b]
        for i in range(n):
            for b in range(m):
                out[b0 + b, i, 0] = x[i, b] + dt / 6.0 * ax[i, b]
                out[b0 + b, i, 1] = y[i, b] + dt / 6.0 * ay[i, b]
    return out


def rk4_step(q, dt, r0, om, g, wc, ws):
    """Dispatch on shape: ``q`` ``(N, 2)`` with ``wc``/``ws`` ``(N, N)``, or ``(B, N, 2)`` with ``(N, N)`` or ``(B, N, N)``."""
    if not (q.dtype == np.float64 and q.flags.c_contiguous):
        q = np.ascontiguousarray(q, dtype=np.float64)
    if not (wc.dtype == np.float64 and wc.flags.c_contiguous and ws.flags.c_contiguous):
        wc = np.ascontiguousarray(wc, dtype=np.float64)
        ws = np.ascontiguousarray(ws, dtype=np.float64)
    dt = float(dt)
    if q.ndim == 2:
        return _step_single(q, dt, r0, om, g, wc, ws)
    if q.shape[0] >= PARALLEL_MIN_BATCH and (wc.ndim == 2 or wc.shape[0] == 1):
        return _step_batch_soa(q, dt, r0, om, g, wc.reshape(wc.shape[-2:]), ws.reshape(ws.shape[-2:]))
    if wc.ndim == 2:
        wc = wc[None]
        ws = ws[None]
    kernel = _step_batch_parallel if q.shape[0] >= PARALLEL_MIN_BATCH else _step_batch_serial
    return kernel(q, dt, r0, om, g, wc, ws)
