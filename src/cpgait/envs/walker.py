"""The walking environment: CPG parameters as the action, the compiled step loop in between."""

from __future__ import annotations

import math

import gymnasium
import numpy as np
from gymnasium import spaces

from ..backends.events import BackendStop
from ..errors import CpgaitError
from ..gaits import get_gait
from ..robots import get_robot
from ..pipeline.build import GRAVITY, build
from ..pipeline.config import MIN_STEPS_PER_CYCLE, from_dict, resolve
from ..pipeline.walk import Walk, make_backend
from ..stability import geometry

#: Rate the policy acts at when ``decimation`` is not given [Hz].
POLICY_HZ = 10.0
#: Policy steps of an episode when neither ``horizon`` nor the registration gives one.
DEFAULT_HORIZON = 1000
#: Beta actions are rounded to this step (each distinct beta tabulates its foot path once).
BETA_STEP = 0.01
#: Action names, in order (the class docstring's table).
ACTION_NAMES = ("frequency_hz", "beta", "df_x_mm", "df_y_mm")


class CpgaitEnv(gymnasium.Env):
    """A legged robot walking with a CPG whose parameters a policy sets (Gymnasium API).

    Every ``decimation`` control steps (default: the policy at :data:`POLICY_HZ`) the action sets
    the CPG's parameters and the compiled step loop (:meth:`cpgait.pipeline.walk.Walk.run_to`)
    walks that many steps with them on the kinematic walker or in MuJoCo.

    **Action**: ``Box(-1, 1, (4,))``; each entry maps piecewise-linearly onto its range, 0 on the
    walk's configured value (so the zero action walks the configured walk):

    =====  =============  ======  ==================================================================
    index  name           unit    range (``c``: the configured value)
    =====  =============  ======  ==================================================================
    0      frequency      Hz      ``c * [1 - frequency_span, 1 + frequency_span]`` (span 0.5), at most
                                  ``control_hz / 4``; the phases stay continuous
    1      beta           1       ``[max(lo, c - beta_span), min(hi, c + beta_span)]`` (span 0.1),
                                  ``lo, hi`` the gait's range; rounded to 0.01; each leg takes it at
                                  its next touch-down, the gait's offsets for it blended over a cycle
    2      DF x           mm      ``c +- df_span_mm`` (20): the stability loop's DF set-point
    3      DF y           mm      ``c +- df_span_mm``
    =====  =============  ======  ==================================================================

    With the stability loop on (``pcrg``, default ``bfp``) the loop sets the DF within
    ``set-point +- df_limit_mm``, and the DF action moves that window
    (:func:`cpgait.pipeline.build.set_df`).

    **Observation**: ``Box(-inf, inf, (8 N + 9,), float32)`` for ``N`` legs, after the policy
    step's last control step:

    ==============  ===================================  =======
    index           name                                 unit
    ==============  ===================================  =======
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
    8N+4 .. 8N+7    frequency, beta in force (leg 0),    Hz, 1, mm, mm
                    DF x, DF y (actual)
    8N+8            command speed                        m/s
    ==============  ===================================  =======

    **Reward** per policy step, each term in ``info`` (``reward_track``, ``reward_energy``,
    ``reward_margin``) with ``speed_mps``, ``energy_j``, ``ssm_m``:

    * ``w_track * exp(-((v - v_cmd) / track_scale_mps)^2)``: ``v`` the body's forward speed
      (along its heading) over the policy step [m/s], ``v_cmd`` ``command_speed_mps`` (default the
      walk's expected speed, stroke x frequency / beta; ``reset(options={"command_speed_mps": v})``
      sets it per episode);
    * ``- w_energy * E``: ``E`` the servos' positive work over the step [J] (MuJoCo's
      ``energy_j``; 0 on the kinematic walker);
    * ``w_margin * ssm``: the mean static stability margin over the step [m] (of the measured COP
      in MuJoCo, of the centre of mass on the kinematic walker).

    ``terminated`` when the MuJoCo robot falls or the simulation diverges (``info["stop"]``);
    ``truncated`` after ``horizon`` policy steps (default the registration's
    ``max_episode_steps``, else :data:`DEFAULT_HORIZON`): the walk's trace is sized for it.

    Keywords: ``robot``, ``backend``, ``terrain``, ``payload`` and any other
    :class:`~cpgait.pipeline.config.WalkConfig` field, directly or in a ``walk`` dict (flat or
    sectioned, as a config file); ``phase_jitter`` defaults to 0.02 cycle here, drawn from the
    reset's seed (the walk's ``seed``: also the MuJoCo pose jitter). ``render_mode="rgb_array"``
    (MuJoCo): :meth:`render` returns the ``track`` camera's ``(height, width, 3)`` uint8 frame.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 30}

    def __init__(self, robot: str = "quadruped", backend: str = "kinematic", walk: dict | None = None, *,
                 decimation: int | None = None, horizon: int | None = None,
                 command_speed_mps: float | None = None, w_track: float = 1.0, w_energy: float = 0.1,
                 w_margin: float = 10.0, track_scale_mps: float = 0.02, frequency_span: float = 0.5,
                 beta_span: float = 0.1, df_span_mm: float = 20.0, render_mode: str | None = None,
                 render_size: tuple[int, int] = (480, 640), **fields):
        fields = {"phase_jitter": 0.02, **dict(walk or {}), **fields, "robot": robot, "backend": backend}
        self._cfg0 = resolve(from_dict(fields))
        cfg = self._cfg0
        if cfg.backend not in ("kinematic", "mujoco"):
            raise ValueError(f"backend {cfg.backend!r}: the environment runs on 'kinematic' or 'mujoco'")
        # the kinematic walker has no scene to draw: it offers no render mode
        self.metadata = {**self.metadata, "render_modes": ["rgb_array"] if cfg.backend == "mujoco" else []}
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode {render_mode!r}: must be None, or 'rgb_array' with backend 'mujoco'")
        self.render_mode, self.render_size = render_mode, tuple(int(v) for v in render_size)
        self.decimation = int(decimation) if decimation is not None else max(1, round(cfg.control_hz / POLICY_HZ))
        if self.decimation < 1:
            raise ValueError(f"decimation {decimation!r}: must be an integer >= 1")
        self.horizon = horizon
        self.weights = {"track": float(w_track), "energy": float(w_energy), "margin": float(w_margin)}
        self.track_scale_mps = float(track_scale_mps)
        self._command0 = command_speed_mps
        f0, b0, df0 = cfg.frequency_hz, float(cfg.beta), np.asarray(cfg.df_mm, dtype=float)
        lo_b, hi_b = get_gait(cfg.gait).beta_range
        f_hi = min(f0 * (1.0 + frequency_span), cfg.control_hz / MIN_STEPS_PER_CYCLE)
        #: (3, 4): each action's value at -1, 0 and +1.
        self.action_table = np.array([
            [f0 * (1.0 - frequency_span), max(lo_b, b0 - beta_span), df0[0] - df_span_mm, df0[1] - df_span_mm],
            [f0, b0, df0[0], df0[1]],
            [f_hi, min(hi_b, b0 + beta_span), df0[0] + df_span_mm, df0[1] + df_span_mm]])
        self.action_space = spaces.Box(-1.0, 1.0, (len(ACTION_NAMES),), np.float32)
        self.n_legs = get_robot(cfg.robot).n_legs
        self.observation_space = spaces.Box(-np.inf, np.inf, (8 * self.n_legs + 9,), np.float32)
        self._backend = None
        self._walk = None
        self._renderer = None

    # ---- parameters ------------------------------------------------------------------------
    def parameters(self, action) -> np.ndarray:
        """The CPG parameters ``(4,)`` (frequency [Hz], beta, DF x, y [mm]) of ``action``."""
        a = np.asarray(action, dtype=float)
        if a.shape != self.action_space.shape or not np.all(np.isfinite(a)) or np.any(np.abs(a) > 1.0 + 1e-6):
            raise ValueError(f"action {action!r}: expected {self.action_space.shape[0]} finite numbers in [-1, 1]")
        t = self.action_table
        v = np.where(a >= 0.0, t[1] + a * (t[2] - t[1]), t[1] + a * (t[1] - t[0]))
        v[1] = round(v[1] / BETA_STEP) * BETA_STEP
        return v

    def _apply(self, v) -> None:
        w, b = self._walk, self._walk.built
        if abs(v[0] - b.cfg.frequency_hz) > 1e-9:
            w.set_frequency(v[0])
        if abs(v[1] - self._beta) > 1e-9:
            w.change_gait(b.cfg.gait, float(v[1]), transition_s=1.0 / b.cfg.frequency_hz)
            self._beta = float(v[1])
        w.set_df(v[2:4])

    # ---- Gymnasium API ---------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        options = dict(options or {})
        horizon = self.horizon or (self.spec.max_episode_steps if self.spec is not None else None) or DEFAULT_HORIZON
        self._horizon = int(horizon)
        cfg = self._cfg0
        cfg = resolve(cfg.replace(seed=int(self.np_random.integers(2**31)),
                                  duration_s=(self._horizon * self.decimation + 1) / cfg.control_hz))
        if self._backend is None:
            self._backend = make_backend(cfg, build(cfg).robot)
        elif cfg.backend == "mujoco":   # the reset's pose jitter on the same model
            from ..pipeline.perturb import pose_offset
            self._backend.start_offset = pose_offset(cfg.seed, cfg.pose_jitter_mm, cfg.yaw_jitter_deg)
        self._walk = Walk(build(cfg), self._backend)
        self._walk.start()
        self._walk.run_to(1)   # the start row
        self._beta = float(cfg.beta)
        self._command = float(options.get("command_speed_mps", self._command0 if self._command0 is not None else
                                          cfg.stroke_mm * 1e-3 * cfg.frequency_hz / float(cfg.beta)))
        self._steps = 0
        self._weight_n = self._walk.built.robot.total_mass_kg * GRAVITY
        return self._obs(), {"command_speed_mps": self._command, "seed": cfg.seed}

    def step(self, action):
        if self._walk is None:
            raise RuntimeError("call reset() before step()")
        if self._steps >= self._horizon:   # the trace holds the horizon's control steps, no more
            raise RuntimeError(f"the episode ended at its horizon of {self._horizon} policy steps (truncated); "
                               f"call reset() (horizon=N for longer episodes)")
        w = self._walk
        self._apply(self.parameters(action))
        k0 = w.k
        e0 = self._energy()
        info: dict = {}
        terminated = False
        try:
            w.run_to(k0 + self.decimation)
        except BackendStop as exc:
            terminated = True
            info["stop"] = exc.as_dict()
        self._steps += 1
        k1 = w.k
        tr, dt = w.tr, w.built.cfg.dt
        pose0, pose1 = tr.body_pose[k0 - 1], tr.body_pose[k1 - 1]
        yaw = pose0[5]
        v = ((pose1[0] - pose0[0]) * math.cos(yaw) + (pose1[1] - pose0[1]) * math.sin(yaw)) / max(k1 - k0, 1) / dt
        energy = self._energy() - e0
        rows = slice(k0, max(k1, k0 + 1)) if k1 > k0 else slice(k0 - 1, k0)
        point = tr.cop[rows] if tr.force.shape[0] else tr.com_world[rows, :2]
        ssm = float(np.mean(geometry.ssm_series(point, tr.feet_world[rows, :, :2], tr.contact[rows])))
        terms = {"reward_track": self.weights["track"] * math.exp(-((v - self._command) / self.track_scale_mps) ** 2),
                 "reward_energy": -self.weights["energy"] * energy,
                 "reward_margin": self.weights["margin"] * ssm}
        info.update(terms, speed_mps=v, energy_j=energy, ssm_m=ssm, command_speed_mps=self._command)
        truncated = not terminated and self._steps >= self._horizon
        return self._obs(), float(sum(terms.values())), terminated, truncated, info

    def _energy(self) -> float:
        return float(getattr(self._backend, "energy_j", 0.0))

    def _obs(self) -> np.ndarray:
        w = self._walk
        b, tr, n = w.built, w.tr, self.n_legs
        k = max(w.k - 1, 0)
        s = b.sense
        c = 2.0 * np.pi * tr.cphase[k]
        pose = tr.body_pose[k]
        rate = (pose[3:5] - tr.body_pose[k - 1, 3:5]) / b.cfg.dt if k > 0 else np.zeros(2)
        forces = tr.force[k] if tr.force.shape[0] else np.zeros(n)
        params = [b.cfg.frequency_hz, b.state.beta[0, 0], 1e3 * b.state.df[0, 0], 1e3 * b.state.df[0, 1]]
        return np.concatenate([np.cos(c), np.sin(c), tr.stance[k], tr.contact[k], forces, pose[3:5], rate,
                               s.q.ravel(), params, [self._command]]).astype(np.float32)

    def render(self):
        if self.render_mode != "rgb_array" or self._backend is None:
            return None
        import mujoco
        if self._renderer is None:
            h, wd = self.render_size
            self._renderer = mujoco.Renderer(self._backend.model, height=h, width=wd)
        self._renderer.update_scene(self._backend.data, camera="track")
        return self._renderer.render()

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        if self._backend is not None:
            self._backend.close()
            self._backend = None
        self._walk = None
