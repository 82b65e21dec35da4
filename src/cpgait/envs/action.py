"""The environment's action (the layouts of :class:`cpgait.envs.walker.CpgaitEnv`'s docstring): the
``"cpg"`` action's CPG parameters, mapped piecewise-linearly through a table
(:func:`cpgait.envs._kernel.cpg_parameters`) and handed to the walk at the legs' events
(:class:`CpgAction`), or the ``"residual"`` action's joint offsets (:class:`ResidualAction`)."""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from ..errors import CpgaitError
from ..gaits import get_gait
from ..pipeline.setpoints import prepare_tables, tables_pending
from ..pipeline.config import MIN_STEPS_PER_CYCLE
from ..robots import get_robot
from . import _kernel

#: The CPG parameters a ``"cpg"`` action sets, in order (the class docstring's table), with their units.
PARAMETERS = (("frequency", "Hz"), ("stroke", "mm"), ("step_height", "mm"), ("beta", "1"), ("df_x", "mm"),
              ("df_y", "mm"), ("turn_rate", "1"))
#: Each parameter's rounding step (0: none): every distinct foot path or beta tabulates its path once.
STEPS = np.array([0.0, 1.0, 1.0, 0.01, 0.0, 0.0, 0.01])
ACTION_MODES = ("cpg", "residual")


def configured_parameters(cfg) -> np.ndarray:
    """The CPG parameters ``(7,)`` of the walk's configuration ``cfg`` (:data:`PARAMETERS`' order and units)."""
    return np.array([cfg.frequency_hz, cfg.stroke_mm, cfg.step_height_mm, float(cfg.beta), cfg.df_mm[0],
                     cfg.df_mm[1], cfg.turn_rate])


def cpg_table(cfg, c, *, frequency_span, stroke_span, height_span, beta_span, df_span_mm, turn_span) -> np.ndarray:
    """``(3, 7)``: each parameter's value at -1, 0 and +1 of the ``"cpg"`` action around the configured
    values ``c`` (:func:`configured_parameters`), with the spans of the class docstring's table."""
    lo_b, hi_b = get_gait(cfg.gait).beta_range
    return np.array([
        [c[0] * (1 - frequency_span), c[1] * (1 - stroke_span), c[2] * (1 - height_span),
         max(lo_b, c[3] - beta_span), c[4] - df_span_mm, c[5] - df_span_mm, max(-1.0, c[6] - turn_span)],
        c,
        [min(c[0] * (1 + frequency_span), cfg.control_hz / MIN_STEPS_PER_CYCLE), c[1] * (1 + stroke_span),
         c[2] * (1 + height_span), min(hi_b, c[3] + beta_span), c[4] + df_span_mm, c[5] + df_span_mm,
         min(1.0, c[6] + turn_span)]])


def check_corners(cfg, t) -> None:
    """Refuse action ranges (the table ``t`` of :func:`cpg_table`) whose foot paths leave a leg's
    workspace (longest stroke, highest step, sharpest turn, at the DF set-point's corners)."""
    from ..spatial.parametric import ParametricSpatial
    from ..spatial.trajectories import FootPath
    robot = get_robot(cfg.robot)
    for turn in {t[0, 6], t[2, 6]}:
        sp = ParametricSpatial(robot, FootPath(cfg.shape, t[2, 1] * 1e-3, t[2, 2] * 1e-3), turn)
        for beta in {t[0, 3], t[2, 3]}:
            for dx in (t[0, 4], t[2, 4]):
                for dy in (t[0, 5], t[2, 5]):
                    try:
                        sp.check_reachable(beta, (dx * 1e-3, dy * 1e-3))
                    except CpgaitError as exc:
                        raise ValueError(f"stroke_span/height_span/turn_span/df_span_mm: the action's corner "
                                         f"(stroke {t[2, 1]:g} mm, step height {t[2, 2]:g} mm, turn {turn:g}, "
                                         f"beta {beta:g}, DF {dx:g},{dy:g} mm) leaves the workspace; "
                                         f"narrow the spans ({exc})") from None


def _refused(action, space) -> ValueError:
    return ValueError(f"action {np.array2string(np.asarray(action), threshold=12)}: expected "
                      f"{space.shape[0]} finite numbers in [-1, 1]")


class CpgAction:
    """The ``"cpg"`` action of one environment: ``Box(-1, 1, (7,))`` mapped through ``table`` (3, 7)
    (:func:`cpg_table`) onto the CPG's parameters and handed to the walk as its legs reach the
    events that take them; ``c0`` (7,) the configured parameters, ``decimation`` the control steps
    of a policy step."""

    def __init__(self, table: np.ndarray, c0: np.ndarray, decimation: int):
        self.table, self.c0, self.decimation = table, c0, decimation
        self.space = spaces.Box(-1.0, 1.0, (len(PARAMETERS),), np.float32)
        # the parameters in force, and the last action and its parameters
        self._applied, self._a, self._v = c0.copy(), np.empty(len(PARAMETERS)), np.empty(len(PARAMETERS))
        self._pending = False

    def reset(self) -> None:
        """A new episode: the configured parameters in force."""
        self._applied[:] = self.c0
        self._pending = False

    def _map(self, action) -> int:
        """The action's parameters into ``self._v``; returns how many differ from those applied.
        Raises on an action outside the space."""
        try:
            if np.shape(action) != self.space.shape:
                raise ValueError
            self._a[:] = action
        except (ValueError, TypeError):
            raise _refused(action, self.space) from None
        changed = _kernel.cpg_parameters(self._a, self.table, STEPS, self._applied, self._v)
        if changed == _kernel.BAD_ACTION:
            raise _refused(action, self.space)
        return changed

    def parameters(self, action) -> np.ndarray:
        """The CPG parameters ``(7,)`` of ``action`` (the class docstring's order and units)."""
        self._map(action)
        return self._v.copy()

    def apply(self, w, action) -> None:
        """Hand ``action``'s parameters to the walk ``w`` (:class:`cpgait.pipeline.walk.Walk`)."""
        if not (self._map(action) or self._pending):
            return
        v = self._v
        changed = v != self._applied
        lift, touch = self._near_events(w)
        if self._pending:   # the legs near an event whose table is not there yet
            up, down = tables_pending(w)
            if np.any(up & lift) or np.any(down & touch):
                prepare_tables(w, up & lift, down & touch)
            self._pending = bool(up.any() or down.any())
        if not changed.any():
            return
        if changed[0]:
            w.set_frequency(v[0])
        # a leg takes a new path at its lift-off and a new beta at its touch-down: each is handed to
        # the walk in the policy steps where a leg can reach that event (the phase advance of the
        # step, with a margin), tabulated for those legs only, so a policy that changes them every
        # step tabulates only the paths the legs take
        if (changed[1] or changed[2] or changed[6]) and lift.any():
            w.set_foot_path(v[1], v[2], v[6], prepare=(lift, touch), check=False)   # the box checked at make
            self._applied[[1, 2, 6]] = v[[1, 2, 6]]
        if changed[3] and touch.any():
            w.change_gait(w.setpoints.gait, float(v[3]), transition_s=1.0 / w.setpoints.frequency_hz, prepare=(lift, touch),
                          check=False)
            self._applied[3] = v[3]
        if changed[4] or changed[5]:
            w.set_df(v[4:6])
        self._applied[[0, 4, 5]] = v[[0, 4, 5]]
        self._pending = True

    def _near_events(self, w) -> tuple[np.ndarray, np.ndarray]:
        """``(lifting, landing)`` ``(N,)`` bool: the legs of the walk ``w`` whose lift-off or
        touch-down can fall in this policy step (its phase advance at the set frequency, with a margin)."""
        s = w.built.state
        adv = 1.25 * w.setpoints.frequency_hz * (self.decimation + 1) * w.built.cfg.dt
        phase, beta = s.phase[0], s.beta[0]
        return (phase < beta) & (phase + adv >= beta), phase + adv >= 1.0


class ResidualAction:
    """The ``"residual"`` action of one environment: ``Box(-1, 1, (3 N,))`` for ``n_legs`` legs, leg by
    leg (coxa, femur, tibia), ``scale_rad`` times the entry added to the CPG's joint references; the
    CPG walks its configured parameters ``c0`` (7,)."""

    def __init__(self, n_legs: int, scale_rad: float, c0: np.ndarray):
        self.n_legs, self.scale_rad = n_legs, scale_rad
        self.space = spaces.Box(-1.0, 1.0, (3 * n_legs,), np.float32)
        #: (3, 7): the CPG parameters at -1, 0 and +1: the configured ones throughout.
        self.table = np.stack([c0, c0, c0])

    def reset(self) -> None:
        """A new episode (the action keeps no state)."""

    def _checked(self, action) -> np.ndarray:
        a = np.asarray(action, dtype=float)
        if a.shape != self.space.shape or not np.isfinite(a).all() or np.abs(a).max(initial=0.0) > 1.0 + 1e-6:
            raise _refused(action, self.space)
        return a

    def apply(self, w, action) -> None:
        """Set ``action``'s joint offsets on the walk ``w`` from its next step on."""
        w.set_joint_offsets(self.scale_rad * self._checked(action).reshape(self.n_legs, 3))
