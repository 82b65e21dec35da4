"""The URDF of a robot imported from a model file: the model's own tree, as MuJoCo compiles it
(:func:`cpgait.backends.mujoco.model_file.load_spec`: the file unchanged, absent visual assets
dropped), written with URDF's elements, so that ROS tools (RViz, ``robot_state_publisher``) and
other simulators load the robot cpgait walks, and ``cpgait robots --import`` reads it back.

* A link per body of the base's subtree, named as the body; the base is the root (URDF has no free
  joint). Its ``inertial`` is MuJoCo's: mass, centre of mass and the principal inertia with the
  principal axes as the origin's ``rpy``.
* A joint per child body: ``revolute`` for a hinge with limits (``continuous`` without), ``fixed``
  for a welded body; slide and ball joints are refused. A URDF joint sits at its child link's
  origin, so a hinge whose anchor is off its body's origin moves the link frame onto the anchor (the
  link's contents move back by as much). ``axis`` the hinge's, ``limit`` its range, ``effort`` the
  force limit the walk's servo has (:func:`cpgait.backends.mujoco.scene.imported_scene`: the model's
  actuator force range), ``velocity`` the servo model's speed limit; ``dynamics`` damping and
  friction loss.
* Geometry: a geom that collides (``contype`` or ``conaffinity``) is a ``collision``, the others
  ``visual``; box, sphere and cylinder as they are, a capsule as its cylinder and two end spheres
  (ROS's URDF has no capsule), an ellipsoid as the sphere of its largest radius, a mesh by its file's
  absolute path with its scale; planes and height fields are not the robot's and are left out.
* Per leg a link ``<leg>_foot`` on a fixed joint at the foot point (the frame ROS tools name a
  foot's contact by, e.g. a ``WrenchStamped``), holding the foot's collision geom where the foot is
  a geom.
* A ``<mujoco>`` element (ignored by ROS parsers): MuJoCo's URDF compiler keeps the links of fixed
  joints and takes the masses from the ``inertial`` elements only.

What URDF cannot carry is not in it: actuators and their gains, contact softness and friction,
joint armature, sensors, keyframes. Re-imported, the robot has the same legs, masses and limits.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import mujoco
import numpy as np

from ...errors import CpgaitError
from ...robots.mjcf import _f, _sub
from .model_file import compile_spec, load_spec
from .scene import SPEED_MAX_RAD_S, _foot_frame, _torque_limits

_G = mujoco.mjtGeom


def _rpy(quat) -> tuple[float, float, float]:
    """Roll, pitch, yaw [rad] (URDF's fixed-axis x-y-z) of a unit quaternion (w, x, y, z)."""
    w, x, y, z = (float(v) for v in quat)
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    yaw = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return roll, pitch, yaw


def _rotate(quat, v) -> np.ndarray:
    out = np.zeros(3)
    mujoco.mju_rotVecQuat(out, np.asarray(v, dtype=float), np.asarray(quat, dtype=float))
    return out


def _origin(el, xyz, quat=(1.0, 0.0, 0.0, 0.0)) -> None:
    _sub(el, "origin", xyz=_f(*xyz), rpy=_f(*_rpy(quat)))


def _geometry(link, kind: str, shape: str, xyz, quat, **size) -> None:
    el = _sub(link, kind)
    _origin(el, xyz, quat)
    _sub(_sub(el, "geometry"), shape, **{k: (v if isinstance(v, str) else _f(v)) for k, v in size.items()})


def _geom(link, m: mujoco.MjModel, g: int, shift) -> None:
    """Geom ``g`` into ``link`` (module docstring), its position moved by ``-shift`` (the link frame's
    offset from its body's)."""
    kind = "collision" if (m.geom_contype[g] or m.geom_conaffinity[g]) else "visual"
    t, size, q = int(m.geom_type[g]), m.geom_size[g], m.geom_quat[g]
    p = m.geom_pos[g] - shift
    if t == _G.mjGEOM_BOX:
        _geometry(link, kind, "box", p, q, size=_f(*(2 * size)))
    elif t == _G.mjGEOM_SPHERE:
        _geometry(link, kind, "sphere", p, q, radius=size[0])
    elif t == _G.mjGEOM_ELLIPSOID:
        _geometry(link, kind, "sphere", p, q, radius=float(np.max(size)))
    elif t in (_G.mjGEOM_CYLINDER, _G.mjGEOM_CAPSULE):
        _geometry(link, kind, "cylinder", p, q, radius=size[0], length=2 * size[1])
        if t == _G.mjGEOM_CAPSULE:
            for end in (1.0, -1.0):
                _geometry(link, kind, "sphere", p + _rotate(q, [0.0, 0.0, end * size[1]]), q, radius=size[0])
    elif t == _G.mjGEOM_MESH:
        mesh = int(m.geom_dataid[g])
        path = m.mesh_pathadr[mesh]
        file = m.paths[path:].split(b"\0", 1)[0].decode() if path >= 0 else ""
        if file:
            _geometry(link, kind, "mesh", p, q, filename=file, scale=_f(*m.mesh_scale[mesh]))


def model_urdf(robot) -> str:
    """The URDF text of an imported ``robot`` (a :class:`~cpgait.robots.spec.RobotSpec` with a
    ``model``), module docstring."""
    ref = robot.model
    if ref is None:
        raise CpgaitError(f"robot {robot.name!r} was not imported from a model file: cpgait.robots.urdf writes its URDF")
    m = compile_spec(load_spec(ref.file), ref.file)
    base = m.body(ref.base).id
    joints = [j for leg in ref.legs for j in leg.joints]
    effort = dict(zip(joints, _torque_limits(m, joints, math.nan)))
    bodies = [b for b in range(m.nbody) if b == base or _below(m, b, base)]
    shift = {}   # body -> its link frame's offset in the body frame (the hinge's anchor)
    for b in bodies:
        own = [j for j in range(m.njnt) if m.jnt_bodyid[j] == b and m.jnt_type[j] != mujoco.mjtJoint.mjJNT_FREE]
        if len(own) > 1 or any(m.jnt_type[j] != mujoco.mjtJoint.mjJNT_HINGE for j in own):
            names = ", ".join(m.joint(j).name for j in own)
            raise CpgaitError(f"model file {ref.file!r}: body {m.body(b).name!r} has joints ({names}) that URDF "
                              f"cannot write (one hinge per link)")
        shift[b] = (own[0], m.jnt_pos[own[0]].copy()) if own and b != base else (None, np.zeros(3))
    root = ET.Element("robot", name=robot.name)
    _sub(_sub(root, "mujoco"), "compiler", discardvisual="false", fusestatic="false", inertiafromgeom="false",
         angle="radian")
    feet = {}
    for name, leg in zip(robot.leg_names, ref.legs):
        feet[name] = _foot_point(m, leg)
    foot_geoms = {g for _b, _p, g in feet.values() if g is not None}
    for b in bodies:
        _j, s = shift[b]
        link = _sub(root, "link", name=m.body(b).name)
        if m.body_mass[b] > 0:
            inertial = _sub(link, "inertial")
            _origin(inertial, m.body_ipos[b] - s, m.body_iquat[b])
            _sub(inertial, "mass", value=_f(m.body_mass[b]))
            i = m.body_inertia[b]
            _sub(inertial, "inertia", ixx=_f(i[0]), ixy="0", ixz="0", iyy=_f(i[1]), iyz="0", izz=_f(i[2]))
        for g in range(m.ngeom):
            if m.geom_bodyid[g] == b and g not in foot_geoms and m.geom_type[g] not in (_G.mjGEOM_PLANE, _G.mjGEOM_HFIELD):
                _geom(link, m, g, s)
    for b in bodies:
        if b == base:
            continue
        parent = int(m.body_parentid[b])
        j, s = shift[b]
        xyz = m.body_pos[b] + _rotate(m.body_quat[b], s) - shift[parent][1]
        if j is None:
            joint = _sub(root, "joint", name=f"{m.body(b).name}_fixed", type="fixed")
        else:
            limited = bool(m.jnt_limited[j])
            joint = _sub(root, "joint", name=m.joint(j).name, type="revolute" if limited else "continuous")
        _origin(joint, xyz, m.body_quat[b])
        _sub(joint, "parent", link=m.body(parent).name)
        _sub(joint, "child", link=m.body(b).name)
        if j is not None:
            _sub(joint, "axis", xyz=_f(*m.jnt_axis[j]))
            tau = effort.get(m.joint(j).name, math.nan)
            lim = {"effort": _f(tau if np.isfinite(tau) else 0.0), "velocity": _f(SPEED_MAX_RAD_S)}
            if m.jnt_limited[j]:
                lim = {"lower": _f(m.jnt_range[j, 0]), "upper": _f(m.jnt_range[j, 1]), **lim}
            _sub(joint, "limit", **lim)
            dof = int(m.jnt_dofadr[j])
            _sub(joint, "dynamics", damping=_f(m.dof_damping[dof]), friction=_f(m.dof_frictionloss[dof]))
    for name, (body, point, g) in feet.items():
        link = _sub(root, "link", name=f"{name}_foot")
        if g is not None:
            _geom(link, m, g, m.geom_pos[g])
        joint = _sub(root, "joint", name=f"{name}_foot", type="fixed")
        _origin(joint, point - shift[body][1])
        _sub(joint, "parent", link=m.body(body).name)
        _sub(joint, "child", link=f"{name}_foot")
    ET.indent(root, space="  ")
    return '<?xml version="1.0"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def _below(m: mujoco.MjModel, b: int, top: int) -> bool:
    while b != 0:
        if b == top:
            return True
        b = int(m.body_parentid[b])
    return False


def _foot_point(m: mujoco.MjModel, leg) -> tuple[int, np.ndarray, int | None]:
    """``(body, point in its frame, the geom centred there or None)`` of a leg's foot (the scene's
    :func:`~cpgait.backends.mujoco.scene._foot_frame`)."""
    name, p = _foot_frame(m, leg.foot, leg.foot_xyz_m)
    b = m.body(name).id
    at = [g for g in range(m.ngeom) if m.geom_bodyid[g] == b and np.linalg.norm(m.geom_pos[g] - p) < 1e-9]
    return b, p, (at[0] if at else None)
