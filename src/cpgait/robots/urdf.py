"""URDF generated from a :class:`~cpgait.robots.spec.RobotSpec` (no mujoco import), so that cpgait's
robots load in ROS tools and other simulators.

The kinematic tree is the MJCF's (:mod:`cpgait.robots.mjcf`, the convention of
:mod:`cpgait.kinematics`), written with URDF's elements:

* link ``body`` (the root; URDF has no free joint: a simulator decides whether the root floats), a
  box ``body_length_m`` x ``body_width_m`` x ``body_thickness_m`` of ``body_mass_kg``;
* per leg, revolute joint ``<leg>_coxa`` (parent ``body``, origin at ``mount_xyz_m`` turned by
  ``mount_yaw_rad`` about z, or a quarter turn about y for roll-pitch-pitch legs; axis ``0 0 1``) -> link ``<leg>_coxa`` -> revolute joint ``<leg>_femur``
  at ``(L1, 0, 0)``, axis ``0 -1 0`` -> link ``<leg>_femur`` -> revolute joint ``<leg>_tibia`` at
  ``(L2, 0, 0)``, axis ``0 -1 0`` -> link ``<leg>_tibia`` -> fixed joint ``<leg>_foot`` at
  ``(L3, 0, 0)`` -> link ``<leg>_foot`` (URDF has no sites: the foot point is this link's origin,
  the centre of its collision sphere of radius ``foot_radius_m``).
* joint ``limit``: ``lower``/``upper`` the spec's limits [rad], ``effort`` the servo's stall
  torque [N m], ``velocity`` its no-load speed [rad/s]; ``dynamics damping`` stall torque /
  no-load speed [N m s/rad], as in the MJCF.
* inertias as in the MJCF: uniform rods along the link (radius
  ``cpgait.robots.mjcf.LINK_RADIUS_M``), the body a uniform box; the foot link massless (it is welded to the tibia).
* collision: the body box, a tibia cylinder, the foot sphere; visual: the body box and a cylinder per
  link (URDF has no capsule).

A ``<mujoco>`` extension element (ignored by ROS parsers) tells MuJoCo's URDF compiler to keep the
visual geometry and the massless foot link (``discardvisual="false" fusestatic="false"``) and to
take the masses from the ``inertial`` elements only (``inertiafromgeom="false"``: else it gives the
foot link the mass of its sphere), so that ``mujoco.MjModel.from_xml_path`` gives one body per URDF
link, named as the link, with the spec's masses.

What the format cannot carry, and so is not in the file: the servos' position gains (URDF has no
actuators; ``transmission`` elements are ROS-control specific), contact softness and friction, the
sensors and sites, the ``home`` keyframe (the neutral stance is ``robots --show``'s) and the scene.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

from ..errors import CpgaitError
from ..legs import JOINTS
from .mjcf import PhysicsOptions, _box_inertia, _f, _rod_inertia, _sub, servo_gains
from .spec import RobotSpec

JOINT_AXES = {"coxa": (0, 0, 1), "femur": (0, -1, 0), "tibia": (0, -1, 0)}
"""Hinge axis of each joint in its link's frame (the MJCF's)."""

_ALONG_X = _f(0, math.pi / 2, 0)   # rpy turning a URDF cylinder (axis z) onto the link's x axis


def _inertial(link, mass: float, xyz, diag) -> None:
    inertial = _sub(link, "inertial")
    _sub(inertial, "origin", xyz=_f(*xyz), rpy="0 0 0")
    _sub(inertial, "mass", value=_f(mass))
    _sub(inertial, "inertia", ixx=_f(diag[0]), ixy="0", ixz="0", iyy=_f(diag[1]), iyz="0", izz=_f(diag[2]))


def _shape(link, kind: str, origin_xyz, geometry: str, rpy: str = "0 0 0", **size) -> None:
    el = _sub(link, kind)
    _sub(el, "origin", xyz=_f(*origin_xyz), rpy=rpy)
    geo = _sub(el, "geometry")
    _sub(geo, geometry, **{k: _f(v) if not isinstance(v, str) else v for k, v in size.items()})
    if kind == "visual":
        _sub(el, "material", name="leg")


def _rod_link(root, name: str, mass: float, length: float, radius: float, collision: bool = False):
    link = _sub(root, "link", name=name)
    _inertial(link, mass, (length / 2, 0, 0), _rod_inertia(mass, length))
    _shape(link, "visual", (length / 2, 0, 0), "cylinder", _ALONG_X, radius=radius, length=length)
    if collision:
        _shape(link, "collision", (length / 2, 0, 0), "cylinder", _ALONG_X, radius=radius, length=length)
    return link


def _joint(root, name: str, kind: str, parent: str, child: str, xyz, rpy=(0, 0, 0)):
    joint = _sub(root, "joint", name=name, type=kind)
    _sub(joint, "origin", xyz=_f(*xyz), rpy=_f(*rpy))
    _sub(joint, "parent", link=parent)
    _sub(joint, "child", link=child)
    return joint


def build_urdf(robot: RobotSpec, options: PhysicsOptions | None = None) -> str:
    """The URDF text of ``robot`` (module docstring); ``options`` gives the foot radius and the servo
    values (None = defaults)."""
    if not isinstance(robot, RobotSpec):
        raise CpgaitError(f"robot = {robot!r} is not a RobotSpec")
    options = PhysicsOptions() if options is None else options
    gains = servo_gains(robot, options)
    root = ET.Element("robot", name=robot.name)
    ext = _sub(root, "mujoco")
    _sub(ext, "compiler", discardvisual="false", fusestatic="false", inertiafromgeom="false", angle="radian")
    material = _sub(root, "material", name="leg")
    _sub(material, "color", rgba="0.25 0.3 0.35 1")
    lx, ly, lz = robot.body_length_m, robot.body_width_m, robot.body_thickness_m
    body = _sub(root, "link", name="body")
    _inertial(body, robot.body_mass_kg, (0, 0, 0), _box_inertia(robot.body_mass_kg, lx, ly, lz))
    for kind in ("visual", "collision"):
        _shape(body, kind, (0, 0, 0), "box", size=_f(lx, ly, lz))
    leg = robot.leg
    lengths = (leg.coxa_m, leg.femur_m, leg.tibia_m)
    masses = (robot.coxa_mass_kg, robot.femur_mass_kg, robot.tibia_mass_kg)
    radii = (0.012, 0.010, 0.007)
    for i, name in enumerate(robot.leg_names):
        rpy = (0, math.pi / 2, 0) if robot.leg.topology == "roll-pitch-pitch" else (0, 0, robot.mount_yaw_rad[i])
        parent, xyz = "body", robot.mount_xyz_m[i]
        for j, joint_name in enumerate(JOINTS):
            link = f"{name}_{joint_name}"
            _rod_link(root, link, masses[j], lengths[j], radii[j], collision=joint_name == "tibia")
            joint = _joint(root, link, "revolute", parent, link, xyz, rpy)
            _sub(joint, "axis", xyz=_f(*JOINT_AXES[joint_name]))
            _sub(joint, "limit", lower=_f(leg.lower_rad[j]), upper=_f(leg.upper_rad[j]),
                 effort=_f(gains["force_limit"]), velocity=_f(robot.servo.speed_rad_s))
            _sub(joint, "dynamics", damping=_f(gains["damping"]), friction="0")
            parent, xyz, rpy = link, (lengths[j], 0, 0), (0, 0, 0)
        foot = _sub(root, "link", name=f"{name}_foot")
        _shape(foot, "collision", (0, 0, 0), "sphere", radius=options.foot_radius_m)
        _joint(root, f"{name}_foot", "fixed", parent, f"{name}_foot", xyz)
    ET.indent(root, space="  ")
    return '<?xml version="1.0"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def robot_urdf(robot: RobotSpec) -> str:
    """The URDF text of any robot: :func:`build_urdf` of a built-in one, the model's own tree
    (:func:`cpgait.backends.mujoco.urdf_export.model_urdf`) of an imported one."""
    if robot.model is not None:
        from ..backends.mujoco.urdf_export import model_urdf

        return model_urdf(robot)
    return build_urdf(robot)
