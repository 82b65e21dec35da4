"""The real robot: a Lynxmotion SSC-32 / SSC-32U servo controller behind the backend interface.

    backend = open_ssc32("my_quadruped.toml", port="/dev/ttyUSB0", control_hz=50)
    with backend:                       # closing sends the safe pose and closes the port
        backend.start(q_stance)         # slow ramp from the queried pose to the stance pose
        for q_ref in references:        # (n_legs, 3) [rad], leg order cpgait.legs.leg_names
            backend.apply(q_ref)        # one group move, every joint together, T = one period
            backend.last_pulses_us      # (n_legs, 3) int [us]: what was just sent

Safety, in the order a reference meets it (nothing else in cpgait writes a pulse):

1. ``q_ref`` must be finite and of shape ``(n_legs, 3)``.
2. The pulse from the calibration (:mod:`cpgait.backends.ssc32.calibration`) is clamped to ``[min_us, max_us]``.
3. The change from the last pulse sent is clamped to ``max_speed_rad_s * us_per_rad * period``.
4. The final gate (:meth:`Ssc32Backend._send`) refuses any pulse outside the calibrated range.

Clamps of steps 2 and 3 are counted per joint (:meth:`Ssc32Backend.metrics`) and warned once per
joint and kind with a :class:`SafetyClampWarning`. :meth:`Ssc32Backend.start` reads each servo's
pulse with ``QP`` and ramps to the stance at ``startup_speed_rad_s``; servos that report 0 (off
since power-up: the board cannot know where they are) go to the stance directly, with a warning.
:meth:`Ssc32Backend.close` (also on an exception, a watchdog trip or a failed write) sends the safe
pose: the stance pose reached within the speed limit (or, during the start-up ramp, the pose
reached so far), or ``P0`` on every channel when the calibration's ``safe_mode = "off"``; then it
closes the port. Every read has a timeout.

Every ``heartbeat_s`` seconds :meth:`~Ssc32Backend.apply` first asks ``QP`` of the first channel:
no answer within the timeout, or 0 (the board reset, e.g. a servo-power brown-out: its next move
would jump at full speed), stops the run before that step's move is sent.
"""

from __future__ import annotations

import math
import os
import threading
import time
import warnings
from dataclasses import dataclass, replace
from typing import Callable

import numpy as np

from .calibration import Calibration, default_calibration_path, load_calibration
from ...errors import CpgaitError, check_choice, check_range, check_shape
from ...legs import JOINTS, leg_names
from .protocol import (BITS_PER_BYTE, CR, PULSE_OFF, TIME_MAX_MS, check_baud, command_bytes_per_second,
                             group_move, query_pulse, query_status, query_version)
from .transport import DryRunTransport, SerialTransport, SimulatedClock, Transport
from ..contract import Backend


class SafetyClampWarning(UserWarning):
    """A reference was clamped to a joint's calibrated range or speed limit (warned once per joint)."""


@dataclass(frozen=True)
class Ssc32State:
    """What the SSC-32 backend knows (hobby servos report no force, no measured angle).

    ``t_s``: time of the last command [s since the backend opened]; ``pulses_us``: the last
    pulses sent (or queried), ``(n_legs, 3)`` int [us], 0 = off; ``q_rad``: the joint angles those
    pulses stand for, ``(n_legs, 3)`` [rad] (NaN where off).
    """

    t_s: float
    pulses_us: np.ndarray
    q_rad: np.ndarray


def ramp_pulses(start_us: np.ndarray, goal_us: np.ndarray, max_step_us: np.ndarray) -> list[np.ndarray]:
    """Integer pulse vectors from ``start_us`` (excluded) to ``goal_us`` (included), all joints together.

    Every joint moves linearly and they arrive at the same step; no joint changes by more than
    ``max_step_us`` (same shape, >= 2) between consecutive vectors, counting from ``start_us``.
    """
    start = np.asarray(start_us, dtype=float)
    goal = np.asarray(goal_us, dtype=float)
    step = np.floor(np.asarray(max_step_us, dtype=float)) - 1.0  # room for the rounding of both ends
    if np.any(step < 1):
        raise CpgaitError(f"ramp step of {np.min(max_step_us):.3g} us is too small; a faster speed or lower rate is needed")
    n = int(np.max(np.ceil(np.abs(goal - start) / step))) if start.size else 0
    return [np.rint(start + (goal - start) * k / n).astype(int) for k in range(1, n + 1)]


class Ssc32Backend(Backend):
    """Sends joint references to an SSC-32 through a :class:`~.ssc32_transport.Transport`.

    ``control_hz``: the rate :meth:`apply` is called at; each group move takes ``T`` = one period,
    so the board interpolates between steps. ``baud``: when given, the link's capacity is checked
    against the command stream. ``clock`` / ``sleep``: the monotonic clock and its sleep (tests
    may pass simulated ones). ``check_board``: probe the board with ``VER`` and ``Q`` first.
    """

    name = "ssc32"
    #: Driven on the monotonic clock by :func:`cpgait.backends.ssc32.realtime.run_realtime`; it
    #: senses nothing (the walk runs the kinematic walker beside it for the trace).
    realtime = True

    def __init__(self, calibration: Calibration, transport: Transport, control_hz: float = 50.0, *,
                 baud: int | None = None, clock: Callable[[], float] = time.monotonic,
                 sleep: Callable[[float], None] = time.sleep, heartbeat_s: float = 1.0, check_board: bool = True):
        self.calibration = calibration
        self.transport = transport
        self.control_hz = check_range("control_hz", control_hz, 1.0, 500.0)
        self.period_ms = int(round(1000.0 / self.control_hz))
        if abs(self.period_ms - 1000.0 / self.control_hz) > 1e-6:
            raise CpgaitError(f"control_hz = {control_hz:g} is not allowed; the period must be a whole number "
                              f"of milliseconds (the board's T), e.g. 50, 100, 40, 25, 20")
        self.heartbeat_s = check_range("heartbeat_s", heartbeat_s, 0.0)
        self._clock, self._sleep = clock, sleep
        self.clock, self.sleep = clock, sleep  # the real-time loop runs on the same clock
        self._lock = threading.RLock()
        cal = calibration
        self._channels = cal.channels
        self._min, self._max = cal.min_us, cal.max_us
        if baud is not None:
            check_link_capacity(cal.n_legs * 3, self.control_hz, check_baud(baud))
        safety = cal.safety
        self._max_step = np.floor(safety.max_speed_rad_s * cal.us_per_rad * self.period_s).astype(int)
        if np.any(self._max_step < 2):
            raise CpgaitError(f"safety.max_speed_rad_s = {safety.max_speed_rad_s:g} allows less than 2 us per "
                              f"step at {self.control_hz:g} Hz; raise it or lower --control-hz")
        self._last: np.ndarray | None = None
        self._stance: np.ndarray | None = None
        self._t0 = clock()
        self._t_last = 0.0
        self._t_heartbeat = -math.inf
        self.stop_reason: str | None = None
        self.version = ""
        self.range_clamps = np.zeros((cal.n_legs, 3), dtype=int)
        self.speed_clamps = np.zeros((cal.n_legs, 3), dtype=int)
        self._warned: set = set()
        self.n_commands = 0
        self.bytes_sent = 0
        self.safe_stop_error: str | None = None
        if check_board:
            self.version = probe_board(transport)

    # ---- properties -------------------------------------------------------------------------------
    @property
    def n_legs(self) -> int:
        return self.calibration.n_legs

    @property
    def period_s(self) -> float:
        return self.period_ms / 1000.0

    @property
    def watchdog_s(self) -> float:
        """The calibration's watchdog timeout [s]; :func:`cpgait.backends.ssc32.realtime.run_realtime` enforces it."""
        return self.calibration.safety.watchdog_s

    @property
    def closed(self) -> bool:
        return self.stop_reason is not None

    @property
    def last_pulses_us(self) -> np.ndarray:
        """The pulses of the last command, ``(n_legs, 3)`` int [us] (zeros before :meth:`start`)."""
        if self._last is None:
            return np.zeros((self.n_legs, 3), dtype=int)
        return self._last.copy()

    # ---- the safety pipeline ----------------------------------------------------------------------
    def limit(self, q_ref: np.ndarray) -> np.ndarray:
        """Pulses for ``q_ref`` ``(n_legs, 3)`` [rad] after the range and speed clamps (counted, warned)."""
        check_shape("q_ref", q_ref, (self.n_legs, 3))
        q = np.asarray(q_ref, dtype=float)
        if q.shape != (self.n_legs, 3):
            raise CpgaitError(f"q_ref has shape {q.shape}; expected ({self.n_legs}, 3)")
        if not np.all(np.isfinite(q)):
            i, j = np.argwhere(~np.isfinite(q))[0]
            raise CpgaitError(f"q_ref {self.calibration.joint_name(i, j)} = {q[i, j]} is not finite; nothing was sent")
        if self._last is None:
            raise CpgaitError("apply() before start(): the start-up ramp must run first")
        target = np.rint(self.calibration.to_pulses(q)).astype(int)
        in_range = np.clip(target, self._min, self._max)
        self._count("range", in_range != target, target, "its calibrated range")
        lo, hi = self._last - self._max_step, self._last + self._max_step
        pulses = np.clip(in_range, lo, hi)
        self._count("speed", pulses != in_range, in_range,
                    f"the speed limit {self.calibration.safety.max_speed_rad_s:g} rad/s")
        return pulses

    def _count(self, kind: str, mask: np.ndarray, target: np.ndarray, what: str) -> None:
        counts = self.range_clamps if kind == "range" else self.speed_clamps
        counts += mask
        for i, j in np.argwhere(mask):
            if (kind, i, j) not in self._warned:
                self._warned.add((kind, i, j))
                warnings.warn(f"SSC-32: {self.calibration.joint_name(i, j)} reference {target[i, j]} us clamped "
                              f"to {what} (warned once per joint; counts in metrics.json)", SafetyClampWarning,
                              stacklevel=3)

    def _send(self, pulses: np.ndarray, time_ms: int | None) -> None:
        """The final gate: every pulse inside its calibrated range (or every one 0 = off), then write."""
        pulses = np.asarray(pulses, dtype=int)
        off = np.all(pulses == PULSE_OFF)
        if not off and np.any((pulses < self._min) | (pulses > self._max)):
            i, j = np.argwhere((pulses < self._min) | (pulses > self._max))[0]
            raise CpgaitError(f"internal safety gate: {self.calibration.joint_name(i, j)} pulse {pulses[i, j]} us "
                              f"is outside [{self._min[i, j]}, {self._max[i, j]}]; nothing was sent")
        data = group_move(dict(zip(self._channels.ravel().tolist(), pulses.ravel().tolist())), time_ms)
        with self._lock:
            if self.closed:
                raise CpgaitError(f"SSC-32 backend stopped ({self.stop_reason}); nothing was sent")
            self.transport.write(data)
            self._last = pulses.copy()
            self._t_last = self._clock() - self._t0
            self.n_commands += 1
            self.bytes_sent += len(data)

    # ---- the backend interface --------------------------------------------------------------------
    def start(self, q_stance: np.ndarray) -> np.ndarray:
        """Ramp slowly from the servos' queried pose to ``q_stance`` ``(n_legs, 3)`` [rad]; return its pulses.

        The stance must lie inside the calibrated range (else a CpgaitError before anything moves).
        Ramp speed: the calibration's ``startup_speed_rad_s``; one group move per control period.
        """
        if self._last is not None:
            raise CpgaitError("start() was already called")
        check_shape("q_stance", q_stance, (self.n_legs, 3))
        q = np.asarray(q_stance, dtype=float).reshape(self.n_legs, 3)
        if not np.all(np.isfinite(q)):
            raise CpgaitError("q_stance is not finite; nothing was sent")
        stance = np.rint(self.calibration.to_pulses(q)).astype(int)
        bad = (stance < self._min) | (stance > self._max)
        if np.any(bad):
            i, j = np.argwhere(bad)[0]
            raise CpgaitError(f"stance pose {self.calibration.joint_name(i, j)} = {q[i, j]:.4g} rad is {stance[i, j]} us, "
                              f"outside its calibrated range [{self._min[i, j]}, {self._max[i, j]}]; nothing was sent")
        current = self.query_pulses()
        off = current == PULSE_OFF
        if np.any(off):
            names = ", ".join(self.calibration.joint_name(i, j) for i, j in np.argwhere(off))
            warnings.warn(f"SSC-32: servos {names} report no pulse (off since power-up, position unknown); "
                          f"they go to the stance pose directly", SafetyClampWarning, stacklevel=2)
        current = np.where(off, stance, current)
        outside = (current < self._min) | (current > self._max)
        if np.any(outside):
            names = ", ".join(self.calibration.joint_name(i, j) for i, j in np.argwhere(outside))
            warnings.warn(f"SSC-32: servos {names} sit outside their calibrated range; the ramp starts at the "
                          f"nearest limit", SafetyClampWarning, stacklevel=2)
            current = np.clip(current, self._min, self._max)
        self._last = current  # the ramp starts where the servos are (nothing sent yet)
        self.ramp_to(stance, self.calibration.safety.startup_speed_rad_s, first=True)
        self._stance = stance
        return stance.copy()

    def ramp_to(self, goal_us: np.ndarray, speed_rad_s: float, first: bool = False) -> None:
        """Move every joint from the last pulses to ``goal_us`` ``(n_legs, 3)`` [us] at ``speed_rad_s``.

        One group move per control period, all joints arriving together; blocks until done.
        """
        speed = check_range("speed_rad_s", speed_rad_s, 0.0, self.calibration.safety.max_speed_rad_s, lo_open=True)
        if self._last is None:
            raise CpgaitError("ramp_to() before start(): the start-up ramp must run first")
        goal = np.asarray(goal_us, dtype=int).reshape(self.n_legs, 3)
        steps = ramp_pulses(self._last, goal, speed * self.calibration.us_per_rad * self.period_s)
        if first and not steps:
            steps = [goal]  # always tell the board where the servos are
        deadline = self._clock()
        for pulses in steps:
            self._sleep_until(deadline)
            self._send(pulses, self.period_ms)
            deadline += self.period_s
        self._sleep_until(deadline)

    def move_pulses(self, pulses_us: np.ndarray, time_ms: int) -> int:
        """One group move to ``pulses_us`` ``(n_legs, 3)`` [us] (inside the calibrated range, else an error).

        ``time_ms`` is raised so that no joint exceeds ``max_speed_rad_s``; returns the ``T`` used.
        """
        if self._last is None:
            raise CpgaitError("move_pulses() before start(): the start-up ramp must run first")
        pulses = np.asarray(pulses_us, dtype=int).reshape(self.n_legs, 3)
        speed = self.calibration.safety.max_speed_rad_s * self.calibration.us_per_rad / 1000.0  # us per ms
        needed = int(np.ceil(np.max(np.abs(pulses - self._last) / speed)))
        t_ms = min(max(int(time_ms), needed, 1), TIME_MAX_MS)
        self._send(pulses, t_ms)
        return t_ms

    def apply(self, q_ref: np.ndarray) -> np.ndarray:
        """Send one control step: ``q_ref`` ``(n_legs, 3)`` [rad]; return the pulses sent ``(n_legs, 3)`` int."""
        if self.closed:
            raise CpgaitError(f"SSC-32 backend stopped ({self.stop_reason}); nothing was sent")
        pulses = self.limit(q_ref)
        now = self._clock() - self._t0
        if self.heartbeat_s and now - self._t_heartbeat >= self.heartbeat_s:
            self._t_heartbeat = now
            self._heartbeat()  # before the move: a board that reset must not get it (it would jump)
        self._send(pulses, self.period_ms)
        return pulses

    def read(self, query: bool = False) -> Ssc32State:
        """The last pulses sent, or (``query=True``) the pulses the board reports now (one ``QP`` per servo)."""
        pulses = self.query_pulses() if query else self.last_pulses_us
        q = np.where(pulses == PULSE_OFF, np.nan, self.calibration.to_angles(pulses))
        return Ssc32State(t_s=self._t_last, pulses_us=pulses, q_rad=q)

    def close(self, reason: str = "closed") -> None:
        """Send the safe pose (stance or servos off) if anything was sent, then close the port. Idempotent.

        Safe from any thread; never raises: a failed safe-pose write is kept in ``safe_stop_error``.
        """
        with self._lock:
            if self.closed:
                return
            try:
                if self.n_commands:
                    self._safe_pose()
            except CpgaitError as exc:
                self.safe_stop_error = str(exc)
                warnings.warn(f"SSC-32: the safe pose could not be sent: {exc}", RuntimeWarning, stacklevel=2)
            finally:
                self.stop_reason = reason
                self.transport.close()

    def _safe_pose(self) -> None:
        mode = self.calibration.safety.safe_mode
        if mode == "off":
            self._send(np.zeros_like(self._last), None)
            return
        if self._stance is None:  # stopped during the start-up ramp: the board holds the last pose
            return
        speed = self.calibration.safety.max_speed_rad_s * self.calibration.us_per_rad / 1000.0  # us per ms
        t_ms = int(np.ceil(np.max(np.abs(self._stance - self._last) / speed)))
        self._send(self._stance, min(max(t_ms, self.period_ms), TIME_MAX_MS))

    def __enter__(self) -> "Ssc32Backend":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        self.close("exception" if exc_type is not None else "closed")

    # ---- queries ----------------------------------------------------------------------------------
    def query_pulses(self) -> np.ndarray:
        """Each servo's pulse as the board reports it (``QP``), ``(n_legs, 3)`` int [us]; 0 = off."""
        out = np.zeros((self.n_legs, 3), dtype=int)
        with self._lock:
            self.transport.reset_input()
            for (i, j), ch in np.ndenumerate(self._channels):
                self.transport.write(query_pulse(ch))
                reply = read_reply(self.transport, 1)
                if not reply:
                    raise CpgaitError(f"the SSC-32 on {self.transport.name} did not answer 'QP {ch}' "
                                      f"within {self.transport.timeout_s:g} s")
                out[i, j] = 10 * reply[0]
        return out

    def query_moving(self) -> bool:
        """True while the board is still executing a move (``Q`` answers ``+``)."""
        with self._lock:
            self.transport.reset_input()
            self.transport.write(query_status())
            reply = read_reply(self.transport, 1)
        if reply not in (b"+", b"."):
            raise CpgaitError(f"the SSC-32 on {self.transport.name} answered {reply!r} to 'Q' "
                              f"within {self.transport.timeout_s:g} s; '+' or '.' was expected")
        return reply == b"+"

    def _heartbeat(self) -> None:
        ch = int(self._channels.flat[0])
        with self._lock:
            self.transport.reset_input()
            self.transport.write(query_pulse(ch))
            reply = read_reply(self.transport, 1)
        if not reply:
            raise CpgaitError(f"the SSC-32 on {self.transport.name} stopped answering "
                              f"(no reply to 'QP {ch}' within {self.transport.timeout_s:g} s)")
        if reply[0] == 0 and self._last.flat[0] != PULSE_OFF:
            raise CpgaitError(f"the SSC-32 on {self.transport.name} reports channel {ch} off: the board reset "
                              f"(servo power brown-out?)")

    def _sleep_until(self, deadline: float) -> None:
        dt = deadline - self._clock()
        if dt > 0:
            self._sleep(dt)

    def trace_fields(self) -> dict:
        """The last pulses as ``trace.csv`` columns: ``{"pulse_<leg>_<joint>": us}`` in leg x joint order."""
        names = leg_names(self.n_legs)
        p = self.last_pulses_us
        return {f"pulse_{names[i]}_{JOINTS[j]}": int(p[i, j]) for i in range(self.n_legs) for j in range(3)}

    def metrics(self) -> dict:
        """Numbers for ``metrics.json``: clamp counts (total and per joint), commands, bytes, stop reason."""
        names = [self.calibration.joint_name(i, j) for i in range(self.n_legs) for j in range(3)]
        return {
            "ssc32_range_clamps": int(self.range_clamps.sum()),
            "ssc32_speed_clamps": int(self.speed_clamps.sum()),
            "ssc32_range_clamps_per_joint": {n: int(c) for n, c in zip(names, self.range_clamps.ravel()) if c},
            "ssc32_speed_clamps_per_joint": {n: int(c) for n, c in zip(names, self.speed_clamps.ravel()) if c},
            "ssc32_commands": self.n_commands,
            "ssc32_bytes_sent": self.bytes_sent,
            "ssc32_version": self.version,
            "ssc32_port": self.transport.name,
            "ssc32_stop_reason": self.stop_reason,
            "ssc32_safe_stop_error": self.safe_stop_error,
        }


def read_reply(transport: Transport, n: int) -> bytes:
    """Up to ``n`` reply bytes, skipping stray CR / LF (no valid one-byte reply is 10 or 13)."""
    out = b""
    deadline = time.monotonic() + transport.timeout_s
    while len(out) < n:
        chunk = transport.read(n - len(out))
        if not chunk:
            break
        out += chunk.replace(b"\r", b"").replace(b"\n", b"")
        if time.monotonic() > deadline:
            break
    return out


def probe_board(transport: Transport) -> str:
    """Check that an SSC-32 answers (``VER``, then ``Q``); return its version string (may be empty)."""
    transport.reset_input()
    transport.write(query_version())
    version = transport.read_until(CR).decode("ascii", "replace").strip()
    transport.reset_input()
    transport.write(query_status())
    reply = read_reply(transport, 1)
    if not reply and not version:
        raise CpgaitError(f"no answer from an SSC-32 on {transport.name} within {transport.timeout_s:g} s "
                          f"(is the board powered, and set to this baud rate?)")
    if reply not in (b"+", b"."):
        raise CpgaitError(f"the device on {transport.name} answered {reply!r} to 'Q' ('+' or '.' expected); "
                          f"is it an SSC-32, at this baud rate?")
    return version


def check_link_capacity(n_servos: int, control_hz: float, baud: int) -> None:
    """Raise if group moves of ``n_servos`` at ``control_hz`` need more than 80 % of ``baud``."""
    need = command_bytes_per_second(n_servos, control_hz) + 10.0  # + the heartbeat query
    have = baud / BITS_PER_BYTE
    if need > 0.8 * have:
        raise CpgaitError(f"--control-hz {control_hz:g} with {n_servos} servos needs up to {need:.0f} bytes/s, "
                          f"more than 80 % of what {baud} baud carries ({have:.0f} bytes/s); "
                          f"use a higher baud rate or a lower rate")


def from_config(cfg, robot) -> Ssc32Backend:
    """The backend of a resolved :class:`~cpgait.pipeline.config.WalkConfig` on ``robot``: its
    calibration (default the robot's), port or dry-run file, baud, control rate and safe mode; a dry
    run on a simulated clock, which writes its byte stream without waiting."""
    kw = {}
    if cfg.dry_run:
        clock = SimulatedClock()
        kw = {"clock": clock.now, "sleep": clock.sleep}
    return open_ssc32(cfg.calibration or default_calibration_path(robot.name), cfg.port, baud=int(cfg.baud),
                      control_hz=cfg.control_hz, dry_run=cfg.dry_run, n_legs=robot.n_legs,
                      safe_mode=cfg.safe_mode, **kw)


def open_ssc32(calibration: Calibration | str | os.PathLike, port: str | None = None, *, baud: int = 115200,
               control_hz: float = 50.0, timeout_s: float = 0.1, dry_run: str | os.PathLike | None = None,
               n_legs: int | None = None, safe_mode: str | None = None, heartbeat_s: float = 1.0,
               clock: Callable[[], float] = time.monotonic, sleep: Callable[[float], None] = time.sleep) -> Ssc32Backend:
    """Validate everything, then open the port (or the ``dry_run`` file) and probe the board.

    ``calibration``: a :class:`Calibration` or a TOML path. Exactly one of ``port`` and ``dry_run``.
    ``n_legs``: the walking robot's leg count, checked against the calibration. ``safe_mode``
    overrides the calibration's (``"stance"`` or ``"off"``). A dry run plays a board whose servos
    sit at their neutral pulses. Every problem is a one-line CpgaitError before any servo moves.
    """
    cal = calibration if isinstance(calibration, Calibration) else load_calibration(calibration)
    if n_legs is not None and n_legs != cal.n_legs:
        raise CpgaitError(f"calibration {cal.source} is for {cal.n_legs} legs ({cal.robot}); the robot has {n_legs}")
    if safe_mode is not None:
        check_choice("safe_mode", safe_mode, ("stance", "off"))
        cal = replace(cal, safety=replace(cal.safety, safe_mode=safe_mode))
    if (port is None) == (dry_run is None):
        raise CpgaitError("the ssc32 backend needs exactly one of --port PORT and --dry-run FILE")
    check_baud(baud)
    check_range("timeout_s", timeout_s, 0.001, 5.0)
    check_link_capacity(cal.n_legs * 3, check_range("control_hz", control_hz, 1.0, 500.0), baud)
    if dry_run is not None:
        initial = dict(zip(cal.channels.ravel().tolist(), cal.neutral_us.ravel().tolist()))
        transport = DryRunTransport(dry_run, clock=clock, initial_pulses_us=initial, timeout_s=timeout_s)
    else:
        transport = SerialTransport(port, baud, timeout_s)
    try:
        return Ssc32Backend(cal, transport, control_hz, baud=baud, clock=clock, sleep=sleep, heartbeat_s=heartbeat_s)
    except BaseException:
        transport.close()
        raise
