"""From a resolved configuration to what the step loop runs: the stages' parameters, the initial
state and the buffers (:mod:`cpgait.pipeline.step`), built once per run.

Every value comes resolved (:func:`cpgait.pipeline.config.resolve`); what is checked here is only
what needs the built stages themselves: a foot path (stroke, step height, DF) that leaves a leg's
workspace, a gait change on a free-running source, an FFNN for another robot or input.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import kinematics
from ..backends.kinematic import kinematic_consts
from ..backends.plants import Plant, Sense, empty_sense, make_plant
from ..errors import CpgaitError
from ..kinematics.limits import _branch_limits, _knee_of
from ..robots import get_robot
from ..robots.spec import RobotSpec
from ..spatial.compliance import compliance_params
from ..temporal.feedback import feedback_params
from ..spatial.parametric import ParametricSpatial, path_beta
from ..spatial.trajectories import FootPath
from ..stability.admittance import ForceDistribution
from ..perturb import phase_offsets
from ..stability.loop import LoopParams, initial_integral, loop_params, preview_horizons
from .._lazy import named
from ..layout import allocate
from ..spatial import SPATIAL_CODES, SPATIAL_STAGES
from ..spatial._neural_kernel import scratch_size
from ..spatial._stage_kernel import Spatial, placeholders
from ..temporal._source_kernel import Temporal
from ..temporal.schedule import GaitSchedule, gait_schedule
from ..temporal.sources import SOURCE_CODES, make_source
from . import step
from .config import WalkConfig

GRAVITY = 9.81


@dataclass
class Built:
    """A run ready to step: its robot, schedule and stage objects, and the step loop's tuples."""

    cfg: WalkConfig
    robot: RobotSpec
    schedule: GaitSchedule
    beta0: float
    source: object
    spatial: object
    params: step.Params
    state: step.State
    scratch: step.Scratch
    sense: Sense

    def with_plant(self, plant: Plant, sense: Sense | None = None) -> None:
        """Drive ``plant`` (a backend's) instead of the kinematic walker; ``sense``: its buffers."""
        self.params = self.params._replace(plant=plant)
        if sense is not None:
            self.sense = sense


def load_ctrnn(path: str | None, frequency_hz: float):
    """A CTRNN pacemaker from a JSON file of ``cpgait synthesize-ctrnn`` (None: Beer's 1995 oscillator)."""
    if path is None:
        return None
    import json

    from ..temporal.ctrnn import CTRNNPacemaker, CTRNNParams
    try:
        d = json.loads(open(path).read())
        params = CTRNNParams(tau=d["tau"], weights=d["weights"], bias=d["bias"], inputs=d.get("input"))
    except FileNotFoundError:
        raise CpgaitError(f"--ctrnn {path!r} does not exist") from None
    except (KeyError, ValueError, TypeError, UnicodeDecodeError) as exc:
        raise CpgaitError(f"--ctrnn {path!r} is not a CTRNN parameter file ({exc})") from None
    return CTRNNPacemaker.from_params(params, frequency_hz)


def temporal_params(cfg: WalkConfig, robot: RobotSpec, source, schedule: GaitSchedule, beta0: float) -> Temporal:
    """The temporal source and the schedule as the step loop reads them: the source's own fields
    (``source.kernel_fields``), the others placeholders."""
    times, transitions, betas, sets = schedule.kernel_arrays()
    return allocate(Temporal, {"N": robot.n_legs, "C": len(times), "S": len(sets)},
                    kind=SOURCE_CODES[source.kind], dt=float(cfg.dt), omega=2.0 * np.pi * float(cfg.frequency_hz),
                    change_t=times, change_transition=transitions, change_beta=betas, offsets=sets,
                    beta0=float(beta0), force_slope=float(cfg.force_slope),
                    weight_n=float(robot.total_mass_kg * GRAVITY), **source.kernel_fields(sets))


def spatial_stage(cfg: WalkConfig, robot: RobotSpec, betas, df0: np.ndarray):
    """The spatial stage object of ``cfg.spatial`` (made as its ``SPATIAL_STAGES`` entry says), with
    its tables for every beta the run can use, checked reachable."""
    sp = named(SPATIAL_STAGES[cfg.spatial])(cfg, robot)
    for b in betas:
        sp.check_reachable(b, df0)
        sp.table_index(b)
    return sp


def spatial_params(robot: RobotSpec, kind: str, sp) -> Spatial:
    """The spatial stage ``sp`` of ``kind`` (a key of SPATIAL_CODES) as the step loop reads it: its
    own fields (``sp.kernel_fields``), the others placeholders, the legs' constants and the IK with
    the exact clamp."""
    leg = robot.leg
    knee = _knee_of(leg, getattr(sp, "knee", None))
    lo, hi = _branch_limits(leg, knee)
    xyz, yaw = robot.mounts()
    betas = sp._betas
    own = placeholders(len(betas), robot.n_legs) | sp.kernel_fields()
    return Spatial(kind=SPATIAL_CODES[kind], table_beta=np.array(betas, dtype=float),
                   neutral=np.ascontiguousarray(sp.neutral_body), mount=np.ascontiguousarray(xyz, dtype=float),
                   yaw_c=np.cos(yaw), yaw_s=np.sin(yaw), topology=kinematics.topology_code(leg),
                   lengths=np.array([leg.coxa_m, leg.femur_m, leg.tibia_m], dtype=float), lo=np.ascontiguousarray(lo),
                   hi=np.ascontiguousarray(hi), knee_up=knee == "up", reach_tol=kinematics.REACH_TOL_M,
                   limit_tol=kinematics.LIMIT_TOL_RAD, frames=kinematics.leg_frames(robot),
                   ik=kinematics.ik_consts(leg, knee), ffnn_scratch=np.zeros(scratch_size(own["ffnn"])), **own)


def stability_loop(cfg: WalkConfig, df0, sway=None, df_shift=(0.0, 0.0)) -> LoopParams:
    """The stability loop of ``cfg`` (:func:`cpgait.stability.loop.loop_params`, every term in SI)
    with its DF window about ``df0`` (2,) [m]; ``sway``: the table of kind ``sway``; ``df_shift``:
    the set-point's move since the start (:func:`set_df`)."""
    return loop_params(cfg.pcrg, cfg.pi_kp, cfg.pi_ki, cfg.df_limit_mm * 1e-3, cfg.dt, df0, cfg.cop_filter_s,
                       cfg.feedforward, cfg.df_rate_mm_s * 1e-3, sway=sway, df_shift=df_shift)


def _feedback(cfg: WalkConfig, robot):
    """The sensory feedback stages' parameters of ``cfg`` (cpgait.temporal.feedback)."""
    return feedback_params(cfg.load_feedback, robot.total_mass_kg * GRAVITY, robot.n_legs, cfg.attitude_reflex,
                           cfg.placement_gain_s, cfg.frequency_hz)


def build(cfg: WalkConfig) -> Built:
    """Everything a run of the resolved ``cfg`` steps, its plant the kinematic walker (a backend
    replaces it with :meth:`Built.with_plant`)."""
    robot = get_robot(cfg.robot)
    n = robot.n_legs
    schedule, beta0 = gait_schedule(cfg.gait, cfg.beta, n, switch_to=cfg.switch_to, switch_at_s=cfg.switch_at_s,
                                    switch_beta=cfg.switch_beta, transition_s=cfg.transition_s)
    source = make_source(cfg.temporal, cfg.frequency_hz, topology=cfg.topology, coupling=cfg.coupling,
                         normalised=cfg.normalise, ctrnn=load_ctrnn(cfg.ctrnn_file, cfg.frequency_hz))
    if schedule.changes and not source.coupled:
        raise CpgaitError(f"a gait change needs coupled oscillators (temporal acpo); {cfg.temporal!r} is free-running")
    df0 = np.array(cfg.df_mm, dtype=float) * 1e-3
    betas = [beta0] + [c.beta for c in schedule.changes if c.beta is not None and c.beta != beta0]
    sp = spatial_stage(cfg, robot, betas, df0)
    lp = stability_loop(cfg, df0, sway=sway_table(cfg) if cfg.pcrg == "sway" else None)
    horizons = preview_horizons(cfg.pcrg, cfg.ref_window_s, cfg.ref_lead_s)
    adm = ForceDistribution(cfg.force_ki_mm_ns * 1e-3, cfg.force_limit_mm * 1e-3, cfg.force_decay_s, cfg.dt,
                            cfg.force_min_feet).params()
    # the FFNN's sub-millimetre ripple on the support line (Fig. 8) would lift support feet off an exact
    # ground: its kinematic walks count a foot within 1 mm of the ground as in contact
    tol = 1e-3 if cfg.spatial == "ffnn" else 1e-6
    plant = make_plant("kinematic", n, kinematic_consts(robot, tol))
    law = {} if robot.model is None else {"load_n": robot.model.leg_compliance_load_n,
                                          "exponent": robot.model.leg_compliance_exponent}
    cp = compliance_params(cfg.leg_compliance_mm_n, robot.total_mass_kg * GRAVITY, n, **law)
    fb = _feedback(cfg, robot)
    params = step.Params(temporal_params(cfg, robot, source, schedule, beta0), spatial_params(robot, cfg.spatial, sp), lp, horizons,
                         float(cfg.frequency_hz), adm, plant, cp, fb)
    raw = source.init_state(np.asarray(schedule.initial, dtype=float)[None, :],
                            shift=phase_offsets(cfg.seed, n, cfg.phase_jitter)[None, :])
    osc = np.zeros((1, n, 2))
    if raw.ndim == 2:   # angle sources: the running angle per leg
        osc[0, :, 0] = raw[0]
    else:
        osc[0] = raw[0]
    tab0 = sp.table_index(beta0)
    state = step.State(np.zeros(1), osc, np.zeros((1, n)), np.full((1, n), float(beta0)),
                       np.full((1, n), tab0, dtype=np.int64), df0[None, :].copy(), initial_integral(lp, df0),
                       np.zeros(3), np.zeros(n), np.zeros(3 * n), np.zeros(3 * n), np.zeros(1, dtype=np.int64), np.zeros((1, n)),
                       np.zeros((1, n)), np.zeros((1, n, 3)), np.zeros((1, n, 3)), np.zeros((1, n), dtype=np.bool_),
                       np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(5))
    scratch = step.empty_scratch(n, len(horizons))
    q_start = robot.neutral_q() if robot.leg.topology == "generic" else 0.0
    for q in (state.q[0], scratch.p_q, scratch.q_dz, cp.q_low):   # where a generic leg's IK first starts
        q[...] = q_start
    return Built(cfg, robot, schedule, float(beta0), source, sp, params, state, scratch, empty_sense(n))


#: Samples of the sway reference's table over one cycle (:func:`sway_table`).
SWAY_SAMPLES = 200
#: The share of the loop's slew rate the sway is planned with (the rest is the PI's headroom).
SWAY_SLEW_SHARE = 0.5

#: The fields a sway plan's nominal walk resets: the plan is the controller's, on ideal servos,
#: flat ground, without the run's start perturbation, gait switch or outputs.
def _nominal_fields() -> dict:
    """The fields the gait's nominal plan sets (:attr:`~cpgait.pipeline.config.FieldSpec.nominal`):
    the kinematic walker without a loop, flat ground, no feedback, jitter, gait switch or outputs."""
    from .config import FIELDS, KEEP
    return {spec.name: spec.nominal for spec in FIELDS if spec.nominal is not KEEP}


def sway_table(cfg: WalkConfig) -> np.ndarray:
    """The ``sway`` reference of ``cfg``'s gait (:mod:`cpgait.stability.sway`): ``(SWAY_SAMPLES, 2)``
    [m, body], at leg 0's raw phases ``k / SWAY_SAMPLES``, the point of the DF = 0 feet where the
    centre of mass should stand.

    The plan comes from a nominal walk of the same controller (the fields' ``nominal`` values: the kinematic walker,
    no loop) over two cycles; its second cycle (the planned feet less the DF, the supports, the
    centre of mass in the body frame) goes into :func:`cpgait.stability.sway.optimal_sway` with the
    loop's DF range (``df_mm`` +- ``df_limit_mm``) and :data:`SWAY_SLEW_SHARE` of its slew rate
    (``df_rate_mm_s``).
    """
    import dataclasses

    from ..stability.sway import optimal_sway, resample_cycle
    from .config import resolve
    from .rollout import kinematic_rollout

    cycle_s = 1.0 / cfg.frequency_hz
    nominal = resolve(dataclasses.replace(cfg, duration_s=2.0 * cycle_s, **_nominal_fields()))
    a = kinematic_rollout(build(nominal), nominal.n_steps + 1)   # the plan's arrays only: no metrics, no margins
    k = max(2, int(round(cycle_s * cfg.control_hz)))
    sl = slice(len(a["t"]) - k, len(a["t"]))
    idx = resample_cycle(k)
    pose = a["body_pose"][sl][idx]
    c, sn = np.cos(pose[:, 5]), np.sin(pose[:, 5])
    d = a["com_world"][sl][idx, :2] - pose[:, :2]
    com = np.stack([c * d[:, 0] + sn * d[:, 1], -sn * d[:, 0] + c * d[:, 1]], axis=1)
    feet = a["feet_body"][sl][idx][..., :2] - a["df"][sl][idx][:, None, :]
    slew = SWAY_SLEW_SHARE * cfg.df_rate_mm_s * 1e-3 * cycle_s / len(idx)   # per sample of the (resampled) cycle
    plan = optimal_sway(feet, a["stance"][sl][idx], com, np.asarray(cfg.df_mm) * 1e-3, cfg.df_limit_mm * 1e-3, slew)
    target = com - plan.df
    phase = a["phase"][sl][idx, 0] % 1.0
    order = np.argsort(phase)
    grid = np.arange(SWAY_SAMPLES) / SWAY_SAMPLES
    return np.stack([np.interp(grid, phase[order], target[order, j], period=1.0) for j in range(2)], axis=1)


def _replan_sway(b: Built) -> None:
    """The sway reference again for ``b.cfg`` (after a gait or frequency change)."""
    if b.cfg.pcrg == "sway":
        b.params = b.params._replace(loop=b.params.loop._replace(sway=sway_table(b.cfg)))


def set_frequency(b: Built, frequency_hz: float) -> None:
    """Change the stepping frequency from the next step on (the phases stay continuous): the
    source at the new frequency and the reference preview with it."""
    from ..errors import check_range
    import dataclasses
    from .config import MIN_STEPS_PER_CYCLE
    hz = float(check_range("frequency", frequency_hz, 0.0, b.cfg.control_hz / MIN_STEPS_PER_CYCLE, lo_open=True))
    b.source = b.source.with_frequency(hz)
    b.cfg = dataclasses.replace(b.cfg, frequency_hz=hz)
    if b.source.kind == "ctrnn":   # its time constants scale with the frequency
        temporal = temporal_params(b.cfg, b.robot, b.source, b.schedule, b.beta0)
    else:   # the other sources turn at omega
        temporal = b.params.temporal._replace(omega=2.0 * np.pi * hz)
    b.params = b.params._replace(temporal=temporal, preview_hz=hz,
                                 feedback=_feedback(b.cfg, b.robot))
    _replan_sway(b)


def change_gait(b: Built, t_s: float, gait: str | None = None, beta: float | None = None,
                transition_s: float = 0.0, prepare=None, check: bool = True) -> None:
    """Switch to ``gait`` (and/or ``beta``) at ``t_s`` [s], its offsets blended over ``transition_s``
    [s]; each leg takes the new beta at its next touch-down (the one rule of the schedule)."""
    from ..gaits import get_gait
    from ..temporal.schedule import GaitChange
    if gait is not None and not b.source.coupled:
        raise CpgaitError(f"a gait change needs coupled oscillators (acpo); the {b.source.kind!r} source is free-running")
    if any(c.t_s > t_s for c in b.schedule.changes):
        raise CpgaitError(f"gait changes after t = {t_s:g} s are already planned")
    n = b.robot.n_legs
    new_beta = b.schedule.beta_at(t_s, b.beta0) if beta is None else float(beta)
    offsets = b.schedule.offsets_at(t_s)
    if gait is not None:
        g = get_gait(gait)
        new_beta = g.check(new_beta, n)
        offsets = g.offsets(new_beta, n)
    change = GaitChange(float(t_s), tuple(float(o) for o in offsets), float(transition_s), new_beta, gait)
    b.schedule, b.beta0 = GaitSchedule(b.schedule.initial, b.schedule.changes + (change,)).since(t_s, b.beta0)
    sp = b.spatial
    if check and hasattr(sp, "set_path"):   # a path not yet checked at this beta: at the set-point, as build()
        if path_beta(sp.path, new_beta) not in {path_beta(sp.path, v) for v, p in zip(sp._betas, sp._paths)
                                                if p == sp.path_id}:
            sp.check_reachable(new_beta, np.array(b.cfg.df_mm) * 1e-3)
    b.params = b.params._replace(temporal=temporal_params(b.cfg, b.robot, b.source, b.schedule, b.beta0))
    prepare_tables(b, *(prepare or (None, None)))
    if b.cfg.pcrg == "sway":   # the sway of the new gait, from the change on
        b.cfg = b.cfg.replace(gait=gait or b.cfg.gait, beta=new_beta)
        _replan_sway(b)


def _coming_betas(b: Built) -> set:
    """The betas a leg can take at its next touch-down: the one in force and the ones scheduled."""
    t = float(b.state.t[0])
    return {b.schedule.beta_at(t, b.beta0), *(c.beta for c in b.schedule.changes if c.beta is not None and c.t_s > t)}


def _leg_tables(b: Built, i: int, coming: set, full: bool = False) -> tuple[set, set]:
    """The tables ``(beta, path)`` leg ``i`` can need: at its lift-off (the current path at its
    beta, when it is on another path or ``full``) and at its touch-down (its path at each of the
    ``coming`` betas it has not)."""
    sp, s = b.spatial, b.state
    p, own = sp._paths[int(s.tab[0, i])], float(s.beta[0, i])
    lift = {(own, sp.path_id)} if p != sp.path_id or full else set()
    return lift, {(beta, p) for beta in coming if beta != own}


def prepare_tables(b: Built, lifting=None, landing=None) -> None:
    """Tabulate the foot paths legs take at their next events (:func:`_leg_tables`): each leg in
    ``lifting`` (``(N,)`` bool) at its lift-off, each leg in ``landing`` at its touch-down; both
    None: every leg both, and the current path at the coming betas. Drop the tables no leg can
    reach, and rebuild the step loop's spatial stage. A leg whose table is not there yet keeps its
    beta or path until the event after (the step loop's rule): with both None none waits.
    Reachability is the caller's (:func:`set_foot_path`, :func:`change_gait`)."""
    sp, s = b.spatial, b.state
    coming = _coming_betas(b)
    full = lifting is None and landing is None
    every = np.ones(b.robot.n_legs, dtype=bool)
    lifting = every if lifting is None else np.asarray(lifting, dtype=bool)
    landing = every if landing is None else np.asarray(landing, dtype=bool)
    if hasattr(sp, "keep_tables"):
        keys = {(beta, sp.path_id) for beta in coming} if full else set()
        for i in range(b.robot.n_legs):
            lift, land = _leg_tables(b, i, coming, full)
            keys |= (lift if lifting[i] else set()) | (land if landing[i] else set())
        tabs = [int(k) for k in s.tab.ravel()]
        keep = tabs + [k for k, key in enumerate(zip(sp._betas, sp._paths)) if key in keys]
        remap = sp.keep_tables(keep)
        s.tab[:] = remap[s.tab]
        for beta, p in sorted(keys):
            sp.table_index(beta, p)
    else:
        for beta in sorted(coming | {float(v) for v in s.beta.ravel()}):
            sp.table_index(beta)
    b.params = b.params._replace(spatial=spatial_params(b.robot, b.cfg.spatial, sp))


def tables_pending(b: Built) -> tuple[np.ndarray, np.ndarray]:
    """``(lifting, landing)``, each ``(N,)`` bool: the legs whose next lift-off (a path) or
    touch-down (a beta) needs a table :func:`prepare_tables` has not made."""
    sp = b.spatial
    n = b.robot.n_legs
    lifting, landing = np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)
    if not hasattr(sp, "keep_tables"):
        return lifting, landing
    coming, have = _coming_betas(b), set(zip(sp._betas, sp._paths))
    for i in range(n):
        lift, land = _leg_tables(b, i, coming)
        lifting[i], landing[i] = bool(lift - have), bool(land - have)
    return lifting, landing


def set_foot_path(b: Built, stroke_mm: float | None = None, step_height_mm: float | None = None,
                  turn_rate: float | None = None, prepare=None, check: bool = True) -> None:
    """A new foot path (the parametric stage's stroke [mm], step height [mm] and turn rate [-1, 1];
    None: unchanged), checked reachable at the DF set-point for the betas in force. Each leg
    finishes its current step on the old path and takes the new one at its next lift-off (in the
    air, so a stance foot never jumps). ``prepare``: ``(lifting, landing)``, the legs to tabulate
    now (:func:`prepare_tables`; None: all), the path checked at the lifting legs' betas; the
    others' tables are made by a later :func:`prepare_tables` call, unchecked. ``check=False``: no
    check (the caller checked the path's range, as the Gymnasium environment its action box)."""
    sp = b.spatial
    if not hasattr(sp, "set_path"):
        raise CpgaitError(f"the foot path of the {b.cfg.spatial!r} spatial stage is its training: "
                          "stroke, step height and turn rate change with the parametric stage only")
    cfg = b.cfg.replace(**{k: float(v) for k, v in (("stroke_mm", stroke_mm), ("step_height_mm", step_height_mm),
                                                   ("turn_rate", turn_rate)) if v is not None})
    if (cfg.stroke_mm, cfg.step_height_mm, cfg.turn_rate) == (b.cfg.stroke_mm, b.cfg.step_height_mm, b.cfg.turn_rate):
        return
    path = FootPath(cfg.shape, cfg.stroke_mm * 1e-3, cfg.step_height_mm * 1e-3)
    if check:
        trial = ParametricSpatial(b.robot, path, cfg.turn_rate, knee=sp.knee)
        legs = np.ones(b.robot.n_legs, dtype=bool) if prepare is None or prepare[0] is None \
            else np.asarray(prepare[0], dtype=bool)
        betas = {float(v) for v in b.state.beta[0, legs]} | {b.schedule.beta_at(float(b.state.t[0]), b.beta0)}
        for beta in sorted({path_beta(path, v) for v in betas}):
            trial.check_reachable(beta, np.array(cfg.df_mm) * 1e-3)
    sp.set_path(path, cfg.turn_rate)
    b.cfg = cfg
    prepare_tables(b, *(prepare or (None, None)))
    _replan_sway(b)


def set_joint_offsets(b: Built, q_offset_rad) -> None:
    """Add ``q_offset_rad`` ``(N, 3)`` [rad] (coxa, femur, tibia per leg) to the joint references
    from the next step on (0: the CPG's references alone)."""
    off = np.asarray(q_offset_rad, dtype=float)
    if off.shape != (b.robot.n_legs, 3) or not np.all(np.isfinite(off)):
        raise CpgaitError(f"joint offsets of shape {off.shape}: {b.robot.n_legs} x 3 finite angles [rad] are required")
    b.state.q_offset[:] = off.ravel()


def set_df(b: Built, df_m) -> None:
    """Move the displacement factor's set-point to ``df_m`` (x, y) [m, body] from the next step on.

    Without a loop the DF is this value. With one, the loop's DF window (``df_m +-
    df_limit_mm``) and its PI state move with the set-point (the integral by the change over ``ki``:
    bumpless), the current DF by the same amount within the window, and the loop's reference the
    other way by the set-point's whole move (``LoopParams.df_shift``), so the loop keeps its
    correction about the new centre instead of pulling the DF back."""
    new = np.asarray(df_m, dtype=float).reshape(2)
    cfg = b.cfg
    old = np.array(cfg.df_mm, dtype=float) * 1e-3
    delta = new - old
    if not delta.any():
        return
    b.cfg = cfg.replace(df_mm=(float(1e3 * new[0]), float(1e3 * new[1])))
    lp = b.params.loop
    s = b.state
    if lp.kind > 0:
        sway = lp.sway if lp.sway.shape[0] else None
        lp = stability_loop(cfg, new, sway=sway, df_shift=lp.df_shift + delta)
        s.integral[:] = np.where(lp.has_i, s.integral + delta / lp.safe_ki, s.integral)
        s.df[0] = np.clip(s.df[0] + delta, lp.lo, lp.hi)
        b.params = b.params._replace(loop=lp)
    else:
        s.df[0] = new
