"""The controller: the chapter's Fig. 11 as one object.

    temporal source (ACPO | UV | ramp | CTRNN)  -> raw phase per leg            (Eq. 1.3-1.5, 3.1)
    companding with the support factor beta     -> companded phase, stance flag (Eq. 4.1)
    spatial subsystem (parametric foot path)    -> foot targets, body frame     (section 5)
    displacement factor DF                      -> every target offset in x, y  (section 4.1)
    inverse kinematics                          -> joint references q_ref [rad]
    reference force profile                     -> what the BFP weighs with     (Eq. 5.1)

Everything carries a leading batch axis ``B`` of robots (``B = 1`` for one robot). The controller
object holds the configuration (robot, source, spatial stage, gait schedule, control period); the
run-time state is an explicit :class:`ControllerState` that :meth:`Controller.advance` maps to
the next one. Gait, beta and frequency can change while it runs (:meth:`Controller.change_gait`,
:meth:`Controller.set_frequency`); DF is part of the state, set by the caller (the PI loop).

A beta change takes effect for each leg at its next touch-down (raw phase wrapping to 0), where
Eq. 4.1 gives c = 0 for every beta, so no joint reference jumps; offset changes are absorbed by the
ACPO network's continuous phases.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from .. import _control_kernel
from ..errors import CpgaitError, check_range
from ..gaits import get_gait
from ..robots.spec import RobotSpec
from ..spatial.parametric import ParametricSpatial
from ..temporal.schedule import GaitChange, GaitSchedule

GRAVITY = 9.81


@dataclass(frozen=True)
class ControllerState:
    """Run-time state for a batch of ``B`` robots with ``N`` legs.

    Attributes:
        t: time [s].
        osc: ``(B, N, d)`` temporal-source state.
        phase: ``(B, N)`` raw phase at ``t`` (the next step compares with it to detect touch-downs).
        beta: ``(B, N)`` support factor each leg currently uses.
        tab: ``(B, N)`` int, index of each leg's foot-path table (one per beta).
        df: ``(B, 2)`` [m] displacement factor.
    """

    t: float
    osc: np.ndarray
    phase: np.ndarray
    beta: np.ndarray
    tab: np.ndarray
    df: np.ndarray

    def with_df(self, df) -> "ControllerState":
        """The same state with a new displacement factor ``(B, 2)`` or ``(2,)`` [m]."""
        return dataclasses.replace(self, df=np.broadcast_to(np.asarray(df, dtype=float), self.df.shape).copy())


@dataclass(frozen=True)
class ControlOutput:
    """One control step's output (all arrays have the batch axis first).

    Attributes:
        t: time [s].
        phase: ``(B, N)`` raw phase in [0, 1).
        cphase: ``(B, N)`` companded phase.
        stance: ``(B, N)`` bool, planned support (cphase < 0.5).
        feet_body: ``(B, N, 3)`` [m] foot targets, body frame.
        q: ``(B, N, 3)`` [rad] joint references (coxa, femur, tibia).
        ref_force: ``(B, N)`` [N] reference normal force of each foot.
        clamped: ``(B, N)`` bool, targets clamped to the workspace.
        signal: ``(B, N, d)`` the temporal source's output vector.
    """

    t: float
    phase: np.ndarray
    cphase: np.ndarray
    stance: np.ndarray
    feet_body: np.ndarray
    q: np.ndarray
    ref_force: np.ndarray
    clamped: np.ndarray
    signal: np.ndarray


def reference_weights(cphase: np.ndarray, slope: float) -> np.ndarray:
    """Per-leg load share profile in [0, 1] ``(..., N)``: 1 in support, 0 in transfer, with linear
    ramps of width ``slope`` (companded-phase units) after touch-down and before lift-off."""
    c = np.asarray(cphase)
    if slope <= 0.0:
        return (c < 0.5).astype(float)
    w = np.minimum(1.0, np.minimum(c, 0.5 - c) / slope)
    return np.where(c < 0.5, np.maximum(w, 0.0), 0.0)


def reference_forces(cphase: np.ndarray, slope: float, weight_n: float) -> np.ndarray:
    """Reference normal forces ``(..., N)`` [N]: the robot's weight shared in proportion to
    :func:`reference_weights` (the BFP's weights, section 5.1)."""
    w = reference_weights(cphase, slope)
    total = w.sum(axis=-1, keepdims=True)
    return np.where(total > 0, weight_n * w / np.where(total > 0, total, 1.0), 0.0)


class Controller:
    """Temporal source -> companding -> spatial stage -> DF -> IK, for a batch of robots.

    Args:
        robot: the robot.
        source: a temporal source (:mod:`cpgait.temporal.sources`).
        spatial: the spatial stage: an object with ``neutral_body`` ``(N, 3)``, ``table_index(beta) -> int``
            and ``solve(cphase (B, N), tab (B, N), df (B, 2), signal (B, N, d)) -> SpatialOutput``
            (:class:`~cpgait.spatial.parametric.ParametricSpatial`; a neural stage has the same interface).
        schedule: initial phase offsets and planned gait changes.
        beta: the initial support factor.
        dt: control period [s].
        force_slope: width of the reference-force ramps, in companded phase (default 0.1 = a fifth
            of the support half).
        batch: number of robots ``B``.
    """

    def __init__(self, robot: RobotSpec, source, spatial: ParametricSpatial, schedule: GaitSchedule,
                 beta: float, dt: float, force_slope: float = 0.1, batch: int = 1):
        self.robot = robot
        self.source = source
        self.spatial = spatial
        self.schedule = schedule
        self.beta0 = check_range("beta", beta, 0.0, 1.0, lo_open=True, hi_open=True)
        self.dt = check_range("dt", dt, 0.0, lo_open=True)
        self.force_slope = check_range("force_slope", force_slope, 0.0, 0.25)
        if int(batch) != batch or batch < 1:
            raise CpgaitError(f"batch = {batch!r} must be a positive integer")
        self.batch = int(batch)
        self.weight_n = robot.total_mass_kg * GRAVITY
        self._beta_settled = self.beta0
        if len(schedule.initial) != robot.n_legs:
            raise CpgaitError(f"the gait has {len(schedule.initial)} offsets, robot {robot.name!r} has {robot.n_legs} legs")

    # ---- run-time changes --------------------------------------------------------------
    def change_gait(self, t_s: float, gait: str | None = None, beta: float | None = None,
                    transition_s: float = 0.0, offsets=None) -> None:
        """Switch to ``gait`` (and/or ``beta``) at ``t_s``; offsets blend over ``transition_s``."""
        if (gait is not None or offsets is not None) and not self.source.coupled:
            raise CpgaitError(f"a gait change needs coupled oscillators (acpo); the {self.source.kind!r} "
                              "source is free-running")
        b = self.schedule.beta_at(t_s, self.beta0) if beta is None else beta
        if offsets is None:
            if gait is None:
                offsets = self.schedule.offsets_at(t_s)
            else:
                g = get_gait(gait)
                b = g.check(b, self.robot.n_legs)
                offsets = g.offsets(b, self.robot.n_legs)
        change = GaitChange(t_s, tuple(float(o) for o in offsets), transition_s, b, gait)
        later = tuple(c for c in self.schedule.changes if c.t_s > t_s)
        if later:
            raise CpgaitError(f"gait changes after t = {t_s:g} s are already planned")
        self.schedule = GaitSchedule(self.schedule.initial, self.schedule.changes + (change,))

    def set_frequency(self, frequency_hz: float) -> None:
        """Change the stepping frequency from the next step on (the phases stay continuous)."""
        check_range("frequency", frequency_hz, 0.0, lo_open=True)
        self.source = self.source.with_frequency(float(frequency_hz))

    # ---- the step ----------------------------------------------------------------------
    def initial_state(self, rng: np.random.Generator | None = None, df=(0.0, 0.0)) -> ControllerState:
        """Oscillators locked at the initial offsets (or random when ``rng`` is given), DF as given."""
        n, b = self.robot.n_legs, self.batch
        off = np.broadcast_to(np.asarray(self.schedule.initial, dtype=float), (b, n))
        raw = self.source.init_state(off, rng)
        phase = self.source.phase(raw)
        osc = raw[..., None] if raw.ndim == 2 else raw
        beta = np.full((b, n), self.beta0)
        tab = np.full((b, n), self.spatial.table_index(self.beta0), dtype=np.int64)
        return ControllerState(0.0, osc, phase, beta, tab,
                               np.broadcast_to(np.asarray(df, dtype=float), (b, 2)).copy())

    @staticmethod
    def _raw(osc):
        """The source's own state shape: angle sources (UV, ramp) keep ``(B, N)``; the controller
        stores every state as ``(B, N, d)``."""
        return osc[..., 0] if osc.shape[-1] == 1 else osc

    def advance(self, state: ControllerState) -> ControllerState:
        """The state one control period later (DF unchanged)."""
        t_next = state.t + self.dt
        offsets = self.schedule.offsets_at(state.t)
        osc = self.source.step(self._raw(state.osc), self.dt, offsets)
        if osc.ndim == 2:
            osc = osc[..., None]
        phase = self.source.phase(self._raw(osc))
        target = self.schedule.beta_at(t_next, self.beta0)
        beta, tab = state.beta, state.tab
        if target != self._beta_settled and np.any(beta != target):
            wrapped = phase < state.phase - 0.5  # touch-down: the raw phase wrapped to 0
            if wrapped.any():
                beta = np.where(wrapped, target, beta)
                tab = np.where(wrapped, self.spatial.table_index(target), tab)
        elif target != self._beta_settled:
            self._beta_settled = target  # every leg uses the target: skip the per-leg check from now on
        return ControllerState(t_next, osc, phase, beta, tab, state.df)

    def output(self, state: ControllerState) -> ControlOutput:
        """Companding, spatial stage and reference forces for ``state``."""
        phase = state.phase
        cphase = np.empty_like(phase)
        ref = np.empty_like(phase)
        _control_kernel.compand_and_forces(phase, state.beta, self.force_slope, self.weight_n, cphase, ref)
        signal = self.source.signal(self._raw(state.osc))
        sp = self.spatial.solve(cphase, state.tab, state.df, signal)
        return ControlOutput(state.t, phase, cphase, cphase < 0.5, sp.feet_body, sp.q, ref, sp.clamped, signal)

    def plan_ahead(self, state: ControllerState, horizons_s, frequency_hz: float) -> tuple[np.ndarray, np.ndarray]:
        """The planned foot targets ``(M, N, 3)`` [m, body frame, DF = 0] and reference forces
        ``(M, N)`` [N] of the first robot ``horizons_s`` ``(M,)`` [s] ahead of ``state``.

        The raw phases are advanced at ``frequency_hz`` (the oscillators locked at their offsets,
        as they are once a walk has started) with each leg's current beta; a gait change that is
        still to come is not foreseen.
        """
        h = np.asarray(horizons_s, dtype=float)
        phase = (state.phase[0][None, :] + frequency_hz * h[:, None]) % 1.0
        beta = np.ascontiguousarray(np.broadcast_to(state.beta[0], phase.shape))
        cphase = np.empty_like(phase)
        ref = np.empty_like(phase)
        _control_kernel.compand_and_forces(phase, beta, self.force_slope, self.weight_n, cphase, ref)
        tab = np.ascontiguousarray(np.broadcast_to(state.tab[0], phase.shape))
        sp = self.spatial.solve(cphase, tab, np.zeros((len(h), 2)))
        return sp.feet_body, ref

    def step(self, state: ControllerState) -> tuple[ControllerState, ControlOutput]:
        """Advance one period and return the new state with its output."""
        new = self.advance(state)
        return new, self.output(new)
