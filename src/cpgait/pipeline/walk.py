"""One walk, end to end: build the run from a configuration, step it in chunks through the one
step loop (:func:`cpgait.pipeline.step.run_chunk`), and return the trace and the metrics (no files:
the CLI writes them).

The plant is the kinematic walker, the MuJoCo model, or the kinematic walker beside the SSC-32
servos (which sense nothing: the walker supplies the planned pose, feet and margins of the trace),
driven in real time on the monotonic clock, one step per call. Chunks of :data:`CHUNK_STEPS` steps
keep the progress bar and Ctrl-C responsive; a video renders between chunks at its frame times
(a frame inside a control period pauses the physics there). A Ctrl-C or SIGTERM ends the run
cleanly: the result holds the steps that ran and ``metrics["stop_reason"] = "interrupted"`` (one
that arrives before the first step is re-raised: there is nothing to return).
"""

from __future__ import annotations

import math
import warnings
from contextlib import nullcontext
from dataclasses import dataclass

import numpy as np

from .._lazy import named
from ..backends.events import BackendStop
from ..backends.kinematic import kinematic_start
from ..backends.plants import BACKEND_KINDS, PAUSED, PLANT_KINEMATIC
from ..errors import CpgaitError
from ..robots.spec import RobotSpec
from ..companding import SUPPORT_END
from . import step, trace
from .robot import StepLoop
from .rollout import trace_spec
from .notice import compile_notice
from .build import Built, build
from .setpoints import (SetPoints, change_gait, set_df, set_foot_path, set_frequency, set_joint_offsets,
                        start_on_current_path)
from .config import WalkConfig, resolve
from .metrics import add_margins, walk_metrics

#: Control steps per call of the step loop (the progress bar and Ctrl-C act between calls).
CHUNK_STEPS = 50


#: What a walk that waits for the step loop's compiled code says (:mod:`cpgait.pipeline.notice`).
STEP_LOOP_NOTICE = "compiling the step loop (once after an install: about a minute; later runs load it in a second)"


@dataclass
class WalkResult:
    """``arrays``: per-step arrays by name (time first, :data:`cpgait.pipeline.trace.TRACE_SCHEMA`);
    ``metrics``: the summary; ``robot``; ``config`` (resolved)."""

    arrays: dict
    metrics: dict
    robot: RobotSpec
    config: WalkConfig


def make_backend(cfg: WalkConfig, robot: RobotSpec):
    """The backend of the resolved ``cfg``, made as its :data:`cpgait.backends.plants.BACKEND_KINDS`
    entry says (None for the kinematic walker)."""
    make = BACKEND_KINDS[cfg.backend].make
    return None if make is None else named(make)(cfg, robot)


class Walk:
    """One run being stepped: the built stages, the trace buffers and the plant's backend.

    ``built``: the :class:`~cpgait.pipeline.build.Built` it steps (read, never rebound; the step loop
    updates its state in place); ``setpoints``: the :class:`~cpgait.pipeline.setpoints.SetPoints` it
    runs at now; ``source``: the temporal source at the set frequency; ``params`` and ``sense``: the
    step loop's stages and sensing buffers, the build's with a backend's compiled plant in place of
    the kinematic walker (:attr:`cpgait.backends.contract.Backend.compiled_plant`) and the run-time
    changes of the set-points.
    """

    def __init__(self, built: Built, backend=None):
        self.built, self.backend = built, backend
        cfg, robot = built.cfg, built.robot
        self.n_steps = cfg.n_steps + 1
        physics = backend is not None and backend.compiled_plant   # it senses forces: the physics arrays
        self.params = built.params._replace(plant=backend.plant) if physics else built.params
        self.sense = backend.sense if physics else built.sense
        self.source = built.source
        self.setpoints = SetPoints.of(built)
        self.spec = trace_spec(self.params, physics=physics, servos=backend is not None and backend.realtime)
        self.tr = trace.allocate(self.n_steps, robot.n_legs, self.spec)
        self.progress = np.zeros(2, dtype=np.int64)
        self.k = 0   # the next step to run
        #: the step at which --switch-frequency takes over (the first at or after --switch-at), or None
        self._frequency_switch = (None if cfg.switch_frequency_hz is None else
                                  (max(1, math.ceil(cfg.switch_at_s / cfg.dt - 1e-9)), cfg.switch_frequency_hz))
        #: this walk's step-loop argument (:meth:`robot`), made anew when a stage or the trace is replaced
        self._loop = StepLoop()
        #: the start ramp while it runs: (its steps, the stroke and step height [mm] it grows to), else None
        self._ramp = None
        n_ramp = math.ceil((cfg.start_ramp_s or 0.0) / cfg.dt - 1e-9)
        if n_ramp > 1:   # (a configuration's ramp needs the parametric stage: checked)
            self._ramp = (n_ramp, self.setpoints.stroke_mm, self.setpoints.step_height_mm)
            self._ramp_path(0)
            start_on_current_path(self)   # the start pose: every foot down, on the ramp's first path

    def robot(self):
        """The :class:`cpgait.pipeline.robot.Robot` of this walk's stages, trace and progress as
        they are now (the step loop's argument)."""
        b = self.built
        return self._loop.robot(self.params, b.state, self.sense, b.scratch, self.tr, self.progress)

    def start(self) -> None:
        """Put the plant in the start pose of the initial state (MuJoCo: reset and settle)."""
        b = self.built
        step.run_chunk(step.START_STEP, 0, self.robot(), -1.0)
        q0 = b.state.q_ref.reshape(b.robot.n_legs, 3).copy()
        plant = self.params.plant
        if plant.kind == PLANT_KINEMATIC:
            kinematic_start(q0, plant.kin_state, plant.kin_consts)
        if self.backend is not None:
            self.backend.start(q0)

    def run_to(self, k_end: int) -> None:
        """Run steps up to (not including) ``k_end``; a video frame renders at its time. Raises
        :class:`BackendStop` when the physics robot falls or diverges."""
        b, be = self.built, self.backend
        if k_end > self.n_steps:   # the compiled loop writes the trace's rows unchecked
            raise ValueError(f"run_to({k_end}): the trace holds {self.n_steps} steps; grow() it first")
        while self.k < k_end:
            if self._ramp is not None:   # the start ramp's path for this step (each leg takes it at its lift-off)
                self._ramp_path(self.k)
            if self._frequency_switch is not None and self.k >= self._frequency_switch[0]:
                self.set_frequency(self._frequency_switch[1])   # between two chunks, at the switch's step
                self._frequency_switch = None
            if self.k > 0 and be is not None and be.pending_stop is not None:
                raise be.pending_stop   # found while settling: the trace keeps the start row
            k1, pause = (k_end if self._ramp is None else self.k + 1), -1.0
            if self._frequency_switch is not None:   # end the chunk where the frequency changes
                k1 = min(k1, max(self.k + 1, self._frequency_switch[0]))
            frame_t = be.next_frame_t if be is not None and be.renders else -1.0
            if frame_t >= 0.0:   # end the chunk at the step whose period holds the next frame
                pause = frame_t
                k1 = min(k1, max(self.k + 1, math.ceil(frame_t / b.cfg.dt - 1e-9) + 1))
            k0 = self.k
            try:
                step.run_chunk(k0, k1, self.robot(), float(pause))
            finally:   # also when Ctrl-C arrived during the call: the steps it ran are kept
                self.k = int(self.progress[0])
                status = int(self.progress[1])
                if be is not None:
                    be.advanced(max(0, self.k - max(k0, 1)) + (1 if status > 0 else 0))
            if status == PAUSED:
                be.capture((self.k - 1) * b.cfg.dt + int(b.state.resume[0]) * self.params.plant.mujoco.timestep,
                           b.state.cphase[0] < SUPPORT_END)
            elif status > 0:
                be.stop_for(status)
            elif frame_t >= 0.0:
                be.capture((self.k - 1) * b.cfg.dt if self.k > 0 else 0.0, b.state.cphase[0] < SUPPORT_END)

    def grow(self, n_steps: int) -> None:
        """Make room for ``n_steps`` steps in all (the trace keeps the steps that ran)."""
        if n_steps > self.n_steps:
            self.tr = trace.grown(self.tr, n_steps, self.k)
            self.n_steps = int(n_steps)

    def set_frequency(self, frequency_hz: float) -> None:
        """Change the stepping frequency from the next step on (the phases stay continuous;
        :func:`cpgait.pipeline.setpoints.set_frequency`)."""
        set_frequency(self, frequency_hz)

    def set_df(self, df_mm) -> None:
        """Move the displacement factor's set-point to ``df_mm`` (x, y) [mm] from the next step on
        (:func:`cpgait.pipeline.setpoints.set_df`: with a loop, its DF window moves with it)."""
        set_df(self, np.asarray(df_mm, dtype=float) * 1e-3)

    def set_foot_path(self, stroke_mm: float | None = None, step_height_mm: float | None = None,
                      turn_rate: float | None = None, prepare=None, check: bool = True) -> None:
        """A new stroke [mm], step height [mm] and/or turn rate [-1, 1]; each leg takes it at its next
        lift-off (:func:`cpgait.pipeline.setpoints.set_foot_path`). It ends a start ramp
        (``start_ramp_s``) still running: the stroke is the one given here, or the ramp's full one."""
        if self._ramp is not None:
            stroke_mm = self._ramp[1] if stroke_mm is None else stroke_mm
            step_height_mm = self._ramp[2] if step_height_mm is None else step_height_mm
            self._ramp = None
        set_foot_path(self, stroke_mm, step_height_mm, turn_rate, prepare, check)

    def _ramp_path(self, k: int) -> None:
        """The start ramp's foot path at step ``k``: stroke and step height ``min(1, (k + 1) / n)``
        of their set values over its ``n`` steps (the last ends the ramp)."""
        n_ramp, stroke, height = self._ramp
        r = min(1.0, (k + 1) / n_ramp)
        if k + 1 >= n_ramp:
            self._ramp = None
        set_foot_path(self, stroke_mm=stroke * r, step_height_mm=height * r, check=False)

    def set_joint_offsets(self, q_offset_rad) -> None:
        """Add ``q_offset_rad`` ``(N, 3)`` [rad] to the joint references from the next step on."""
        set_joint_offsets(self, q_offset_rad)

    def change_gait(self, gait: str | None = None, beta: float | None = None, transition_s: float = 0.0,
                    prepare=None, check: bool = True) -> None:
        """Switch to ``gait`` and/or ``beta`` now (offsets blended over ``transition_s`` [s]; each leg
        takes the new beta at its next touch-down; ``prepare``: :func:`cpgait.pipeline.setpoints.prepare_tables`)."""
        change_gait(self, float(self.built.state.t[0]), gait, beta, transition_s, prepare, check)

    def step_once(self, k: int, t_s: float):
        """Step ``k`` alone (the real-time loop's step function): its joint references ``(N, 3)`` [rad]."""
        self.run_to(k + 1)
        return self.built.state.q_ref.reshape(self.built.robot.n_legs, 3).copy()

    def arrays(self) -> dict:
        """The recorded arrays of the steps that ran, with the derived margins."""
        a = trace.arrays_of(self.tr, self.k)
        add_margins(a)
        if not self.spec.physics:
            a.pop("cop", None)
        return a


def run_walk(cfg: WalkConfig, backend=None, progress: bool = False, built: Built | None = None) -> WalkResult:
    """Run one walk of ``cfg`` (resolved here) and return its arrays and metrics; ``built``: the
    :func:`~cpgait.pipeline.build.build` of ``cfg`` when the caller checked it that way already."""
    cfg = resolve(cfg)
    if cfg.rosbag is not None:   # before anything runs: the extra, and a folder that is not there yet
        from ..ros.bag import check_bag_path, require_rosbags
        require_rosbags()
        check_bag_path(cfg.rosbag)
    built = build(cfg) if built is None else built
    robot = built.robot
    backend = make_backend(cfg, robot) if backend is None else backend
    walk = Walk(built, backend)
    extra: dict = {}
    stop_reason = "completed"
    bar = None
    try:
        with compile_notice(STEP_LOOP_NOTICE) if progress else nullcontext():
            walk.start()   # compiles the step loop on the first run of an install: said while it does
        if progress:   # after the compile, so that its rate and time left are the walk's own
            from tqdm import tqdm
            bar = tqdm(total=walk.n_steps - 1, unit="step", desc=f"walk {robot.name} ({cfg.backend})", delay=2.0,
                       leave=False)
        if backend is not None and backend.realtime:
            from ..backends.ssc32.realtime import RealtimeAborted, run_realtime

            def sent(k: int, t_s: float, q) -> None:
                walk.tr.pulses[k] = backend.last_pulses_us
            try:
                clock = {k: v for k, v in (("clock", backend.clock), ("sleep", backend.sleep)) if v is not None}
                stats = run_realtime(walk.step_once, cfg.dt, walk.n_steps, backend, on_step=sent, **clock)
            except RealtimeAborted as exc:
                stats = exc.stats
                extra["error"] = str(exc)
            stop_reason = stats.stop_reason
            extra.update(stats.as_metrics())
        else:
            while walk.k < walk.n_steps:
                k0 = walk.k
                walk.run_to(min(walk.n_steps, walk.k + CHUNK_STEPS))
                if bar is not None:
                    bar.update(walk.k - max(k0, 1))
    except KeyboardInterrupt:
        stop_reason = "interrupted"
    except BackendStop as exc:   # the physics robot fell or the simulation diverged: keep the trace so far
        stop_reason = exc.reason
        extra["stop"] = exc.as_dict()
    finally:
        if bar is not None:
            bar.close()
        if backend is not None:
            backend.close()
            extra.update(backend.metrics())
    if walk.k == 0:
        if stop_reason == "interrupted":   # nothing ran: the interrupt is the caller's
            raise KeyboardInterrupt
        raise CpgaitError(f"the walk stopped before its first step ({stop_reason}): {extra.get('error', '')}")
    arrays = walk.arrays()
    metrics = walk_metrics(arrays, cfg, robot)
    metrics.update(extra)
    metrics["stop_reason"] = stop_reason
    result = WalkResult(arrays, metrics, robot, cfg)
    if cfg.rosbag is not None:
        _write_rosbag(cfg.rosbag, result)
    return result


def _write_rosbag(path: str, result: WalkResult) -> None:
    """The walk's ROS 2 bag (:mod:`cpgait.ros.bag`); a disk that cannot take it loses the bag alone,
    said in the metrics (``rosbag_error``) and in one warning, and the walk's other outputs are kept."""
    from ..ros.bag import write_walk_bag

    try:
        result.metrics["rosbag"] = str(write_walk_bag(path, result))
    except OSError as exc:
        result.metrics["rosbag"] = None
        result.metrics["rosbag_error"] = f"cannot write the bag {path} ({exc.strerror or exc}); nothing of it was kept"
        warnings.warn(result.metrics["rosbag_error"], stacklevel=2)
