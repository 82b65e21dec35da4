"""The one step loop of a walk (Fig. 11 closed through a plant), compiled.

:func:`run_chunk` runs control steps ``k0 <= k < k1`` of one robot without returning to Python,
any chunk from one step to the whole run. Per step, each stage is one call of its own kernel::

    temporal source      ACPO (Eq. 1.3-1.5) | UV (Eq. 3.1) | ramp | CTRNN (Eq. 1.1-1.2), phase read-out
    load feedback        each ACPO node turned by its foot's measured load (Tegotae,
                         cpgait.temporal.feedback), sigma 0: off
    gait schedule        offsets in force (soft transitions blended), beta change at touch-down
    companding           Eq. 4.1, reference forces (the BFP's weights)
    spatial stage        parametric foot path | FFNN; DF; IK with the exact workspace clamp
    compliance           support feet commanded below the path by their planned load's deflection
                         (servo-compliance feedforward, spatial.compliance)
    leg admittance       foot height offsets on the planned targets (stability.admittance), with the
                         attitude reflex's and the foot placement's (cpgait.temporal.feedback) added
    plant                kinematic walker | MuJoCo control period (physics, sensing, fall checks)
    COP                  Eq. 5.1 from the measured forces of the loaded feet (``se.contact``: the
                         support polygon's feet, one threshold); the COM where none is loaded
    trace row            every recorded array of :data:`cpgait.pipeline.trace.TRACE_SCHEMA`
    stability loop       PCRG reference (previewed), COP filter, PI + feedforward on DF (Fig. 13)

Step 0 is the start row: the initial state's outputs and the plant's start pose, sensed, recorded
and fed to the loop (no advance, no physics). Everything passes as named tuples built once per run
by :mod:`cpgait.pipeline.build`: :class:`Params` (constant over a chunk), :class:`State` (updated
in place) and :class:`Scratch` (per-step work arrays). With ``NUMBA_DISABLE_JIT=1`` the same source
runs as plain Python.

``progress`` (2,) int64 is kept current after every step: the next step index and the status,
:data:`OK` when the chunk is done, :data:`PAUSED` when the physics stopped inside step ``k`` at
``pause_t`` (a video frame; the next call resumes that step), else a plant stop code (the step ran,
its row is not written).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numba import njit, types

from .._control_kernel import _compand_serial
from .._stage import STAGE
from ..backends.plants import PAUSED, plant_period, plant_sense
from ..companding import SUPPORT_END
from ..kinematics.body import ik_leg_into
from ..kinematics.constants import DLS_MAX_ITER, GENERIC
from ..kinematics.frames import _hip_from_body
from ..layout import allocate
from ..spatial._parametric_kernel import feet_ik
from ..spatial._stage_kernel import Spatial, clamp_leg
from ..spatial._stage_kernel import targets as spatial_targets
from ..spatial.compliance import lower_feet_into
from ..stability.admittance import admittance_step
from ..stability.loop import loop_step
from ..stability.pcrg import PCRG_SWAY, pcrg_point, sway_point
from ..temporal._source_kernel import Temporal, readout
from ..temporal._source_kernel import advance as advance_source
from ..temporal._source_kernel import signal as source_signal
from ..temporal.feedback import attitude_offsets_into, latch_touchdowns, load_feedback_into, placement_offsets_into
from ..temporal.schedule import beta_at_touchdown, beta_target
from ..temporal.sources import SOURCE_ACPO


#: Status of a chunk that ran to its end (the plant's stop codes are > 0; PAUSED: a video frame).
OK = 0
#: The step before the start row: the start pose's references only (:func:`run_chunk`).
START_STEP = -1


class Params(NamedTuple):
    """Everything constant over a chunk."""

    temporal: Temporal        # cpgait.temporal._source_kernel.Temporal
    spatial: Spatial          # cpgait.spatial._stage_kernel.Spatial
    loop: object              # cpgait.stability.loop.LoopParams
    horizons: np.ndarray      # (M,) [s] reference preview times ahead (M = 0: the current reference)
    preview_hz: float         # the stepping frequency the preview advances the phases at
    admittance: object        # cpgait.stability.admittance.AdmittanceParams
    plant: object             # cpgait.backends.plants.Plant
    compliance: object        # cpgait.spatial.compliance.ComplianceParams (compliance 0: off)
    feedback: object          # cpgait.temporal.feedback.FeedbackParams (sigma 0: off)


class State(NamedTuple):
    """The run's state, updated in place by every step."""

    t: np.ndarray             # (1,) [s]
    osc: np.ndarray           # (1, N, 2) source state (UV, ramp: the angle in column 0)
    phase: np.ndarray         # (1, N) raw phase
    beta: np.ndarray          # (1, N) each leg's support factor
    tab: np.ndarray           # (1, N) int64 each leg's foot-path table
    df: np.ndarray            # (1, 2) [m] displacement factor, body frame
    integral: np.ndarray      # (2,) [m s] PI integral
    cop_f: np.ndarray         # (3,) filtered COP x, y [m, body] and a started flag
    dz: np.ndarray            # (N,) [m] leg admittance offsets
    q_ref: np.ndarray         # (3N,) [rad] the references sent this step
    q_offset: np.ndarray      # (3N,) [rad] added to every step's references (a residual policy's)
    resume: np.ndarray        # (1,) int64 physics steps of the current step already taken (video)
    cphase: np.ndarray        # (1, N) this step's outputs ...
    ref: np.ndarray           # (1, N) [N]
    feet: np.ndarray          # (1, N, 3) [m, body]
    q: np.ndarray             # (1, N, 3) [rad]
    bad: np.ndarray           # (1, N) bool clamped
    load: np.ndarray          # (N,) [N] the feet's measured loads of the last step (physics; else 0)
    fb_rate: np.ndarray       # (N,) [rad/s] the load feedback's phase rates of this step
    att_dz: np.ndarray        # (N,) [m] the attitude reflex's foot height offsets for the next step
    place_dy: np.ndarray      # (N,) [m] the foot placement's lateral offsets for the next step
    place_latch: np.ndarray   # (N,) [m] the offsets the feet touched down with
    place_c: np.ndarray       # (N,) the companded phases the offsets were computed at
    vel: np.ndarray           # (5,) the body's measured velocity x, y [m/s, world] (low-passed), its last
                              # position x, y [m] and a started flag


class Scratch(NamedTuple):
    """Work arrays of one step (allocated once per run); each annotation is the field's type and
    shape (:mod:`cpgait.layout`; ``N`` legs, ``M`` preview horizons)."""

    new_osc: "f8[1,N,2]"
    k: "f8[6,N,2]"             # RK4 stages
    signal: "f8[N,2]"          # the source's output vector
    unit_signal: "f8[N,2]"     # unit vectors (the preview plans with unit magnitude)
    new_phase: "f8[1,N]"
    new_beta: "f8[1,N]"
    new_tab: "i8[1,N]"
    wc: "f8[N,N]"              # coupling terms in force
    ws: "f8[N,N]"
    p_phase: "f8[M,N]"         # preview (M horizons)
    p_beta: "f8[M,N]"
    p_tab: "i8[M,N]"
    p_cphase: "f8[M,N]"
    p_ref: "f8[M,N]"
    p_feet: "f8[M,N,3]"
    p_q: "f8[M,N,3]"
    p_bad: "b1[M,N]"
    p_df: "f8[M,2]"            # zeros
    feet_dz: "f8[N,3]"
    q_dz: "f8[N,3]"
    ok_dz: "b1[N]"
    stance: "b1[N]"
    dz_new: "f8[N]"
    vec2: "f8[3,2]"            # COP, reference, COM in the body frame
    df_new: "f8[2]"


# ---- temporal ----------------------------------------------------------------------------

@njit(**STAGE)
def _copy2(src, dst):
    """``dst[:] = src`` for 2-D float arrays of one shape (an explicit loop: numba's broadcasting
    slice assignment costs seconds of compile time)."""
    for i in range(src.shape[0]):
        for j in range(src.shape[1]):
            dst[i, j] = src[i, j]


@njit(**STAGE)
def _load_feedback(fb, tp, S, scr):
    """The load feedback (:mod:`cpgait.temporal.feedback`) on the new source state ``scr.new_osc``:
    each ACPO node turned by its foot's last measured load ``S.load`` at its companded phase
    ``S.cphase``; the rates into ``S.fb_rate``. Called for sigma > 0 only (:func:`_controller`);
    nothing done for another source."""
    if tp.kind != SOURCE_ACPO:
        return
    load_feedback_into(scr.new_osc[0], S.cphase[0], S.load, fb.load_sigma, fb.load_ref_n, tp.dt, S.fb_rate)


@njit(**STAGE)
def _table_of(sp, beta, path):
    """The table of ``beta`` on foot path ``path`` (-1: none yet)."""
    for j in range(sp.table_beta.shape[0]):
        if sp.table_beta[j] == beta and sp.table_path[j] == path:
            return j
    return -1


# ---- the steps ---------------------------------------------------------------------------

@njit(**STAGE)
def _controller(tp, fb, sp, loop_kind, horizons, preview_hz, S, scr, advance):
    """Temporal source (with its load feedback ``fb``), schedule, companding and spatial stage: the
    step's outputs into ``S`` (``advance`` 0: the outputs of the current state, the start row)."""
    n = S.phase.shape[1]
    if advance > 0:
        t0 = S.t[0]
        advance_source(tp, S.osc, t0, scr)
        if fb.load_sigma > 0.0:
            _load_feedback(fb, tp, S, scr)
        readout(tp, scr.new_osc, scr.new_phase)
        target = beta_target(tp.beta0, tp.change_t, tp.change_beta, t0 + tp.dt)
        beta_at_touchdown(S.phase[0], scr.new_phase[0], S.beta[0], target, scr.new_beta[0])
        for i in range(n):   # a new beta (at touch-down) on the leg's path; the current path at lift-off,
            b, tab = scr.new_beta[0, i], S.tab[0, i]   # each once its table is there (else at the next one)
            scr.new_tab[0, i] = tab
            if b != S.beta[0, i]:
                j = _table_of(sp, b, sp.table_path[tab])
                if j >= 0:
                    scr.new_tab[0, i] = j
                else:
                    scr.new_beta[0, i] = S.beta[0, i]
            elif sp.table_path[tab] != sp.path_now and S.phase[0, i] < b <= scr.new_phase[0, i]:
                j = _table_of(sp, b, sp.path_now)
                if j >= 0:
                    scr.new_tab[0, i] = j
    else:
        _copy2(S.osc[0], scr.new_osc[0])
        readout(tp, S.osc, scr.new_phase)
        _copy2(S.beta, scr.new_beta)
        for i in range(n):
            scr.new_tab[0, i] = S.tab[0, i]
    _compand_serial(scr.new_phase, scr.new_beta, tp.force_slope, tp.weight_n, S.cphase, S.ref)
    source_signal(tp, scr.new_osc, scr.signal)
    spatial_targets(sp, S.cphase, scr.new_tab, S.df, scr.signal, S.feet, S.q, S.bad)
    n_h = horizons.shape[0]
    if loop_kind > 0 and n_h > 0:   # the planned references ahead (DF = 0)
        for h in range(n_h):
            for i in range(n):
                scr.p_phase[h, i] = (scr.new_phase[0, i] + preview_hz * horizons[h]) % 1.0
                scr.p_beta[h, i], scr.p_tab[h, i] = scr.new_beta[0, i], scr.new_tab[0, i]
        _compand_serial(scr.p_phase, scr.p_beta, tp.force_slope, tp.weight_n, scr.p_cphase, scr.p_ref)
        spatial_targets(sp, scr.p_cphase, scr.p_tab, scr.p_df, scr.unit_signal, scr.p_feet, scr.p_q, scr.p_bad)
    if advance > 0:
        S.t[0] = S.t[0] + tp.dt
    _copy2(scr.new_osc[0], S.osc[0])
    _copy2(scr.new_phase, S.phase)
    _copy2(scr.new_beta, S.beta)
    for i in range(n):
        S.tab[0, i] = scr.new_tab[0, i]


@njit(**STAGE)
def _compliance(cp, sp, S):
    """The servo-compliance feedforward (:mod:`cpgait.spatial.compliance`): every planned-support
    foot of this step ``compliance * planned load`` below its path, into ``cp.feet_low`` (N, 3)
    [m, body] and its joints ``cp.q_low`` (N, 3); the planned loads (``cp.loads``) from the planned
    feet and the reference forces. A lowered target outside the workspace goes through the exact
    clamp and flags the leg clamped (``S.bad``). Returns whether the stage acts (compliance > 0)."""
    if cp.compliance_m_n <= 0.0:
        return False
    n = S.dz.shape[0]
    lower_feet_into(S.feet[0], S.ref[0], cp.weight_n, cp.compliance_m_n, cp.load_n, cp.exponent, cp.loads, cp.feet_low)
    feet_ik(cp.feet_low, sp.mount, sp.yaw_c, sp.yaw_s, sp.topology, sp.lengths, sp.lo, sp.hi, sp.knee_up, sp.reach_tol,
            sp.limit_tol, cp.q_low, cp.ok_low)
    for i in range(n):
        if not cp.ok_low[i]:
            if clamp_leg(sp, i, cp.feet_low[i], cp.q_low[i]):
                S.bad[0, i] = True
    return True


@njit(**STAGE)
def _references(sp, cp, offsets_on, S, scr):
    """The joint references of this step into ``S.q_ref``: the spatial stage's targets, lowered by
    the servo-compliance feedforward (:func:`_compliance`) where it acts, with the foot height
    offsets on top where they act (``offsets_on``: the leg admittance's ``S.dz`` plus the attitude
    reflex's ``S.att_dz`` in height, the foot placement's ``S.place_dy`` sideways; a foot they would
    push out of reach keeps its target).
    ``S.q_offset`` is added last. ``S.feet`` and ``S.q`` stay the plan (the trace's ``feet_body``, ``q``)."""
    n = S.dz.shape[0]
    lowered = _compliance(cp, sp, S)
    for i in range(n):
        for j in range(3):
            S.q_ref[3 * i + j] = cp.q_low[i, j] if lowered else S.q[0, i, j]
    if offsets_on:
        any_dz = False
        for i in range(n):
            any_dz = any_dz or S.dz[i] + S.att_dz[i] != 0.0 or S.place_dy[i] != 0.0
        if any_dz:
            for i in range(n):
                if lowered:
                    scr.feet_dz[i, 0], scr.feet_dz[i, 1] = cp.feet_low[i, 0], cp.feet_low[i, 1] + S.place_dy[i]
                    scr.feet_dz[i, 2] = cp.feet_low[i, 2] + (S.dz[i] + S.att_dz[i])
                else:
                    scr.feet_dz[i, 0], scr.feet_dz[i, 1] = S.feet[0, i, 0], S.feet[0, i, 1] + S.place_dy[i]
                    scr.feet_dz[i, 2] = S.feet[0, i, 2] + (S.dz[i] + S.att_dz[i])
            feet_ik(scr.feet_dz, sp.mount, sp.yaw_c, sp.yaw_s, sp.topology, sp.lengths, sp.lo, sp.hi, sp.knee_up, sp.reach_tol,
                    sp.limit_tol, scr.q_dz, scr.ok_dz)
            if sp.topology == GENERIC:   # no closed form: the damped least squares (from the last step's)
                for i in range(n):
                    hx, hy, hz = _hip_from_body(sp.frames, i, scr.feet_dz[i, 0], scr.feet_dz[i, 1], scr.feet_dz[i, 2])
                    miss_dz, _m = ik_leg_into(sp.frames, i, hx, hy, hz, sp.ik, scr.q_dz[i], DLS_MAX_ITER)
                    scr.ok_dz[i] = not miss_dz
            for i in range(n):
                if scr.ok_dz[i]:
                    for j in range(3):
                        S.q_ref[3 * i + j] = scr.q_dz[i, j]
    for j in range(3 * n):
        S.q_ref[j] += S.q_offset[j]


@njit(**STAGE)
def _to_body(px, py, pose):
    c, s = np.cos(pose[5]), np.sin(pose[5])
    dx, dy = px - pose[0], py - pose[1]
    return c * dx + s * dy, -s * dx + c * dy


@njit(**STAGE)
def _to_world(bx, by, pose):
    c, s = np.cos(pose[5]), np.sin(pose[5])
    return c * bx - s * by + pose[0], s * bx + c * by + pose[1]


@njit(**STAGE)
def _record(S, se, tr, k, cop_x, cop_y):
    """Row ``k`` of every recorded array (cpgait.pipeline.trace.TRACE_SCHEMA)."""
    n = S.dz.shape[0]
    tr.t[k] = S.t[0]
    physics = tr.force.shape[0] > 0
    for i in range(n):
        tr.phase[k, i] = S.phase[0, i]
        tr.cphase[k, i] = S.cphase[0, i]
        tr.stance[k, i] = S.cphase[0, i] < SUPPORT_END
        tr.ref_force[k, i] = S.ref[0, i]
        tr.clamped[k, i] = S.bad[0, i]
        tr.contact[k, i] = se.contact[i]
        for j in range(3):
            tr.q[k, i, j] = S.q[0, i, j]
            tr.feet_body[k, i, j] = S.feet[0, i, j]
            tr.feet_world[k, i, j] = se.feet[i, j]
        if physics:
            tr.force[k, i] = se.forces[i]
            tr.acc_z[k, i] = se.acc[i]
            for j in range(3):
                tr.q_meas[k, i, j] = se.q[i, j]
                tr.effort[k, i, j] = se.effort[i, j]
        if tr.load_fb.shape[0] > 0:
            tr.load_fb[k, i] = S.fb_rate[i]
        if tr.att_dz.shape[0] > 0:
            tr.att_dz[k, i] = S.att_dz[i]
        if tr.place_dy.shape[0] > 0:
            tr.place_dy[k, i] = S.place_dy[i]
    for j in range(6):
        tr.body_pose[k, j] = se.pose[j]
    for j in range(3):
        tr.com_world[k, j] = se.com[j]
    tr.df[k, 0], tr.df[k, 1] = S.df[0, 0], S.df[0, 1]
    if physics:
        tr.cop[k, 0], tr.cop[k, 1] = cop_x, cop_y


@njit(**STAGE)
def _feedback(lp, n_h, ap, dt, S, se, scr, tr, k, cop_x, cop_y):
    """The stability loop after step ``k``: DF (and the admittance's offsets) for the next step;
    ``n_h`` preview samples (0: the current reference), ``ap`` the admittance. Called with a loop
    only (``lp.kind > 0``, :func:`run_chunk`)."""
    n = S.dz.shape[0]
    kind = lp.kind
    if kind == PCRG_SWAY:   # the planned sway at this phase, a point of the DF = 0 feet: moved with DF
        rx, ry = sway_point(lp.sway, S.phase[0, 0])
        rx, ry = rx + S.df[0, 0], ry + S.df[0, 1]
    elif n_h > 0:   # the previewed reference: the mean over the horizons, moved with the current DF
        rx = ry = 0.0
        for h in range(n_h):
            px_h, py_h = pcrg_point(kind, scr.p_feet[h], scr.p_ref[h])
            rx += px_h
            ry += py_h
        rx, ry = rx / n_h + S.df[0, 0], ry / n_h + S.df[0, 1]
    else:
        rx, ry = pcrg_point(kind, S.feet[0], S.ref[0])
    rx, ry = rx - lp.df_shift[0], ry - lp.df_shift[1]   # a moved DF set-point: the DF settles moved by it
    pose = se.pose
    bx, by = _to_body(cop_x, cop_y, pose)
    mx, my = _to_body(se.com[0], se.com[1], pose)
    n_stance = 0
    for i in range(n):
        scr.stance[i] = S.cphase[0, i] < SUPPORT_END
        n_stance += scr.stance[i]
    v = scr.vec2
    v[1, 0], v[1, 1] = rx, ry
    v[2, 0], v[2, 1] = mx, my
    loop_step(lp, S.integral, S.cop_f, bx, by, v, S.df[0], n_stance / n, scr.df_new)
    S.df[0, 0], S.df[0, 1] = scr.df_new[0], scr.df_new[1]
    tr.pcrg[k, 0], tr.pcrg[k, 1] = _to_world(rx, ry, pose)
    if ap.active and tr.force.shape[0] > 0:   # the leg admittance's offsets for the next period
        admittance_step(S.dz, scr.stance, se.forces, S.ref[0], se.feet, ap, dt, scr.dz_new)
        for i in range(n):
            S.dz[i] = scr.dz_new[i]
            tr.foot_dz[k, i] = scr.dz_new[i]


@njit(**STAGE)
def _attitude(fb, S, se, scr):
    """The attitude reflex (:mod:`cpgait.temporal.feedback`) after a step: the next step's foot
    height offsets ``S.att_dz`` of the planned-support feet from the body's measured roll and pitch
    (``se.pose``) and this step's planned feet. Called for gain > 0 only (:func:`run_chunk`)."""
    for i in range(S.dz.shape[0]):
        scr.stance[i] = S.cphase[0, i] < SUPPORT_END
    attitude_offsets_into(S.feet[0], scr.stance, se.pose[3], se.pose[4], fb.attitude_gain, S.att_dz)


@njit(**STAGE)
def _placement(fb, dt, S, se):
    """The foot placement (:mod:`cpgait.temporal.feedback`) after a step: the body's velocity
    (``S.vel``: low-passed from ``se.pose``'s change over the period), the touch-downs latched, the
    next step's lateral offsets ``S.place_dy``. Called for gain > 0 only (:func:`run_chunk`)."""
    pose, v = se.pose, S.vel
    if v[4] > 0.0:   # a previous position: the velocity over this period, low-passed
        a = dt / (fb.velocity_filter_s + dt)
        v[0] += a * ((pose[0] - v[2]) / dt - v[0])
        v[1] += a * ((pose[1] - v[3]) / dt - v[1])
    v[2], v[3], v[4] = pose[0], pose[1], 1.0
    lateral = -math.sin(pose[5]) * v[0] + math.cos(pose[5]) * v[1]   # the body frame's y
    latch_touchdowns(S.place_c, S.cphase[0], S.place_dy, S.place_latch)
    placement_offsets_into(S.cphase[0], lateral, fb.placement_gain_s, S.place_latch, S.place_dy)
    for i in range(S.place_c.shape[0]):
        S.place_c[i] = S.cphase[0, i]


@njit(**STAGE)
def _cop(se, physics):
    """Eq. 5.1 over the loaded feet [m, world]: the force-weighted mean of the feet that carry load
    (``se.contact``: force above the plant's ``contact_n`` =
    :data:`cpgait.stability.geometry.CONTACT_THRESHOLD_N`, the feet of the support polygon), so
    the COP lies in the polygon's hull by construction; the COM where none is loaded."""
    if physics:
        total = 0.0
        for i in range(se.forces.shape[0]):
            if se.contact[i]:
                total += se.forces[i]
        if total > 0.0:
            cx = cy = 0.0
            for i in range(se.forces.shape[0]):
                if se.contact[i]:
                    cx += se.forces[i] * se.feet[i, 0]
                    cy += se.forces[i] * se.feet[i, 1]
            return cx / total, cy / total
    return se.com[0], se.com[1]


@njit(cache=True, nogil=True)
def run_chunk(k0, k1, robot, pause_t):
    """Run steps ``k0 <= k < k1`` (module docstring) of ``robot`` (a
    :class:`cpgait.pipeline.robot.Robot`: its params, state, sensing, scratch, trace and progress);
    ``pause_t`` [s]: a physics time inside a step at which to pause (a video frame), or a negative
    number. Step :data:`START_STEP` (``k0 = -1, k1 = 0``) only puts the start pose's joint
    references (the initial state's outputs) into ``S.q_ref``, for the plant to start in. Releases
    the GIL: robots of their own step in parallel threads (:mod:`cpgait.envs.vector`)."""
    P, S, se, scr, tr, progress = robot.params, robot.state, robot.sense, robot.scratch, robot.trace, robot.progress
    progress[0], progress[1] = k0, OK
    physics = tr.force.shape[0] > 0
    tp, lp = P.temporal, P.loop
    n_h = P.horizons.shape[0]
    fb = P.feedback
    attitude_on, placement_on = fb.attitude_gain > 0.0, fb.placement_gain_s > 0.0
    offsets_on = (lp.kind > 0 and P.admittance.active) or attitude_on or placement_on
    for k in range(k0, k1):
        if S.resume[0] == 0:
            _controller(tp, P.feedback, P.spatial, lp.kind, P.horizons, P.preview_hz, S, scr, min(max(k, 0), 1))
            _references(P.spatial, P.compliance, offsets_on, S, scr)
        if k == START_STEP:   # the start pose: the initial state's joint references, nothing else
            progress[0] = 0
            continue
        if k == 0:
            status = plant_sense(P.plant, S.q_ref, se)
        else:
            status = plant_period(P.plant, S.q_ref, (k - 1) * tp.dt, pause_t, S.resume, se)
        if status == PAUSED:
            progress[1] = PAUSED
            return
        if status != OK:
            progress[1] = status
            return
        cop_x, cop_y = _cop(se, physics)
        _record(S, se, tr, k, cop_x, cop_y)
        if physics:   # the measured loads, for the next step's load feedback
            for i in range(S.load.shape[0]):
                S.load[i] = se.forces[i]
        if lp.kind > 0:
            _feedback(lp, n_h, P.admittance, tp.dt, S, se, scr, tr, k, cop_x, cop_y)
        if attitude_on:   # a stage call passes its tuples' every array: none while a stage is off
            _attitude(P.feedback, S, se, scr)
        if placement_on:
            _placement(P.feedback, tp.dt, S, se)
        progress[0] = k + 1


def stage_calls(P, S, se, scr, tr, typeof) -> dict:
    """The stage kernels :func:`run_chunk` calls, each with the argument types of its call there
    (``typeof``: numba's type of a Python value), by name: what lets them be compiled before the
    step loop, some on another core (:func:`cpgait.pipeline.robot.compile_step_loop`). A type
    that drifted from the call only costs a second compile of that stage."""
    i64, f64 = types.int64, types.float64
    tS, tscr, tse, tsp = typeof(S), typeof(scr), typeof(se), typeof(P.spatial)
    return {
        "_controller": (_controller, (typeof(P.temporal), typeof(P.feedback), tsp, i64, typeof(P.horizons), f64,
                                      tS, tscr, i64)),
        "_references": (_references, (tsp, typeof(P.compliance), types.boolean, tS, tscr)),
        "plant_sense": (plant_sense, (typeof(P.plant), typeof(S.q_ref), tse)),
        "plant_period": (plant_period, (typeof(P.plant), typeof(S.q_ref), f64, f64, typeof(S.resume), tse)),
        "_feedback": (_feedback, (typeof(P.loop), i64, typeof(P.admittance), f64, tS, tse, tscr, typeof(tr), i64,
                                  f64, f64)),
    }


def empty_scratch(n_legs: int, n_horizons: int) -> Scratch:
    """Work arrays for an ``n_legs`` robot and ``n_horizons`` preview samples."""
    unit = np.zeros((n_legs, 2))
    unit[:, 0] = 1.0
    return allocate(Scratch, {"N": n_legs, "M": n_horizons}, unit_signal=unit)
