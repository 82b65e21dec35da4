"""The live walk of ``cpgait view``: a :class:`~cpgait.pipeline.walk.Walk` stepped in chunks, its
controls applied between chunks through the walk's own calls, its trace kept as a rolling window.
No viser here: the state is testable without a browser.

Controls (:data:`CONTROLS`; a change is queued by :meth:`LiveSession.request` from any thread and
applied before the next chunk by the thread that steps, so it lands within one chunk):

==================  ====================================================================================
control             applied through
==================  ====================================================================================
``gait``, ``beta``  :meth:`Walk.change_gait` (the ACPO network's offsets blended over ``transition_s``;
                    each leg takes the new beta at its next touch-down); a gait whose range excludes
                    the current beta takes its default one
``frequency_hz``    :meth:`Walk.set_frequency` (phases continuous)
``df_mm``           :meth:`Walk.set_df` (with a loop its window moves along)
``stroke_mm``,      :meth:`Walk.set_foot_path` (each leg takes the new path at its next lift-off)
``step_height_mm``,
``turn_rate``
``pcrg``, ``pi_kp``, a rebuild at the current time: the walk is built again from the changed configuration
``pi_ki``            and takes over the running one's controller state (time, oscillators, outputs, the
                    DF clipped into the new loop's window with a bumpless integral), the kinematic
                    walker's pose or the same MuJoCo physics, and the trace window so far
==================  ====================================================================================

``pause``, ``step`` (one control step while paused), ``reset`` (a fresh walk of the configuration
in force from t = 0) and the real-time factor (:class:`Pacer`) act on the loop.

The trace: the walk is built for :data:`WINDOW_S` of steps; when its buffers are full the last
:data:`KEEP_S` move to the front and the walk continues writing after them, so a live walk runs
for as long as the page is open with bounded memory. The margins (``ssm_m``, ``ssm_best_m``) of
each chunk's rows are derived as a run derives them (:func:`cpgait.pipeline.metrics.add_margins`).
"""

from __future__ import annotations

import dataclasses
import math
import threading
import time

import numpy as np

from ..backends.events import BackendStop
from ..errors import CpgaitError, check_range, one_line
from ..pipeline import trace
from ..pipeline.build import build
from ..pipeline.config import FIELD_BY_NAME, WalkConfig, resolve
from ..pipeline.metrics import add_margins
from ..pipeline.walk import Walk, make_backend
from ..stability.loop import initial_integral
from ..temporal.schedule import gait_betas

#: Seconds of trace the live walk holds [s] (its buffers' rows: ``WINDOW_S * control_hz + 1``).
WINDOW_S = 60.0
#: Seconds of trace kept when the window is full [s].
KEEP_S = 20.0
#: The push button's sideways velocity change of the body [m/s] (an impulse of mass x this; what it
#: does to the built-in quadruped: docs/view.md).
PUSH_MPS = 1.0
#: Most wall time one chunk of steps is planned to take [s]: a control waits at most about this long.
CHUNK_WALL_S = 0.04
#: The controls of a live walk (configuration fields) in panel order.
CONTROLS = ("gait", "beta", "frequency_hz", "stroke_mm", "step_height_mm", "df_mm", "turn_rate", "pcrg", "pi_kp",
            "pi_ki")
#: Controls of the foot path (:meth:`Walk.set_foot_path`).
FOOT_PATH = ("stroke_mm", "step_height_mm", "turn_rate")
#: Controls applied by rebuilding the walk at the current time.
REBUILT = ("pcrg", "pi_kp", "pi_ki")
#: Backends a live walk can drive.
LIVE_BACKENDS = ("kinematic", "mujoco")
#: State fields a rebuild carries over as they are (the loop's DF and integral are fitted to the new loop).
_CARRIED = ("t", "osc", "phase", "cop_f", "dz", "q_ref", "cphase", "ref", "feet", "q", "bad")


def live_config(cfg: WalkConfig) -> WalkConfig:
    """``cfg`` resolved and checked for a live walk: a kinematic or MuJoCo backend, no video, no
    scheduled gait switch (the gait control switches gaits)."""
    if cfg.backend not in LIVE_BACKENDS:
        raise CpgaitError(f"--backend {cfg.backend}: a live view drives {' or '.join(LIVE_BACKENDS)}; "
                          f"replay an SSC-32 run's folder with --replay DIR")
    if cfg.switch_to is not None:
        raise CpgaitError(f"--switch-to {cfg.switch_to}: a live view switches gaits with its gait control; "
                          "drop --switch-to / --switch-at")
    if cfg.video is not None:
        raise CpgaitError(f"--video {cfg.video}: a live view draws in the browser; record a video with cpgait walk")
    return resolve(cfg)


class Pacer:
    """Real-time pacing: how many control steps of period ``dt`` [s] are due at a wall time, at
    real-time factor ``rtf`` (simulated seconds per wall second).

    Time the walk could not keep up with is dropped, not owed (at most ``max_lag_s`` [s] of
    simulated time is due at once), so a slow machine runs slower than asked instead of in bursts;
    :attr:`achieved` is the simulated / wall time ratio over the last :attr:`window_s` seconds.
    """

    def __init__(self, dt: float, rtf: float = 1.0, max_lag_s: float = CHUNK_WALL_S, window_s: float = 2.0):
        self.dt, self.rtf, self.max_lag_s, self.window_s = float(dt), float(rtf), float(max_lag_s), float(window_s)
        self._last: float | None = None
        self._owed = 0.0
        self._hist: list[tuple[float, int]] = []

    def due(self, now: float) -> int:
        """Steps due at wall time ``now`` [s] since the last call (0 on the first)."""
        if self._last is not None:
            self._owed = min(self._owed + (now - self._last) * self.rtf, self.max_lag_s * max(self.rtf, 1.0))
        self._last = now
        n = int(self._owed / self.dt + 1e-9)
        self._owed -= n * self.dt
        return n

    def ran(self, now: float, n_steps: int) -> None:
        """Record that ``n_steps`` ran by wall time ``now`` [s] (for :attr:`achieved`)."""
        self._hist.append((now, n_steps))
        while self._hist and self._hist[0][0] < now - self.window_s:
            self._hist.pop(0)

    @property
    def achieved(self) -> float:
        """Simulated seconds per wall second over the recent window (0 before two records)."""
        if len(self._hist) < 2:
            return 0.0
        span = self._hist[-1][0] - self._hist[0][0]
        return sum(n for _, n in self._hist[1:]) * self.dt / span if span > 0 else 0.0

    def reset(self) -> None:
        self._last, self._owed, self._hist = None, 0.0, []


class LiveSession:
    """A live walk of the resolved configuration ``cfg`` (module docstring).

    ``cfg``: the configuration in force, the start one with every applied control (what
    :meth:`config_toml` writes); ``walk``: the running :class:`Walk`; ``status``: the last
    control's error or the reason the walk stopped (one line, "" when fine); ``stopped``: the
    :class:`BackendStop` of a physics robot that fell, else None.
    """

    def __init__(self, cfg: WalkConfig, window_s: float = WINDOW_S, keep_s: float = KEEP_S):
        self.cfg = live_config(cfg)
        self.window_s, self.keep_s = float(window_s), float(keep_s)
        self.paused = False
        self.status = ""
        self.stopped: BackendStop | None = None
        self.pacer = Pacer(self.cfg.dt, max_lag_s=CHUNK_WALL_S)
        self._lock = threading.Lock()
        self._pending: dict = {}
        self._steps_requested = 0
        self._reset_requested = False
        self._push_requested = False
        self.last_applied: list[str] = []   # the controls the last apply_pending applied
        self.walk: Walk | None = None
        self._start()

    # ---- building ------------------------------------------------------------------------------
    def _run_cfg(self, cfg: WalkConfig) -> WalkConfig:
        return resolve(dataclasses.replace(cfg, duration_s=self.window_s))

    def _start(self) -> None:
        """A fresh walk of :attr:`cfg` from t = 0 (its start pose and first row)."""
        self.close()
        run_cfg = self._run_cfg(self.cfg)
        built = build(run_cfg)
        walk = Walk(built, make_backend(run_cfg, built.robot))
        self._margins = np.zeros((2, walk.n_steps))
        self.walk, self.stopped, self.status = walk, None, ""
        walk.start()
        self._run(1)

    def _rebuild(self, cfg: WalkConfig) -> None:
        """The walk built again for ``cfg`` at the current time (module docstring). Raises (with the
        running walk untouched) when ``cfg`` cannot be built (a foot path out of reach)."""
        old = self.walk
        built = build(self._run_cfg(cfg))
        so, sn = old.built.state, built.state
        for name in _CARRIED:
            np.copyto(getattr(sn, name), getattr(so, name))
        lp = built.params.loop
        if lp.kind > 0:
            sn.df[0] = np.clip(so.df[0], lp.lo, lp.hi)
            sn.integral[:] = initial_integral(lp, sn.df[0])
        if old.backend is None:   # the kinematic walker: its pose and feet
            for src, dst in zip(old.params.plant.kin_state, built.params.plant.kin_state):
                np.copyto(dst, src)
        walk = Walk(built, old.backend)   # MuJoCo: the same physics goes on
        for name in trace.RECORDED:
            src, dst = getattr(old.tr, name), getattr(walk.tr, name)
            if src.shape[0] and dst.shape[0]:
                dst[:old.k] = src[:old.k]
        walk.k = old.k
        self.walk = walk

    # ---- controls --------------------------------------------------------------------------------
    def request(self, name: str, value=None) -> None:
        """Queue control ``name`` (one of :data:`CONTROLS`, or ``pause``, ``resume``, ``step``,
        ``reset``, ``rtf``, ``push``: :data:`PUSH_MPS` sideways in MuJoCo) with ``value``; the stepping thread applies it before its next chunk (the
        last value of a control queued twice wins). Thread-safe."""
        with self._lock:
            if name == "pause":
                self.paused = True
            elif name == "resume":
                self.paused = False
                self.pacer.reset()
            elif name == "step":
                self._steps_requested += 1
            elif name == "reset":
                self._reset_requested = True
            elif name == "push":
                self._push_requested = True
            elif name == "rtf":
                self.pacer.rtf = check_range("real-time factor", value, 0.0, 100.0, lo_open=True)
            elif name in CONTROLS:
                self._pending[name] = value
            else:
                raise CpgaitError(f"control {name!r} is unknown; known: {', '.join(CONTROLS)}, pause, resume, "
                                  "step, reset, rtf, push")

    def apply_pending(self) -> list[str]:
        """Apply the queued controls now (the stepping thread); returns the names applied. A control
        that cannot be applied leaves the walk as it was and says why in :attr:`status`."""
        with self._lock:
            pending, self._pending = self._pending, {}
            reset, self._reset_requested = self._reset_requested, False
            push, self._push_requested = self._push_requested, False
        if reset:
            self._start()
        if push:
            self._push()
        done: list[str] = []
        self.last_applied = done
        for name, value in pending.items():
            try:
                self._apply(name, value)
                done.append(name)
                self.status = ""
            except CpgaitError as exc:
                self.status = one_line(f"{name} = {value!r}: {exc}")
        return done

    def _push(self) -> None:
        """Push the body sideways (to its left) by :data:`PUSH_MPS` at once, in MuJoCo."""
        be = self.walk.backend
        if be is None or not be.can_push:
            self.status = "push: the physics backend (--backend mujoco) can be pushed; the kinematic walker cannot"
            return
        yaw = float(self.walk.tr.body_pose[max(0, self.walk.k - 1), 5])
        impulse = be.push((-PUSH_MPS * math.sin(yaw), PUSH_MPS * math.cos(yaw), 0.0))
        self.status = f"pushed: {PUSH_MPS:g} m/s to the left ({impulse:.2f} N s) at t = {self.t:.2f} s"

    def _apply(self, name: str, value) -> None:
        v = FIELD_BY_NAME[name].coerce(value, name)
        if v == getattr(self.cfg, name):
            return
        w, cfg = self.walk, self.cfg
        if name == "frequency_hz":
            new = cfg.replace(frequency_hz=v)   # the rules between fields (steps per cycle) first
            w.set_frequency(v)
        elif name in ("gait", "beta"):
            gait = v if name == "gait" else cfg.gait
            robot = w.built.robot
            beta = gait_betas(cfg.gait, cfg.beta, robot.n_legs, gait, v if name == "beta" else None,
                              own=dict(robot.gait_beta))[1]
            new = cfg.replace(gait=gait, beta=beta)
            saved = (w.setpoints, w.params)
            try:
                w.change_gait(gait if name == "gait" else None, beta, cfg.transition_s)
            except CpgaitError:
                w.setpoints, w.params = saved
                raise
        elif name == "df_mm":
            new = cfg.replace(df_mm=v)
            w.set_df(v)
        elif name in FOOT_PATH:
            new = cfg.replace(**{name: v})
            w.set_foot_path(**{name: v})
        else:   # a rebuild at the current time
            new = cfg.replace(**{name: v})
            self._rebuild(new)
        self.cfg = new

    # ---- stepping ----------------------------------------------------------------------------------
    def _run(self, k_end: int) -> None:
        w = self.walk
        k0 = w.k
        try:
            w.run_to(k_end)
        except BackendStop as exc:   # the physics robot fell: the trace so far stays on show
            self.stopped = exc
            self.status = f"the robot {exc.reason} at t = {w.k * self.cfg.dt:.2f} s; press reset"
        if w.k > k0:
            rows = {n: a[k0:w.k] for n, a in trace.arrays_of(w.tr, w.k).items()}
            add_margins(rows)
            self._margins[0, k0:w.k] = rows["ssm_m"]
            self._margins[1, k0:w.k] = rows["ssm_best_m"]

    def _roll(self) -> None:
        """Move the last ``keep_s`` of the full window to its front."""
        w = self.walk
        keep = min(w.k - 1, max(1, int(round(self.keep_s * self.cfg.control_hz))))
        for arr in (*w.tr, self._margins.T):
            if arr.shape[0]:
                arr[:keep] = arr[w.k - keep:w.k]
        w.k = keep

    def advance(self, n_steps: int) -> int:
        """Apply the queued controls, then run ``n_steps`` control steps (none while paused or
        stopped, except the single steps asked for); returns the steps run."""
        self.apply_pending()
        with self._lock:
            if self.paused:
                n_steps, self._steps_requested = self._steps_requested, 0
        if self.stopped is not None or n_steps <= 0:
            return 0
        w = self.walk
        done = 0
        while done < n_steps and self.stopped is None:
            if w.k >= w.n_steps:
                self._roll()
            k0 = w.k
            self._run(min(w.n_steps, w.k + n_steps - done))
            if w.k == k0:
                break
            done += w.k - k0
        return done

    def tick(self, now: float | None = None) -> int:
        """Run the steps due at wall time ``now`` [s] (monotonic clock; at most :data:`CHUNK_WALL_S`
        times the real-time factor of simulated time, so that the caller applies controls and draws
        in between); returns the steps run."""
        now = time.monotonic() if now is None else now
        n = self.advance(self.pacer.due(now))
        self.pacer.ran(now, n)
        return n

    # ---- what is shown ---------------------------------------------------------------------------
    @property
    def robot(self):
        return self.walk.built.robot

    @property
    def t(self) -> float:
        """The walk's time [s]."""
        return float(self.walk.built.state.t[0])

    def arrays(self) -> dict:
        """The window's recorded arrays by name, with ``ssm_m`` and ``ssm_best_m`` (views: copy what is kept)."""
        w = self.walk
        a = trace.arrays_of(w.tr, w.k)
        a["ssm_m"], a["ssm_best_m"] = self._margins[0, :w.k], self._margins[1, :w.k]
        return a

    def controls(self) -> dict:
        """The value of every control in force, by name (:data:`CONTROLS`)."""
        return {name: getattr(self.cfg, name) for name in CONTROLS}

    def config_toml(self) -> str:
        """The configuration in force as a TOML file that ``cpgait walk --config FILE`` runs."""
        from ..io import sections_to_toml
        return sections_to_toml(self.cfg.to_dict(), f"cpgait view: the configuration at t = {self.t:.2f} s\n"
                                                    "run it: cpgait walk --config THIS.toml --out DIR")

    def close(self) -> None:
        """Close the walk's backend (MuJoCo)."""
        if self.walk is not None and self.walk.backend is not None:
            self.walk.backend.close()
