"""Numba kernel of the parametric spatial stage: path table look-up, DF, body->hip, analytic IK.

Its analytic IK is the in-workspace branch of :func:`cpgait.kinematics.ik_hip_into`, written as
one atan2 of the angle difference for speed (tested equal to 1e-12); legs whose analytic solution
is outside the workspace are flagged, and the step loop gives them the exact nearest reachable
point of :func:`cpgait.kinematics.ik_hip_into` (rare: only when a target leaves the workspace).
Generic legs are always flagged: the step loop solves them by :func:`cpgait.kinematics.ik_leg_into`.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

#: batch size from which the threaded kernel is used.
PARALLEL_MIN_BATCH = 256


@njit(cache=True, fastmath=True, inline="always")
def _leg_ik(i, px, py, pz, mount, yaw_c, yaw_s, topology, l1, l2, l3, lo, hi, knee_up, reach_tol, limit_tol,
            q_out):
    """Analytic IK of leg ``i`` for the body-frame foot target (px, py, pz) [m]: writes ``q_out``
    (3,) [rad]; returns whether the target is inside the workspace (within the tolerances).
    ``topology``: the legs' code in :data:`cpgait.kinematics.TOPOLOGIES` (the hip frame's orientation);
    a generic leg (code 2) has no closed form: flagged outside, ``q_out`` (its warm start) untouched."""
    if topology == 2:
        return False
    dx = px - mount[i, 0]
    dy = py - mount[i, 1]
    if topology == 1:   # roll-pitch-pitch: hip x = -z, y = y, z = x (cpgait.kinematics.hip_from_mount)
        hx = mount[i, 2] - pz
        hy = dy
        hz = dx
    else:
        hx = yaw_c[i] * dx + yaw_s[i] * dy
        hy = -yaw_s[i] * dx + yaw_c[i] * dy
        hz = pz - mount[i, 2]
    q1 = np.arctan2(hy, hx)
    d = np.sqrt(hx * hx + hy * hy) - l1
    r2 = d * d + hz * hz
    c3 = (r2 - l2 * l2 - l3 * l3) / (2.0 * l2 * l3)
    if c3 > 1.0:
        c3 = 1.0
    elif c3 < -1.0:
        c3 = -1.0
    q3 = np.arccos(c3)
    s3 = np.sqrt(1.0 - c3 * c3)  # sin(arccos c3), without two more transcendentals
    if knee_up:
        q3 = -q3
        s3 = -s3
    # q2 = atan2(hz, d) - atan2(l3 s3, l2 + l3 c3), as one atan2 of the angle difference
    # (already wrapped to (-pi, pi], as cpgait.kinematics.closed_form._planar_ik wraps it)
    u = l3 * s3
    v = l2 + l3 * c3
    q2 = np.arctan2(hz * v - d * u, d * v + hz * u)
    r = np.sqrt(r2)
    ok = (r <= l2 + l3 + reach_tol) and (r >= abs(l2 - l3) - reach_tol)
    ok = ok and (q1 >= lo[0] - limit_tol) and (q1 <= hi[0] + limit_tol)
    ok = ok and (q2 >= lo[1] - limit_tol) and (q2 <= hi[1] + limit_tol)
    ok = ok and (q3 >= lo[2] - limit_tol) and (q3 <= hi[2] + limit_tol)
    q_out[0] = q1
    q_out[1] = q2
    q_out[2] = q3
    return ok


@njit(cache=True, fastmath=True)
def feet_ik(feet, mount, yaw_c, yaw_s, topology, lengths, lo, hi, knee_up, reach_tol, limit_tol, q_out, ok_out):
    """Analytic IK of body-frame foot targets ``feet`` (N, 3) [m]: writes ``q_out`` (N, 3) [rad] and
    ``ok_out`` (N,) (inside the workspace)."""
    for i in range(feet.shape[0]):
        ok_out[i] = _leg_ik(i, feet[i, 0], feet[i, 1], feet[i, 2], mount, yaw_c, yaw_s, topology, lengths[0], lengths[1],
                            lengths[2], lo, hi, knee_up, reach_tol, limit_tol, q_out[i])


def _spatial_body(cphase, tab_idx, tables, df, mount, yaw_c, yaw_s, topology, lengths, lo, hi, knee_up,
                 reach_tol, limit_tol, feet_out, q_out, bad_out):
    """cphase (B, N) in [0, 1); tab_idx (B, N) int; tables (T, K, N, 3); df (B, 2); mount (N, 3);
    yaw_c, yaw_s (N,); topology (int code); lengths (3,); lo, hi (3,) branch limits. Writes feet_out (B, N, 3) body frame,
    q_out (B, N, 3), bad_out (B, N)."""
    b_n, n = cphase.shape
    k_n = tables.shape[1]
    l1, l2, l3 = lengths[0], lengths[1], lengths[2]
    for b in prange(b_n):
        for i in range(n):
            u = cphase[b, i] * k_n
            k0 = int(np.floor(u))
            fr = u - k0
            k0 = k0 % k_n
            k1 = (k0 + 1) % k_n
            t = tab_idx[b, i]
            px = (1.0 - fr) * tables[t, k0, i, 0] + fr * tables[t, k1, i, 0] + df[b, 0]
            py = (1.0 - fr) * tables[t, k0, i, 1] + fr * tables[t, k1, i, 1] + df[b, 1]
            pz = (1.0 - fr) * tables[t, k0, i, 2] + fr * tables[t, k1, i, 2]
            feet_out[b, i, 0] = px
            feet_out[b, i, 1] = py
            feet_out[b, i, 2] = pz
            bad_out[b, i] = not _leg_ik(i, px, py, pz, mount, yaw_c, yaw_s, topology, l1, l2, l3, lo, hi, knee_up,
                                        reach_tol, limit_tol, q_out[b, i])


_serial = njit(cache=True, fastmath=True)(_spatial_body)
_parallel = njit(cache=True, parallel=True, fastmath=True)(_spatial_body)


def spatial_step(cphase, *args):
    """Dispatch to the serial kernel for small batches and the threaded one for large ones."""
    kernel = _parallel if cphase.shape[0] >= PARALLEL_MIN_BATCH else _serial
    kernel(cphase, *args)
