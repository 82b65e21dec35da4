"""The MuJoCo scene of a robot imported from a model file (:mod:`cpgait.robots.imported`): the user's
MJCF or URDF, read and never edited, with what a walk needs added to the compiled copy in memory.

Added (names as in :mod:`cpgait.robots.mjcf`, so the backend reads both alike):

* a free joint on the base body where it has none (a URDF's root is welded to the world);
* contact settings as in cpgait's own models: the robot's collision geoms collide with the ground
  only (``contype 1, conaffinity 0``; the world's ``contype 0, conaffinity 1``), so links that
  overlap at the joints do not push each other apart; where the robot has no visual geoms (every
  geom collides, or none is in a drawn group 0-2), its collision geoms go to group 2, so that they
  are drawn (:func:`_show_collision_if_no_visual`);
* the ground of the run's terrain, cpgait's own (:func:`cpgait.robots.mjcf.scene_parts_mjcf`,
  attached with the prefix ``cpgait_``) where the world has no plane or the terrain is uneven or
  sloped (the model's own planes are then removed), and the payload box on the base; a light and
  the tracking camera ``track``; the physics timestep of the run and the ``implicitfast`` integrator;
* per leg joint a **position servo** ``<leg>_<joint>`` (the model's own actuators on the leg joints
  are removed: torque motors cannot follow joint references), a PD on the joint angle whose gains
  come from the model's weight ``W``, leg length ``L`` (femur + tibia) and torques (:func:`servo_gains`):
  ``forcerange = ± tau_max``, with ``tau_max`` the joint's actuator force range in the model (an
  actuator's force or control range times its gear, else the joint's ``actuatorfrcrange``, a
  URDF's ``effort``), else ``W L / 2``; the stiffness ``kp`` that lets half the weight at half the
  leg length (a pair of feet carrying the body, as in a trot) bend the joint by :data:`SAG_RAD`,
  and at most ``tau_max / 3°`` (full torque at a 3° error); the derivative gain ``kv`` that gives
  the joint with half the mass at half the leg length the damping ratio :data:`DAMPING_RATIO`. Both
  numbers are design choices measured on the corpus' trot and crawl (docs/gaits.md); the model's
  own joint damping, armature and friction stay as it states them;
* per leg the sites ``<leg>_foot`` (the foot point), ``<leg>_touch`` (a sphere of 1.5 foot radii,
  at least 15 mm, around it: the touch sensor ``<leg>_touch``, the summed normal force) and
  ``<leg>_shoulder`` at the mount (accelerometer ``<leg>_shoulder_acc``); on the base the site
  ``belly`` (the body box grown by 2 mm; touch sensor ``body_touch``);
* the keyframe ``cpgait_home``: the base ``start_height`` above z = 0, level, the legs in the
  neutral stance.

Joint angles map as the robot TOML says: ``q_model = sign (q_cpgait - offset)``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import mujoco
import numpy as np

from ...legs import JOINTS
from ...robots.mass import GRAVITY
from ...robots.mjcf import scene_parts_mjcf
from .addresses import free_joint
from .model_file import compile_spec, load_spec

#: [rad/s] the joint speed limit a URDF export states (the model has none of its own).
SPEED_MAX_RAD_S = 10.0
#: [rad] the servo error at which its torque saturates: the stiffest servo is ``tau_max`` over it.
SATURATION_RAD = math.radians(3.0)
#: [rad] how far half the robot's weight at half the leg length bends a servo (its stiffness).
SAG_RAD = math.radians(4.0)
#: The servo's damping ratio with half the robot's mass at half the leg length on it.
DAMPING_RATIO = 0.2
#: The geom groups MuJoCo's renderer and viewer draw by default (``mjvOption.geomgroup``), and the
#: one a model's collision geoms are moved to when it has no visual geoms (cpgait's visual group).
DRAWN_GROUPS = (0, 1, 2)
VISIBLE_GROUP = 2


class Scene(NamedTuple):
    """The compiled scene: ``model``, the key name ``home``, ``base`` body name, ``sign``,
    ``offset (3N,)`` of the leg joints in leg order, ``tau_max (3N,)`` [N m], ``kp``, ``kv (3N,)``."""

    model: mujoco.MjModel
    home: str
    base: str
    sign: np.ndarray
    offset: np.ndarray
    tau_max: np.ndarray
    kp: np.ndarray
    kv: np.ndarray


def _torque_limits(m: mujoco.MjModel, joints: list[str], fallback: float) -> np.ndarray:
    out = np.full(len(joints), fallback)
    for k, name in enumerate(joints):
        j = m.joint(name).id
        for a in range(m.nu):
            if m.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT and m.actuator_trnid[a, 0] == j:
                if m.actuator_forcelimited[a]:
                    out[k] = float(np.max(np.abs(m.actuator_forcerange[a])))
                elif m.actuator_ctrllimited[a]:
                    out[k] = float(np.max(np.abs(m.actuator_ctrlrange[a])) * abs(m.actuator_gear[a, 0]))
                break
        else:
            if m.jnt_actfrclimited[j]:
                out[k] = float(np.max(np.abs(m.jnt_actfrcrange[j])))
    return out


def _foot_frame(m: mujoco.MjModel, foot: str, xyz=None):
    """``(body name, position (3,) in that body)`` of a foot named as a site, body or geom (a body
    with ``xyz``: that point of its frame)."""
    if xyz is not None:
        return m.body(foot).name, np.asarray(xyz, dtype=float)
    for obj, pos, body in ((mujoco.mjtObj.mjOBJ_SITE, m.site_pos, m.site_bodyid),
                           (mujoco.mjtObj.mjOBJ_GEOM, m.geom_pos, m.geom_bodyid)):
        k = mujoco.mj_name2id(m, obj, foot)
        if k >= 0:
            return m.body(int(body[k])).name, pos[k].copy()
    return m.body(foot).name, np.zeros(3)


def _show_collision_if_no_visual(geoms) -> None:
    """Put the robot's collision geoms in :data:`VISIBLE_GROUP` when none of its ``geoms`` (MjSpec
    geoms of the base's subtree) is a visual one: not colliding (``contype`` and ``conaffinity``
    0), in a group MuJoCo draws by default (:data:`DRAWN_GROUPS`) and not transparent. A model of
    collision geoms only (a URDF without visuals, an MJCF whose geoms are in a hidden group)
    is then drawn as its collision geometry, in the video and in ``cpgait view``, not as its feet
    only. Drawing only: the groups do not enter the physics."""
    if any(not (g.contype or g.conaffinity) and g.group in DRAWN_GROUPS and g.rgba[3] > 0 for g in geoms):
        return
    for g in geoms:
        if g.contype or g.conaffinity:
            g.group = VISIBLE_GROUP


def servo_gains(tau_max: np.ndarray, weight_n: float, leg_m: float) -> tuple[np.ndarray, np.ndarray]:
    """``(kp, kv)`` (3N,) [N m/rad, N m s/rad] of the position servos of a robot of weight
    ``weight_n`` [N] and leg length ``leg_m`` [m] (femur + tibia) whose joints' torque limits are
    ``tau_max`` (3N,) [N m] (module docstring): ``kp = min(tau_max / SATURATION_RAD, tau_load /
    SAG_RAD)`` with ``tau_load = (weight / 2) (leg / 2)``, half the weight at half the leg length
    (a pair of feet carrying the body); ``kv = 2 DAMPING_RATIO sqrt(kp m r^2)`` with ``m`` half the
    mass at ``r`` half the leg length, the joint's damping ratio with that load on it."""
    tau_load = 0.5 * weight_n * 0.5 * leg_m
    kp = np.minimum(tau_max / SATURATION_RAD, tau_load / SAG_RAD)
    kv = 2.0 * DAMPING_RATIO * np.sqrt(kp * 0.5 * weight_n / GRAVITY * (0.5 * leg_m) ** 2)
    return kp, kv


def imported_scene(robot, timestep_s: float, start_height_m: float, q_neutral: np.ndarray, terrain=None,
                   payload=None) -> Scene:
    """The :class:`Scene` of ``robot`` (a :class:`~cpgait.robots.spec.RobotSpec` with a ``model``),
    physics step ``timestep_s`` [s], base ``start_height_m`` [m] above z = 0 in ``cpgait_home``,
    legs at ``q_neutral (N, 3)`` [rad, cpgait angles], on ``terrain`` (a
    :class:`~cpgait.terrain.TerrainSpec`; None or flat: the model's own floor plane if it has one)
    with ``payload`` (a :class:`~cpgait.terrain.PayloadSpec` on the base, or None): the ground and
    the payload are :func:`cpgait.robots.mjcf.scene_parts_mjcf`'s, as on a built-in robot."""
    ref = robot.model
    path = ref.file
    user = compile_spec(load_spec(path), path)
    joints = [j for leg in ref.legs for j in leg.joints]
    sign = np.array([s for leg in ref.legs for s in leg.sign], dtype=float)
    offset = np.array([o for leg in ref.legs for o in leg.offset_rad])
    weight = float(user.body_subtreemass[user.body(ref.base).id]) * GRAVITY
    leg = robot.leg.femur_m + robot.leg.tibia_m
    tau = _torque_limits(user, joints, 0.5 * weight * leg)
    kp, kv = servo_gains(tau, weight, leg)
    spec = load_spec(path)
    spec.option.timestep = timestep_s
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.visual.global_.offwidth, spec.visual.global_.offheight = 1280, 720
    base = spec.body(ref.base)
    if not any(j.type == mujoco.mjtJoint.mjJNT_FREE for j in base.joints):
        base.add_freejoint(name="root")
    for act in list(spec.actuators):
        if act.target in joints:
            spec.delete(act)
    world = spec.worldbody
    for g in spec.geoms:   # collision geoms: the robot's touch the ground only, as in cpgait's own models
        if g.contype or g.conaffinity:
            ground = g.parent.name == world.name
            g.contype, g.conaffinity = (0, 1) if ground else (1, 0)
    _show_collision_if_no_visual(base.find_all(mujoco.mjtObj.mjOBJ_GEOM))
    planes = [g for g in world.geoms if g.type == mujoco.mjtGeom.mjGEOM_PLANE]
    rough = terrain is not None and terrain.kind != "flat"
    if rough:   # the model's own floor would cut through a slope or under a height field
        for g in planes:
            spec.delete(g)
    parts = mujoco.MjSpec.from_string(scene_parts_mjcf(robot, terrain, payload))
    if rough or not planes:
        world.add_frame().attach_body(parts.body("ground"), "cpgait_", "")
    if payload is not None:
        base.add_frame().attach_body(parts.body("payload"), "cpgait_", "")
    world.add_light(name="cpgait_sun", pos=[0, 0, 3], dir=[0, 0, -1], type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
                    diffuse=[0.5, 0.5, 0.5])
    base.add_camera(name="track", mode=mujoco.mjtCamLight.mjCAMLIGHT_TRACKCOM, pos=[0.6, -1.4, 1.0],
                    xyaxes=[0.919, 0.394, 0, -0.25, 0.58, 0.78])
    radius = max(ref.foot_radius_m, 0.01)
    for i, (name, leg) in enumerate(zip(robot.leg_names, ref.legs)):
        for k, joint in enumerate(JOINTS):
            a = spec.add_actuator(name=f"{name}_{joint}", target=leg.joints[k], trntype=mujoco.mjtTrn.mjTRN_JOINT)
            a.set_to_position(kp=float(kp[3 * i + k]), kv=float(kv[3 * i + k]))
            a.forcelimited = True
            a.forcerange = [-float(tau[3 * i + k]), float(tau[3 * i + k])]
        body, pos = _foot_frame(user, leg.foot, leg.foot_xyz_m)
        foot_body = spec.body(body)
        foot_body.add_site(name=f"{name}_foot", pos=pos, size=[0.004, 0, 0])
        foot_body.add_site(name=f"{name}_touch", pos=pos, type=mujoco.mjtGeom.mjGEOM_SPHERE,
                           size=[max(1.5 * radius, 0.015), 0, 0], rgba=[0.2, 0.8, 0.2, 0.2])
        base.add_site(name=f"{name}_shoulder", pos=list(robot.mount_xyz_m[i]))
        spec.add_sensor(name=f"{name}_touch", type=mujoco.mjtSensor.mjSENS_TOUCH, objtype=mujoco.mjtObj.mjOBJ_SITE,
                        objname=f"{name}_touch")
    for name in robot.leg_names:
        spec.add_sensor(name=f"{name}_shoulder_acc", type=mujoco.mjtSensor.mjSENS_ACCELEROMETER,
                        objtype=mujoco.mjtObj.mjOBJ_SITE, objname=f"{name}_shoulder")
    half = [robot.body_length_m / 2 + 0.002, robot.body_width_m / 2 + 0.002, robot.body_thickness_m / 2 + 0.002]
    base.add_site(name="belly", type=mujoco.mjtGeom.mjGEOM_BOX, size=half, rgba=[1, 0, 0, 0.1])
    spec.add_sensor(name="body_touch", type=mujoco.mjtSensor.mjSENS_TOUCH, objtype=mujoco.mjtObj.mjOBJ_SITE,
                    objname="belly")
    m = compile_spec(spec, path)
    qpos = m.qpos0.copy()
    free = free_joint(m, m.body(ref.base).id)
    qpos[free.pos] = [0.0, 0.0, start_height_m]
    qpos[free.quat] = [1.0, 0.0, 0.0, 0.0]
    q_model = sign * (np.ravel(q_neutral) - offset)
    ctrl = np.zeros(m.nu)
    servos = [f"{leg}_{joint}" for leg in robot.leg_names for joint in JOINTS]
    for name, servo, v in zip(joints, servos, q_model):
        qpos[m.jnt_qposadr[m.joint(name).id]] = v
        ctrl[m.actuator(servo).id] = v
    spec.add_key(name="cpgait_home", qpos=qpos.tolist(), ctrl=ctrl.tolist())
    model = compile_spec(spec, path)
    return Scene(model, "cpgait_home", ref.base, sign, offset, tau, kp, kv)


