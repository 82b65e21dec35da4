"""Forward kinematics of a URDF by MuJoCo's URDF reader: the foot links' poses that a ROS tool
computes from the same URDF (the bag's ``tf`` frames, :mod:`cpgait.ros.bag`)."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import mujoco
import numpy as np


def kinematic_tree(urdf_text: str) -> str:
    """``urdf_text`` without its visual and collision shapes: the links, joints and inertias alone
    (what forward kinematics needs; an imported robot's meshes may be absent)."""
    root = ET.fromstring(urdf_text)
    for link in root.iter("link"):
        for shape in [c for c in link if c.tag in ("visual", "collision")]:
            link.remove(shape)
    return ET.tostring(root, encoding="unicode")


class UrdfKinematics:
    """Forward kinematics of a URDF (its kinematic tree compiled by MuJoCo's URDF reader): the foot
    links' poses in the base link's frame for joint angles in the URDF's convention."""

    def __init__(self, urdf_text: str, joints):
        """``joints``: the URDF's :class:`cpgait.ros.frames.UrdfJoints` (joint names, foot links, base link)."""
        self.model = mujoco.MjModel.from_xml_string(kinematic_tree(urdf_text))
        self.data = mujoco.MjData(self.model)
        self._qadr = np.array([self.model.joint(name).qposadr[0] for name in joints.names])
        self._feet = np.array([self.model.body(name).id for name in joints.foot_links])
        self._base = self.model.body(joints.base_link).id
        self._mj_kinematics = mujoco.mj_kinematics

    def feet(self, q_urdf) -> tuple[np.ndarray, np.ndarray]:
        """Foot link origins ``(N, 3)`` [m] and orientations ``(N, 3, 3)`` in the base link's frame
        for the URDF joint angles ``q_urdf`` (3N,) [rad]."""
        d = self.data
        d.qpos[self._qadr] = q_urdf
        self._mj_kinematics(self.model, d)
        rb = d.xmat[self._base].reshape(3, 3)
        pos = (d.xpos[self._feet] - d.xpos[self._base]) @ rb
        rot = np.einsum("ji,njk->nik", rb, d.xmat[self._feet].reshape(-1, 3, 3))
        return pos, rot
