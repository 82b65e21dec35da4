"""The walking environment: CPG parameters (or joint offsets) as the action, the compiled step loop in between."""

from __future__ import annotations

import math
import os

import gymnasium
import numpy as np
from gymnasium import spaces

from ..backends.events import BackendStop
from ..errors import CpgaitError
from ..pipeline.build import build
from ..pipeline.config import FIELD_BY_NAME, MAX_STEPS, from_dict, resolve
from ..pipeline.notice import compile_notice
from ..pipeline.walk import STEP_LOOP_NOTICE, Walk, make_backend
from ..robots import get_robot
from ..companding import SUPPORT_END
from . import _kernel
from .action import ACTION_MODES, CpgAction, ResidualAction, check_corners, configured_parameters, cpg_table
from .action import PARAMETERS  # noqa: F401  (cpgait.envs.walker.PARAMETERS, as before the action had its module)
from .batch import RobotBatch
from .observation import OBS_MODES, obs_bounds, obs_names, obs_rows, obs_work, set_now
from .reward import episode_command, reward

#: Rate the policy acts at when ``decimation`` is not given [Hz].
POLICY_HZ = 10.0
#: Policy steps the walk's trace is first sized for when ``horizon`` is not given (it grows past them).
DEFAULT_HORIZON = 250


def _bad(name: str, value, allowed: str) -> ValueError:
    return ValueError(f"{name}={value!r}: {allowed}")


def _has_display() -> bool:
    """A window can open: Linux with an X or Wayland display, or macOS and Windows."""
    import sys
    return sys.platform in ("darwin", "win32") or bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


class CpgaitEnv(gymnasium.Env):
    """A legged robot walking with a CPG whose parameters a policy sets (Gymnasium API).

    Every ``decimation`` control steps (default: the policy at :data:`POLICY_HZ`) the action sets
    the CPG's parameters (``action_mode="cpg"``) or offsets on its joint references
    (``"residual"``), and the compiled step loop (:meth:`cpgait.pipeline.walk.Walk.run_to`) walks
    that many steps on the kinematic walker or in MuJoCo.

    **Action, ``action_mode="cpg"``** (the default, CPG-RL style): ``Box(-1, 1, (7,))``; each entry
    maps piecewise-linearly onto its range, 0 on the walk's configured value ``c`` (the zero action
    walks the configured walk):

    =====  ===========  ====  ===================================================================
    index  name         unit  range
    =====  ===========  ====  ===================================================================
    0      frequency    Hz    ``c * [1 - frequency_span, 1 + frequency_span]`` (0.5), at most
                              ``control_hz / 4``; the phases stay continuous
    1      stroke       mm    ``c * [1 - stroke_span, 1 + stroke_span]`` (0.5); rounded to 1 mm
    2      step height  mm    ``c * [1 - height_span, 1 + height_span]`` (0.5); rounded to 1 mm
    3      beta         1     ``[max(lo, c - beta_span), min(hi, c + beta_span)]`` (0.1), ``lo, hi``
                              the gait's range; rounded to 0.01
    4      DF x         mm    ``c +- df_span_mm`` (20): the displacement factor's set-point
    5      DF y         mm    ``c +- df_span_mm``
    6      turn rate    1     ``c +- turn_span`` (0.5) within [-1, 1]; rounded to 0.01
    =====  ===========  ====  ===================================================================

    The frequency is global: one ACPO network keeps the legs' phase relations, so a per-leg
    frequency would fight its coupling. A new stroke, step height or turn rate is a new foot path
    that each leg takes at its next lift-off; a new beta each leg takes at its next touch-down (the
    gait's offsets for it blended over a cycle); a new frequency and DF act at the next step. With
    the stability loop on (``pcrg``, default ``bfp``) the loop sets the DF within ``set-point +-
    df_limit_mm``, and the DF action moves that window (:func:`cpgait.pipeline.setpoints.set_df`).

    **Action, ``action_mode="residual"``**: ``Box(-1, 1, (3 N,))`` for ``N`` legs: leg by leg
    (coxa, femur, tibia), ``residual_scale_rad`` (0.2) rad times the entry is added to the CPG's
    joint references from the next step on; the CPG walks its configured parameters.

    **Observation** (``obs_mode``), a ``Box`` of float32 (bounded where the physics or the action
    bounds an entry, :func:`cpgait.envs.observation.obs_bounds`) after the policy step's last control
    step; ``"full"`` (the default) has ``8 N + 12`` entries:

    ==============  ===================================  =============================
    index           name                                 unit
    ==============  ===================================  =============================
    0 .. N-1        cos(2 pi companded phase), per leg   1
    N .. 2N-1       sin(2 pi companded phase)            1
    2N .. 3N-1      planned support (cphase < 0.5)       0/1
    3N .. 4N-1      measured contact                     0/1
    4N .. 5N-1      foot normal force (0: kinematic)     N
    5N .. 5N+3      body roll, pitch, roll rate,         rad, rad/s
                    pitch rate (rates over the last
                    control step)
    5N+4 .. 8N+3    joint angles, leg by leg (coxa,      rad
                    femur, tibia), measured
    8N+4 .. 8N+10   the CPG parameters in force:         Hz, mm, mm, 1, mm, mm, 1
                    frequency, stroke, step height,
                    beta (leg 0), DF x, DF y (actual),
                    turn rate
    8N+11           command speed                        m/s
    ==============  ===================================  =============================

    ``"blind"`` (``6 N + 12``): the same without the measured contacts and forces (a robot without
    foot sensors); ``"cpg"`` (``3 N + 8``): the phases (cos, sin), the planned support, the CPG
    parameters and the command only. :attr:`obs_names` names every entry.

    **Reward** per policy step, each term in ``info`` (``reward_track``, ``reward_energy``,
    ``reward_margin``) with ``speed_mps``, ``energy_j``, ``ssm_m``:

    * ``w_track * exp(-((v - v_cmd) / track_scale_mps)^2)``: ``v`` the body's forward speed
      (along its heading) over the policy step [m/s], ``v_cmd`` ``command_speed_mps`` (default the
      walk's expected speed, stroke x frequency / beta; ``reset(options={"command_speed_mps": v})``
      sets it per episode, and ``command_range_mps=(lo, hi)`` samples it per episode);
    * ``- w_energy * E``: ``E`` the servos' positive work over the step [J] (MuJoCo's
      ``energy_j``; 0 on the kinematic walker);
    * ``w_margin * ssm``: the mean static stability margin over the step [m] (of the measured COP
      in MuJoCo, of the centre of mass on the kinematic walker).

    ``terminated`` when the MuJoCo robot falls or the simulation diverges (``info["stop"]``);
    ``truncated`` after ``max_episode_steps`` (Gymnasium's ``TimeLimit``, the registered ids: 200)
    or the env's own ``horizon`` policy steps (None: :attr:`max_horizon`, what a walk's trace holds,
    ``MAX_STEPS`` control steps; a larger ``horizon`` is refused); the walk's trace starts sized for
    :data:`DEFAULT_HORIZON` policy steps (or fewer) and grows as an episode outlasts it.

    Keywords: ``robot``, ``backend``, ``terrain``, ``payload`` and any other
    :class:`~cpgait.pipeline.config.WalkConfig` field, directly or in a ``walk`` dict (flat or
    sectioned, as a config file); ``phase_jitter`` defaults to 0.02 cycle here, drawn from the
    reset's seed (the walk's ``seed``: also the MuJoCo pose jitter). ``render_mode="rgb_array"``
    (MuJoCo): :meth:`render` returns the ``track`` camera's frame with the videos' overlays (support
    polygon, COP, COM, the top view and the gait strip), ``(height + strip, width, 3)`` uint8;
    ``render_mode="human"`` (MuJoCo, where a display exists; refused in one line elsewhere) opens
    MuJoCo's own viewer on the walk's model and syncs it after every reset and step. ``dt`` is the
    walking time of a step [s] and ``metadata["render_fps"]`` its rate; the observation space is
    finite where the physics or the action bounds an entry (:func:`cpgait.envs.observation.obs_bounds`).
    """

    #: Both modes (``gymnasium.make`` reads the class's: without "human" it would wrap the env in its
    #: pygame window instead of refusing); an instance lists "human" only where a window can open, so
    #: that Gymnasium's checker tries only what works here.
    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": int(POLICY_HZ)}

    def __init__(self, robot: str = "quadruped", backend: str = "kinematic", walk: dict | None = None, *,
                 action_mode: str = "cpg", obs_mode: str = "full", decimation: int | None = None,
                 horizon: int | None = None, command_speed_mps: float | None = None,
                 command_range_mps: tuple[float, float] | None = None, w_track: float = 1.0,
                 w_energy: float = 0.1, w_margin: float = 10.0, track_scale_mps: float = 0.02,
                 frequency_span: float = 0.5, stroke_span: float = 0.5, height_span: float = 0.5,
                 beta_span: float = 0.1, df_span_mm: float = 20.0, turn_span: float = 0.5,
                 residual_scale_rad: float = 0.2, render_mode: str | None = None,
                 render_size: tuple[int, int] = (480, 640), **fields):
        unknown = [k for k in fields if k not in FIELD_BY_NAME]
        if unknown:   # a typo of an environment keyword or of a walk field: name both lists
            import difflib
            import inspect
            own = [k for k in inspect.signature(CpgaitEnv.__init__).parameters if k not in ("self", "fields")]
            near = difflib.get_close_matches(unknown[0], own + list(FIELD_BY_NAME), n=2)
            raise ValueError(f"{type(self).__name__}: unknown keyword {unknown[0]!r}"
                            + (f" (did you mean {' or '.join(near)}?)" if near else "")
                            + f"; the environment's keywords: {', '.join(own)}; and any walk field "
                              f"(cpgait walk --help): {', '.join(FIELD_BY_NAME)}")
        fields = {"phase_jitter": 0.02, **dict(walk or {}), **fields, "robot": robot, "backend": backend}
        try:
            self._cfg0 = cfg = resolve(from_dict(fields))
        except CpgaitError as exc:
            raise ValueError(str(exc)) from None
        if cfg.backend not in ("kinematic", "mujoco"):
            raise _bad("backend", cfg.backend, "the environment runs on 'kinematic' or 'mujoco'")
        if action_mode not in ACTION_MODES:
            raise _bad("action_mode", action_mode, f"must be one of {ACTION_MODES}")
        if obs_mode not in OBS_MODES:
            raise _bad("obs_mode", obs_mode, f"must be one of {OBS_MODES}")
        if action_mode == "cpg" and cfg.spatial != "parametric":
            raise _bad("action_mode", action_mode, "the 'cpg' action sets the parametric foot path; "
                       f"spatial={cfg.spatial!r} takes action_mode='residual'")
        # the kinematic walker has no scene to draw: it offers no render mode
        modes = (["human"] if _has_display() else []) + ["rgb_array"]
        self.metadata = {**self.metadata, "render_modes": modes if cfg.backend == "mujoco" else []}
        if render_mode == "human" and cfg.backend == "mujoco" and not _has_display():
            raise _bad("render_mode", render_mode, "opens MuJoCo's own viewer, which needs a display (neither DISPLAY "
                       "nor WAYLAND_DISPLAY is set here); render_mode='rgb_array' draws offscreen")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise _bad("render_mode", render_mode, "must be None, or 'human' or 'rgb_array' with backend 'mujoco'")
        self.render_mode, self.render_size = render_mode, tuple(int(v) for v in render_size)
        if decimation is not None and (not isinstance(decimation, (int, np.integer)) or decimation < 1):
            raise _bad("decimation", decimation, "must be an integer >= 1")
        self.decimation = int(decimation) if decimation is not None else max(1, round(cfg.control_hz / POLICY_HZ))
        self.metadata["render_fps"] = cfg.control_hz / self.decimation   # one frame a policy step
        #: Policy steps an episode's walk can hold (its trace: at most MAX_STEPS control steps).
        self.max_horizon = (MAX_STEPS - 1) // self.decimation
        if horizon is not None and (not isinstance(horizon, (int, np.integer)) or not 1 <= horizon <= self.max_horizon):
            raise _bad("horizon", horizon, f"must be an integer in [1, {self.max_horizon}] (at decimation "
                       f"{self.decimation}: at most {MAX_STEPS} control steps an episode)")
        self.horizon = horizon
        self._limit = horizon or self.max_horizon   # the policy steps an episode ends at
        spans = dict(frequency_span=frequency_span, stroke_span=stroke_span, height_span=height_span)
        for name, v in spans.items():
            if not 0.0 <= float(v) < 1.0:
                raise _bad(name, v, "must be in [0, 1)")
        for name, v in dict(beta_span=beta_span, df_span_mm=df_span_mm, turn_span=turn_span,
                            residual_scale_rad=residual_scale_rad, track_scale_mps=track_scale_mps).items():
            if not (math.isfinite(float(v)) and float(v) >= 0.0) or (name == "track_scale_mps" and float(v) == 0.0):
                raise _bad(name, v, "must be a finite number >= 0" + (" (> 0)" if name == "track_scale_mps" else ""))
        if command_range_mps is not None:
            lo_c, hi_c = (float(v) for v in command_range_mps)
            if not (math.isfinite(lo_c) and math.isfinite(hi_c) and lo_c <= hi_c):
                raise _bad("command_range_mps", command_range_mps, "must be (low, high) finite, low <= high")
        self._command_range = command_range_mps
        self.action_mode, self.obs_mode = action_mode, obs_mode
        self.weights = {"track": float(w_track), "energy": float(w_energy), "margin": float(w_margin)}
        self.track_scale_mps = float(track_scale_mps)
        self._command0 = command_speed_mps
        self.n_legs = n = get_robot(cfg.robot).n_legs
        self._c0 = configured_parameters(cfg)
        if action_mode == "cpg":
            #: (3, 7): each parameter's value at -1, 0 and +1.
            self.action_table = cpg_table(cfg, self._c0, frequency_span=frequency_span, stroke_span=stroke_span,
                                          height_span=height_span, beta_span=beta_span, df_span_mm=df_span_mm,
                                          turn_span=turn_span)
            check_corners(cfg, self.action_table)
            self._action = CpgAction(self.action_table, self._c0, self.decimation)
        else:
            self.residual_scale_rad = float(residual_scale_rad)
            self._action = ResidualAction(n, self.residual_scale_rad, self._c0)
        self.action_space = self._action.space
        self._obs_rows = obs_rows(obs_mode, n)
        #: The name of each observation entry (the class docstring's table).
        self.obs_names = [obs_names(n)[i] for i in self._obs_rows]
        lo, hi = obs_bounds(n, self._action.table, cfg)
        self.observation_space = spaces.Box(lo[self._obs_rows].astype(np.float32), hi[self._obs_rows].astype(np.float32),
                                            dtype=np.float32)
        # the observation kernel's work arrays (_observe, and the batched policy step's)
        self._work = obs_work(n, self.decimation, self._obs_rows)
        self._out = self._work.out
        #: On the kinematic walker a policy step is one call of the batched controller
        #: (:mod:`cpgait.envs.batch`), its observation included; in MuJoCo the walk's ``run_to``.
        self.batched = cfg.backend == "kinematic"
        self._batch = RobotBatch([self]) if self.batched else None
        self._backend = None
        self._walk = None
        self._renderer = None

    @property
    def dt(self) -> float:
        """Seconds of walking per :meth:`step` (``decimation`` control periods), as Gymnasium's MuJoCo
        environments have it."""
        return self.decimation * self._cfg0.dt

    def parameters(self, action) -> np.ndarray:
        """The CPG parameters ``(7,)`` of a ``"cpg"`` ``action`` (the class docstring's order and units)."""
        return self._action.parameters(action)

    # ---- Gymnasium API ---------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        options = dict(options or {})
        unknown = set(options) - {"command_speed_mps"}
        if unknown:
            raise _bad("options", sorted(unknown), "the reset takes 'command_speed_mps' only")
        # made through gymnasium.make, the TimeLimit wrapper truncates; the trace starts sized for
        # the horizon (or DEFAULT_HORIZON policy steps) and grows when an episode outlasts it
        sized = min(self.horizon or DEFAULT_HORIZON, DEFAULT_HORIZON)
        cfg = self._cfg0
        cfg = resolve(cfg.replace(seed=int(self.np_random.integers(2**31)),
                                  duration_s=(sized * self.decimation + 1) / cfg.control_hz))
        built = build(cfg)
        if self._backend is None:
            self._backend = make_backend(cfg, built.robot)
        elif cfg.backend == "mujoco":   # the reset's pose jitter on the same model
            from ..perturb import pose_offset
            self._backend.start_offset = pose_offset(cfg.seed, cfg.pose_jitter_mm, cfg.yaw_jitter_deg)
        self._walk = Walk(built, self._backend)
        with compile_notice(STEP_LOOP_NOTICE):
            self._walk.start()
            self._walk.run_to(1)   # the start row
        self._action.reset()
        self._command = episode_command(options, self._command_range, self._command0, self.np_random, cfg)
        self._steps = 0
        if self._renderer is not None:   # a new episode's gait strip
            self._renderer.close()
            self._renderer = None
        self._set_now()
        self._observe(1, 1)
        if self.render_mode == "human":
            self.render()
        return self._out.copy(), {"command_speed_mps": self._command, "seed": cfg.seed}

    def step(self, action):
        self._begin(action)
        self._advance()
        out = self._finish()
        if self.render_mode == "human":   # Gymnasium's convention: a human render follows every step
            self.render()
        return out

    # a policy step in three parts, so that a vector of environments (:mod:`cpgait.envs.vector`)
    # can run every robot's step loop at once between the first and the last
    def _begin(self, action) -> None:
        """Check and apply ``action`` before the policy step's control steps."""
        if self._walk is None:
            raise RuntimeError("call reset() before step()")
        if self._steps >= self._limit:
            raise RuntimeError(f"the episode ended at its horizon of {self._limit} policy steps (truncated); "
                               f"call reset()")
        w = self._walk
        if w.k + self.decimation > w.n_steps:
            w.grow(min(2 * w.n_steps, MAX_STEPS))
        self._action.apply(w, action)
        self._k0, self._e0, self._stop = w.k, self._energy(), None
        self._set_now()

    def _advance(self) -> None:
        """The policy step's control steps (the compiled step loop; it releases the GIL)."""
        if self.batched:
            self._batch.run()
            return
        try:
            self._walk.run_to(self._k0 + self.decimation)
        except BackendStop as exc:
            self._stop = exc.as_dict()

    def _finish(self):
        """``(obs, reward, terminated, truncated, info)`` of the policy step that ran."""
        self._steps += 1
        energy = self._energy() - self._e0
        if not self.batched:   # the batched controller observed in its own call
            self._observe(self._k0, self._walk.k)
        v, ssm = float(self._work.result[0]), float(self._work.result[1])
        terminated = self._stop is not None
        r, info = reward(self.weights, self.track_scale_mps, self._command, v, energy, ssm)
        if terminated:
            info["stop"] = self._stop
        truncated = not terminated and self._steps >= self._limit
        return self._out.copy(), r, terminated, truncated, info

    def _energy(self) -> float:
        return 0.0 if self._backend is None else float(self._backend.energy_j)

    def _set_now(self) -> None:
        """The CPG parameters in force that the observation reports, the walk's set-points."""
        set_now(self._work, self._walk.setpoints, self._command)

    def _observe(self, k0: int, k1: int) -> None:
        """The observation after the steps ``k0 <= k < k1`` into ``self._out`` (the parameters in
        force set by :meth:`_set_now`), the step's forward speed [m/s] and mean SSM [m] into
        ``self._work.result`` (:func:`cpgait.envs._kernel.observe_robot`, as the batched
        controller does)."""
        w = self._walk
        _kernel.observe_robot(k0, k1, w.robot(), self._work)

    def render(self):
        if self.render_mode == "human" and self._backend is not None:   # MuJoCo's viewer, synced each step
            self._backend.show()
            return None
        if self.render_mode != "rgb_array" or self._backend is None:
            return None
        if self._renderer is None:
            from ..backends.mujoco.video import FrameRenderer
            h, wd = self.render_size
            self._renderer = FrameRenderer(self._backend.model, size=(wd, h), camera="track",
                                           legs=self._walk.built.robot.leg_names,
                                           strip_frames=round(4 * self.metadata["render_fps"]))
        w = self._walk
        return self._renderer.frame(self._backend.data, **self._backend.overlays(w.built.state.cphase[0] < SUPPORT_END))

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        if self._backend is not None:
            self._backend.close()
            self._backend = None
        self._walk = None
        if self.batched:   # the compiled side's references to the walk's arrays go with it
            self._batch = RobotBatch([self])
