"""One walk, end to end: build the controller and a backend from a :class:`WalkConfig`, run the
control loop, and return the trace and the metrics (no files: the CLI writes them).

The loop (Fig. 11 closed through a backend)::

    state, out = controller.step(state)        # temporal -> companding -> spatial -> DF -> IK
    backend.apply(out.q[0]); sensing = backend.read()
    trace.record(...)

A Ctrl-C (KeyboardInterrupt) ends the loop cleanly: the result holds the steps that ran and
``metrics["stop_reason"] = "interrupted"``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..stability import geometry as stability
from .controller import Controller
from ..errors import CpgaitError
from ..robots import get_robot
from ..spatial.parametric import ParametricSpatial
from ..spatial.trajectories import FootPath
from ..temporal.schedule import gait_schedule
from ..temporal.sources import make_source
from .trace import TraceRecorder
from .config import WalkConfig


@dataclass
class WalkResult:
    """``arrays``: per-step arrays by name (time first); ``metrics``: the summary; ``robot``; ``config``."""

    arrays: dict
    metrics: dict
    robot: object
    config: WalkConfig


def load_ctrnn(path: str | None, frequency_hz: float):
    """A CTRNN pacemaker from a JSON file of ``cpgait synthesize-ctrnn`` (None: Beer's 1995 oscillator)."""
    if path is None:
        return None
    import json

    from ..temporal.ctrnn import CTRNNParams, CTRNNPacemaker
    try:
        d = json.loads(open(path).read())
        params = CTRNNParams(tau=d["tau"], weights=d["weights"], bias=d["bias"], inputs=d.get("input"))
    except FileNotFoundError:
        raise CpgaitError(f"--ctrnn {path!r} does not exist") from None
    except (KeyError, ValueError, TypeError) as exc:
        raise CpgaitError(f"--ctrnn {path!r} is not a CTRNN parameter file ({exc})") from None
    return CTRNNPacemaker.from_params(params, frequency_hz)


def build_controller(cfg: WalkConfig, batch: int = 1):
    """Validate ``cfg`` against its robot and build ``(robot, controller, df0 (2,) [m])``.

    Raises a :class:`CpgaitError` naming the field for anything that cannot work, before any step:
    unknown robot/gait/shape, a beta outside the gait's range, a stroke, step height or DF that
    leaves a leg's workspace.
    """
    robot = get_robot(cfg.robot)
    schedule, beta = gait_schedule(cfg.gait, cfg.beta, robot.n_legs, switch_to=cfg.switch_to,
                                   switch_at_s=cfg.switch_at_s, switch_beta=cfg.switch_beta,
                                   transition_s=cfg.transition_s)
    source = make_source(cfg.temporal, cfg.frequency_hz, topology=cfg.topology, coupling=cfg.coupling,
                         normalised=cfg.normalise, ctrnn=load_ctrnn(cfg.ctrnn_file, cfg.frequency_hz))
    if schedule.changes and not source.coupled:
        raise CpgaitError(f"a gait change needs coupled oscillators (temporal acpo); {cfg.temporal!r} is free-running")
    df0 = np.array(cfg.df_mm) * 1e-3
    if cfg.spatial == "ffnn":  # Models 1 and 2: the trained network (cpgait.spatial.neural)
        from ..spatial.neural import build_ffnn_spatial
        spatial = build_ffnn_spatial(robot, cfg.weights_file, cfg.temporal, cfg.mode)
        spatial.check_reachable(beta, df0)
    else:
        path = FootPath(cfg.shape, cfg.stroke_mm * 1e-3, cfg.step_height_mm * 1e-3)
        spatial = ParametricSpatial(robot, path, cfg.turn_rate)
        for b in {beta, *(c.beta for c in schedule.changes if c.beta is not None)}:
            spatial.check_reachable(b, df0)
    controller = Controller(robot, source, spatial, schedule, beta, cfg.dt, cfg.force_slope, batch)
    return robot, controller, df0


def make_backend(cfg: WalkConfig, robot):
    """The backend named by ``cfg.backend``. Hardware settings (ssc32) come from ``cfg.extra``:
    ``port``, ``calibration``, ``baud``, ``dry_run``, ``safe_mode``."""
    if cfg.backend == "kinematic":
        from ..backends.kinematic import KinematicBackend
        # the FFNN's sub-millimetre ripple on the support line (Fig. 8) would lift support feet off
        # an exact ground: its walks count a foot within 1 mm of the ground as in contact
        tol = 1e-3 if cfg.spatial == "ffnn" else 1e-6
        return KinematicBackend(robot, cfg.dt, contact_tol_m=tol)
    if cfg.backend == "ssc32":
        from ..backends.ssc32.driver import open_ssc32
        from ..backends.ssc32.calibration import default_calibration_path

        x = cfg.extra
        cal = x.get("calibration") or default_calibration_path(robot.name)
        kw = {}
        if x.get("dry_run"):  # simulated clock: a dry run writes its byte stream without waiting
            clock = _SimClock()
            kw = {"clock": clock.now, "sleep": clock.sleep}
        return open_ssc32(cal, x.get("port"), baud=int(x.get("baud", 115200)), control_hz=cfg.control_hz,
                          dry_run=x.get("dry_run"), n_legs=robot.n_legs, safe_mode=x.get("safe_mode"), **kw)
    if cfg.backend == "mujoco":  # terrain, payload, timestep: cfg fields; video, settle_s: cfg.extra
        from ..backends.mujoco.backend import MujocoBackend
        return MujocoBackend.from_config(cfg, robot)
    raise CpgaitError(f"backend {cfg.backend!r} is not available in this build of cpgait")


class _SimClock:
    """A clock that only moves when slept on (dry runs)."""

    def __init__(self):
        self.t = 0.0

    def now(self) -> float:
        return self.t

    def sleep(self, dt: float) -> None:
        self.t += max(0.0, dt)


def run_walk(cfg: WalkConfig, backend=None, progress: bool = False, built=None, compiled: bool = True) -> WalkResult:
    """Run one walk and return its arrays and metrics (see :func:`walk_metrics`).

    ``built``: the ``(robot, controller, df0)`` of :func:`build_controller` for ``cfg``, when the
    caller validated the configuration by building it already (it is built here otherwise).

    A backend that senses nothing (``senses = False``, the SSC-32 servos) is shadowed by the
    kinematic model, which supplies the planned body pose, feet and margins of the trace. A
    real-time backend (``realtime = True``) is driven by :func:`cpgait.backends.ssc32.realtime.run_realtime` on the
    monotonic clock; the others step as fast as they can. A MuJoCo walk runs the steps it can
    compiled (:mod:`cpgait.pipeline.compiled`, the same trace); ``compiled=False`` runs every step
    in Python (the reference the tests compare with).
    """
    from ..backends.events import BackendStop
    from ..backends.kinematic import KinematicBackend

    from ..stability.admittance import ForceDistribution
    from ..kinematics import q_from_foot_body
    from ..stability.loop import StabilityLoop, body_to_world_xy, measured_cop_world, world_to_body_xy

    robot, controller, df0 = build_controller(cfg) if built is None else built
    loop = StabilityLoop.build(cfg.pcrg, cfg.pi_kp, cfg.pi_ki, cfg.df_limit_mm * 1e-3, cfg.dt, df0,
                               cfg.cop_filter_s, cfg.feedforward, cfg.df_rate_mm_s * 1e-3, cfg.ref_window_s,
                               cfg.ref_lead_s)
    # the leg admittance is part of the force control: only with a loop and with force sensing
    fdist = ForceDistribution(cfg.force_ki_mm_ns * 1e-3, cfg.force_limit_mm * 1e-3, cfg.force_decay_s, cfg.dt,
                              cfg.force_min_feet)
    backend = make_backend(cfg, robot) if backend is None else backend
    model = backend if getattr(backend, "senses", True) else KinematicBackend(robot, cfg.dt)
    n_steps = int(round(cfg.duration_s * cfg.control_hz)) + 1
    rec = TraceRecorder(n_steps)
    box = {"state": controller.initial_state(df=df0), "integral": loop.initial_integral(df0)}
    box["out"] = controller.output(box["state"])
    extra_metrics: dict = {}
    stop_reason = "completed"
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=n_steps - 1, unit="step", desc=f"walk {robot.name} ({cfg.backend})", delay=2.0,
                   leave=False)

    def record(k: int) -> None:
        out, state = box["out"], box["state"]
        s = model.read()
        cop = measured_cop_world(s)
        row = dict(t=out.t, phase=out.phase[0], cphase=out.cphase[0], stance=out.stance[0],
                   q=out.q[0], feet_body=out.feet_body[0], ref_force=out.ref_force[0],
                   clamped=out.clamped[0], df=state.df[0], feet_world=s.feet_world, contact=s.contact,
                   body_pose=s.body_pose, com_world=s.com_world, cop=cop)
        if s.forces is not None:
            row["force"] = s.forces
        if s.shoulder_acc_z is not None:
            row["acc_z"] = s.shoulder_acc_z
        if loop.active:  # the PI step on DF for the next control period (Fig. 13)
            if loop.previews:  # the planned reference ahead (DF = 0), moved with the current DF
                feet_p, ref_p = controller.plan_ahead(state, loop.preview_horizons(), cfg.frequency_hz)
                ref_b = loop.preview_reference(feet_p, ref_p) + state.df[0]
            else:
                ref_b = loop.reference(out.feet_body[0], out.ref_force[0])
            box["cop_f"] = loop.filter_cop(box.get("cop_f"), world_to_body_xy(cop, s.body_pose))
            df, box["integral"] = loop.step(box["integral"], box["cop_f"], ref_b, state.df[0],
                                            world_to_body_xy(s.com_world, s.body_pose),
                                            float(np.mean(out.stance[0])))
            box["state"] = state.with_df(df)
            row["pcrg"] = body_to_world_xy(ref_b, s.body_pose)
            if fdist.active and s.forces is not None:  # vertical foot offsets for the next period
                dz = box.get("dz", np.zeros(robot.n_legs))
                box["dz"] = fdist.step(dz, out.stance[0], s.forces, out.ref_force[0], s.feet_world[:, :2])
                row["foot_dz"] = box["dz"]
        if hasattr(backend, "last_pulses_us"):
            row["pulses"] = backend.last_pulses_us
        rec.record(k, **row)
        if bar is not None and k:
            bar.update(1)

    def next_reference(k: int, t_s: float | None = None):
        if k > 0:
            box["state"], box["out"] = controller.step(box["state"])
        q = box["out"].q[0]
        if "dz" in box and np.any(box["dz"]):  # the leg admittance's offsets; a foot it would push
            feet = box["out"].feet_body[0].copy()  # out of the workspace keeps its planned target
            feet[:, 2] += box["dz"]
            q_dz, bad = q_from_foot_body(robot, feet, clamp=True)
            q = np.where(bad[:, None], q, q_dz)
        if model is not backend and k > 0:
            model.apply(q)
        return q

    from .compiled import CompiledSteps
    fast = None
    try:
        q0 = box["out"].q[0]
        backend.start(q0)
        if model is not backend:
            model.start(q0)
        if getattr(backend, "realtime", False):
            from ..backends.ssc32.realtime import RealtimeAborted, run_realtime
            try:
                clock = {k: getattr(backend, k) for k in ("clock", "sleep") if hasattr(backend, k)}
                stats = run_realtime(next_reference, cfg.dt, n_steps, backend,
                                     on_step=lambda k, t, q: record(k), **clock)
            except RealtimeAborted as exc:
                stats = exc.stats
                extra_metrics["error"] = str(exc)
            stop_reason = stats.stop_reason
            extra_metrics.update(stats.as_metrics())
        else:
            fast = CompiledSteps.for_run(controller, loop, backend, rec, fdist, cfg.frequency_hz) if compiled else None
            k = 0
            while k < n_steps:
                if fast is not None and k > 0:   # runs of compiled steps where they apply
                    k_next = fast.run(k, n_steps, box)
                    if k_next > k:
                        if bar is not None:
                            bar.update(k_next - k)
                        k = k_next
                        continue
                q = next_reference(k)
                if k > 0:
                    backend.apply(q)
                record(k)
                k += 1
    except KeyboardInterrupt:
        stop_reason = "interrupted"
    except BackendStop as exc:  # the physics robot fell or the simulation diverged: keep the trace so far
        stop_reason = exc.reason
        extra_metrics["stop"] = exc.as_dict()
    finally:
        if fast is not None:
            extra_metrics["compiled_steps"] = fast.steps
        if bar is not None:
            bar.close()
        backend.close()
        if hasattr(backend, "metrics"):
            extra_metrics.update(backend.metrics())
    if rec.n_done == 0:
        raise CpgaitError(f"the walk stopped before its first step ({stop_reason}): {extra_metrics.get('error', '')}")
    arrays = rec.arrays()
    arrays["ssm_com_m"] = stability.ssm_series(arrays["com_world"][:, :2], arrays["feet_world"][..., :2],
                                               arrays["contact"])
    arrays["ssm_best_m"] = stability.best_margin_series(arrays["feet_world"][..., :2], arrays["contact"])[0]
    if "force" in arrays:  # as the chapter measured it: from the measured centre of pressure
        arrays["ssm_m"] = stability.ssm_series(arrays["cop"], arrays["feet_world"][..., :2], arrays["contact"])
    else:
        arrays["ssm_m"] = arrays.pop("ssm_com_m")
        arrays.pop("cop")
    metrics = walk_metrics(arrays, cfg, robot, controller)
    metrics.update(extra_metrics)
    metrics["stop_reason"] = stop_reason
    return WalkResult(arrays, metrics, robot, cfg)


#: A margin counts as negative below this [m]: a COP on the segment between two feet reads 0 up to
#: rounding (|SSM| ~ 1e-17 m), which would otherwise count as negative about half the time.
NEGATIVE_MARGIN_TOL_M = 1e-9


def walk_metrics(a: dict, cfg: WalkConfig, robot, controller) -> dict:
    """The summary of DESIGN.md section 5: margins and speed after the first cycle, and the configuration."""
    t = a["t"]
    settled = t >= min(1.0 / cfg.frequency_hz, t[-1] / 2)
    x = a["body_pose"][:, 0]
    xy = a["body_pose"][:, :2]
    t_s = t[settled]
    dur = float(t_s[-1] - t_s[0]) if len(t_s) > 1 else 0.0
    speed = float((x[settled][-1] - x[settled][0]) / dur) if dur > 0 else float("nan")
    ssm = a["ssm_m"][settled]
    path_len = float(np.sum(np.linalg.norm(np.diff(xy, axis=0), axis=1)))
    best_planned = stability.best_margin_series(a["feet_world"][settled][..., :2], a["stance"][settled])[0]
    best = {  # the bound of any stability loop: the largest margin a point could have had on each step's support
        "ssm_best_mean_mm": float(np.mean(a["ssm_best_m"][settled]) * 1e3),
        "ssm_best_planned_mean_mm": float(np.mean(best_planned) * 1e3),
    }
    com_based = {}
    if "ssm_com_m" in a:  # physics runs: the true-COM margins beside the measured-COP ones
        ssm_com = a["ssm_com_m"][settled]
        com_based = {"ssm_com_mean_mm": float(np.mean(ssm_com) * 1e3), "ssm_com_min_mm": float(np.min(ssm_com) * 1e3)}
    return {
        "robot": robot.name,
        "gait": cfg.gait,
        "beta": float(controller.beta0),
        "frequency_hz": cfg.frequency_hz,
        "shape": cfg.shape,
        "backend": cfg.backend,
        "duration_s": float(t[-1] - t[0]),
        "steps": int(len(t)),
        "ssm_mean_mm": float(np.mean(ssm) * 1e3),
        "ssm_min_mm": float(np.min(ssm) * 1e3),
        "ssm_negative_fraction": float(np.mean(ssm < -NEGATIVE_MARGIN_TOL_M)),
        **best,
        **com_based,
        "speed_mps": speed,
        "expected_speed_mps": cfg.stroke_mm * 1e-3 * cfg.frequency_hz / float(controller.beta0),
        "distance_m": float(np.linalg.norm(xy[-1] - xy[0])),
        "path_length_m": path_len,
        "heading_drift_rad": float(a["body_pose"][-1, 5] - a["body_pose"][0, 5]),
        "ik_clamped_steps": int(np.count_nonzero(a["clamped"].any(axis=1))),
        "fell": False,
        "config": cfg.to_dict(),
    }


#: How each recorded array becomes CSV columns: (array name, column prefix, per-leg?, suffixes).
#: Arrays a backend does not record are skipped, so physics runs add their columns by recording them.
TRACE_LAYOUT = (
    ("phase", "phase", True, ()),
    ("cphase", "cphase", True, ()),
    ("stance", "stance", True, ()),
    ("contact", "contact", True, ()),
    ("q", "q", True, ("coxa", "femur", "tibia")),
    ("feet_world", "foot", True, ("x", "y", "z")),
    ("ref_force", "ref_force", True, ()),
    ("clamped", "clamped", True, ()),
    ("force", "force", True, ()),
    ("acc_z", "acc", True, ("z",)),
    ("com_world", "cog", False, ("x", "y")),
    ("cop", "cop", False, ("x", "y")),
    ("ssm_m", "ssm_m", False, ()),
    ("ssm_com_m", "ssm_com_m", False, ()),
    ("pulses", "pulse", True, ("coxa", "femur", "tibia")),
    ("foot_dz", "foot_dz", True, ()),
    ("df", "df", False, ("x", "y")),
    ("pcrg", "pcrg", False, ("x", "y")),
    ("body_pose", "body", False, ("x", "y", "z", "roll", "pitch", "yaw")),
)


def trace_columns(arrays: dict, leg_names) -> dict:
    """The ``trace.csv`` columns of DESIGN.md section 5 from a run's arrays (``t`` first)."""
    from ..io import columns_per_leg

    cols = {"t": arrays["t"]}
    for name, prefix, per_leg, suffixes in TRACE_LAYOUT:
        if name not in arrays:
            continue
        v = arrays[name]
        if per_leg:
            if suffixes and v.ndim == 2:
                v = v[..., None]
            cols.update(columns_per_leg(prefix, leg_names, v, suffixes))
        elif suffixes:
            for j, s in enumerate(suffixes):
                cols[f"{prefix}_{s}"] = v[:, j]
        else:
            cols[prefix] = v
    return cols
