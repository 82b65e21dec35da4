"""The one contract between a walk and the backend of its plant.

The kinematic walker needs no backend (its plant is compiled into the step loop: a walk without a
backend, ``None``); every other plant has a backend, a subclass of :class:`Backend`, that says what
it offers by four capabilities, class attributes a walk reads instead of asking which methods a
backend happens to define (:class:`cpgait.pipeline.walk.Walk` and
:func:`cpgait.backends.ssc32.realtime.run_realtime` read only this contract):

- ``compiled_plant`` (MuJoCo; True for a backend that sets ``plant``): ``plant``, a
  :class:`cpgait.backends.plants.Plant` the step loop drives in place of the kinematic walker, and
  ``sense``, its :class:`~cpgait.backends.plants.Sense` buffers; it senses forces, so the run
  records the physics arrays. ``advanced(n)`` is told how many control periods the loop took, a stop code of the loop
  goes to ``stop_for(status)`` (which raises), and a stop found before the loop ran (while
  settling) is ``pending_stop``, which the walk raises at its first step.
- ``renders`` (MuJoCo): a video when one was asked for; frames due at ``next_frame_t`` [s] (-1:
  none due), rendered by ``capture(t, planned)``.
- ``can_push`` (MuJoCo): ``push(dv_world)`` changes the body's velocity (``cpgait view``'s push).
- ``realtime`` (SSC-32): a device stepped once per period, beside the kinematic walker, on
  ``clock`` / ``sleep`` (None: the monotonic clock) by
  :func:`~cpgait.backends.ssc32.realtime.run_realtime`: ``apply(q_ref)`` sends one step's joint
  references ``(N, 3)`` [rad], ``last_pulses_us`` ``(N, 3)`` int [us] is what it sent (the trace's
  ``pulses``), ``watchdog_s`` [s] is the longest it may go without a step (None: no watchdog).

Every backend has ``name``, ``start(q0)`` (the start pose ``(N, 3)`` [rad]), ``energy_j`` (the
servos' positive work since the start [J], 0 where it is not measured), ``metrics()`` (what it adds
to ``metrics.json``) and ``close()`` (idempotent). The defaults below are those of a backend
without the capability.
"""

from __future__ import annotations


class Backend:
    """The defaults of the contract (module docstring): no capability."""

    name: str = ""
    #: A video: ``next_frame_t``, ``capture``.
    renders: bool = False
    #: A push of the body: ``push``.
    can_push: bool = False
    #: A real-time device: ``apply``, ``clock``, ``sleep``, ``last_pulses_us``, ``watchdog_s``.
    realtime: bool = False

    plant = None
    sense = None
    pending_stop = None
    next_frame_t: float = -1.0
    clock = None
    sleep = None
    last_pulses_us = None
    watchdog_s: float | None = None
    energy_j: float = 0.0

    @property
    def compiled_plant(self) -> bool:
        """A compiled plant of its own, which senses forces (``plant`` set): ``plant``, ``sense``,
        ``advanced``, ``stop_for``, ``pending_stop``."""
        return self.plant is not None

    def start(self, q0) -> None:   # pragma: no cover - every backend defines it
        raise NotImplementedError

    def advanced(self, n_periods: int) -> None:
        """The step loop took ``n_periods`` control periods of the plant."""

    def stop_for(self, status: int) -> None:
        """Raise the stop the step loop's status code > 0 stands for."""
        raise RuntimeError(f"backend {self.name!r}: the step loop stopped with status {status}")

    def capture(self, t: float, planned=None) -> None:
        """Render the video frame of time ``t`` [s] (``planned``: each leg's planned support)."""

    def push(self, dv_world) -> float:
        """Change the body's velocity by ``dv_world`` (3,) [m/s]; returns the impulse [N s]."""
        raise NotImplementedError(f"backend {self.name!r} cannot be pushed")

    def apply(self, q_ref):
        """Send one real-time step's joint references ``q_ref`` ``(N, 3)`` [rad]."""
        raise NotImplementedError(f"backend {self.name!r} is not a real-time device")

    def metrics(self) -> dict:
        """What the backend adds to the run's ``metrics.json``."""
        return {}

    def close(self) -> None:
        """Release the device or the model (idempotent)."""
