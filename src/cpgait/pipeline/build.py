"""From a resolved configuration to what the step loop runs: the stages' parameters, the initial
state and the buffers (:mod:`cpgait.pipeline.step`), built once per run.

:func:`build` is a function of the configuration alone: it builds, it does not change a walk (the
run-time changes of a walk's set-points are :mod:`cpgait.pipeline.setpoints`) nor its own result
(a :class:`Built` is frozen; the step loop updates its state's arrays in place).

Every value comes resolved (:func:`cpgait.pipeline.config.resolve`); what is checked here is only
what needs the built stages themselves: a foot path (stroke, step height, DF) that leaves a leg's
workspace, a gait change on a free-running source, an FFNN for another robot or input.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import kinematics
from ..backends.kinematic import kinematic_consts
from ..backends.plants import Sense, empty_sense, make_plant
from ..errors import CpgaitError
from ..kinematics.limits import _branch_limits, _knee_of
from ..robots import get_robot
from ..robots.mass import GRAVITY
from ..robots.spec import RobotSpec
from ..spatial.compliance import compliance_params
from ..temporal.feedback import feedback_params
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


@dataclass(frozen=True)
class Built:
    """A run ready to step: its robot, schedule and stage objects, and the step loop's tuples, its
    plant the kinematic walker (a :class:`~cpgait.pipeline.walk.Walk` on a backend with a compiled
    plant runs that plant instead, in its own copy of ``params``)."""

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
    the set-point's move since the start (:func:`cpgait.pipeline.setpoints.set_df`)."""
    return loop_params(cfg.pcrg, cfg.pi_kp, cfg.pi_ki, cfg.df_limit_mm * 1e-3, cfg.dt, df0, cfg.cop_filter_s,
                       cfg.feedforward, cfg.df_rate_mm_s * 1e-3, sway=sway, df_shift=df_shift)


def sensory_feedback(cfg: WalkConfig, robot: RobotSpec):
    """The sensory feedback stages' parameters of ``cfg`` (:mod:`cpgait.temporal.feedback`)."""
    return feedback_params(cfg.load_feedback, robot.total_mass_kg * GRAVITY, robot.n_legs, cfg.attitude_reflex,
                           cfg.placement_gain_s, cfg.dt)


def build(cfg: WalkConfig) -> Built:
    """Everything a run of the resolved ``cfg`` steps, its plant the kinematic walker."""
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
    fb = sensory_feedback(cfg, robot)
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
