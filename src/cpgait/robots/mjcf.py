"""MJCF (MuJoCo's XML) generated from a :class:`~cpgait.robots.spec.RobotSpec` (no mujoco import).

The model follows MuJoCo Menagerie's conventions: ``<compiler angle="radian" autolimits="true"/>``,
default classes per joint role (``coxa``, ``femur``, ``tibia``) and for ``visual`` / ``collision``
geometry, sites, joints and actuators named after legs and joints, a ``home`` keyframe (the neutral
stance of the spec). One file holds the robot and its scene (ground, light, cameras) so that
``cpgait model --robot NAME --out FILE.xml`` gives a file MuJoCo's viewer opens directly.

Kinematic tree (the convention of :mod:`cpgait.kinematics`, checked to 1e-6 by the physics tests):
body ``body`` (free joint ``root``, origin at the body's geometric centre) -> per leg ``<leg>_coxa``
at ``mount_xyz_m`` turned by ``mount_yaw_rad`` about z (hinge ``<leg>_coxa``, axis z) ->
``<leg>_femur`` at (L1, 0, 0) (hinge axis -y, positive raises the foot) -> ``<leg>_tibia`` at
(L2, 0, 0) (hinge axis -y) -> site ``<leg>_foot`` at (L3, 0, 0), the FK foot point, which is also
the centre of the spherical foot geom ``<leg>_foot`` (radius ``foot_radius_m``): a foot standing on
the ground has its site ``foot_radius_m`` above it.

Servos (class ``servo`` values, :class:`PhysicsOptions`): a position actuator per joint,
``kp = stall_torque / saturation_rad`` (full torque at a 3° error, a hobby servo's proportional
band), force limited to ± the stall torque of ``robot.servo`` (HS-485HB: 0.588 N m), and joint
damping ``stall_torque / no_load_speed`` (0.101 N m s/rad), so ``torque = clip(kp e, ±stall) -
damping * speed``: the DC motor's torque-speed line, which caps the joint speed at the servo's
no-load speed (5.82 rad/s) at full command. ``armature`` 1.5e-3 kg m² is the rotor inertia reflected
through the gearbox (~2e-8 kg m² coreless rotor × ~270²). Joint ranges are the spec's limits.

Where each servo and contact parameter comes from (HS-485HB, Lynxmotion 3-DOF leg):

=====================  =================  =========================================================
parameter              value              source
=====================  =================  =========================================================
stall torque           0.588 N m          Hitec HS-485HB datasheet, 6.0 V: 6.0 kg cm (4.8 V: 4.8)
no-load speed          5.82 rad/s         datasheet, 6.0 V: 0.18 s / 60° (4.8 V: 0.22 s)
servo mass             45 g               datasheet
kp                     11.2 N m/rad       **guess**: stall torque at a 3° error. No datasheet
                                          gives an analog servo's proportional band; the deadband
                                          (datasheet: 8 us, ~0.8°) and gear backlash (~1°) are not
                                          modelled. The walk does not depend on it being right: the
                                          servo-compliance feedforward (:mod:`cpgait.spatial.
                                          compliance`) uses the leg compliance *measured* on the
                                          standing robot, which a real robot measures the same way
damping                0.101 N m s/rad    stall torque / no-load speed: the DC motor's linear
                                          torque-speed line (an approximation of the datasheet pair)
armature               1.5e-3 kg m²       **guess**: a ~2e-8 kg m² rotor through a ~270:1 gearbox
                                          (neither is published)
foot                   sphere, r 10 mm    the leg's rubber foot cap (approximate size)
foot friction          1.0                **guess** for rubber on a hard floor (0.6-1.2 typical)
contact softness       solref 0.01 1,     numerical choice (10 ms, 5 physics steps); its
                       solimp .95 .99     penetration, ~0.1 mm/N, is part of the measured leg
                                          compliance (0.385 mm/N, standing on four feet)
force reading          period mean        a FlexiForce read behind an anti-aliasing (RC) filter:
                                          the touch sensor averaged over the control period
                                          (:func:`cpgait.backends.mujoco.kernel.control_period`);
                                          a design choice, the sensor itself is fast
contact threshold      0.5 N              :data:`cpgait.stability.geometry.CONTACT_THRESHOLD_N`
=====================  =================  =========================================================

Measured torques (MuJoCo, 20 s, no loop): in planned support the femur servos stay below the
stall torque (peak 0.42 N m on the crawl's ~8 N diagonal loads, 0.50 at beta 0.85, 0.44 on the
hexapod tripod: the splayed legs' friction forces carry part of the load's moment), so the force
limit does not act in stance. In transfer the bezier's vertical lift runs the femur at full torque
(the servo's speed limit) for 6 % of the crawl's transfer time and 33 % of beta 0.85's (0 % on the
tripod, whose transfer lasts 1 s).

Masses and inertias: the body a uniform box of ``body_mass_kg`` (chassis, battery, electronics, coxa
servos); each link a uniform rod of its mass along its length (coxa, femur, tibia masses of the
spec, each carrying the servo of the next joint); inertia about the rod axis that of a 15 mm-radius
cylinder. A payload (:class:`~cpgait.terrain.PayloadSpec`) is a 40 mm steel-coloured box of the
given mass on the body's top plate at (x, y).

Sensors: ``<leg>_touch`` (touch sensor on a site enclosing the foot sphere: the summed normal
force, the chapter's FlexiForce), ``<leg>_shoulder_acc`` (3-axis accelerometer on site
``<leg>_shoulder`` at the leg's mount, body-aligned, Fig. 10), and at the body centre site ``imu``:
``imu_acc`` (accelerometer), ``imu_gyro`` (gyro), ``imu_quat`` (orientation); ``body_touch`` (touch
sensor on site ``belly`` around the body box: non-zero when the body touches the ground).

Contacts: robot collision geoms (body box, tibia capsules, feet) collide with the ground only
(``contype=1, conaffinity=0`` on the robot, ``contype=0, conaffinity=1`` on the ground), so legs
never catch on each other. Feet: rubber on the floor, sliding friction ``foot_friction`` (1.0).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np

from .. import kinematics
from ..errors import CpgaitError, check_range
from ..legs import JOINTS
from ..terrain import FIELD_BASE_M, PayloadSpec, TerrainSpec
from .spec import RobotSpec

DEFAULT_TIMESTEP_S = 0.002
#: The allowed physics timesteps [s], the one range every entry point checks (``--timestep``,
#: ``timestep_s`` in config and sweep files, :class:`PhysicsOptions`).
TIMESTEP_RANGE_S = (1e-4, 0.01)
PAYLOAD_SIZE_M = 0.04
LINK_RADIUS_M = 0.015


@dataclass(frozen=True)
class PhysicsOptions:
    """Physics constants of the generated model (SI units; see the module docstring for the choices).

    ``timestep_s`` physics step; ``foot_radius_m`` foot sphere; ``foot_friction`` sliding friction;
    ``saturation_rad`` servo error at which the torque saturates (sets kp); ``armature_kgm2``
    reflected rotor inertia; ``start_clearance_m`` gap under the feet at the start (the robot drops
    onto the ground and settles).
    """

    timestep_s: float = DEFAULT_TIMESTEP_S
    foot_radius_m: float = 0.010
    foot_friction: float = 1.0
    saturation_rad: float = math.radians(3.0)
    armature_kgm2: float = 1.5e-3
    start_clearance_m: float = 0.002

    def __post_init__(self):
        object.__setattr__(self, "timestep_s", check_range("timestep_s", self.timestep_s, *TIMESTEP_RANGE_S, unit="s"))
        object.__setattr__(self, "foot_radius_m", check_range("foot_radius_m", self.foot_radius_m, 1e-3, 0.05))
        object.__setattr__(self, "foot_friction", check_range("foot_friction", self.foot_friction, 0.05, 5.0))
        object.__setattr__(self, "saturation_rad", check_range("saturation_rad", self.saturation_rad, 1e-3, 1.0))
        object.__setattr__(self, "armature_kgm2", check_range("armature_kgm2", self.armature_kgm2, 0.0, 1.0))
        object.__setattr__(self, "start_clearance_m",
                           check_range("start_clearance_m", self.start_clearance_m, 0.0, 0.1))


def foot_radius_of(robot: RobotSpec, options: PhysicsOptions | None = None) -> float:
    """The foot radius [m] of ``robot`` in MuJoCo: its model file's for a robot imported from one,
    else the generated model's (``options``, None = defaults)."""
    if robot.model is not None:
        return robot.model.foot_radius_m
    return (PhysicsOptions() if options is None else options).foot_radius_m


def servo_gains(robot: RobotSpec, options: PhysicsOptions) -> dict:
    """The servo class values: ``kp`` [N m/rad], ``force_limit`` [N m], ``damping`` [N m s/rad], ``armature``."""
    s = robot.servo
    return {"kp": s.stall_torque_nm / options.saturation_rad, "force_limit": s.stall_torque_nm,
            "damping": s.stall_torque_nm / s.speed_rad_s, "armature": options.armature_kgm2}


def _f(*vals) -> str:
    return " ".join(f"{float(v):.9g}" for v in vals)


def _rod_inertia(mass: float, length: float) -> tuple[float, float, float]:
    axial = 0.5 * mass * LINK_RADIUS_M ** 2
    trans = mass * (length ** 2 / 12.0 + LINK_RADIUS_M ** 2 / 4.0)
    return axial, trans, trans


def _box_inertia(mass: float, sx: float, sy: float, sz: float) -> tuple[float, float, float]:
    return (mass * (sy ** 2 + sz ** 2) / 12.0, mass * (sx ** 2 + sz ** 2) / 12.0, mass * (sx ** 2 + sy ** 2) / 12.0)


def _sub(parent, tag, **attrs):
    return ET.SubElement(parent, tag, {k.rstrip("_"): str(v) for k, v in attrs.items()})


def start_height_m(robot: RobotSpec, terrain: TerrainSpec | None, options: PhysicsOptions) -> float:
    """Height [m] of the body origin in the start pose: neutral stance on the highest ground under
    the feet, plus the foot radius (:func:`foot_radius_of`) and the start clearance."""
    ground = 0.0
    if terrain is not None and terrain.kind != "flat":
        ground = float(np.max(terrain.height_at(robot.neutral_feet_body()[:, :2])))
    return robot.stance_height_m + foot_radius_of(robot, options) + options.start_clearance_m + ground


def _defaults(root, robot: RobotSpec, options: PhysicsOptions):
    g = servo_gains(robot, options)
    default = _sub(root, "default")
    top = _sub(default, "default", class_="robot")
    _sub(top, "joint", type="hinge", damping=_f(g["damping"]), armature=_f(g["armature"]), frictionloss="0")
    _sub(top, "position", kp=_f(g["kp"]), forcerange=_f(-g["force_limit"], g["force_limit"]))
    _sub(top, "site", group="4", rgba="1 0.2 0.2 1", size="0.004")
    leg = robot.leg
    axes = {"coxa": "0 0 1", "femur": "0 -1 0", "tibia": "0 -1 0"}
    for j, name in enumerate(JOINTS):
        d = _sub(top, "default", class_=name)
        lo, hi = leg.lower_rad[j], leg.upper_rad[j]
        _sub(d, "joint", axis=axes[name], range=_f(lo, hi))
        _sub(d, "position", ctrlrange=_f(lo, hi))
    vis = _sub(top, "default", class_="visual")
    _sub(vis, "geom", contype="0", conaffinity="0", group="2", density="0", rgba="0.25 0.3 0.35 1")
    col = _sub(top, "default", class_="collision")
    _sub(col, "geom", contype="1", conaffinity="0", group="3", density="0", rgba="0.6 0.6 0.6 0.3")
    foot = _sub(col, "default", class_="foot")
    _sub(foot, "geom", type="sphere", size=_f(options.foot_radius_m), condim="3",
         friction=_f(options.foot_friction, 0.005, 0.0001), priority="1", solref="0.01 1",
         solimp="0.95 0.99 0.001")


def _leg(parent, robot: RobotSpec, i: int, options: PhysicsOptions):
    name = robot.leg_names[i]
    leg = robot.leg
    l1, l2, l3 = leg.coxa_m, leg.femur_m, leg.tibia_m
    x, y, z = robot.mount_xyz_m[i]
    quat = _f(*kinematics.hip_quat(robot.mount_yaw_rad[i], robot.leg.topology))
    masses = (robot.coxa_mass_kg, robot.femur_mass_kg, robot.tibia_mass_kg)
    coxa = _sub(parent, "body", name=f"{name}_coxa", pos=_f(x, y, z), quat=quat)
    _sub(coxa, "inertial", pos=_f(l1 / 2, 0, 0), mass=_f(masses[0]), diaginertia=_f(*_rod_inertia(masses[0], l1)))
    _sub(coxa, "joint", name=f"{name}_coxa", class_="coxa")
    _sub(coxa, "geom", name=f"{name}_coxa_visual", class_="visual", type="capsule", size=_f(0.012),
         fromto=_f(0, 0, 0, l1, 0, 0))
    femur = _sub(coxa, "body", name=f"{name}_femur", pos=_f(l1, 0, 0))
    _sub(femur, "inertial", pos=_f(l2 / 2, 0, 0), mass=_f(masses[1]), diaginertia=_f(*_rod_inertia(masses[1], l2)))
    _sub(femur, "joint", name=f"{name}_femur", class_="femur")
    _sub(femur, "geom", name=f"{name}_femur_visual", class_="visual", type="capsule", size=_f(0.01),
         fromto=_f(0, 0, 0, l2, 0, 0), rgba="0.85 0.55 0.1 1")
    tibia = _sub(femur, "body", name=f"{name}_tibia", pos=_f(l2, 0, 0))
    _sub(tibia, "inertial", pos=_f(l3 / 2, 0, 0), mass=_f(masses[2]), diaginertia=_f(*_rod_inertia(masses[2], l3)))
    _sub(tibia, "joint", name=f"{name}_tibia", class_="tibia")
    _sub(tibia, "geom", name=f"{name}_tibia_visual", class_="visual", type="capsule", size=_f(0.007),
         fromto=_f(0, 0, 0, l3, 0, 0))
    shin_end = l3 - 2.5 * options.foot_radius_m
    _sub(tibia, "geom", name=f"{name}_tibia_collision", class_="collision", type="capsule", size=_f(0.006),
         fromto=_f(0.01, 0, 0, max(shin_end, 0.011), 0, 0))
    _sub(tibia, "geom", name=f"{name}_foot", class_="foot", pos=_f(l3, 0, 0))
    _sub(tibia, "site", name=f"{name}_foot", pos=_f(l3, 0, 0))
    _sub(tibia, "site", name=f"{name}_touch", pos=_f(l3, 0, 0), type="sphere",
         size=_f(1.5 * options.foot_radius_m), rgba="0.2 0.8 0.2 0.2")


def check_payload(robot: RobotSpec, payload: PayloadSpec | None) -> None:
    """Refuse a ``payload`` whose centre is off the body's top (its length and width)."""
    if payload is not None:
        if abs(payload.x_m) > robot.body_length_m / 2 or abs(payload.y_m) > robot.body_width_m / 2:
            raise CpgaitError(f"payload at ({1e3 * payload.x_m:g}, {1e3 * payload.y_m:g}) mm is off the body; "
                              f"|x| <= {1e3 * robot.body_length_m / 2:g} mm and "
                              f"|y| <= {1e3 * robot.body_width_m / 2:g} mm are allowed")


def _payload(body, payload: PayloadSpec, thickness_m: float, **geom):
    """The payload box on top of ``body`` (a body ``thickness_m`` thick about its origin)."""
    s = PAYLOAD_SIZE_M / 2
    pb = _sub(body, "body", name="payload", pos=_f(payload.x_m, payload.y_m, thickness_m / 2 + s))
    _sub(pb, "inertial", pos="0 0 0", mass=_f(payload.mass_kg),
         diaginertia=_f(*_box_inertia(payload.mass_kg, 2 * s, 2 * s, 2 * s)))
    _sub(pb, "geom", name="payload", type="box", size=_f(s, s, s), rgba="0.55 0.55 0.6 1", contype="0",
         conaffinity="0", group="2", density="0", **geom)


def scene_parts_mjcf(robot: RobotSpec, terrain: TerrainSpec | None, payload: PayloadSpec | None) -> str:
    """An MJCF holding what a scene adds around a robot, as bodies to attach (an imported robot's
    scene, :mod:`cpgait.backends.mujoco.scene`): ``ground``, a static body with the ground of
    ``terrain`` (the same as :func:`build_mjcf`'s), and ``payload`` when one is given."""
    check_payload(robot, payload)
    root = ET.Element("mujoco", model="cpgait_scene_parts")
    asset = _sub(root, "asset")
    world = _sub(root, "worldbody")
    _ground(_sub(world, "body", name="ground"), asset, terrain)
    if payload is not None:
        _payload(world, payload, robot.body_thickness_m)
    return ET.tostring(root, encoding="unicode")


def _ground(world, asset, terrain: TerrainSpec | None):
    _sub(asset, "texture", name="grid", type="2d", builtin="checker", rgb1="0.82 0.84 0.86", rgb2="0.7 0.72 0.74",
         width="512", height="512", mark="edge", markrgb="0.5 0.5 0.5")
    _sub(asset, "material", name="grid", texture="grid", texrepeat="10 10", texuniform="true", reflectance="0")
    _sub(asset, "texture", name="skybox", type="skybox", builtin="gradient", rgb1="0.55 0.7 0.9", rgb2="0.1 0.15 0.2",
         width="512", height="512")
    attrs = dict(contype="0", conaffinity="1", condim="3", material="grid", friction="1 0.005 0.0001")
    if terrain is None or terrain.kind == "flat":
        _sub(world, "geom", name="floor", type="plane", size="0 0 0.05", **attrs)
    elif terrain.kind == "slope":
        a = -terrain.slope_rad  # rotation about +y by -slope: the plane rises along +x
        _sub(world, "geom", name="floor", type="plane", size="0 0 0.05",
             quat=_f(math.cos(a / 2), 0, math.sin(a / 2), 0), **attrs)
    else:
        h = terrain.heights()
        top = float(h.max())
        n = h.shape[0]
        half = (n - 1) * terrain.cell_m / 2
        data = (h / top if top > 0 else h)[::-1]   # MuJoCo's first elevation row lies at +y
        _sub(asset, "hfield", name="terrain", nrow=str(n), ncol=str(n),
             size=_f(half, half, max(top, 1e-6), FIELD_BASE_M), elevation=" ".join(f"{v:.6g}" for v in data.ravel()))
        _sub(world, "geom", name="floor", type="plane", size="0 0 0.05", **attrs)
        _sub(world, "geom", name="terrain", type="hfield", hfield="terrain", rgba="0.6 0.55 0.45 1",
             **{k: v for k, v in attrs.items() if k != "material"})


def build_mjcf(robot: RobotSpec, *, terrain: TerrainSpec | None = None, payload: PayloadSpec | None = None,
               options: PhysicsOptions | None = None) -> str:
    """The MJCF text of ``robot`` in its scene (module docstring): ground of ``terrain`` (None = flat),
    an optional ``payload``, physics ``options`` (None = defaults)."""
    options = PhysicsOptions() if options is None else options
    if not isinstance(robot, RobotSpec):
        raise CpgaitError(f"robot = {robot!r} is not a RobotSpec")
    check_payload(robot, payload)
    root = ET.Element("mujoco", model=robot.name)
    _sub(root, "compiler", angle="radian", autolimits="true")
    opt = _sub(root, "option", timestep=_f(options.timestep_s), integrator="implicitfast", cone="elliptic",
               impratio="10")
    del opt
    _sub(root, "statistic", center="0 0 0.05", extent="0.6")
    vis = _sub(root, "visual")
    _sub(vis, "global", offwidth="1280", offheight="720", azimuth="120", elevation="-20")
    _sub(vis, "quality", shadowsize="1024", offsamples="0")   # cheap enough for software (llvmpipe) EGL
    _sub(vis, "headlight", diffuse="0.6 0.6 0.6", ambient="0.3 0.3 0.3", specular="0 0 0")
    _defaults(root, robot, options)
    asset = _sub(root, "asset")
    world = _sub(root, "worldbody")
    _ground(world, asset, terrain)
    _sub(world, "light", name="sun", pos="0 0 3", dir="0 0 -1", directional="true", diffuse="0.5 0.5 0.5")
    z0 = start_height_m(robot, terrain, options)
    body = _sub(world, "body", name="body", pos=_f(0, 0, z0), childclass="robot")
    _sub(body, "freejoint", name="root")
    lx, ly, lz = robot.body_length_m, robot.body_width_m, robot.body_thickness_m
    _sub(body, "inertial", pos="0 0 0", mass=_f(robot.body_mass_kg),
         diaginertia=_f(*_box_inertia(robot.body_mass_kg, lx, ly, lz)))
    _sub(body, "camera", name="track", mode="trackcom", pos=_f(0.3, -0.7, 0.5), xyaxes="0.919 0.394 0 -0.25 0.58 0.78")
    _sub(body, "geom", name="body_visual", class_="visual", type="box", size=_f(lx / 2, ly / 2, lz / 2),
         rgba="0.15 0.35 0.7 0.75")
    _sub(body, "geom", name="body_collision", class_="collision", type="box", size=_f(lx / 2, ly / 2, lz / 2))
    _sub(body, "site", name="imu", pos="0 0 0")
    _sub(body, "site", name="belly", type="box", size=_f(lx / 2 + 0.002, ly / 2 + 0.002, lz / 2 + 0.002),
         rgba="1 0 0 0.1")
    for i, name in enumerate(robot.leg_names):
        _sub(body, "site", name=f"{name}_shoulder", pos=_f(*robot.mount_xyz_m[i]))
    if payload is not None:
        _payload(body, payload, lz, class_="visual")
    for i in range(robot.n_legs):
        _leg(body, robot, i, options)
    act = _sub(root, "actuator")
    for name in robot.leg_names:
        for j in JOINTS:
            _sub(act, "position", name=f"{name}_{j}", joint=f"{name}_{j}", class_=j)
    sens = _sub(root, "sensor")
    for name in robot.leg_names:
        _sub(sens, "touch", name=f"{name}_touch", site=f"{name}_touch")
    for name in robot.leg_names:
        _sub(sens, "accelerometer", name=f"{name}_shoulder_acc", site=f"{name}_shoulder")
    _sub(sens, "touch", name="body_touch", site="belly")
    _sub(sens, "accelerometer", name="imu_acc", site="imu")
    _sub(sens, "gyro", name="imu_gyro", site="imu")
    _sub(sens, "framequat", name="imu_quat", objtype="site", objname="imu")
    q = robot.neutral_q()
    key = _sub(root, "keyframe")
    _sub(key, "key", name="home", qpos=_f(0, 0, z0, 1, 0, 0, 0, *q.ravel()), ctrl=_f(*q.ravel()))
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="unicode") + "\n"
