"""Numba kernels of the step loop's glue (:mod:`cpgait.pipeline.step`): the ACPO phase read-out,
companding (Eq. 4.1) and the reference-force profile (the BFP's weights, section 5.1), fused so
one control step costs a few microseconds. The array forms of the read-out and of Eq. 4.1 for
whole trajectories are :func:`cpgait.temporal.integrate.phase_of` and :func:`cpgait.companding.compand`
(the tests compare them).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

#: batch size from which the threaded kernels are used.
PARALLEL_MIN_BATCH = 256

TWO_PI = 2.0 * np.pi


def _phase_body(q, out):
    b_n, n = out.shape
    for b in prange(b_n):
        for i in range(n):
            p = np.arctan2(q[b, i, 1], q[b, i, 0]) / TWO_PI
            if p < 0.0:
                p += 1.0
            if p >= 1.0:
                p -= 1.0
            out[b, i] = p


def _compand_body(phase, beta, slope, weight_n, cphase_out, ref_out):
    b_n, n = phase.shape
    for b in prange(b_n):
        total = 0.0
        for i in range(n):
            x = phase[b, i]
            be = beta[b, i]
            if x <= be:
                c = x / (2.0 * be)
            else:
                c = x / (2.0 * (1.0 - be)) + 0.5 * (1.0 - be / (1.0 - be))
            cphase_out[b, i] = c
            if c < 0.5:
                if slope > 0.0:
                    w = min(c, 0.5 - c) / slope
                    if w > 1.0:
                        w = 1.0
                    if w < 0.0:
                        w = 0.0
                else:
                    w = 1.0
            else:
                w = 0.0
            ref_out[b, i] = w
            total += w
        for i in range(n):
            ref_out[b, i] = weight_n * ref_out[b, i] / total if total > 0.0 else 0.0


_phase_serial = njit(cache=True)(_phase_body)
_phase_parallel = njit(cache=True, parallel=True)(_phase_body)
_compand_serial = njit(cache=True)(_compand_body)
_compand_parallel = njit(cache=True, parallel=True)(_compand_body)


def phase_from_xy(q, out):
    """Phase in [0, 1) of ``q`` (B, N, 2) about the origin, counter-clockwise; writes ``out`` (B, N)."""
    (_phase_parallel if out.shape[0] >= PARALLEL_MIN_BATCH else _phase_serial)(q, out)


def compand_and_forces(phase, beta, slope, weight_n, cphase_out, ref_out):
    """Eq. 4.1 per leg and the reference forces; phase, beta (B, N) -> cphase_out, ref_out (B, N)."""
    kernel = _compand_parallel if phase.shape[0] >= PARALLEL_MIN_BATCH else _compand_serial
    kernel(phase, beta, float(slope), float(weight_n), cphase_out, ref_out)
