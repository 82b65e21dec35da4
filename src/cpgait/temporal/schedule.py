"""Gait changes at run time: a schedule of phase-offset targets with optional soft transitions.

The ACPO network's differential form keeps every node's phase continuous even when the target
offsets jump (section 4.1: "there will be always a continuous trajectory for the phase component
of q vector, even for abrupt phase reference changes"). A soft transition additionally blends the
targets over ``transition_s``: each leg's offset moves along the shorter arc from the old target
to the new one, so the blended targets stay a consistent gait at every instant.

**The one rule for beta changes** (:func:`beta_at_touchdown`, used by ``cpgait cpg`` and by a walk):
a leg takes a new support factor at its next touch-down, the step where its raw phase wraps from
near 1 to near 0. There Eq. 4.1 gives c = 0 for every beta, so the companded phase, and with it
every foot target and joint reference, stays continuous; legs therefore switch one by one, each at
its own touch-down, not all at the switch time.

After a gait switch without its own beta, the beta in force stays when the new gait allows it,
else the new gait's default (:func:`gait_betas`, which :func:`cpgait.pipeline.config.resolve` calls).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from ..errors import CpgaitError, check_range


@njit(cache=True)
def blend_into(old, new, s, out):
    """Offsets ``out`` (N,) a fraction ``s`` in [0, 1] of the way from ``old`` to ``new`` (N,) along
    the shorter arc, in [0, 1) (a soft transition's targets)."""
    for i in range(old.shape[0]):
        d = (new[i] - old[i] + 0.5) % 1.0 - 0.5
        out[i] = (old[i] + s * d) % 1.0


def blend_offsets(old: np.ndarray, new: np.ndarray, s: float) -> np.ndarray:
    """Offsets a fraction ``s`` in [0, 1] of the way from ``old`` to ``new`` along the shorter arc, in [0, 1)."""
    old = np.ascontiguousarray(old, dtype=float)
    out = np.empty_like(old)
    blend_into(old, np.ascontiguousarray(new, dtype=float), float(s), out)
    return out


@njit(cache=True)
def schedule_index(change_t, change_transition, t):
    """Index of the offset set in force at ``t`` [s] (0: the initial one, ``c + 1``: after change
    ``c``) and the blend fraction towards the next set while a soft transition runs (-1: none);
    ``change_t``, ``change_transition`` (C,) [s]: the changes' times and transition times."""
    j = 0
    for c in range(change_t.shape[0]):
        if t < change_t[c]:
            break
        tr = change_transition[c]
        if tr > 0.0 and t < change_t[c] + tr:
            return j, (t - change_t[c]) / tr
        j = c + 1
    return j, -1.0


@njit(cache=True)
def beta_target(beta0, change_t, change_beta, t):
    """The support factor scheduled at ``t`` [s]: the last change's (``change_beta`` (C,), NaN =
    unchanged) at or before ``t``, else ``beta0``."""
    b = beta0
    for c in range(change_t.shape[0]):
        if t < change_t[c]:
            break
        if not math.isnan(change_beta[c]):
            b = change_beta[c]
    return b


@dataclass(frozen=True)
class GaitChange:
    """At ``t_s`` [s] switch the targets to ``offsets`` ``(N,)``, blended over ``transition_s`` [s]."""

    t_s: float
    offsets: tuple[float, ...]
    transition_s: float = 0.0
    beta: float | None = None
    gait: str | None = None

    def __post_init__(self):
        check_range("switch time", self.t_s, lo=0.0)
        check_range("transition time", self.transition_s, lo=0.0)


@dataclass(frozen=True)
class GaitSchedule:
    """Initial offsets and a time-ordered list of :class:`GaitChange`."""

    initial: tuple[float, ...]
    changes: tuple[GaitChange, ...] = ()

    def __post_init__(self):
        times = [c.t_s for c in self.changes]
        if times != sorted(times):
            raise CpgaitError("gait changes must be given in time order")
        for c in self.changes:
            if len(c.offsets) != len(self.initial):
                raise CpgaitError(f"a gait change at t = {c.t_s:g} s has {len(c.offsets)} offsets, "
                                  f"the robot has {len(self.initial)} legs")
        # the offsets as read-only arrays, built once: offsets_at runs every control step and its
        # callers memoise by identity (ACPOSource.terms)
        arrays = [np.array(o, dtype=float) for o in (self.initial, *(c.offsets for c in self.changes))]
        for a in arrays:
            a.flags.writeable = False
        object.__setattr__(self, "_arrays", tuple(arrays))
        object.__setattr__(self, "_times", np.array([c.t_s for c in self.changes], dtype=float))
        object.__setattr__(self, "_transitions", np.array([c.transition_s for c in self.changes], dtype=float))
        object.__setattr__(self, "_betas", np.array([np.nan if c.beta is None else c.beta for c in self.changes],
                                                    dtype=float))

    def kernel_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(change times (C,) [s], transition times (C,) [s], betas (C,) (NaN = unchanged),
        offsets (C + 1, N))``: the schedule as :func:`schedule_index` and :func:`beta_target` read it."""
        return self._times, self._transitions, self._betas, np.stack(self._arrays)

    def offsets_at(self, t: float) -> np.ndarray:
        """Target offsets ``(N,)`` at time ``t`` [s] (read-only: the same array while they hold)."""
        j, s = schedule_index(self._times, self._transitions, float(t))
        return self._arrays[j] if s < 0.0 else blend_offsets(self._arrays[j], self._arrays[j + 1], s)

    def steady_until(self, t: float) -> float:
        """The time [s] up to which :meth:`offsets_at` and :meth:`beta_at` keep their values at ``t``:
        the next change's time (``inf`` after the last), or ``t`` itself while a soft transition blends."""
        for c in self.changes:
            if t < c.t_s:
                return c.t_s
            if c.transition_s > 0.0 and t < c.t_s + c.transition_s:
                return t
        return math.inf

    def since(self, t: float, beta0: float) -> tuple["GaitSchedule", float]:
        """The same schedule for times ``>= t`` [s] without the changes it no longer needs: those
        before the last change fully in force at ``t`` (its time plus its transition passed), which
        becomes the initial state. Returns ``(schedule, beta0)``, ``beta0`` the support factor of
        the new initial state."""
        j = -1
        for i, c in enumerate(self.changes):
            if c.t_s + c.transition_s <= t:
                j = i
        if j < 0:
            return self, float(beta0)
        c = self.changes[j]
        return GaitSchedule(c.offsets, self.changes[j + 1:]), self.beta_at(c.t_s, beta0)

    def beta_at(self, t: float, beta0: float) -> float:
        """The support factor in force at ``t`` (changes with a ``beta`` take effect at their time)."""
        return float(beta_target(float(beta0), self._times, self._betas, float(t)))


@njit(cache=True)
def beta_at_touchdown(prev_phase, phase, beta, target, out):
    """The one rule for a beta change: ``out[i] = target`` for every leg ``i`` that touched down
    during the step (its raw phase wrapped: ``phase[i] < prev_phase[i] - 0.5``), else ``beta[i]``.

    Args:
        prev_phase: ``(N,)`` raw phase in [0, 1) at the previous step.
        phase: ``(N,)`` raw phase in [0, 1) now.
        beta: ``(N,)`` support factor each leg used until now.
        target: the support factor in force now (:meth:`GaitSchedule.beta_at`).
        out: ``(N,)`` float64, written: each leg's support factor from now on (may be ``beta`` itself).

    Returns the number of legs that changed their beta in this step. Element-wise, so any
    C-contiguous arrays of one shape work (ravel a batch ``(B, N)``).
    """
    n_changed = 0
    for i in range(phase.shape[0]):
        b = beta[i]
        if b != target and phase[i] < prev_phase[i] - 0.5:
            out[i] = target
            n_changed += 1
        else:
            out[i] = b
    return n_changed


def gait_betas(gait: str, beta: float | None, n_legs: int, switch_to: str | None = None,
               switch_beta: float | None = None, names: tuple[str, str] = ("beta", "switch_beta"),
               own: dict | None = None) -> tuple[float, float | None]:
    """The support factors a gait (and an optional switch) will use on ``n_legs`` legs, checked
    against each gait's range: ``(beta, switch_beta)``.

    ``beta``: the given one, else the robot's own default of the gait (``own``: gait -> beta, a
    robot's ``gait_beta``), else the gait's. ``switch_beta`` (``None`` without a switch): the given
    one, else ``beta`` when ``switch_to`` allows it, else that gait's default (the robot's own
    first). ``names``: how the messages call the two values (field names or CLI flags).
    """
    from ..gaits import get_gait

    own = own or {}
    g = get_gait(gait)
    b = g.check(own.get(gait, g.default_beta) if beta is None else beta, n_legs, names[0])
    if switch_to is None:
        if switch_beta is not None:
            raise CpgaitError(f"{names[1]} = {switch_beta!r} needs a gait switch (switch_to)")
        return b, None
    new = get_gait(switch_to)
    if switch_beta is None:
        lo, hi = new.beta_range
        switch_beta = b if lo <= b <= hi else own.get(switch_to, new.default_beta)
    return b, new.check(switch_beta, n_legs, names[1])


def gait_schedule(gait: str, beta: float | None, n_legs: int, *, switch_to: str | None = None,
                  switch_at_s: float | None = None, switch_beta: float | None = None,
                  transition_s: float = 0.0) -> tuple[GaitSchedule, float]:
    """Validate a gait (and an optional switch) for ``n_legs`` legs; return the schedule and the initial beta.

    After a switch, beta is ``switch_beta`` if given, else the current beta when the new gait allows
    it, else the new gait's default.
    """
    from ..gaits import get_gait

    if (switch_to is None) != (switch_at_s is None):
        raise CpgaitError("--switch-to and --switch-at must be given together")
    b, b2 = gait_betas(gait, beta, n_legs, switch_to, switch_beta)
    changes = ()
    if switch_to is not None:
        new = get_gait(switch_to)
        changes = (GaitChange(switch_at_s, tuple(new.offsets(b2, n_legs)), transition_s, b2, new.name),)
    return GaitSchedule(tuple(get_gait(gait).offsets(b, n_legs)), changes), b
