"""The MuJoCo physics backend: the robot of a :class:`RobotSpec` in the model of
:func:`cpgait.robots.mjcf.build_mjcf`, its position servos driven by the controller's references.

A backend of the contract (:mod:`cpgait.backends.contract`) with a compiled plant, a video and a
push: ``start(q_ref)``, then the step loop drives :attr:`MujocoBackend.plant` directly
(:mod:`cpgait.backends.plants`), each control period (``n_substeps`` physics steps; the control
period must be an integer multiple of the timestep, checked) one call of the compiled
:func:`.kernel.control_period`: servo commands, the physics steps (MuJoCo's own ``mj_step``), servo
work, accelerometers, sensing and the fall / divergence checks.

``start`` resets to the ``home`` keyframe with the joints at ``q_ref``, lets the robot drop the start
clearance and settle for ``settle_s`` holding ``q_ref``, then zeroes the run clock and the body's
planar start offset is what the trace shows at t = 0.

A robot imported from a model file (``robot.model``) runs in the scene of :mod:`.scene` (the
user's file with servos, sensors and a floor added), and must first **stand** in its neutral
stance for ``STAND_CHECK_S`` (2 s, or ``settle_s`` if longer): a fall, a body more than
``STAND_HEIGHT_TOL`` (15 %) of the stance height off its planned height, or a foot without load
is a :class:`~cpgait.errors.CpgaitError` naming the reason, before the walk starts.

Sensing (the :attr:`MujocoBackend.sense` buffers, a :class:`~cpgait.backends.plants.Sense`, after
every control period):

=================  =========  ================================================================
field              unit       source
=================  =========  ================================================================
``q``              rad        joint positions ``qpos`` (N, 3)
``feet``           m          foot sites (the FK foot point, the foot sphere's centre) (N, 3)
``forces``         N          touch sensors around each foot: summed contact normal force (N,),
                              the mean over the control period's physics steps (``force_period_mean``,
                              default; False: the sample at the period's end; :func:`.kernel.control_period`)
``contact``        bool       ``forces > contact_threshold_n`` (``CONTACT_THRESHOLD_N`` = 0.5 N, ~3 % of a
                              foot's share; the one threshold of the polygon, the COP and the metrics)
``pose``           m, rad     body origin x, y, z; roll, pitch, yaw (z-y-x Euler angles)
``com``            m          true whole-robot centre of mass (``subtree_com`` of the body)
``acc``            m/s^2      world-vertical acceleration of each shoulder site (accelerometer
                              reading turned into the world frame, gravity removed: 0 at rest)
=================  =========  ================================================================

**Fall criterion** (checked after every control period; the run stops with
:class:`~cpgait.backends.events.BackendStop` ``reason="fell"``; a fall while settling is
:attr:`~MujocoBackend.pending_stop`, raised by the walk's first step, so the trace keeps its t = 0
row): the body box touches the ground (touch sensor ``body_touch`` > 0), or
the body origin is less than ``fall_height_fraction`` (0.5) of the stance height above the ground
under it, or ``|roll|`` or ``|pitch|`` exceeds ``fall_tilt_rad`` (0.6 rad, 34°) relative to the
terrain's slope. **Divergence** (``reason="diverged"``): any MuJoCo warning (bad qacc, which makes
MuJoCo reset the state; NaN / huge qpos, qvel or ctrl; contact or constraint buffers full).

Energy: ``energy_j`` accumulates the positive mechanical work of the servos, ``sum_j max(tau_j
omega_j, 0) dt`` sampled once per control period (tau: actuator force, omega: joint speed), for the
cost of transport ``energy_j / (m g distance)``.
"""

from __future__ import annotations

import math
import os

import mujoco
import numpy as np

from ...perturb import pose_offset
from ...errors import CpgaitError, check_range
from ...robots.mass import GRAVITY
from ...robots.mjcf import DEFAULT_TIMESTEP_S, PhysicsOptions, foot_radius_of, start_height_m
from ...robots.spec import RobotSpec
from ...terrain import PayloadSpec, TerrainSpec, make_terrain, parse_payload
from . import kernel as K
from .addresses import joint_addresses
from .geometry import robot_model
from ..events import BackendStop
from ...stability.geometry import CONTACT_THRESHOLD_N
from ..kinematic import kinematic_consts
from ..plants import empty_sense, make_plant
from ..contract import Backend

WARNING_NAMES = [n for n in dir(mujoco.mjtWarning) if n.startswith("mjWARN_")]
_WARNING_BY_INDEX = {int(getattr(mujoco.mjtWarning, n)): n[len("mjWARN_"):] for n in WARNING_NAMES}


def quat_to_rpy(q) -> np.ndarray:
    """Roll, pitch, yaw [rad] (z-y-x Euler: R = Rz(yaw) Ry(pitch) Rx(roll)) of a unit quaternion (w, x, y, z).

    The reference for the body angles the compiled sensing (:mod:`.kernel`) reads from the
    body's rotation matrix."""
    w, x, y, z = q
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return np.array([roll, pitch, yaw])


def servo_lead(m: mujoco.MjModel, actuators) -> np.ndarray:
    """``kv / kp`` [s] of each position servo in ``actuators`` (ids, leg order), from the model's
    actuator parameters (``gainprm[0] = kp``, ``biasprm = (0, -kp, -kv)``); 0 for a servo without a
    derivative term (:func:`cpgait.backends.mujoco.kernel.control_period`)."""
    out = np.zeros(len(actuators))
    for k, a in enumerate(actuators):
        kp, kv = float(m.actuator_gainprm[a, 0]), -float(m.actuator_biasprm[a, 2])
        if m.actuator_biastype[a] == mujoco.mjtBias.mjBIAS_AFFINE and kp > 0.0 and kv > 0.0:
            out[k] = kv / kp
    return out


def substeps(control_dt: float, timestep: float) -> int:
    """Physics steps per control period; raises unless ``control_dt`` is an integer multiple of ``timestep``."""
    n = int(round(control_dt / timestep))
    if n < 1 or abs(n * timestep - control_dt) > 1e-9 * max(control_dt, 1.0):
        raise CpgaitError(f"control period {control_dt:g} s is not an integer multiple of the physics timestep "
                          f"{timestep:g} s; choose --control-hz so that 1/control_hz = k * {timestep:g} s")
    return n


STAND_CHECK_S = 2.0
STAND_HEIGHT_TOL = 0.15


class MujocoBackend(Backend):
    """The robot in MuJoCo. ``dt`` is the control period [s]; see the module docstring.

    Attributes after a run: ``energy_j`` (servo positive work [J]), ``mass_kg`` (robot plus payload),
    ``n_substeps``, ``model`` / ``data`` (the MuJoCo structures), ``xml`` (the MJCF text).
    """

    name = "mujoco"
    renders = True
    can_push = True

    def __init__(self, robot: RobotSpec, dt: float, *, terrain: TerrainSpec | None = None,
                 payload: PayloadSpec | None = None, options: PhysicsOptions | None = None,
                 settle_s: float = 0.5, video: str | None = None, video_size: tuple[int, int] = (640, 480),
                 contact_threshold_n: float = CONTACT_THRESHOLD_N, fall_height_fraction: float = 0.5,
                 fall_tilt_rad: float = 0.6, force_period_mean: bool = True,
                 start_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)):
        self.robot = robot
        self.start_offset = tuple(float(v) for v in start_offset)
        self.options = PhysicsOptions() if options is None else options
        self.terrain = terrain if terrain is not None else TerrainSpec("flat")
        self.payload = payload
        self.dt = float(dt)
        self.n_substeps = substeps(self.dt, self.options.timestep_s)
        self.settle_s = check_range("settle_s", settle_s, 0.0, 10.0)
        self.contact_threshold_n = check_range("contact_threshold_n", contact_threshold_n, 0.0)
        self.force_period_mean = bool(force_period_mean)
        self.fall_height_fraction = check_range("fall_height_fraction", fall_height_fraction, 0.0, 1.0)
        self.fall_tilt_rad = check_range("fall_tilt_rad", fall_tilt_rad, 0.0, math.pi, lo_open=True)
        rm = robot_model(robot, self.terrain, payload, self.options)
        self.model, self.xml = rm.model, rm.xml
        self._map = (rm.sign, rm.offset, rm.home, rm.base)
        self.foot_radius_m = foot_radius_of(robot, self.options)
        self.data = mujoco.MjData(self.model)
        slope = self.terrain.slope_rad if self.terrain.kind == "slope" else 0.0
        self._cos_slope, self._tan_slope = math.cos(slope), math.tan(slope)
        self._pitch_ref = -slope   # the body pitches nose-up (negative pitch) on a rising slope
        self._fall_height_m = self.fall_height_fraction * robot.stance_height_m
        self._index()
        self._t0 = 0.0
        self._k = 0
        self._stop = None
        self._pending = None
        self._start_xy = np.zeros(2)
        self._closed = False
        self._video = None
        self._viewer = None   # MuJoCo's interactive viewer (show)
        self._video_path = video
        self._video_size = video_size

    @classmethod
    def from_config(cls, cfg, robot: RobotSpec) -> "MujocoBackend":
        """A backend from a resolved :class:`~cpgait.pipeline.config.WalkConfig`: its terrain,
        payload, timestep, settling time and video fields."""
        terrain = make_terrain(cfg.terrain, roughness_mm=cfg.roughness_mm, terrain_seed=cfg.terrain_seed,
                               slope_rad=cfg.slope_rad, distance_m=cfg.planned_distance_m)
        payload = parse_payload(cfg.payload) if cfg.payload is not None else None
        return cls(robot, cfg.dt, terrain=terrain, payload=payload, options=PhysicsOptions(timestep_s=cfg.timestep_s),
                   settle_s=cfg.settle_s, video=cfg.video,
                   start_offset=pose_offset(cfg.seed, cfg.pose_jitter_mm, cfg.yaw_jitter_deg))

    # ---- set-up ----------------------------------------------------------------------------

    def _index(self):
        m, robot = self.model, self.robot
        n = robot.n_legs
        names = robot.leg_names
        obj = mujoco.mjtObj
        sign, offset, home, base = self._map
        ja = joint_addresses(m, robot, base)
        self._body, self._free, self._qadr, self._cadr = ja.body, ja.free, ja.qpos, ja.servo
        self._foot_sites = np.array([mujoco.mj_name2id(m, obj.mjOBJ_SITE, f"{k}_foot") for k in names])

        def adr(name):
            return int(m.sensor_adr[mujoco.mj_name2id(m, obj.mjOBJ_SENSOR, name)])

        self._home = mujoco.mj_name2id(m, obj.mjOBJ_KEY, home)
        self.mass_kg = float(m.body_subtreemass[self._body])
        servo = [int(a) for a in self._cadr]
        joint = [int(m.actuator_trnid[a, 0]) for a in servo]
        self._sign, self._offset = sign, offset
        hfield, h_x0, h_cell, h_lim = np.zeros((1, 1)), 0.0, 0.0, 0.0
        ground = {"flat": K.GROUND_FLAT, "slope": K.GROUND_SLOPE}.get(self.terrain.kind, K.GROUND_HFIELD)
        if ground == K.GROUND_HFIELD:
            hfield = np.ascontiguousarray(self.terrain.heights())
            c = self.terrain.grid_coords()
            h_x0, h_cell, h_lim = float(c[0]), float(self.terrain.cell_m), float(c[-1])
        mj_step = K.mj_step_function()
        if mj_step is None:
            raise CpgaitError(f"cannot find libmujoco next to the mujoco package ({os.path.dirname(mujoco.__file__)}); "
                              f"reinstall mujoco from PyPI (pip install --force-reinstall mujoco)")
        d = self.data   # numpy views of mjData's fixed buffers
        per_joint = lambda values: np.array(values, dtype=np.int64).reshape(n, 3)   # noqa: E731
        self._mp = K.MujocoPlant(
            mj_step=mj_step, model_ptr=self.model._address, data_ptr=self.data._address, n_substeps=self.n_substeps,
            timestep=float(self.options.timestep_s), dt=float(self.dt),
            ctrl=d.ctrl, qpos=d.qpos, qvel=d.qvel, act_force=d.actuator_force, sensordata=d.sensordata,
            site_xpos=d.site_xpos, xpos=d.xpos, xmat=d.xmat, subtree_com=d.subtree_com, warnings=d.warning.number,
            body=int(self._body), belly_adr=adr("body_touch"),
            touch_adr=np.array([adr(f"{k}_touch") for k in names], dtype=np.int64),
            foot_site=np.asarray(self._foot_sites, dtype=np.int64),
            acc_adr=np.array([adr(f"{k}_shoulder_acc") + np.arange(3) for k in names], dtype=np.int64),
            qpos_adr=per_joint(self._qadr), qvel_adr=per_joint([m.jnt_dofadr[j] for j in joint]),
            actuator=per_joint(servo), joint_sign=np.ascontiguousarray(sign, dtype=float),
            joint_offset=np.ascontiguousarray(offset, dtype=float), ref_lead=servo_lead(m, servo), q_last=np.zeros(3 * n),
            gravity=float(GRAVITY), contact_n=float(self.contact_threshold_n), force_mean=bool(self.force_period_mean),
            ground=int(ground), tan_slope=float(self._tan_slope), cos_slope=float(self._cos_slope),
            fall_height=float(self._fall_height_m), fall_tilt=float(self.fall_tilt_rad), pitch_ref=float(self._pitch_ref),
            hfield=hfield, h_x0=h_x0, h_cell=h_cell, h_lim=h_lim, warn0=np.zeros(1, dtype=np.int64),
            acc_sq=np.zeros(n), energy=np.zeros(1), diag=np.zeros(3), force_acc=np.zeros(n + 1))
        #: The plant the step loop drives (:mod:`cpgait.backends.plants`).
        self.plant = make_plant("mujoco", n, kinematic_consts(robot), mujoco=self._mp)
        #: The sensing buffers the plant writes after every step.
        self.sense = empty_sense(n)
        self._q_ref = np.zeros(3 * n)

    @property
    def video_path(self) -> str | None:
        """The MP4 this run renders to, or None."""
        return self._video_path

    @property
    def next_frame_t(self) -> float:
        """The time [s] of the next video frame, or -1 without a video."""
        return self._video._next_t if self._video is not None else -1.0

    @property
    def pending_stop(self) -> BackendStop | None:
        """A fall while settling, raised by the first step."""
        return self._pending

    @property
    def stopped(self) -> BackendStop | None:
        """The stop that ended the run (a fall while settling included), if any."""
        return self._stop if self._stop is not None else self._pending

    def advanced(self, n_periods: int) -> None:
        """Count ``n_periods`` control periods stepped through :attr:`plant` by the step loop."""
        self._k += n_periods

    def stop_for(self, status: int) -> None:
        """Raise (and keep) the :class:`BackendStop` of a plant status other than OK."""
        try:
            self._raise_for(status, "run")
        except BackendStop as exc:
            self._stop = exc
            raise

    @property
    def energy_j(self) -> float:
        """Positive mechanical work of the servos since ``start`` [J]."""
        return float(self._mp.energy[0])

    # ---- interface -------------------------------------------------------------------------

    def start(self, q_ref: np.ndarray) -> None:
        """Reset to ``home`` with the joints at ``q_ref`` ``(N, 3)`` [rad] and settle for ``settle_s``."""
        m, d = self.model, self.data
        q = self._check_q(q_ref)
        if self.robot.model is not None:
            self._check_stands()
        mujoco.mj_resetDataKeyframe(m, d, self._home)
        dx, dy, dyaw = self.start_offset
        if dx or dy or dyaw:   # set down off the home pose (cpgait.perturb.pose_offset)
            d.qpos[self._free.pos] += (dx, dy, 0.0)
            quat = d.qpos[self._free.quat]   # a view
            turn = np.array([math.cos(0.5 * dyaw), 0.0, 0.0, math.sin(0.5 * dyaw)])
            mujoco.mju_mulQuat(quat, turn, quat.copy())
        q_model = (q - self._offset) * self._sign
        d.qpos[self._qadr] = q_model
        d.ctrl[self._cadr] = q_model
        self._q_ref[:] = q
        self._mp.q_last[:] = q
        mujoco.mj_forward(m, d)
        n_settle = int(round(self.settle_s / m.opt.timestep))
        if n_settle:
            mujoco.mj_step(m, d, nstep=n_settle)
        self._t0 = float(d.time)
        self._k = 0
        self._mp.energy[0] = 0.0
        self._mp.acc_sq[:] = 0.0
        self._mp.force_acc[:] = 0.0
        self._stop = None
        self._start_xy = d.xpos[self._body, :2].copy()
        self._mp.warn0[0] = 0            # settling: any warning at all is a divergence
        status = K.control_period(self._mp, 0, 2, self._q_ref, self.sense)
        self._warn0 = np.array(d.warning.number)
        self._mp.warn0[0] = int(self._warn0.sum())
        try:
            self._raise_for(status, "settling")
        except BackendStop as exc:   # reported by the first step, so the trace keeps the start row
            self._pending = exc
        else:
            self._pending = None

        if self._video_path is not None and self._video is None:
            from .video import VideoRecorder
            self._video = VideoRecorder(m, self._video_path, size=self._video_size, legs=self.robot.leg_names)
        if self._video is not None:
            self.capture(0.0)

    def push(self, dv_world) -> float:
        """Change the base body's velocity by ``dv_world`` ``(3,)`` [m/s, world frame] at once: an
        impulse of mass x dv on the robot (between control periods). Returns the impulse's size [N s]."""
        dv = np.asarray(dv_world, dtype=float).reshape(3)
        self.data.qvel[self._free.vel] += dv
        return float(self.mass_kg * np.linalg.norm(dv))

    def stand(self, extra_kg: float = 0.0) -> float:
        """Stand the robot in its neutral stance for ``STAND_CHECK_S`` with ``extra_kg`` [kg] added to
        the body; return the body origin's height [m]. Refuses a robot that cannot stand
        (:meth:`_check_stands`)."""
        m = self.model
        base_mass = float(m.body_mass[self._body])
        m.body_mass[self._body] = base_mass + extra_kg
        try:
            self._check_stands()
        finally:
            m.body_mass[self._body] = base_mass
        return float(self.sense.pose[2])

    def com_offset_m(self) -> np.ndarray:
        """``(x, y)`` [m, body frame] of the centre of mass from the centre of the feet, as sensed at
        the last control step (a trot's diagonals cross at the feet's centre)."""
        s = self.sense
        d = s.com[:2] - s.feet[:, :2].mean(axis=0)
        c, sn = math.cos(s.pose[5]), math.sin(s.pose[5])
        return np.array([c * d[0] + sn * d[1], -sn * d[0] + c * d[1]])

    def _check_stands(self) -> None:
        """Refuse an imported robot that does not stand in its neutral stance (module docstring)."""
        m, d, robot, s = self.model, self.data, self.robot, self.sense
        mujoco.mj_resetDataKeyframe(m, d, self._home)   # the neutral stance
        settle_s = max(self.settle_s, STAND_CHECK_S)
        mujoco.mj_step(m, d, nstep=int(round(settle_s / m.opt.timestep)))
        self._mp.warn0[0] = 0
        status = K.control_period(self._mp, 0, 2, self._q_ref, s)
        planned = start_height_m(robot, self.terrain, self.options) - self.options.start_clearance_m   # on its ground
        why = None
        try:
            self._raise_for(status, "the stand check")
        except BackendStop as exc:
            why = f"it {exc.reason}: {exc.detail}"
        if why is None and abs(s.pose[2] - planned) > STAND_HEIGHT_TOL * robot.stance_height_m:
            why = (f"its body is {1e3 * s.pose[2]:.0f} mm above the ground, planned {1e3 * planned:.0f} mm "
                   f"(servos too weak, or joints at their limits)")
        if why is None and not s.contact.all():
            free = [k for k, c in zip(robot.leg_names, s.contact) if not c]
            why = f"feet {', '.join(free)} carry no load"
        if why is not None:
            raise CpgaitError(f"robot {robot.name!r} cannot stand in MuJoCo: {why}, {settle_s:g} s after it was "
                              f"set down in its neutral stance ({1e3 * robot.stance_height_m:.0f} mm); change "
                              f"the stance (robots --import --stance-height-mm, --foot-reach-mm) or the model")

    def _check_q(self, q_ref) -> np.ndarray:
        q = np.asarray(q_ref, dtype=float)
        if q.shape != (self.robot.n_legs, 3):
            raise CpgaitError(f"q_ref has shape {q.shape}; expected ({self.robot.n_legs}, 3)")
        return q.ravel()

    def _raise_for(self, status: int, phase: str) -> None:
        """The :class:`BackendStop` of a kernel status (none for ``OK``)."""
        if status == K.OK:
            return
        t = self._k * self.dt if phase == "run" else 0.0   # MuJoCo resets d.time when it diverges
        if status == K.DIVERGED:
            new = np.asarray(self.data.warning.number) - (self._warn0 if phase == "run" else 0)
            which = ", ".join(_WARNING_BY_INDEX.get(i, str(i)) for i in np.flatnonzero(new))
            raise BackendStop("diverged", t, f"MuJoCo warning {which} during {phase}")
        if status == K.BELLY:
            raise BackendStop("fell", t, "the body touched the ground")
        height, roll, pitch = self._mp.diag
        if status == K.LOW:
            raise BackendStop("fell", t, f"body {1e3 * height:.0f} mm above the ground, below "
                                         f"{self.fall_height_fraction:g} x stance height")
        raise BackendStop("fell", t, f"body tilted (roll {roll:.2f}, pitch {pitch:.2f} rad) beyond "
                                     f"{self.fall_tilt_rad:g} rad")

    def capture(self, t: float, planned=None) -> None:
        """Render the video frame due at ``t`` [s] (if one is due) from the current state;
        ``planned`` ``(N,)`` bool: the planned support, for the gait strip (None: as measured)."""
        if self._video is None or t + 1e-9 < self._video._next_t:
            return
        self._video.maybe_capture(self.data, t, **self.overlays(planned))

    def overlays(self, planned=None) -> dict:
        """The video's overlays of the current state (:meth:`~cpgait.backends.mujoco.video.FrameRenderer.frame`'s
        keywords): the ground under the feet in contact, the measured COP, the COM, the contacts;
        ``planned`` ``(N,)`` bool: the planned support."""
        s = self.sense
        from ...stability.geometry import loaded_centre_of_pressure
        cop = loaded_centre_of_pressure(s.feet[:, :2], s.forces, s.com[:2], self.contact_threshold_n) \
            if s.contact.any() else None
        ground = s.feet[s.contact] - [0.0, 0.0, self.foot_radius_m]
        return dict(support_xyz=ground, cop_xy=cop, com_xy=s.com[:2].copy(), contact=s.contact.copy(),
                    planned=None if planned is None else np.array(planned, dtype=bool))

    def show(self) -> None:
        """MuJoCo's interactive viewer of this run's model and data (a window: needs a display),
        opened at the first call, again if its window was closed, and brought up to the current state
        at every call."""
        viewer = self._viewer
        if viewer is None or not viewer.is_running():
            import mujoco.viewer
            self._viewer = viewer = mujoco.viewer.launch_passive(self.model, self.data)
        viewer.sync()

    def metrics(self) -> dict:
        """Physics entries of ``metrics.json``: ``fell`` and ``stop`` (reason, time, detail, or None),
        ``energy_j``, ``mass_kg``, ``cost_of_transport`` (energy / (m g distance), NaN if the body did
        not move), ``acc_rms_<leg>`` [m/s^2] (RMS of ``shoulder_acc_z`` over the control steps), the
        physics set-up (``physics_timestep_s``, ``physics_substeps``, ``terrain``, ``payload``) and the
        video's ``video_frames`` / ``video_render_fps`` when one was rendered."""
        stop = self.stopped
        out = {"fell": bool(stop is not None and stop.reason == "fell"),
               "stop": stop.as_dict() if stop is not None else None,
               "energy_j": self.energy_j, "mass_kg": self.mass_kg}
        if stop is None or stop.reason != "diverged":
            dist = float(np.linalg.norm(self.data.xpos[self._body, :2] - self._start_xy))
        else:
            dist = float("nan")
        out["cost_of_transport"] = self.energy_j / (self.mass_kg * GRAVITY * dist) if dist > 1e-3 else float("nan")
        acc = np.sqrt(self._mp.acc_sq / max(self._k, 1))
        out.update({f"acc_rms_{leg}": float(v) for leg, v in zip(self.robot.leg_names, acc)})
        out.update({"physics_timestep_s": self.options.timestep_s, "physics_substeps": self.n_substeps,
                    "terrain": self.terrain.describe(),
                    "payload": None if self.payload is None else
                    {"mass_kg": self.payload.mass_kg, "x_mm": 1e3 * self.payload.x_m, "y_mm": 1e3 * self.payload.y_m}})
        if self._video is not None:
            v = self._video
            out.update({"video": str(v.path), "video_frames": v.frames,
                        "video_render_fps": v.frames / v.render_s if v.render_s > 0 else float("nan")})
        return out

    def close(self) -> None:
        """Finish the video (if any) and close the viewer's window (if open). Idempotent."""
        if self._closed:
            return
        self._closed = True
        if self._video is not None:
            self._video.close()
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


#: The load added to measure the slope of the leg's deflection: this fraction of the robot's weight.
COMPLIANCE_LOAD_FRACTION = 0.1


def measure_compliance(robot: RobotSpec) -> dict:
    """The vertical leg compliance of ``robot`` standing in MuJoCo in its neutral stance, as the
    deflection law ``d(F) = c F0 (F / F0) ** p`` of the servo-compliance feedforward
    (:mod:`cpgait.spatial.compliance`): ``F0`` [N] the standing foot load (weight / legs), ``c``
    [mm/N] the secant, how much lower than planned (the stance height on the feet's radius) the body
    stands per newton of ``F0``, and ``p`` the slope over the secant, from the body's drop with
    ``COMPLIANCE_LOAD_FRACTION`` more weight (``d'(F0) = c p``). A soft, stiffening contact (MuJoCo
    Menagerie's ``solimp`` feet) gives ``p`` well below 1, servo springs alone about 1. Returns
    ``{"leg_compliance_mm_n", "leg_compliance_load_n", "leg_compliance_exponent", "com_offset_m"}``;
    ``c`` 0 for a robot that stands at or above its plan, ``p`` in [0.05, 1]; ``com_offset_m`` ``[x,
    y]`` [m, body frame] the centre of mass from the centre of the feet as it stands
    (:meth:`MujocoBackend.com_offset_m`). Refuses a robot that cannot stand
    (:meth:`MujocoBackend.stand`)."""
    with MujocoBackend(robot, 10 * DEFAULT_TIMESTEP_S) as be:
        h0 = be.stand()
        com = be.com_offset_m()
        extra = COMPLIANCE_LOAD_FRACTION * be.mass_kg
        h1 = be.stand(extra)
        planned = start_height_m(robot, be.terrain, be.options) - be.options.start_clearance_m
        load = be.mass_kg * GRAVITY / robot.n_legs
    secant = max(0.0, 1e3 * (planned - h0) / load)
    slope = max(0.0, 1e3 * (h0 - h1) / (extra * GRAVITY / robot.n_legs))
    exponent = 1.0 if secant <= 0.0 else min(1.0, max(0.05, slope / secant))
    return {"leg_compliance_mm_n": secant, "leg_compliance_load_n": load, "leg_compliance_exponent": exponent,
            "com_offset_m": [float(v) for v in com]}
