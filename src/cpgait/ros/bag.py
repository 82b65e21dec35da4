"""A walk as a ROS 2 bag in MCAP storage (``cpgait walk --rosbag DIR``), for ``ros2 bag play``, RViz 2
and Foxglove, written with ``rosbags`` (the ``ros`` extra) without a ROS installation.

The topics (standard message types; every stamp is the walk's time ``t`` [s] from 0, the same as
each message's bag time; frames are the URDF's links and ``odom``):

- ``/robot_description`` (``std_msgs/msg/String``): the robot's URDF (:func:`cpgait.robots.urdf.robot_urdf`),
  the first message, offered with transient-local durability (latched);
- ``/joint_states`` (``sensor_msgs/msg/JointState``), one per control step: the URDF's leg joint names
  and the joint references of the spatial stage as positions (``q_<leg>_<joint>`` of ``trace.csv``
  in the URDF's convention, :mod:`cpgait.ros.frames`);
- ``/measured/joint_states`` (the same type; physics runs): the measured joint angles as positions
  (``qm_<leg>_<joint>``) and the servos' torques as efforts (``effort_<leg>_<joint>``) [N m];
- ``/tf`` (``tf2_msgs/msg/TFMessage``): ``odom`` -> the base link, the body pose (``body_*``: measured in
  physics, planned on the kinematic walker);
- ``/feet/<leg>/wrench`` (``geometry_msgs/msg/WrenchStamped``, frame ``<leg>_foot``; physics runs): the
  measured foot normal force (``force_<leg>``) as a world-vertical force, expressed in the foot link's
  frame (its orientation by the URDF's kinematics at the measured angles and pose); and all of them as
  ``/feet/forces`` (``std_msgs/msg/Float64MultiArray``, leg order, the dimension's label names the legs) [N],
  what a plot takes;
- ``/markers`` (``visualization_msgs/msg/MarkerArray``, frame ``odom``): the support polygon (a closed
  line through the feet in contact), the COP (physics), the centre of mass and the PCRG reference
  (a stability loop), as the video draws them;
- ``/stability/ssm`` (``std_msgs/msg/Float64``) [m]: the static stability margin (``ssm_m``: of the
  measured COP in physics, of the centre of mass elsewhere); ``/stability/ssm_com`` [m] (physics): the
  true centre of mass's margin (``ssm_com_m``);
- ``/clock`` (``rosgraph_msgs/msg/Clock``): the walk's time, for ``use_sim_time``.

Message definitions are ROS 2 Jazzy's (the bag records them, as rosbag2 does); the metadata is
rosbag2's version 8.
"""

from __future__ import annotations

import importlib.util
import os
import shutil
from pathlib import Path

import numpy as np

from ..errors import CpgaitError
from .messages import typestore
from .frames import ODOM_FRAME, euler_to_matrix, euler_to_quaternion, urdf_joints

#: The extra that provides the bag writer.
EXTRA = "ros"
#: Marker colours (r, g, b, a), as the video draws them.
_COLORS = {"support": (0.1, 0.6, 1.0, 1.0), "cop": (1.0, 0.2, 0.2, 1.0), "com": (0.1, 0.8, 0.2, 1.0),
           "pcrg": (1.0, 0.8, 0.0, 1.0)}


def require_rosbags(what: str = "--rosbag") -> None:
    """Raise a one-line :class:`CpgaitError` naming the extra when ``rosbags`` is not installed."""
    if importlib.util.find_spec("rosbags") is None:
        raise CpgaitError(f"{what} needs the ROS 2 bag writer: pip install 'cpgait[{EXTRA}]' (rosbags is not installed)")


def check_bag_path(path, what: str = "--rosbag") -> Path:
    """The bag folder ``path``, refused in one line when it exists already (a bag is never overwritten)."""
    p = Path(path)
    if p.exists():
        raise CpgaitError(f"{what} {p}: exists already; a bag is written into a new folder")
    return p


class BagWriter:
    """A rosbag2 MCAP writer with the messages' types at hand: ``add(topic, msgtype)`` once, then
    ``write(topic, t_s, message)``. Writes into a hidden sibling folder and renames it into place on
    :meth:`close`, so ``path`` is a complete bag or absent."""

    def __init__(self, path):
        from rosbags.rosbag2 import StoragePlugin, Writer

        self.path = check_bag_path(path)
        self.ts = typestore()
        self.T = self.ts.types
        self._stage = self.path.parent / f".{self.path.name}.partial-{os.getpid()}"
        shutil.rmtree(self._stage, ignore_errors=True)
        self._stage.mkdir(parents=True)
        self._writer = Writer(self._stage / self.path.name, version=8, storage_plugin=StoragePlugin.MCAP)
        self._writer.open()
        self._conns: dict = {}

    def add(self, topic: str, msgtype: str, latched: bool = False) -> None:
        qos = ()
        if latched:
            from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness, QosReliability,
                                            QosTime)
            zero = QosTime(0, 0)
            qos = (Qos(QosHistory.KEEP_LAST, 1, QosReliability.RELIABLE, QosDurability.TRANSIENT_LOCAL, zero, zero,
                       QosLiveliness.AUTOMATIC, zero, False),)
        self._conns[topic] = (self._writer.add_connection(topic, msgtype, typestore=self.ts,
                                                          offered_qos_profiles=qos), msgtype)

    def write(self, topic: str, t_ns: int, message) -> None:
        conn, msgtype = self._conns[topic]
        self._writer.write(conn, t_ns, self.ts.serialize_cdr(message, msgtype))

    def write_raw(self, topic: str, t_ns: int, data) -> None:
        """Write one message already serialized (CDR bytes) at ``t_ns`` [ns]."""
        self._writer.write(self._conns[topic][0], t_ns, data)

    def close(self) -> Path:
        """Finish the bag (its ``metadata.yaml``) and move it into place; returns its folder."""
        self._writer.close()
        os.replace(self._stage / self.path.name, self.path)
        shutil.rmtree(self._stage, ignore_errors=True)
        return self.path

    def abort(self) -> None:
        try:
            self._writer.close()
        except Exception:   # the bag is discarded whatever state the writer is in
            pass
        shutil.rmtree(self._stage, ignore_errors=True)


def _nanoseconds(t_s: np.ndarray) -> np.ndarray:
    return np.round(np.asarray(t_s, dtype=float) * 1e9).astype(np.int64)


def _path_step(obj, key: str):
    return obj[int(key)] if key.isdigit() else getattr(obj, key)


def _set_path(obj, path: str, value) -> None:
    *head, last = path.split(".")
    for key in head:
        obj = _path_step(obj, key)
    if last.isdigit():
        obj[int(last)] = value
    else:
        setattr(obj, last, value)


def serialize_series(ts, msgtype: str, message, columns: dict) -> np.ndarray:
    """The CDR bytes ``(T, size)`` of ``T`` messages equal to ``message`` but for the scalar fields
    ``columns`` (``{"a.b.0.c": (dtype, (T,) values)}``; ``dtype`` '<f8', '<i4' or '<u4').

    ``rosbags`` serializes ``message`` once with a distinct sentinel in each of those fields; each
    row is that layout with the step's values written where the sentinels landed (a field that
    several paths share, as one stamp object in several headers, is written at each place). Only
    for messages whose size does not change with the values (no strings or sequences among them)."""
    n = len(next(iter(columns.values()))[1])
    sentinels = {}
    for i, (path, (dtype, _values)) in enumerate(columns.items()):
        code = 0x5A5A0000 + i   # a bit pattern no other field of these messages holds
        value = np.array([(code << 32) | 0x7FF1A5A5], dtype="<u8").view("<f8")[0] if dtype == "<f8" else code
        sentinels[path] = np.array([value], dtype=dtype).tobytes()
        _set_path(message, path, float(value) if dtype == "<f8" else int(value))
    raw = bytes(ts.serialize_cdr(message, msgtype))
    rows = np.tile(np.frombuffer(raw, dtype=np.uint8), (n, 1))
    for path, (dtype, values) in columns.items():
        mark, width = sentinels[path], np.dtype(dtype).itemsize
        places = [i for i in range(len(raw) - width + 1) if raw.startswith(mark, i)]
        if not places:
            raise RuntimeError(f"{msgtype} {path}: its sentinel is not in the serialized message")
        cells = np.ascontiguousarray(values, dtype=dtype).view(np.uint8).reshape(n, width)
        for at in places:
            rows[:, at:at + width] = cells
    return rows


def _templates(T, joint_names: list, base_link: str, foot_links: tuple, n_ring: int) -> dict:
    """One message per kind (its fields zero), as :func:`serialize_series` takes them; every header
    shares one stamp object, so one stamp column serves a message's every header."""
    V3, Point, Quat = T["geometry_msgs/msg/Vector3"], T["geometry_msgs/msg/Point"], T["geometry_msgs/msg/Quaternion"]
    stamp = T["builtin_interfaces/msg/Time"](sec=0, nanosec=0)
    header = lambda frame: T["std_msgs/msg/Header"](stamp=stamp, frame_id=frame)   # noqa: E731
    out = {"clock": T["rosgraph_msgs/msg/Clock"](clock=stamp)}
    for kind, efforts in (("joints", 0), ("measured", len(joint_names))):
        out[kind] = T["sensor_msgs/msg/JointState"](header=header(""), name=list(joint_names),
                                                     position=np.zeros(len(joint_names)), velocity=np.zeros(0),
                                                     effort=np.zeros(efforts))
    tf = T["geometry_msgs/msg/TransformStamped"](
        header=header(ODOM_FRAME), child_frame_id=base_link,
        transform=T["geometry_msgs/msg/Transform"](translation=V3(x=0.0, y=0.0, z=0.0),
                                                   rotation=Quat(x=0.0, y=0.0, z=0.0, w=1.0)))
    out["tf"] = T["tf2_msgs/msg/TFMessage"](transforms=[tf])
    for frame in foot_links:
        out[frame] = T["geometry_msgs/msg/WrenchStamped"](
            header=header(frame), wrench=T["geometry_msgs/msg/Wrench"](force=V3(x=0.0, y=0.0, z=0.0),
                                                                         torque=V3(x=0.0, y=0.0, z=0.0)))
    M = T["visualization_msgs/msg/Marker"]
    no_texture = T["sensor_msgs/msg/CompressedImage"](header=header(""), format="", data=np.zeros(0, dtype=np.uint8))
    no_mesh = T["visualization_msgs/msg/MeshFile"](filename="", data=np.zeros(0, dtype=np.uint8))
    zero = T["builtin_interfaces/msg/Duration"](sec=0, nanosec=0)
    markers = []
    for ns, kind, size in (("support", M.LINE_STRIP, 0.004), ("com", M.SPHERE, 0.02), ("cop", M.SPHERE, 0.015),
                           ("pcrg", M.SPHERE, 0.015)):
        pose = T["geometry_msgs/msg/Pose"](position=Point(x=0.0, y=0.0, z=0.0), orientation=Quat(x=0.0, y=0.0, z=0.0, w=1.0))
        points = [Point(x=0.0, y=0.0, z=0.0) for _ in range(n_ring if kind == M.LINE_STRIP else 0)]
        markers.append(M(header=header(ODOM_FRAME), ns=ns, id=0, type=kind, action=M.ADD, pose=pose,
                         scale=V3(x=size, y=size, z=size), color=T["std_msgs/msg/ColorRGBA"](*map(float, _COLORS[ns])),
                         lifetime=zero, frame_locked=False, points=points, colors=[], texture_resource="",
                         texture=no_texture, uv_coordinates=[], text="", mesh_resource="", mesh_file=no_mesh,
                         mesh_use_embedded_materials=False))
    out["markers"] = markers
    return out


def _stamp_columns(path: str, t_ns: np.ndarray) -> dict:
    return {f"{path}.sec": ("<i4", t_ns // 1_000_000_000), f"{path}.nanosec": ("<u4", t_ns % 1_000_000_000)}


def _support_rings(feet: np.ndarray, contact: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    """``(T, N + 1, 3)`` [m]: each step's support polygon as a closed line at the mean height of the
    feet in contact, padded to N + 1 points by repeating its first vertex (a line strip draws the
    same); one foot or none: every point on that foot or at ``fallback`` (T, 3) (nothing drawn)."""
    from ..stability.geometry import support_polygon

    n_steps, n = contact.shape
    rings = np.empty((n_steps, n + 1, 3))
    for k in range(n_steps):
        down = contact[k]
        z = feet[k, down, 2].mean() if down.any() else fallback[k, 2]
        hull = support_polygon(feet[k, :, :2], down)
        if len(hull) == 0:
            hull = fallback[k, None, :2]
        ring = np.vstack([hull, np.repeat(hull[:1], n + 1 - len(hull), axis=0)])
        rings[k, :, :2], rings[k, :, 2] = ring, z
    return rings


def write_walk_bag(path, result) -> Path:
    """Write the bag of a finished (or interrupted) walk, a :class:`~cpgait.pipeline.walk.WalkResult`,
    into the new folder ``path`` (module docstring); returns the folder."""
    require_rosbags()
    from ..robots.urdf import robot_urdf

    a, robot = result.arrays, result.robot
    urdf = robot_urdf(robot)
    joints = urdf_joints(robot)
    t_ns = _nanoseconds(a["t"])
    n_steps, n = a["contact"].shape
    physics = "force" in a
    pose = a["body_pose"]
    quat = euler_to_quaternion(pose[:, 3], pose[:, 4], pose[:, 5])
    bag = BagWriter(path)
    try:
        ts = bag.ts
        tpl = _templates(bag.T, list(joints.names), joints.base_link, joints.foot_links, n + 1)
        series = {}   # topic -> (msgtype, (T, size) bytes)

        def add(topic, msgtype, message, columns, stamp="header.stamp"):
            stamps = _stamp_columns(stamp, t_ns) if stamp else {}
            series[topic] = (msgtype, serialize_series(ts, msgtype, message, {**stamps, **columns}))

        add("/clock", "rosgraph_msgs/msg/Clock", tpl["clock"], {}, stamp="clock")
        q_ref = joints.to_urdf(a["q"])
        add("/joint_states", "sensor_msgs/msg/JointState", tpl["joints"],
            {f"position.{j}": ("<f8", q_ref[:, j]) for j in range(3 * n)})
        tf_cols = {f"transforms.0.transform.translation.{c}": ("<f8", pose[:, i]) for i, c in enumerate("xyz")}
        tf_cols.update({f"transforms.0.transform.rotation.{c}": ("<f8", quat[:, i]) for i, c in enumerate("xyzw")})
        add("/tf", "tf2_msgs/msg/TFMessage", tpl["tf"], tf_cols, stamp="transforms.0.header.stamp")
        if physics:
            q_meas, effort = joints.to_urdf(a["q_meas"]), joints.effort_to_urdf(a["effort"])
            cols = {f"position.{j}": ("<f8", q_meas[:, j]) for j in range(3 * n)}
            cols.update({f"effort.{j}": ("<f8", effort[:, j]) for j in range(3 * n)})
            add("/measured/joint_states", "sensor_msgs/msg/JointState", tpl["measured"], cols)
            from ..backends.mujoco.urdf_kinematics import UrdfKinematics
            kin = UrdfKinematics(urdf, joints)
            rot_body = euler_to_matrix(pose[:, 3], pose[:, 4], pose[:, 5])
            up = np.empty((n_steps, n, 3))   # the world vertical in each foot link's frame
            for k in range(n_steps):
                _pos, rot = kin.feet(q_meas[k])
                up[k] = np.einsum("j,njk->nk", rot_body[k][2], rot)   # row z of each foot link's world rotation
            force = a["force"][:, :, None] * up
            for i, (leg, frame) in enumerate(zip(robot.leg_names, joints.foot_links)):
                add(f"/feet/{leg}/wrench", "geometry_msgs/msg/WrenchStamped", tpl[frame],
                    {f"wrench.force.{c}": ("<f8", force[:, i, j]) for j, c in enumerate("xyz")})
            T = bag.T
            dims = [T["std_msgs/msg/MultiArrayDimension"](label=",".join(robot.leg_names), size=n, stride=n)]
            forces = T["std_msgs/msg/Float64MultiArray"](layout=T["std_msgs/msg/MultiArrayLayout"](dim=dims, data_offset=0),
                                                         data=np.zeros(n))
            add("/feet/forces", "std_msgs/msg/Float64MultiArray", forces,
                {f"data.{i}": ("<f8", a["force"][:, i]) for i in range(n)}, stamp=None)
        Float64 = bag.T["std_msgs/msg/Float64"]
        for topic, key in (("/stability/ssm", "ssm_m"), ("/stability/ssm_com", "ssm_com_m")):
            if key in a:
                add(topic, "std_msgs/msg/Float64", Float64(data=0.0), {"data": ("<f8", a[key])}, stamp=None)
        feet, contact, com = a["feet_world"], a["contact"], a["com_world"]
        rings = _support_rings(feet, contact, com)
        markers = tpl["markers"]
        cols = {f"markers.0.points.{p}.{c}": ("<f8", rings[:, p, j]) for p in range(n + 1) for j, c in enumerate("xyz")}
        spheres = {"com": com}
        if "cop" in a:
            spheres["cop"] = np.column_stack([a["cop"], rings[:, 0, 2]])
        if "pcrg" in a:
            spheres["pcrg"] = np.column_stack([a["pcrg"], rings[:, 0, 2]])
        kept = [markers[0]] + [m for m in markers[1:] if m.ns in spheres]
        for i, m in enumerate(kept[1:], start=1):
            cols.update({f"markers.{i}.pose.position.{c}": ("<f8", spheres[m.ns][:, j]) for j, c in enumerate("xyz")})
        add("/markers", "visualization_msgs/msg/MarkerArray", bag.T["visualization_msgs/msg/MarkerArray"](markers=kept),
            cols, stamp="markers.0.header.stamp")
        bag.add("/robot_description", "std_msgs/msg/String", latched=True)
        for topic, (msgtype, _rows) in series.items():
            bag.add(topic, msgtype)
        bag.write("/robot_description", int(t_ns[0]), bag.T["std_msgs/msg/String"](data=urdf))
        for k, tk in enumerate(t_ns.tolist()):
            for topic, (_msgtype, rows) in series.items():
                bag.write_raw(topic, tk, rows[k])
    except BaseException:
        bag.abort()
        raise
    return bag.close()
