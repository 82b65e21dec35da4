"""The one contract between a walk and the backend of its plant.

The kinematic walker needs no backend (its plant is compiled into the step loop); every other
plant has a backend, a subclass of :class:`Backend`, that says what it offers by these attributes
and methods instead of by which of them it happens to define. :class:`cpgait.pipeline.walk.Walk`
reads only these.

- a **compiled plant** (MuJoCo): ``plant`` (a :class:`cpgait.backends.plants.Plant` the step loop
  drives) and ``sense`` (its :class:`~cpgait.backends.plants.Sense` buffers); the run then records
  the physics arrays. ``advanced(n)`` is told how many control periods the loop took, a stop code
  of the loop goes to ``stop_for(status)``, a stop found before the loop ran is ``pending_stop``
  (raised by ``apply``), and a video asks for frames at ``next_frame_t`` [s] (-1: none), rendered by
  ``capture(t, planned)``;
- a **real-time** device (SSC-32): ``realtime`` True, stepped once per period on ``clock`` /
  ``sleep`` (None: the monotonic clock) by :func:`cpgait.backends.ssc32.realtime.run_realtime`.

A backend that can be pushed (MuJoCo: a body velocity change, ``cpgait view``'s push button) has
``can_push`` True and ``push(dv_world)``.

Every backend has ``name``, ``start(q0)`` (the start pose ``(N, 3)`` [rad]), ``metrics()`` (what it
adds to ``metrics.json``) and ``close()`` (idempotent).
"""

from __future__ import annotations


class Backend:
    """The defaults of the contract (module docstring): no compiled plant, not real time, no video."""

    name: str = ""
    plant = None
    sense = None
    realtime: bool = False
    clock = None
    sleep = None
    pending_stop = None
    next_frame_t: float = -1.0
    can_push: bool = False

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

    def metrics(self) -> dict:
        """What the backend adds to the run's ``metrics.json``."""
        return {}

    def close(self) -> None:
        """Release the device or the model (idempotent)."""
