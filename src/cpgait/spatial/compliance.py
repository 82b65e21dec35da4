"""Servo-compliance feedforward: the support feet are commanded below the ground by the deflection
their planned load will cause, so the loaded robot stands where the plan puts it.

A hobby position servo is a spring: its torque grows with the error, ``tau = kp (q_ref - q)``
(:mod:`cpgait.robots.mjcf`), so a loaded leg gives way by ``c * f`` at the foot (``c`` [m/N] the
leg's vertical compliance, ``f`` [N] its load). Uncompensated (MuJoCo, HS-485HB model), the body
sits 1.5-2 mm low and, worse, rolls towards the foot in transfer: in three-foot support the two
diagonal feet carry most of the weight and sink, the lightly loaded third foot does not, and the
corner of the lifted foot drops by about twice the diagonal's sag, so the swing foot scuffs.

The planned loads (:func:`planned_loads_into`) are the statics of the plan with the centre of mass
at the body origin: the loads ``f`` of the planned-support feet that balance the weight ``W`` and
its moments, ``sum f = W``, ``sum f x = W x_com``, ``sum f y = W y_com`` (body frame), with the
least weighted norm ``sum f_i^2 / w_i``, ``w`` the step's reference forces (the ramps of
Eq. 4.1's companding, :func:`cpgait._control_kernel._compand_serial`):

* three feet down: the determinate loads (``W`` times the COM's barycentric coordinates);
* four or more (the quadruped's four-foot phases, the hexapod's five): the indeterminate support
  is resolved by the plan: a foot ramping towards lift-off is unloaded smoothly onto the others
  before it lifts, a foot that touched down is loaded smoothly. The position servos realise this
  distribution because each foot is commanded ``c * f_i`` below the ground: the body at the
  planned height with those deflections is the equilibrium (same compliance on every leg);
* fewer than three feet, or a degenerate support: the reference forces themselves.

Negative loads (the planned COM outside the support) are clipped to zero.

The centre of mass is taken at the body origin: the built-in robots' leg masses move it by at most
0.4 mm in x and 1.3 mm in y over a cycle (``cpgait.robots.mass.com_body``), which changes a
planned load by < 0.1 N (< 0.04 mm of deflection).

Compliance ``c`` (``leg_compliance_mm_n`` of the walk configuration): the MuJoCo model's is measured,
not derived: the robot standing on four feet with 0, 0.5 and 1 kg on the body sits 0.385 mm lower
per newton of foot load (at 4.0, 5.3, 6.5 N per foot: 98.51, 98.03, 97.55 mm), the servo spring
(kp = 11.2 N m/rad) through the leg with the foot held by friction (0.27 mm/N from
``1 / (kp [(J J^T)^-1]_zz)``) plus the contact's softness and some foot slip. The free leg would
give 0.71 mm/N. On the real robot measure it the same way: the body height with and without a
known weight on it.

In the step loop (:mod:`cpgait.pipeline.step`) this is the ``_compliance`` stage between the
spatial stage and the joint references: :func:`cpgait.pipeline.step._compliance` lowers the step's
planned feet (``S.feet``) into the joint references, with its parameters in :class:`ComplianceParams`
(``Params.compliance``, built from the resolved ``leg_compliance_mm_n``).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

#: The MuJoCo model's measured vertical leg compliance [mm/N] (module docstring).
MUJOCO_LEG_COMPLIANCE_MM_N = 0.385


class ComplianceParams(NamedTuple):
    """The servo-compliance feedforward stage of the step loop."""

    compliance_m_n: float     # [m/N] vertical leg compliance at the load load_n, 0 = off
    load_n: float             # [N] the load at which it is the secant (1 for a linear leg)
    exponent: float           # deflection = compliance * load_n * (load / load_n) ** exponent (1: linear)
    weight_n: float           # [N] robot weight the planned loads balance
    loads: np.ndarray         # (N,) [N] work array: this step's planned loads
    feet_low: np.ndarray      # (N, 3) [m, body] work array: the lowered feet
    q_low: np.ndarray         # (N, 3) [rad] work array: their joints
    ok_low: np.ndarray        # (N,) bool work array: reachable by the analytic IK


def compliance_params(compliance_mm_n: float, weight_n: float, n_legs: int, load_n: float = 1.0,
                      exponent: float = 1.0) -> ComplianceParams:
    """The stage's parameters for a compliance [mm/N] (resolved, >= 0) and a robot weight [N]; a
    leg that stiffens under load (a soft contact) by its secant compliance at ``load_n`` [N] and
    ``exponent`` (module docstring; 1: linear)."""
    n = int(n_legs)
    return ComplianceParams(float(compliance_mm_n) * 1e-3, float(load_n), float(exponent), float(weight_n), np.zeros(n),
                            np.zeros((n, 3)), np.zeros((n, 3)), np.zeros(n, dtype=np.bool_))


@njit(cache=True)
def _det3(a00, a01, a02, a10, a11, a12, a20, a21, a22):
    return a00 * (a11 * a22 - a12 * a21) - a01 * (a10 * a22 - a12 * a20) + a02 * (a10 * a21 - a11 * a20)


@njit(cache=True)
def planned_loads_into(feet, ref, weight_n, com_x, com_y, out):
    """Planned vertical loads ``out`` (N,) [N] of the feet ``feet`` (N, >= 2) [m, body frame] whose
    reference forces are ``ref`` (N,) [N] (> 0 in planned support): the least ``sum f^2 / ref``
    loads that balance ``weight_n`` at (com_x, com_y) (module docstring)."""
    n = feet.shape[0]
    m = 0
    s = 0.0
    for i in range(n):
        out[i] = 0.0
        if ref[i] > 0.0:
            m += 1
            s += ref[i]
    if m < 3:
        for i in range(n):
            out[i] = ref[i] if ref[i] > 0.0 else 0.0
        return
    # the weighted normal matrix S = A D A^T, A = [1; x; y], D = diag(ref / sum ref)
    s00 = s01 = s02 = s11 = s12 = s22 = 0.0
    scale = 0.0
    for i in range(n):
        if ref[i] > 0.0:
            w = ref[i] / s
            x, y = feet[i, 0], feet[i, 1]
            s00 += w
            s01 += w * x
            s02 += w * y
            s11 += w * x * x
            s12 += w * x * y
            s22 += w * y * y
            scale = max(scale, x * x + y * y)
    det = _det3(s00, s01, s02, s01, s11, s12, s02, s12, s22)
    if abs(det) <= 1e-9 * scale * scale:   # collinear feet (or one foot carrying all the weight)
        for i in range(n):
            out[i] = ref[i] if ref[i] > 0.0 else 0.0
        return
    b0, b1, b2 = weight_n, weight_n * com_x, weight_n * com_y
    l0 = _det3(b0, s01, s02, b1, s11, s12, b2, s12, s22) / det
    l1 = _det3(s00, b0, s02, s01, b1, s12, s02, b2, s22) / det
    l2 = _det3(s00, s01, b0, s01, s11, b1, s02, s12, b2) / det
    for i in range(n):
        if ref[i] > 0.0:
            f = ref[i] / s * (l0 + l1 * feet[i, 0] + l2 * feet[i, 1])
            out[i] = f if f > 0.0 else 0.0


@njit(cache=True)
def lower_feet_into(feet, ref, weight_n, compliance_m_n, load_n, exponent, loads, feet_out):
    """``feet_out`` (N, 3) = ``feet`` (N, 3) [m, body frame] with every planned-support foot
    ``compliance_m_n * load_n * (load / load_n) ** exponent`` lower (``load_n`` 1 N and ``exponent``
    1: ``compliance_m_n * load``); ``loads`` (N,) receives the planned loads [N]."""
    planned_loads_into(feet, ref, weight_n, 0.0, 0.0, loads)
    for i in range(feet.shape[0]):
        feet_out[i, 0] = feet[i, 0]
        feet_out[i, 1] = feet[i, 1]
        feet_out[i, 2] = feet[i, 2] - compliance_m_n * load_n * (loads[i] / load_n) ** exponent


def planned_loads(feet_body, ref_force, weight_n: float, com_xy=(0.0, 0.0)) -> np.ndarray:
    """Planned foot loads (..., N) [N] for feet (..., N, 3 or 2) [m, body frame] and reference
    forces (..., N) [N] (:func:`planned_loads_into` row by row)."""
    feet = np.asarray(feet_body, dtype=float)
    ref = np.asarray(ref_force, dtype=float)
    lead = ref.shape[:-1]
    f2 = np.ascontiguousarray(feet.reshape((-1,) + feet.shape[-2:]))
    r2 = np.ascontiguousarray(ref.reshape(-1, ref.shape[-1]))
    out = np.empty_like(r2)
    for k in range(len(r2)):
        planned_loads_into(f2[k], r2[k], float(weight_n), float(com_xy[0]), float(com_xy[1]), out[k])
    return out.reshape(lead + ref.shape[-1:])
