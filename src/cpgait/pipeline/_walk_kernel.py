"""The closed loop of a MuJoCo walk compiled: many control steps in one call.

:func:`run_steps` runs control steps ``k0 .. k1-1`` of :func:`cpgait.pipeline.walk.run_walk` without
returning to Python: per step the controller (ACPO RK4 step, phase read-out, beta change at
touch-down, Eq. 4.1 companding and reference forces, the parametric foot path and the analytic
IK), one physics control period with sensing and checks (:func:`cpgait.backends.mujoco.kernel.
control_period`), the measured COP (Eq. 5.1), the trace row, and the stability loop (PCRG
reference, COP low-pass, PI with anti-windup, planned-COM feedforward, DF slew limit).

It calls the same compiled kernels as the Python step (``_acpo_kernel``, ``_control_kernel``,
``_parametric_kernel``, ``_mujoco_kernel``) and ports the rest of the Python step operation by
operation: :func:`cpgait.stability.pi.pi_step`, :meth:`cpgait.stability.loop.StabilityLoop.step`. The test
suite runs both paths and compares the traces. Why: one control step of the quadruped's physics
costs about 150 us, the Python step about 60 us; this one costs a few.

It returns early, before touching any state of the step, when that step needs the Python path:
a foot target outside the workspace (the exact clamp of :mod:`cpgait.kinematics`); and after a
physics stop (fall, divergence: the step ran, no row is written, as in Python).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .._control_kernel import _compand_serial, _phase_serial
from ..backends.mujoco.kernel import OK, control_period
from ..stability._geometry_kernel import KIND_CODES, pcrg_point  # noqa: F401  (KIND_CODES: for callers)
from ..stability.admittance import admittance_step
from ..spatial._parametric_kernel import _serial as _spatial_serial
from ..spatial._parametric_kernel import feet_ik
from ..temporal._acpo_kernel import step_into

#: ``run_steps`` statuses besides the physics ones of ``_mujoco_kernel`` (OK = 0 is "all done").
NEEDS_PYTHON = -1


# layout of the leg admittance's parameters ``fp`` (cpgait.stability.admittance)
F_ACTIVE, F_KI, F_LIMIT, F_DECAY, F_MIN_FEET = range(5)
N_FORCE_PARAMS = 5

# layout of the loop parameters ``lp``
(L_KP, L_KI, L_LO, L_HI, L_SAFE_KI, L_HAS_I, L_I_LO, L_I_HI) = (0, 2, 4, 6, 8, 10, 12, 14)
L_DT, L_FILTER_A, L_FF, L_FF_LOW_FRAC, L_FF_LOW_MULT, L_FF_HIGH_MULT, L_SLEW = 16, 17, 18, 19, 20, 21, 22
N_LOOP_PARAMS = 23


# ---- the loop step (port of StabilityLoop.step with pi_step) --------------------------------

@njit(cache=True)
def loop_step(lp, integral, cop_b, ref_b, df, com_b, support_fraction, df_out):
    """One stability-loop step per axis; updates ``integral`` (2,) and writes the new DF to ``df_out`` (2,)."""
    ff_mult = lp[L_FF_LOW_MULT] if support_fraction <= lp[L_FF_LOW_FRAC] + 1e-9 else lp[L_FF_HIGH_MULT]
    gain = ff_mult * lp[L_FF]
    for a in range(2):
        kp, ki, lo, hi = lp[L_KP + a], lp[L_KI + a], lp[L_LO + a], lp[L_HI + a]
        e = cop_b[a] - ref_b[a]
        i0 = integral[a]
        i1 = i0 + e * lp[L_DT]
        u1 = kp * e + ki * i1
        up = (u1 > hi) and (e > 0.0)
        if up or ((u1 < lo) and (e < 0.0)):
            i_lim = ((hi if up else lo) - kp * e) / lp[L_SAFE_KI + a]
            i_lim = min(max(i_lim, min(i0, i1)), max(i0, i1))
            i1 = i_lim
        if lp[L_HAS_I + a] == 0.0:
            i1 = i0
        i_new = min(max(i1, lp[L_I_LO + a]), lp[L_I_HI + a])
        u = min(max(kp * e + ki * i_new, lo), hi)
        if gain > 0.0:
            ff = gain * (com_b[a] - (ref_b[a] - df[a]))
            u = min(max(u + ff - 0.5 * (lo + hi), lo), hi)
        if lp[L_SLEW] > 0.0:
            step = lp[L_SLEW] * lp[L_DT]
            u = min(max(u, df[a] - step), df[a] + step)
        integral[a] = i_new
        df_out[a] = u


@njit(cache=True)
def _to_body(px, py, pose):
    c, s = np.cos(pose[5]), np.sin(pose[5])
    dx, dy = px - pose[0], py - pose[1]
    return c * dx + s * dy, -s * dx + c * dy


@njit(cache=True)
def _to_world(bx, by, pose):
    c, s = np.cos(pose[5]), np.sin(pose[5])
    return c * bx - s * by + pose[0], s * bx + c * by + pose[1]


# ---- the steps -------------------------------------------------------------------------------

@njit(cache=True)
def run_steps(k0, k1, ts, osc, phase, beta, tab, df, cc, coupling, tables, lengths, lo_q, hi_q, mount, yc, ys,
              knee_up, kind, lp, loop_state, horizons, freq_hz, fp, dz, mj_step, model_ptr, data_ptr, n_substeps, q_ref, ctrl, qpos, qvel,
              act_force, sensordata, site_xpos, xpos, xmat, subtree_com, warnings, index, params, hfield, acc_sq,
              energy, sense, diag, contact_n, tr_t, tr_phase, tr_cphase, tr_stance, tr_q, tr_feet_body,
              tr_ref_force, tr_clamped, tr_df, tr_feet_world, tr_contact, tr_body_pose, tr_com, tr_cop, tr_force,
              tr_acc, tr_pcrg, tr_foot_dz, progress):
    """Run steps ``k0 <= k < k1``. ``progress`` (2,) int: the next step index and the status, kept
    current after every step (so a caller interrupted on return still knows how far it got):
    ``k1, OK`` when done, else the step it stopped at and ``NEEDS_PYTHON`` or the physics status
    (that step's controller update and physics ran, its row is not written).

    Controller state (updated in place): ``ts`` (1,) time [s]; ``osc`` (1, N, 2); ``phase``, ``beta``
    (1, N); ``tab`` (1, N) int; ``df`` (1, 2) [m]. Controller constants: ``cc`` (10,) dt [s], ACPO
    r0, omega [rad/s], g [1/s], the target beta and its table index, force slope, weight [N], IK
    reach [m] and limit [rad] tolerances; ``coupling`` (2, N, N) the ACPO rotation terms (wc, ws)
    of the offsets in force; the parametric path's ``tables``, ``lengths``, ``lo_q``, ``hi_q``,
    ``mount``, ``yc``, ``ys``, ``knee_up``. Loop: ``kind`` (0 none, 1 BFP, 2 AC, 3 CC), ``lp`` (module layout ``L_*``), ``loop_state`` (5,):
    integral x, y [m s], filtered COP x, y [m, body], has-filtered flag; ``horizons`` (M,) [s]
    the reference preview's times ahead (M = 0: the current reference), ``freq_hz`` the stepping
    frequency they advance the phases at (``Controller.plan_ahead``); the leg admittance ``fp``
    (layout ``F_*``) and its foot offsets ``dz`` (N,) [m] (updated). Backend: the arguments of
    :func:`control_period` and the contact threshold ``contact_n`` [N]. Trace: the rows to fill
    (``tr_pcrg`` is written when ``kind`` > 0, ``tr_foot_dz`` when the admittance is active too).
    """
    n = phase.shape[1]
    dt, r0, om, g = cc[0], cc[1], cc[2], cc[3]
    beta_target, tab_target, slope, weight_n, reach_tol, limit_tol = cc[4], int(cc[5]), cc[6], cc[7], cc[8], cc[9]
    wc, ws = coupling[0], coupling[1]
    new_osc = np.empty((n, 2))
    scratch = np.empty((5, n, 2))
    new_phase = np.empty((1, n))
    cphase = np.empty((1, n))
    ref = np.empty((1, n))
    feet = np.empty((1, n, 3))
    q = np.empty((1, n, 3))
    bad = np.empty((1, n), dtype=np.bool_)
    new_beta = np.empty((1, n))
    new_tab = np.empty((1, n), dtype=np.int64)
    df_new = np.empty(2)
    n_h = horizons.shape[0]
    p_phase = np.empty((n_h, n))
    p_beta = np.empty((n_h, n))
    p_tab = np.empty((n_h, n), dtype=np.int64)
    p_cphase = np.empty((n_h, n))
    p_ref = np.empty((n_h, n))
    p_feet = np.empty((n_h, n, 3))
    p_q = np.empty((n_h, n, 3))
    p_bad = np.empty((n_h, n), dtype=np.bool_)
    p_df = np.zeros((n_h, 2))
    feet_dz = np.empty((n, 3))
    q_dz = np.empty((n, 3))
    ok_dz = np.empty(n, dtype=np.bool_)
    stance = np.empty(n, dtype=np.bool_)
    dz_new = np.empty(n)
    fd_on = kind > 0 and fp[F_ACTIVE] > 0.0
    progress[0], progress[1] = k0, OK
    for k in range(k0, k1):
        # controller: advance (Controller.advance) and output (Controller.output)
        step_into(osc[0], dt, r0, om, g, wc, ws, new_osc, scratch[0], scratch[1], scratch[2], scratch[3],
                  scratch[4])
        _phase_serial(new_osc.reshape(1, n, 2), new_phase)
        for i in range(n):
            wrapped = new_phase[0, i] < phase[0, i] - 0.5
            if beta[0, i] != beta_target and wrapped:
                new_beta[0, i], new_tab[0, i] = beta_target, tab_target
            else:
                new_beta[0, i], new_tab[0, i] = beta[0, i], tab[0, i]
        _compand_serial(new_phase, new_beta, slope, weight_n, cphase, ref)
        _spatial_serial(cphase, new_tab, tables, df, mount, yc, ys, lengths, lo_q, hi_q, knee_up, reach_tol,
                        limit_tol, feet, q, bad)
        if kind > 0 and n_h > 0:   # the planned references ahead (Controller.plan_ahead, DF = 0)
            for h in range(n_h):
                for i in range(n):
                    p_phase[h, i] = (new_phase[0, i] + freq_hz * horizons[h]) % 1.0
                    p_beta[h, i], p_tab[h, i] = new_beta[0, i], new_tab[0, i]
            _compand_serial(p_phase, p_beta, slope, weight_n, p_cphase, p_ref)
            _spatial_serial(p_cphase, p_tab, tables, p_df, mount, yc, ys, lengths, lo_q, hi_q, knee_up, reach_tol,
                            limit_tol, p_feet, p_q, p_bad)
            for h in range(n_h):
                for i in range(n):
                    if p_bad[h, i]:
                        bad[0, i] = True
        for i in range(n):
            if bad[0, i]:   # the exact workspace clamp is Python's: nothing of step k is kept
                progress[1] = NEEDS_PYTHON
                return
        ts[0] = ts[0] + dt
        osc[0] = new_osc
        phase[:] = new_phase
        beta[:] = new_beta
        tab[:] = new_tab
        # physics (MujocoBackend.apply), the admittance's foot offsets on top (run_walk's next_reference)
        for i in range(n):
            for j in range(3):
                q_ref[3 * i + j] = q[0, i, j]
        if fd_on:
            any_dz = False
            for i in range(n):
                any_dz = any_dz or dz[i] != 0.0
            if any_dz:
                for i in range(n):
                    feet_dz[i, 0], feet_dz[i, 1], feet_dz[i, 2] = feet[0, i, 0], feet[0, i, 1], feet[0, i, 2] + dz[i]
                feet_ik(feet_dz, mount, yc, ys, lengths, lo_q, hi_q, knee_up, reach_tol, limit_tol, q_dz, ok_dz)
                for i in range(n):
                    if ok_dz[i]:   # a foot pushed out of the workspace keeps its planned target
                        for j in range(3):
                            q_ref[3 * i + j] = q_dz[i, j]
        status = control_period(mj_step, model_ptr, data_ptr, n_substeps, 1, q_ref, ctrl, qpos, qvel, act_force,
                                sensordata, site_xpos, xpos, xmat, subtree_com, warnings, index, params, hfield,
                                acc_sq, energy, sense, diag)
        if status != OK:
            progress[1] = status
            return
        # sensing, measured COP (measured_cop_world) and the trace row (run_walk's record)
        pose = sense[7 * n:7 * n + 6]
        total = 0.0
        for i in range(n):
            total += sense[i]
        if total > 0.0:
            cx = cy = 0.0
            for i in range(n):
                cx += sense[i] * sense[4 * n + 3 * i]
                cy += sense[i] * sense[4 * n + 3 * i + 1]
            cx, cy = cx / total, cy / total
        else:
            cx, cy = sense[7 * n + 6], sense[7 * n + 7]
        tr_t[k] = ts[0]
        n_stance = 0
        for i in range(n):
            tr_phase[k, i] = phase[0, i]
            tr_cphase[k, i] = cphase[0, i]
            st = cphase[0, i] < 0.5
            stance[i] = st
            tr_stance[k, i] = st
            n_stance += st
            tr_ref_force[k, i] = ref[0, i]
            tr_clamped[k, i] = bad[0, i]
            tr_force[k, i] = sense[i]
            tr_contact[k, i] = sense[i] > contact_n
            tr_acc[k, i] = sense[7 * n + 9 + i]
            for j in range(3):
                tr_q[k, i, j] = q[0, i, j]
                tr_feet_body[k, i, j] = feet[0, i, j]
                tr_feet_world[k, i, j] = sense[4 * n + 3 * i + j]
        for j in range(6):
            tr_body_pose[k, j] = pose[j]
        for j in range(3):
            tr_com[k, j] = sense[7 * n + 6 + j]
        tr_df[k, 0], tr_df[k, 1] = df[0, 0], df[0, 1]
        tr_cop[k, 0], tr_cop[k, 1] = cx, cy
        if kind > 0:   # the stability loop: DF for the next period (StabilityLoop)
            if n_h > 0:   # the previewed reference: the mean over the horizons, moved with the current DF
                rx = ry = 0.0
                for h in range(n_h):
                    px_h, py_h = pcrg_point(kind, p_feet[h], p_ref[h])
                    rx += px_h
                    ry += py_h
                rx, ry = rx / n_h + df[0, 0], ry / n_h + df[0, 1]
            else:
                rx, ry = pcrg_point(kind, feet[0], ref[0])
            bx, by = _to_body(cx, cy, pose)
            if loop_state[4] == 0.0 or lp[L_FILTER_A] >= 1.0:
                fx, fy = bx, by
            else:
                a = lp[L_FILTER_A]
                fx, fy = loop_state[2] + a * (bx - loop_state[2]), loop_state[3] + a * (by - loop_state[3])
            loop_state[2], loop_state[3], loop_state[4] = fx, fy, 1.0
            mx, my = _to_body(sense[7 * n + 6], sense[7 * n + 7], pose)
            loop_step(lp, loop_state[:2], np.array((fx, fy)), np.array((rx, ry)), df[0], np.array((mx, my)),
                      n_stance / n, df_new)
            df[0, 0], df[0, 1] = df_new[0], df_new[1]
            wx, wy = _to_world(rx, ry, pose)
            tr_pcrg[k, 0], tr_pcrg[k, 1] = wx, wy
            if fd_on:   # the leg admittance's offsets for the next period
                admittance_step(dz, stance, sense[:n], ref[0], sense[4 * n:7 * n].reshape(n, 3), fp[F_KI],
                                fp[F_LIMIT], fp[F_DECAY], int(fp[F_MIN_FEET]), dt, dz_new)
                for i in range(n):
                    dz[i] = dz_new[i]
                    tr_foot_dz[k, i] = dz_new[i]
        progress[0] = k + 1
