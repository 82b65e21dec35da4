"""Numba kernels of the controller's per-step glue: phase read-out, companding (Eq. 4.1) and the
reference-force profile, fused so one control step costs a few microseconds.

Each kernel has a plain-numpy twin in the library (:func:`cpgait.temporal.integrate.phase_of`,
:func:`cpgait.companding.compand`, :func:`cpgait.control.reference_forces`) that the tests
compare it with.
"""

from __future__ import annotations

import numpy as np
from numba import njit

TWO_PI = 2.0 * np.pi


@njit(cache=True)
def phase_from_xy(q, out):
    """Phase in [0, 1) of ``q`` (B, N, 2) about the origin, counter-clockwise; writes ``out`` (B, N)."""
    b_n, n = out.shape
    for b in range(b_n):
        for i in range(n):
            p = np.arctan2(q[b, i, 1], q[b, i, 0]) / TWO_PI
            if p < 0.0:
                p += 1.0
            if p >= 1.0:
                p -= 1.0
            out[b, i] = p


@njit(cache=True)
def compand_and_forces(phase, beta, slope, weight_n, cphase_out, ref_out):
    """Eq. 4.1 per leg and the reference forces; phase, beta (B, N) -> cphase_out, ref_out (B, N)."""
    b_n, n = phase.shape
    for b in range(b_n):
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
