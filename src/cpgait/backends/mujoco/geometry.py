"""The robot's MuJoCo model as a MuJoCo run builds it (:func:`robot_model`), its joint addresses
(:func:`cpgait.backends.mujoco.addresses.joint_addresses`, the mapping of cpgait's joint angles onto ``qpos``) and its visual
geometry posed from a body pose and joint angles (:class:`ModelGeometry`, what ``cpgait view``
draws).

Drawn geoms (:attr:`ModelGeometry.geoms`): every geom of a body of the robot (the base body's
subtree, so neither the floor nor the terrain) in a visible group (0-2, what MuJoCo's own viewer
shows) with a visible colour, and each leg's foot geom (the geom at the foot site ``<leg>_foot``
of its body: a collision sphere in cpgait's own models, of any group). Each is a triangle mesh ``(V, 3)`` / ``(F, 3)``
in its own frame (:func:`geom_mesh`: box, sphere, capsule, cylinder, ellipsoid tessellated; a mesh
geom's own vertices); geoms of the same shape share one (the legs' links), so that a page draws
each shape as one batch of instances.

Pose (:meth:`ModelGeometry.pose`): the free joint's ``qpos`` is the body position and quaternion,
each leg joint ``q_model = sign (q - offset)`` at its servo's joint (the mapping the backend
drives with), then ``mj_kinematics``; a geom's world pose is MuJoCo's ``geom_xpos`` and its
body's ``xquat`` times its ``geom_quat``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import mujoco
import numpy as np

from ...errors import CpgaitError
from ...robots.mjcf import PhysicsOptions, build_mjcf, start_height_m
from ...robots.spec import RobotSpec
from .addresses import joint_addresses

#: Geom groups drawn (MuJoCo's viewer shows 0-2 by default; cpgait's collision geoms are group 3).
VISIBLE_GROUPS = (0, 1, 2)
#: Segments around a tessellated round geom.
ROUND_SEGMENTS = 16


class RobotModel(NamedTuple):
    """The compiled model of a robot in its scene: ``model``, ``xml`` (the generated MJCF, None for
    an imported robot), the leg joints' ``sign`` / ``offset`` ``(3N,)`` (``q_model = sign (q -
    offset)``), the ``home`` keyframe's and the ``base`` body's names."""

    model: mujoco.MjModel
    xml: str | None
    sign: np.ndarray
    offset: np.ndarray
    home: str
    base: str


def robot_model(robot: RobotSpec, terrain=None, payload=None, options: PhysicsOptions | None = None) -> RobotModel:
    """The :class:`RobotModel` of ``robot`` on ``terrain`` (a :class:`~cpgait.terrain.TerrainSpec`,
    None = flat) with ``payload``: a built-in robot's generated MJCF (:func:`build_mjcf`), an
    imported one's scene around its model file (:func:`.scene.imported_scene`)."""
    options = PhysicsOptions() if options is None else options
    n = 3 * robot.n_legs
    if robot.model is None:
        xml = build_mjcf(robot, terrain=terrain, payload=payload, options=options)
        try:
            model = mujoco.MjModel.from_xml_string(xml)
        except ValueError as exc:  # a bug of the generator, not of the user's input
            raise CpgaitError(f"MuJoCo rejected the generated model of {robot.name!r}: {exc}") from None
        return RobotModel(model, xml, np.ones(n), np.zeros(n), "home", "body")
    from .scene import imported_scene
    sc = imported_scene(robot, options.timestep_s, start_height_m(robot, terrain, options), robot.neutral_q(), terrain,
                        payload)
    return RobotModel(sc.model, None, sc.sign, sc.offset, sc.home, sc.base)


def _round(n: int, th: np.ndarray):
    """Unit sphere ``(V, 3)`` / faces of latitude rings at polar angles ``th`` (0 to pi) by ``n`` segments."""
    rings = len(th)
    ph = np.linspace(0.0, 2 * math.pi, n, endpoint=False)
    v = np.stack([np.outer(np.sin(th), np.cos(ph)), np.outer(np.sin(th), np.sin(ph)),
                  np.repeat(np.cos(th)[:, None], n, 1)], -1).reshape(-1, 3)
    r, s = np.meshgrid(np.arange(rings - 1), np.arange(n), indexing="ij")
    a, b = r * n + s, r * n + (s + 1) % n
    faces = np.concatenate([np.stack([a, a + n, b], -1), np.stack([b, a + n, b + n], -1)]).reshape(-1, 3)
    return v, faces


def geom_mesh(kind: int, size, n: int = ROUND_SEGMENTS) -> tuple[np.ndarray, np.ndarray]:
    """Triangles of a MuJoCo primitive geom in its own frame: vertices ``(V, 3)`` [m] and faces
    ``(F, 3)`` (counter-clockwise seen from outside). ``kind``: ``mjtGeom`` box (``size`` the half
    sizes), sphere (radius), capsule and cylinder (radius, half length along z), ellipsoid (radii)."""
    g = mujoco.mjtGeom
    s = np.asarray(size, dtype=float)
    if kind == g.mjGEOM_BOX:
        v = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float) * s
        f = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                      [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]])
        return v, f
    if kind in (g.mjGEOM_SPHERE, g.mjGEOM_ELLIPSOID):
        v, f = _round(n, np.linspace(0.0, math.pi, n // 2 + 1))
        return v * (s[:3] if kind == g.mjGEOM_ELLIPSOID else s[0]), f
    if kind == g.mjGEOM_CAPSULE:   # a sphere split at its equator, the halves moved apart by the length
        half = np.linspace(0.0, 0.5 * math.pi, n // 4 + 1)
        v, f = _round(n, np.concatenate([half, math.pi - half[::-1]]))   # two rings at the equator
        v = v * s[0]
        v[:, 2] += np.where(np.arange(len(v)) < len(v) // 2, s[1], -s[1])
        return v, f
    if kind == g.mjGEOM_CYLINDER:
        ph = np.linspace(0.0, 2 * math.pi, n, endpoint=False)
        ring = np.column_stack([s[0] * np.cos(ph), s[0] * np.sin(ph)])
        v = np.vstack([np.column_stack([ring, np.full(n, -s[1])]), np.column_stack([ring, np.full(n, s[1])]),
                       [[0.0, 0.0, -s[1]], [0.0, 0.0, s[1]]]])
        i, j = np.arange(n), (np.arange(n) + 1) % n
        f = np.concatenate([np.stack([i, j, j + n], -1), np.stack([i, j + n, i + n], -1),
                            np.stack([np.full(n, 2 * n), j, i], -1), np.stack([np.full(n, 2 * n + 1), i + n, j + n], -1)])
        return v, f
    raise CpgaitError(f"geom type {kind} cannot be drawn; box, sphere, capsule, cylinder, ellipsoid or mesh")


@dataclass(frozen=True)
class DrawnGeom:
    """One drawn geom: ``name`` (may be ''), ``id`` (MuJoCo's), ``shape`` (the index of its mesh in
    :attr:`ModelGeometry.shapes`), ``rgba`` ``(4,)`` in [0, 1], ``foot`` (the leg index of a foot
    geom, else -1)."""

    name: str
    id: int
    shape: int
    rgba: np.ndarray
    foot: int


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton products ``(G, 4)`` of quaternions (w, x, y, z) ``a`` and ``b`` ``(G, 4)``."""
    aw, ax, ay, az = a.T
    bw, bx, by, bz = b.T
    return np.stack([aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw], axis=1)


class ModelGeometry:
    """The visual geoms of ``robot``'s MuJoCo model (module docstring), posed by :meth:`pose`.

    ``model`` / ``data``: the compiled model (:func:`robot_model`, flat ground, with ``payload``)
    and its own data; ``geoms`` the :class:`DrawnGeom` list; ``shapes`` the distinct meshes,
    ``(vertices (V, 3) [m, geom frame], faces (F, 3))``."""

    def __init__(self, robot: RobotSpec, payload=None):
        self.robot = robot
        rm = robot_model(robot, payload=payload)
        self.model, self.sign, self.offset = rm.model, rm.sign, rm.offset
        self.data = mujoco.MjData(self.model)
        self.adr = joint_addresses(self.model, robot, rm.base)
        m = self.model
        subtree = {self.adr.body}
        for b in range(1, m.nbody):   # parents precede children in a compiled model
            if int(m.body_parentid[b]) in subtree:
                subtree.add(b)
        feet = self._foot_geoms()
        self.geoms: list[DrawnGeom] = []
        self.shapes: list[tuple[np.ndarray, np.ndarray]] = []
        seen: dict = {}
        for g in range(m.ngeom):
            kind = int(m.geom_type[g])
            if int(m.geom_bodyid[g]) not in subtree or kind in (mujoco.mjtGeom.mjGEOM_PLANE, mujoco.mjtGeom.mjGEOM_HFIELD):
                continue
            foot = feet.get(g, -1)
            if foot < 0 and (int(m.geom_group[g]) not in VISIBLE_GROUPS or m.geom_rgba[g, 3] <= 0.0):
                continue
            key = (kind, int(m.geom_dataid[g])) if kind == mujoco.mjtGeom.mjGEOM_MESH else \
                (kind, *np.round(m.geom_size[g], 9))
            if key not in seen:
                seen[key] = len(self.shapes)
                self.shapes.append(self._mesh(g))
            self.geoms.append(DrawnGeom(m.geom(g).name, g, seen[key], m.geom_rgba[g].copy(), foot))
        self.geom_ids = np.array([g.id for g in self.geoms], dtype=int)
        self._quat = m.geom_quat[self.geom_ids].copy()
        self._body = m.geom_bodyid[self.geom_ids].copy()

    def _foot_geoms(self) -> dict:
        """Geom id -> leg index of each leg's foot geom: on the body of the site ``<leg>_foot`` (the
        foot point), the geom nearest it, if the site lies within the geom's bounding sphere."""
        m, out = self.model, {}
        for i, leg in enumerate(self.robot.leg_names):
            site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, f"{leg}_foot")
            on = np.flatnonzero(m.geom_bodyid == m.site_bodyid[site])
            if site < 0 or not len(on):
                continue
            dist = np.linalg.norm(m.geom_pos[on] - m.site_pos[site], axis=1)
            k = int(np.argmin(dist))
            if dist[k] <= m.geom_rbound[on[k]]:
                out[int(on[k])] = i
        return out

    def _mesh(self, g: int) -> tuple[np.ndarray, np.ndarray]:
        m = self.model
        if int(m.geom_type[g]) != mujoco.mjtGeom.mjGEOM_MESH:
            return geom_mesh(int(m.geom_type[g]), m.geom_size[g])
        k = int(m.geom_dataid[g])
        v0, nv, f0, nf = m.mesh_vertadr[k], m.mesh_vertnum[k], m.mesh_faceadr[k], m.mesh_facenum[k]
        return m.mesh_vert[v0:v0 + nv].astype(float), m.mesh_face[f0:f0 + nf].astype(int)

    def pose(self, body_xyz, body_wxyz, q) -> tuple[np.ndarray, np.ndarray]:
        """Pose the model at the base body's position ``body_xyz`` ``(3,)`` [m, world] and
        orientation ``body_wxyz`` ``(4,)`` with joint angles ``q`` ``(N, 3)`` [rad, cpgait's];
        returns the world positions ``(G, 3)`` [m] and quaternions ``(G, 4)`` of :attr:`geoms`
        (``data`` then holds MuJoCo's ``geom_xpos`` / ``geom_xmat``)."""
        d, a = self.data, self.adr
        d.qpos[a.free.pos] = body_xyz
        d.qpos[a.free.quat] = body_wxyz
        d.qpos[a.qpos] = self.sign * (np.ravel(q) - self.offset)
        mujoco.mj_kinematics(self.model, d)
        return d.geom_xpos[self.geom_ids].copy(), _quat_mul(d.xquat[self._body], self._quat)
