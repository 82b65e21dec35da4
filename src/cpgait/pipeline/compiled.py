"""The compiled path of :func:`cpgait.pipeline.walk.run_walk`: runs of control steps in one call of
:func:`cpgait.pipeline._walk_kernel.run_steps` instead of a Python step each.

It serves a MuJoCo walk (no video) of one robot with the ACPO network and the parametric foot
path, with or without the stability loop: every Table 2 run and every sweep trial of that kind.
Whatever it cannot do runs the Python step of ``run_walk`` instead, which stays the reference:
another temporal source or spatial stage, a video (frames are rendered between physics steps), a
soft gait transition while it blends (offsets change every step), the step that crosses a
scheduled gait change, and a foot target outside the workspace (the exact clamp). Both paths
produce the same trace (the test suite compares them).

The state moves between the two paths through the run's own objects: the controller's
:class:`~cpgait.pipeline.controller.ControllerState`, the loop's integral and filtered COP, the leg
admittance's foot offsets, the backend's step counter and stop, and the trace recorder's arrays
(allocated by the first row, which the Python path records).
"""

from __future__ import annotations

import math

import numpy as np

from . import _walk_kernel as WK
from .. import kinematics
from .controller import ControllerState
from ..stability.loop import FEEDFORWARD_SCHEDULE

#: Control steps per compiled call (the progress bar and Ctrl-C act between calls).
CHUNK_STEPS = 50

_TRACE = ("t", "phase", "cphase", "stance", "q", "feet_body", "ref_force", "clamped", "df", "feet_world",
          "contact", "body_pose", "com_world", "cop", "force", "acc_z")


class CompiledSteps:
    """Runs the steps it can of one walk; see the module docstring. Build with :meth:`for_run`."""

    def __init__(self, controller, loop, backend, recorder, fdist, frequency_hz: float):
        self.controller, self.loop, self.backend, self.rec = controller, loop, backend, recorder
        self._lp = self._loop_params(loop)
        self._horizons = np.ascontiguousarray(loop.preview_horizons(), dtype=float) if loop.previews else np.zeros(0)
        self._freq = float(frequency_hz)
        self._fp = np.zeros(WK.N_FORCE_PARAMS)
        self._fd_on = loop.active and fdist.active
        if self._fd_on:
            fp = self._fp
            fp[WK.F_ACTIVE], fp[WK.F_KI], fp[WK.F_LIMIT] = 1.0, fdist.ki_m_per_ns, fdist.limit_m
            fp[WK.F_DECAY], fp[WK.F_MIN_FEET] = fdist.decay_factor, fdist.min_feet
        self._kind = WK.KIND_CODES[loop.kind]
        self.steps = 0   # steps run compiled (for the tests and the benchmark)

    @classmethod
    def for_run(cls, controller, loop, backend, recorder, fdist, frequency_hz: float):
        """A :class:`CompiledSteps` when this run can use it, else None (``fdist``: the leg
        admittance, ``frequency_hz``: the stepping frequency the reference preview assumes)."""
        from ..backends.mujoco.backend import MujocoBackend
        from ..spatial.parametric import ParametricSpatial
        from ..temporal.sources import ACPOSource
        if not (isinstance(backend, MujocoBackend) and backend.video_path is None and controller.batch == 1
                and type(controller.source) is ACPOSource and type(controller.spatial) is ParametricSpatial):
            return None
        return cls(controller, loop, backend, recorder, fdist, frequency_hz)

    @staticmethod
    def _loop_params(loop) -> np.ndarray:
        lp = np.zeros(WK.N_LOOP_PARAMS)
        kp, ki, lo, hi, safe_ki, has_i, _all, i_lo, i_hi = loop.pi._arrays
        for off, v in ((WK.L_KP, kp), (WK.L_KI, ki), (WK.L_LO, lo), (WK.L_HI, hi), (WK.L_SAFE_KI, safe_ki),
                       (WK.L_HAS_I, has_i), (WK.L_I_LO, i_lo), (WK.L_I_HI, i_hi)):
            lp[off:off + 2] = np.broadcast_to(np.asarray(v, dtype=float), (2,))
        lp[WK.L_DT] = loop.pi.dt
        lp[WK.L_FILTER_A] = 1.0 - np.exp(-loop.pi.dt / loop.cop_filter_s) if loop.cop_filter_s > 0.0 else 1.0
        lp[WK.L_FF] = loop.feedforward
        (low_frac, low_mult), (high_frac, high_mult) = FEEDFORWARD_SCHEDULE
        assert high_frac == 1.0, "the kernel knows a two-entry schedule ending at 1.0"
        lp[WK.L_FF_LOW_FRAC], lp[WK.L_FF_LOW_MULT], lp[WK.L_FF_HIGH_MULT] = low_frac, low_mult, high_mult
        lp[WK.L_SLEW] = loop.df_rate_m_s
        return lp

    def steady_steps(self, t: float, k: int, n_steps: int) -> int:
        """How many steps from state time ``t`` keep the schedule's offsets and beta target fixed."""
        ctl = self.controller
        until = ctl.schedule.steady_until(t)
        if until == math.inf:
            return n_steps - k
        return max(0, min(n_steps - k, int((until - t) / ctl.dt) - 1))

    def run(self, k: int, n_steps: int, box: dict) -> int:
        """Run compiled steps from ``k`` (at most :data:`CHUNK_STEPS`); returns the next step index.

        ``box`` holds run_walk's ``state``, ``integral``, ``cop_f`` and ``dz``; they are updated. Raises
        :class:`BackendStop` as ``MujocoBackend.apply`` does.
        """
        be, ctl = self.backend, self.controller
        if be.pending_stop is not None or be.stopped is not None:
            return k   # the Python step raises it
        state: ControllerState = box["state"]
        m = min(self.steady_steps(state.t, k, n_steps), CHUNK_STEPS)
        if m <= 0:
            return k
        src, sp = ctl.source, ctl.spatial
        wc, ws = src.terms(ctl.schedule.offsets_at(state.t))
        target = ctl.schedule.beta_at(state.t + ctl.dt, ctl.beta0)
        tab_target = sp.table_index(target)
        cc = np.array([ctl.dt, src.params.r0, src.params.omega, src.params.g, target, tab_target, ctl.force_slope,
                       ctl.weight_n, kinematics.REACH_TOL_M, kinematics.LIMIT_TOL_RAD])
        coupling = np.ascontiguousarray(np.stack((wc, ws)), dtype=float)
        ts = np.array([state.t])
        osc = np.array(state.osc, dtype=float)
        phase, beta = np.array(state.phase, dtype=float), np.array(state.beta, dtype=float)
        tab, df = np.array(state.tab, dtype=np.int64), np.array(state.df, dtype=float)
        cop_f = box.get("cop_f")
        ls = np.zeros(5)
        ls[:2] = box["integral"]
        if cop_f is not None:
            ls[2:4], ls[4] = cop_f, 1.0
        tr = [self.rec.column(name) for name in _TRACE]
        tr.append(self.rec.column("pcrg") if self._kind > 0 else np.zeros((1, 2)))
        tr.append(self.rec.column("foot_dz") if self._fd_on else np.zeros((1, ctl.robot.n_legs)))
        dz = np.array(box.get("dz", np.zeros(ctl.robot.n_legs)), dtype=float)
        progress = np.zeros(2, dtype=np.int64)
        try:
            WK.run_steps(k, k + m, ts, osc, phase, beta, tab, df, cc, coupling, sp._tables, sp._lengths, sp._lo,
                         sp._hi, sp._mount, sp._yc, sp._ys, sp._knee_up, self._kind, self._lp, ls, self._horizons,
                         self._freq, self._fp, dz, *be.kernel_args(), be.contact_threshold_n, *tr, progress)
        finally:   # also when Ctrl-C arrived during the call: the steps it ran are kept
            k_end, status = int(progress[0]), int(progress[1])
            done = k_end - k
            be.advanced(done + (1 if status > 0 else 0))
            self.rec.mark_done(k_end)
            self.steps += done
            box["state"] = ControllerState(float(ts[0]), osc, phase, beta, tab, df)
            box["integral"] = ls[:2].copy()
            if ls[4] != 0.0:
                box["cop_f"] = ls[2:4].copy()
            if self._fd_on:
                box["dz"] = dz
        if status > 0:
            be.stop_for(status)   # raises BackendStop
        return k_end

