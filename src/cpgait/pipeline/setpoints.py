"""A walk's set-points and their run-time changes.

A :class:`SetPoints` is the record of what a walk runs at now: its stepping frequency, its gait
(the gait, the beta last asked for, the schedule of changes), the displacement factor's set-point,
the foot path (stroke, step height, turn rate) and the joint offsets. A
:class:`~cpgait.pipeline.walk.Walk` starts with those of its configuration (:meth:`SetPoints.of`)
and owns the record; each change below is one of its methods, from the next step on:

=========================  ============================================================================
change                     what it replaces on the walk ``w``
=========================  ============================================================================
:func:`set_frequency`      ``w.source`` at the new frequency; ``w.params``' temporal stage, preview
                           frequency and feedback (the phases stay continuous)
:func:`change_gait`        the schedule (a :class:`~cpgait.temporal.schedule.GaitChange` now), the
                           temporal stage's schedule arrays; each leg takes the new beta at its next
                           touch-down
:func:`set_foot_path`      the parametric stage's path; each leg takes it at its next lift-off
:func:`set_df`             the DF set-point; with a loop, its DF window and PI state move with it
:func:`set_joint_offsets`  the offsets added to the joint references
=========================  ============================================================================

Every change replaces ``w.setpoints`` by a new record (its values checked by the configuration's
own field specs, :data:`cpgait.pipeline.config.FIELD_BY_NAME`) and ``w.params`` by the step loop's
new stages, and writes the set-point arrays of the walk's state in place (``df``, ``integral``,
``q_offset``, ``tab``). The walk's :class:`~cpgait.pipeline.build.Built` is read, never rebound:
its configuration stays the one the walk was built from. With the ``sway`` reference the loop's
table is planned again for the set-points (:func:`cpgait.pipeline.build.sway_table` of
:meth:`SetPoints.config`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ..errors import CpgaitError, check_range
from ..gaits import get_gait
from ..spatial.parametric import ParametricSpatial, path_beta
from ..spatial.trajectories import FootPath
from ..temporal.schedule import GaitChange, GaitSchedule
from .build import Built, spatial_params, stability_loop, sway_table, temporal_params
from .config import FIELD_BY_NAME, MIN_STEPS_PER_CYCLE, WalkConfig, label

#: The configuration fields a walk's set-points start from, and that :meth:`SetPoints.config` sets.
CONFIG_FIELDS = ("frequency_hz", "gait", "beta", "stroke_mm", "step_height_mm", "df_mm", "turn_rate")


def _read_only(a: np.ndarray) -> np.ndarray:
    a = np.array(a, dtype=float)
    a.flags.writeable = False
    return a


@dataclass(frozen=True, eq=False)
class SetPoints:
    """What a walk runs at now (module docstring); a change makes a new record.

    ``frequency_hz`` [Hz]; ``gait`` (a :mod:`cpgait.gaits` name) and ``beta`` (the support factor
    last asked for); ``schedule`` and ``beta0``: the gait schedule from the last change on and the
    beta in force before its first change (:meth:`cpgait.temporal.schedule.GaitSchedule.since`);
    ``df_mm`` (x, y) [mm, body]: the DF set-point; ``stroke_mm``, ``step_height_mm`` [mm] and
    ``turn_rate`` [-1, 1]: the foot path; ``q_offset_rad`` ``(N, 3)`` [rad], read-only: the offsets
    added to the joint references.
    """

    frequency_hz: float
    gait: str
    beta: float | None
    schedule: GaitSchedule
    beta0: float
    df_mm: tuple[float, float]
    stroke_mm: float
    step_height_mm: float
    turn_rate: float
    q_offset_rad: np.ndarray

    @classmethod
    def of(cls, built: Built) -> "SetPoints":
        """The set-points ``built`` starts at: its configuration's, its schedule, its state's offsets."""
        cfg = built.cfg
        return cls(frequency_hz=cfg.frequency_hz, gait=cfg.gait, beta=cfg.beta, schedule=built.schedule,
                   beta0=built.beta0, df_mm=cfg.df_mm, stroke_mm=cfg.stroke_mm, step_height_mm=cfg.step_height_mm,
                   turn_rate=cfg.turn_rate,
                   q_offset_rad=_read_only(built.state.q_offset.reshape(built.robot.n_legs, 3)))

    def changed(self, **values) -> "SetPoints":
        """A record with ``values`` (configuration fields of :data:`CONFIG_FIELDS`), each checked and
        normalised by its field spec, as a configuration checks it (a one-line CpgaitError)."""
        return dataclasses.replace(self, **{k: FIELD_BY_NAME[k].coerce(v, label(k)) for k, v in values.items()})

    def config(self, cfg: WalkConfig) -> WalkConfig:
        """``cfg`` with these set-points (:data:`CONFIG_FIELDS`), validated: the configuration a walk
        runs at now, which the ``sway`` reference is planned for."""
        return cfg.replace(**{k: getattr(self, k) for k in CONFIG_FIELDS})

    @property
    def df_m(self) -> np.ndarray:
        """The DF set-point ``(2,)`` [m, body]."""
        return np.array(self.df_mm, dtype=float) * 1e-3


def _temporal(built: Built, points: SetPoints, source):
    """The step loop's temporal stage of ``source`` and the schedule of ``points``, turning at the
    set frequency (:func:`cpgait.pipeline.build.temporal_params` takes the rest from the configuration)."""
    temporal = temporal_params(built.cfg, built.robot, source, points.schedule, points.beta0)
    return temporal._replace(omega=2.0 * np.pi * float(points.frequency_hz))


def _with_sway(built: Built, points: SetPoints, params):
    """``params`` with the ``sway`` reference planned again for ``points`` (other references: as they are)."""
    if built.cfg.pcrg != "sway":
        return params
    return params._replace(loop=params.loop._replace(sway=sway_table(points.config(built.cfg))))


def set_frequency(w, frequency_hz: float) -> None:
    """Change the stepping frequency of the walk ``w`` to ``frequency_hz`` [Hz] from the next step
    on (the phases stay continuous): the source at the new frequency and the reference preview with it."""
    b = w.built
    hz = float(check_range("frequency", frequency_hz, 0.0, b.cfg.control_hz / MIN_STEPS_PER_CYCLE, lo_open=True))
    points = w.setpoints.changed(frequency_hz=hz)
    source = w.source.with_frequency(hz)
    if source.kind == "ctrnn":   # its time constants scale with the frequency
        temporal = _temporal(b, points, source)
    else:   # the other sources turn at omega
        temporal = w.params.temporal._replace(omega=2.0 * np.pi * hz)
    params = w.params._replace(temporal=temporal, preview_hz=hz)
    w.setpoints, w.source, w.params = points, source, _with_sway(b, points, params)


def change_gait(w, t_s: float, gait: str | None = None, beta: float | None = None,
                transition_s: float = 0.0, prepare=None, check: bool = True) -> None:
    """Switch the walk ``w`` to ``gait`` (and/or ``beta``) at ``t_s`` [s], its offsets blended over
    ``transition_s`` [s]; each leg takes the new beta at its next touch-down (the one rule of the
    schedule). ``prepare``: :func:`prepare_tables`' ``(lifting, landing)``; ``check=False``: the
    path is not checked at the new beta (the caller checked it)."""
    b, p = w.built, w.setpoints
    if gait is not None and not w.source.coupled:
        raise CpgaitError(f"a gait change needs coupled oscillators (acpo); the {w.source.kind!r} source is free-running")
    if any(c.t_s > t_s for c in p.schedule.changes):
        raise CpgaitError(f"gait changes after t = {t_s:g} s are already planned")
    n = b.robot.n_legs
    new_beta = p.schedule.beta_at(t_s, p.beta0) if beta is None else float(beta)
    offsets = p.schedule.offsets_at(t_s)
    if gait is not None:
        g = get_gait(gait)
        new_beta = g.check(new_beta, n)
        offsets = g.offsets(new_beta, n)
    change = GaitChange(float(t_s), tuple(float(o) for o in offsets), float(transition_s), new_beta, gait)
    schedule, beta0 = GaitSchedule(p.schedule.initial, p.schedule.changes + (change,)).since(t_s, p.beta0)
    sp = b.spatial
    if check and isinstance(sp, ParametricSpatial):   # a path not yet checked at this beta: at the set-point
        if path_beta(sp.path, new_beta) not in {path_beta(sp.path, v) for v, q in zip(sp._betas, sp._paths)
                                                if q == sp.path_id}:
            sp.check_reachable(new_beta, p.df_m)
    points = dataclasses.replace(p, gait=gait or p.gait, beta=new_beta, schedule=schedule, beta0=beta0)
    w.setpoints, w.params = points, w.params._replace(temporal=_temporal(b, points, w.source))
    prepare_tables(w, *(prepare or (None, None)))
    w.params = _with_sway(b, points, w.params)   # the sway of the new gait, from the change on


def _coming_betas(w) -> set:
    """The betas a leg of the walk ``w`` can take at its next touch-down: the one in force and the
    ones scheduled."""
    p, t = w.setpoints, float(w.built.state.t[0])
    return {p.schedule.beta_at(t, p.beta0), *(c.beta for c in p.schedule.changes if c.beta is not None and c.t_s > t)}


def _leg_tables(sp, state, i: int, coming: set, full: bool = False) -> tuple[set, set]:
    """The tables ``(beta, path)`` leg ``i`` can need: at its lift-off (the current path at its
    beta, when it is on another path or ``full``) and at its touch-down (its path at each of the
    ``coming`` betas it has not)."""
    p, own = sp._paths[int(state.tab[0, i])], float(state.beta[0, i])
    lift = {(own, sp.path_id)} if p != sp.path_id or full else set()
    return lift, {(beta, p) for beta in coming if beta != own}


def prepare_tables(w, lifting=None, landing=None) -> None:
    """Tabulate the foot paths the legs of the walk ``w`` take at their next events
    (:func:`_leg_tables`): each leg in ``lifting`` (``(N,)`` bool) at its lift-off, each leg in
    ``landing`` at its touch-down; both None: every leg both, and the current path at the coming
    betas. Drop the tables no leg can reach, and rebuild the step loop's spatial stage. A leg whose
    table is not there yet keeps its beta or path until the event after (the step loop's rule):
    with both None none waits. Reachability is the caller's (:func:`set_foot_path`, :func:`change_gait`)."""
    b = w.built
    sp, s, n = b.spatial, b.state, b.robot.n_legs
    coming = _coming_betas(w)
    full = lifting is None and landing is None
    every = np.ones(n, dtype=bool)
    lifting = every if lifting is None else np.asarray(lifting, dtype=bool)
    landing = every if landing is None else np.asarray(landing, dtype=bool)
    if isinstance(sp, ParametricSpatial):
        keys = {(beta, sp.path_id) for beta in coming} if full else set()
        for i in range(n):
            lift, land = _leg_tables(sp, s, i, coming, full)
            keys |= (lift if lifting[i] else set()) | (land if landing[i] else set())
        tabs = [int(k) for k in s.tab.ravel()]
        keep = tabs + [k for k, key in enumerate(zip(sp._betas, sp._paths)) if key in keys]
        remap = sp.keep_tables(keep)
        s.tab[:] = remap[s.tab]
        for beta, p in sorted(keys):
            sp.table_index(beta, p)
    else:
        for beta in sorted(coming | {float(v) for v in s.beta.ravel()}):
            sp.table_index(beta)
    w.params = w.params._replace(spatial=spatial_params(b.robot, b.cfg.spatial, sp))


def tables_pending(w) -> tuple[np.ndarray, np.ndarray]:
    """``(lifting, landing)``, each ``(N,)`` bool: the legs of the walk ``w`` whose next lift-off (a
    path) or touch-down (a beta) needs a table :func:`prepare_tables` has not made."""
    b = w.built
    sp, n = b.spatial, b.robot.n_legs
    lifting, landing = np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)
    if not isinstance(sp, ParametricSpatial):
        return lifting, landing
    coming, have = _coming_betas(w), set(zip(sp._betas, sp._paths))
    for i in range(n):
        lift, land = _leg_tables(sp, b.state, i, coming)
        lifting[i], landing[i] = bool(lift - have), bool(land - have)
    return lifting, landing


def set_foot_path(w, stroke_mm: float | None = None, step_height_mm: float | None = None,
                  turn_rate: float | None = None, prepare=None, check: bool = True) -> None:
    """A new foot path for the walk ``w`` (the parametric stage's stroke [mm], step height [mm] and
    turn rate [-1, 1]; None: unchanged), checked reachable at the DF set-point for the betas in
    force. Each leg finishes its current step on the old path and takes the new one at its next
    lift-off (in the air, so a stance foot never jumps). ``prepare``: ``(lifting, landing)``, the
    legs to tabulate now (:func:`prepare_tables`; None: all), the path checked at the lifting legs'
    betas; the others' tables are made by a later :func:`prepare_tables` call, unchecked.
    ``check=False``: no check (the caller checked the path's range, as the Gymnasium environment its
    action box)."""
    b, p = w.built, w.setpoints
    sp = b.spatial
    if not isinstance(sp, ParametricSpatial):
        raise CpgaitError(f"the foot path of the {b.cfg.spatial!r} spatial stage is its training: "
                          "stroke, step height and turn rate change with the parametric stage only")
    points = p.changed(**{k: float(v) for k, v in (("stroke_mm", stroke_mm), ("step_height_mm", step_height_mm),
                                                  ("turn_rate", turn_rate)) if v is not None})
    if (points.stroke_mm, points.step_height_mm, points.turn_rate) == (p.stroke_mm, p.step_height_mm, p.turn_rate):
        return
    path = FootPath(b.cfg.shape, points.stroke_mm * 1e-3, points.step_height_mm * 1e-3)
    if check:
        trial = ParametricSpatial(b.robot, path, points.turn_rate, knee=sp.knee)
        legs = np.ones(b.robot.n_legs, dtype=bool) if prepare is None or prepare[0] is None \
            else np.asarray(prepare[0], dtype=bool)
        betas = {float(v) for v in b.state.beta[0, legs]} | {p.schedule.beta_at(float(b.state.t[0]), p.beta0)}
        for beta in sorted({path_beta(path, v) for v in betas}):
            trial.check_reachable(beta, points.df_m)
    sp.set_path(path, points.turn_rate)
    w.setpoints = points
    prepare_tables(w, *(prepare or (None, None)))
    w.params = _with_sway(b, points, w.params)


def start_on_current_path(w) -> None:
    """Put every leg of the walk ``w`` on the current foot path now, not at its next lift-off: for
    a walk that has not started (no foot has moved, so none jumps)."""
    b = w.built
    sp, s = b.spatial, b.state
    if not isinstance(sp, ParametricSpatial):
        return
    for i in range(b.robot.n_legs):
        s.tab[0, i] = sp.table_index(float(s.beta[0, i]))
    prepare_tables(w)


def set_joint_offsets(w, q_offset_rad) -> None:
    """Add ``q_offset_rad`` ``(N, 3)`` [rad] (coxa, femur, tibia per leg) to the joint references of
    the walk ``w`` from the next step on (0: the CPG's references alone)."""
    n = w.built.robot.n_legs
    off = np.asarray(q_offset_rad, dtype=float)
    if off.shape != (n, 3) or not np.all(np.isfinite(off)):
        raise CpgaitError(f"joint offsets of shape {off.shape}: {n} x 3 finite angles [rad] are required")
    w.built.state.q_offset[:] = off.ravel()
    w.setpoints = dataclasses.replace(w.setpoints, q_offset_rad=_read_only(off))


def set_df(w, df_m) -> None:
    """Move the displacement factor's set-point of the walk ``w`` to ``df_m`` (x, y) [m, body] from
    the next step on.

    Without a loop the DF is this value. With one, the loop's DF window (``df_m +-
    df_limit_mm``) and its PI state move with the set-point (the integral by the change over ``ki``:
    bumpless), the current DF by the same amount within the window, and the loop's reference the
    other way by the set-point's whole move (``LoopParams.df_shift``), so the loop keeps its
    correction about the new centre instead of pulling the DF back. The loop is made again by
    :func:`cpgait.pipeline.build.stability_loop`, as the build made it, with every term of the
    configuration."""
    b, p = w.built, w.setpoints
    new = np.asarray(df_m, dtype=float).reshape(2)
    delta = new - p.df_m
    if not delta.any():
        return
    points = p.changed(df_mm=(float(1e3 * new[0]), float(1e3 * new[1])))
    lp = w.params.loop
    s = b.state
    if lp.kind > 0:
        sway = lp.sway if lp.sway.shape[0] else None
        lp = stability_loop(b.cfg, new, sway=sway, df_shift=lp.df_shift + delta)
        s.integral[:] = np.where(lp.has_i, s.integral + delta / lp.safe_ki, s.integral)
        s.df[0] = np.clip(s.df[0] + delta, lp.lo, lp.hi)
        w.params = w.params._replace(loop=lp)
    else:
        s.df[0] = new
    w.setpoints = points
