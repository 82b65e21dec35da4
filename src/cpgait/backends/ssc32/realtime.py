"""A fixed-rate control loop on the monotonic clock, for any real-time backend (:mod:`cpgait.backends.contract`).

    stats = run_realtime(step_fn, period_s=0.02, n_steps=1500, backend=backend, on_step=record)

Step ``k`` is due at ``t0 + k * period_s`` (``t0``: when the loop starts). The loop sleeps until
that deadline, calls ``q_ref = step_fn(k, t_s)`` with the controller time ``t_s = k * period_s``,
sends it with ``backend.apply(q_ref)`` (skipped when ``step_fn`` returns None) and calls
``on_step(k, t_s, q_ref)`` (e.g. to write a trace row; ``backend.last_pulses_us`` holds the pulses).

Deadline misses: a step that finishes after the next step's deadline is a miss. The loop then
does not try to catch up (a burst of commands would move the servos faster than planned): the
following deadlines are re-based on the current time, so wall time slips and the controller
time stays uniform. ``max_lateness_s`` is the largest delay of a step's start past its deadline.

Stopping: Ctrl-C ends the loop with ``stop_reason = "interrupted"`` and returns the stats; an
exception (a failed write, a board that stopped answering, a bug) or a watchdog trip (no completed
step for ``watchdog_s``, checked by a separate thread that closes the backend itself, so the safe
pose goes out even while the main thread hangs) raises :class:`RealtimeAborted` (a CpgaitError
carrying the stats) for CpgaitError / OSError causes, and re-raises anything else. In every
abnormal case ``backend.close(reason)`` runs first (the safe pose). On normal completion the
backend is left open: the caller closes it (``with backend:``).
"""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass
from typing import Any, Callable

from ...errors import CpgaitError, check_positive
from ..contract import Backend


@dataclass(frozen=True)
class RealtimeStats:
    """How a real-time run went: deadline misses, worst lateness [s], steps done, why it stopped."""

    deadline_misses: int
    max_lateness_s: float
    steps_done: int
    stop_reason: str
    wall_time_s: float = 0.0

    def as_metrics(self) -> dict:
        """The stats as ``metrics.json`` entries."""
        return {"deadline_misses": self.deadline_misses, "max_lateness_ms": 1000.0 * self.max_lateness_s,
                "steps_done": self.steps_done, "stop_reason": self.stop_reason, "wall_time_s": self.wall_time_s}


class RealtimeAborted(CpgaitError):
    """The loop stopped on an error or a watchdog trip; ``stats`` says how far it got."""

    def __init__(self, message: str, stats: RealtimeStats):
        super().__init__(message)
        self.stats = stats


class Watchdog:
    """Calls ``on_trip()`` once from its own thread if :meth:`kick` is not called for ``timeout_s``."""

    def __init__(self, timeout_s: float, on_trip: Callable[[], None], clock: Callable[[], float] = time.monotonic):
        self.timeout_s = check_positive("watchdog_s", timeout_s)
        self._on_trip, self._clock = on_trip, clock
        self._last = clock()
        self._stop = threading.Event()
        self.tripped = False
        self._thread = threading.Thread(target=self._run, name="cpgait-watchdog", daemon=True)

    def __enter__(self) -> "Watchdog":
        self._last = self._clock()
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        self._thread.join(timeout=1.0)

    def kick(self) -> None:
        self._last = self._clock()

    def _run(self) -> None:
        while not self._stop.wait(self.timeout_s / 5.0):
            if self._clock() - self._last > self.timeout_s:
                self.tripped = True
                self._on_trip()
                return


def run_realtime(step_fn: Callable[[int, float], Any], period_s: float, n_steps: int, backend: Backend,
                 on_step: Callable[[int, float, Any], None] | None = None, *, watchdog_s: float | None = None,
                 clock: Callable[[], float] = time.monotonic,
                 sleep: Callable[[float], None] = time.sleep) -> RealtimeStats:
    """Run ``n_steps`` steps at ``period_s`` (module docstring); return :class:`RealtimeStats`.

    ``backend``: a real-time device of the contract (:mod:`cpgait.backends.contract`: ``apply``,
    ``close(reason)``, ``watchdog_s``). ``watchdog_s``: default the backend's; None there too means
    no watchdog. It must exceed two periods.
    """
    period = check_positive("period_s", period_s)
    if int(n_steps) != n_steps or n_steps < 0:
        raise CpgaitError(f"n_steps = {n_steps!r} is not allowed; an integer >= 0 is required")
    if watchdog_s is None:
        watchdog_s = backend.watchdog_s
    if watchdog_s is not None and watchdog_s <= 2 * period:
        raise CpgaitError(f"watchdog_s = {watchdog_s:g} s is not allowed; more than two periods "
                          f"({2 * period:g} s) is required")
    misses, max_late, done = 0, 0.0, 0
    t_start = clock()

    def stats(reason: str) -> RealtimeStats:
        return RealtimeStats(misses, max_late, done, reason, clock() - t_start)

    def trip() -> None:
        backend.close(f"watchdog: no control step for {watchdog_s:g} s")

    dog = Watchdog(watchdog_s, trip, clock) if watchdog_s is not None else None
    try:
        if dog is not None:
            dog.__enter__()
        t0 = clock()
        for k in range(int(n_steps)):
            deadline = t0 + k * period
            now = clock()
            if deadline > now:
                sleep(deadline - now)
                now = clock()
            max_late = max(max_late, now - deadline)
            t_s = k * period
            q_ref = step_fn(k, t_s)
            if q_ref is not None:
                backend.apply(q_ref)
            if on_step is not None:
                on_step(k, t_s, q_ref)
            done = k + 1
            if dog is not None:
                dog.kick()
            end = clock()
            if end > deadline + period:
                misses += 1
                t0 = end - (k + 1) * period  # re-base: the next step is due now, no catch-up burst
        return stats("completed")
    except KeyboardInterrupt:
        backend.close("interrupted (Ctrl-C)")
        return stats("interrupted")
    except (CpgaitError, OSError) as exc:
        if dog is not None and dog.tripped:
            reason = f"watchdog: no control step for {watchdog_s:g} s"
        else:
            reason = f"error: {exc}"
        backend.close(reason)
        raise RealtimeAborted(f"real-time loop stopped after {done} steps: {reason.removeprefix('error: ')}",
                              stats(reason)) from None
    except BaseException:
        backend.close("exception")
        raise
    finally:
        if dog is not None:
            dog.__exit__(None, None, None)
