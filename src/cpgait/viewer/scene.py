"""The three.js scene of ``cpgait view`` (viser): the ground, the robot, the overlays.

Drawn from a :class:`~cpgait.viewer.frame.StepView` (world frame, metres):

==================  =====================================================================
node                what
==================  =====================================================================
``/world``          the parent of the rest, shifted to keep the robot in view (:meth:`follow`)
``/world/ground``   flat: a grid on z = 0; slope: the grid tilted rising along +x; uneven:
                    the height field as a mesh (the MuJoCo model's ground) and the grid on z = 0
                    around it. The grid moves with the robot by whole sections (1 m), so it is
                    under the robot however far it walks (:meth:`follow`)
``.../robot/...``   the robot, one of two drawings (:data:`DRAWINGS`, :class:`RobotDrawing`):
                    ``model`` (:class:`ModelDrawing`): the MuJoCo model's visual geoms and feet,
                    posed by MuJoCo's kinematics, one batch of instances per shape; ``links``
                    (:class:`LinkDrawing`): the body box, each leg's coxa, femur and tibia as
                    segments (the kinematic model's FK), the feet as points. Feet green in
                    contact, orange in the air
``.../overlay/...`` ``support`` the support polygon of the feet in contact (filled, with its
                    outline), ``com`` the centre of mass (red ball) and its ground point,
                    ``cop`` the measured centre of pressure (magenta, physics runs),
                    ``pcrg`` the loop's reference (green, runs with a loop), ``trails`` the
                    feet's recent paths, ``forces`` the measured foot forces as pink arrows
                    up from the feet (physics runs; :attr:`SceneView.show_forces`)
==================  =====================================================================
"""

from __future__ import annotations

import importlib.util
import math
from typing import Protocol

import numpy as np

from ..errors import CpgaitError
from ..robots.mass import GRAVITY
from ..robots.spec import RobotSpec
from .frame import StepView

BODY_RGB = (70, 110, 200)
LEG_RGB = (40, 40, 48)
CONTACT_RGB = (30, 170, 60)
AIR_RGB = (240, 140, 20)
SUPPORT_RGB = (0, 160, 170)
COM_RGB = (220, 30, 30)
COP_RGB = (210, 40, 210)
PCRG_RGB = (20, 160, 20)
TRAIL_RGB = (120, 120, 140)
FORCE_RGB = (255, 40, 150)
#: A foot force arrow's length [m] for the foot's share of the robot's weight (m g / N).
FORCE_ARROW_M = 0.1
#: The robot's drawings: the MuJoCo model's geometry, the kinematic model's links.
DRAWINGS = ("model", "links")
#: Ground grid side [m] and cell [m].
GROUND_SIZE_M = 6.0
GROUND_CELL_M = 0.1
#: The grid's section [m]: it follows the robot by whole sections, so its lines do not slide.
GRID_SECTION_M = 1.0


def robot_mass_kg(robot: RobotSpec) -> float:
    """The robot's mass [kg]: its body and every leg's links."""
    return float(robot.body_mass_kg + robot.n_legs * (robot.coxa_mass_kg + robot.femur_mass_kg + robot.tibia_mass_kg))


def _rgb(n: int, rgb) -> np.ndarray:
    return np.tile(np.array(rgb, dtype=np.uint8), (n, 1))


def _closed_loop(points: np.ndarray) -> np.ndarray:
    """Segments ``(M, 2, 3)`` of the closed polygon through ``points`` ``(M, 3)``."""
    return np.stack([points, np.roll(points, -1, axis=0)], axis=1)


def default_drawing() -> str:
    """``model`` when MuJoCo is installed (the model's geometry needs it), else ``links``."""
    return "model" if importlib.util.find_spec("mujoco") is not None else "links"


def _feet_rgb(contact) -> np.ndarray:
    """The feet's colours ``(N, 3)`` uint8 of ``contact`` ``(N,)``: in contact, in the air."""
    return np.where(np.asarray(contact)[:, None], np.array(CONTACT_RGB), np.array(AIR_RGB)).astype(np.uint8)


class RobotDrawing(Protocol):
    """A drawing of the robot: :meth:`draw` moves it to a step; ``visible`` shows or hides it."""

    visible: bool

    def draw(self, v: StepView) -> None: ...


class _Shown:
    """``visible``: shows or hides every node of :attr:`handles` (the drawing's viser handles)."""

    handles: tuple = ()

    @property
    def visible(self) -> bool:
        return all(h.visible for h in self.handles)

    @visible.setter
    def visible(self, on: bool) -> None:
        for h in self.handles:
            h.visible = bool(on)


class LinkDrawing(_Shown):
    """The kinematic model's links (module docstring) under ``/world/robot``."""

    def __init__(self, sc, robot: RobotSpec):
        self.robot = robot
        n = robot.n_legs
        self.body = sc.add_box("/world/robot/body", color=BODY_RGB,
                               dimensions=(robot.body_length_m, robot.body_width_m, robot.body_thickness_m))
        seg = np.zeros((3 * n, 2, 3))
        self.legs = sc.add_line_segments("/world/robot/legs", seg, _rgb(3 * n, LEG_RGB)[:, None, :].repeat(2, 1),
                                         thickness=0.012)
        self.feet = sc.add_point_cloud("/world/robot/feet", np.zeros((n, 3)), _rgb(n, CONTACT_RGB), point_size=0.016,
                                       point_shape="circle")
        self.handles = (self.body, self.legs, self.feet)

    def draw(self, v: StepView) -> None:
        n = self.robot.n_legs
        self.body.position, self.body.wxyz = v.body_xyz, v.body_wxyz
        self.legs.points = np.stack([v.links[:, :-1], v.links[:, 1:]], axis=2).reshape(3 * n, 2, 3)
        self.feet.points = v.links[:, -1]
        self.feet.colors = _feet_rgb(v.contact)


class ModelDrawing(_Shown):
    """The MuJoCo model's visual geometry (:class:`cpgait.backends.mujoco.geometry.ModelGeometry`)
    under ``/world/robot``: one batch of mesh instances per shape (the mesh sent once; the legs'
    links of one kind are one batch), a step posts each batch's instance poses and recolours the
    feet (opaque, their colour the contact) when a contact changed. ``payload``: the run's
    :class:`~cpgait.terrain.PayloadSpec`."""

    def __init__(self, sc, robot: RobotSpec, payload=None):
        from ..backends.mujoco.geometry import ModelGeometry
        self.geometry = g = ModelGeometry(robot, payload)
        pos, wxyz = g.pose(np.zeros(3), (1.0, 0.0, 0.0, 0.0), robot.neutral_q())
        #: per batch: the indices of its geoms in ``geometry.geoms``
        self.members = [np.array([j for j, x in enumerate(g.geoms) if x.shape == k]) for k in range(len(g.shapes))]
        self._rgb = np.array([[int(round(255 * c)) for c in x.rgba[:3]] for x in g.geoms], dtype=np.uint8)
        self._rgb[[j for j, x in enumerate(g.geoms) if x.foot >= 0]] = CONTACT_RGB
        self.batches = []
        for k, ((verts, faces), idx) in enumerate(zip(g.shapes, self.members)):
            alpha = np.array([1.0 if g.geoms[j].foot >= 0 else g.geoms[j].rgba[3] for j in idx])   # feet opaque
            self.batches.append(sc.add_batched_meshes_simple(
                f"/world/robot/shape{k}", verts, faces, wxyz[idx], pos[idx], batched_colors=self._rgb[idx],
                batched_opacities=None if (alpha >= 1.0).all() else alpha, lod="off", cast_shadow=False))
        self._feet = np.array([x.foot for x in g.geoms])
        self._contact = np.ones(robot.n_legs, dtype=bool)
        self.handles = tuple(self.batches)

    def draw(self, v: StepView) -> None:
        pos, wxyz = self.geometry.pose(v.body_xyz, v.body_wxyz, v.q)
        changed = v.contact != self._contact
        if changed.any():
            feet = self._feet >= 0
            self._rgb[feet] = _feet_rgb(v.contact[self._feet[feet]])
            self._contact = v.contact.copy()
        for batch, idx in zip(self.batches, self.members):
            batch.batched_positions, batch.batched_wxyzs = pos[idx], wxyz[idx]
            if changed.any() and (self._feet[idx] >= 0).any():
                batch.batched_colors = self._rgb[idx]


class SceneView:
    """The scene of one robot on ``terrain`` (a :class:`~cpgait.terrain.TerrainSpec` or None for
    the flat ground) in ``server`` (a ``viser.ViserServer``), the robot drawn as ``drawing`` (one
    of :data:`DRAWINGS`, None = :func:`default_drawing`; ``payload`` for the model's);
    :meth:`draw` moves it to a step."""

    def __init__(self, server, robot: RobotSpec, terrain=None, drawing: str | None = None, payload=None):
        drawing = default_drawing() if drawing is None else drawing
        if drawing not in DRAWINGS:
            raise CpgaitError(f"--draw {drawing}: unknown; choose {' or '.join(DRAWINGS)}")
        self.server, self.robot, self.drawing = server, robot, drawing
        sc = server.scene
        sc.set_up_direction("+z")
        # offline-safe lighting: no environment map (viser fetches its HDR images from a CDN), the default
        # lights without shadows (cheap on software WebGL) and an ambient light; no fog
        sc.configure_environment_map(None)
        sc.configure_default_lights(True, cast_shadow=False)
        sc.add_light_ambient("/light/ambient", intensity=0.6)
        sc.configure_fog(10.0, 20.0, enabled=False)
        # everything hangs under /world, which follow() shifts so that the robot stays in view
        self.world = sc.add_frame("/world", show_axes=False)
        self._ground(terrain)
        self.robot_drawing: RobotDrawing = (ModelDrawing(sc, robot, payload) if drawing == "model"
                                            else LinkDrawing(sc, robot))
        self.support_fill = sc.add_mesh_simple("/world/overlay/support_fill", np.zeros((3, 3)), np.array([[0, 1, 2]]),
                                               color=SUPPORT_RGB, opacity=0.35, side="double", cast_shadow=False)
        self.support_line = sc.add_line_segments("/world/overlay/support", np.zeros((3, 2, 3)), SUPPORT_RGB, thickness=0.006)
        self.com = sc.add_icosphere("/world/overlay/com", radius=0.014, color=COM_RGB)
        self.com_ground = sc.add_icosphere("/world/overlay/com_ground", radius=0.008, color=COM_RGB)
        self.cop = sc.add_icosphere("/world/overlay/cop", radius=0.01, color=COP_RGB, visible=False)
        self.pcrg = sc.add_icosphere("/world/overlay/pcrg", radius=0.01, color=PCRG_RGB, visible=False)
        self.trails = sc.add_line_segments("/world/overlay/trails", np.zeros((1, 2, 3)), TRAIL_RGB, thickness=0.003)
        n = robot.n_legs
        self.forces = sc.add_line_segments("/world/overlay/forces", np.zeros((n, 2, 3)), FORCE_RGB, thickness=0.008,
                                           visible=False)
        #: Draw the measured foot forces as arrows (where the run measured them).
        self.show_forces = True
        self._weight_share_n = robot_mass_kg(robot) * GRAVITY / n

    def _ground(self, terrain) -> None:
        sc = self.server.scene
        kind = "flat" if terrain is None else terrain.kind
        if kind == "uneven":
            c = terrain.grid_coords()
            h = terrain.heights()
            xx, yy = np.meshgrid(c, c)
            verts = np.column_stack([xx.ravel(), yy.ravel(), h.ravel()])
            n = len(c)
            i = np.arange(n - 1)[:, None] * n + np.arange(n - 1)[None, :]
            i = i.ravel()
            faces = np.concatenate([np.stack([i, i + 1, i + n + 1], 1), np.stack([i, i + n + 1, i + n], 1)])
            self.ground = sc.add_mesh_simple("/world/ground", verts, faces, color=(170, 160, 140), flat_shading=True)
        wxyz = (1.0, 0.0, 0.0, 0.0)
        self._grid_slope = 0.0
        if kind == "slope":   # rising along +x: a rotation about -y by the slope
            a = 0.5 * terrain.slope_rad
            wxyz = (math.cos(a), 0.0, -math.sin(a), 0.0)
            self._grid_slope = math.tan(terrain.slope_rad)
        grid = sc.add_grid("/world/grid", width=GROUND_SIZE_M, height=GROUND_SIZE_M, plane="xy", cell_size=GROUND_CELL_M,
                           section_size=GRID_SECTION_M, wxyz=wxyz)
        self.grid = grid
        if kind != "uneven":
            self.ground = grid

    def draw(self, v: StepView) -> None:
        """Move the scene to the step ``v``."""
        self.robot_drawing.draw(v)
        m = len(v.support)
        if m >= 3:
            self.support_fill.vertices = v.support
            self.support_fill.faces = np.stack([np.zeros(m - 2, int), np.arange(1, m - 1), np.arange(2, m)], 1)
        self.support_fill.visible = m >= 3
        if m >= 2:
            self.support_line.points = _closed_loop(v.support) if m >= 3 else v.support[None]
        self.support_line.visible = m >= 2
        self.com.position = v.com
        self.com_ground.position = (v.com[0], v.com[1], v.ground_z)
        for handle, point in ((self.cop, v.cop), (self.pcrg, v.pcrg)):
            handle.visible = point is not None
            if point is not None:
                handle.position = point
        on = self.show_forces and v.forces is not None and v.feet is not None
        if on:   # up from each foot, FORCE_ARROW_M for its share of the weight
            tip = v.feet.copy()
            tip[:, 2] += FORCE_ARROW_M * np.maximum(v.forces, 0.0) / self._weight_share_n
            self.forces.points = np.stack([v.feet, tip], axis=1)
        self.forces.visible = on
        tr = v.trails
        if tr.shape[1] >= 2:
            self.trails.points = np.stack([tr[:, :-1], tr[:, 1:]], axis=2).reshape(-1, 2, 3)

    def follow(self, xy) -> None:
        """Shift the world so that the world point ``xy`` ``(2,)`` [m] is drawn at the origin (the
        cameras stay where their users put them while the robot walks), and move the grid under it
        by whole sections (on a slope along the slope)."""
        self.world.position = (-float(xy[0]), -float(xy[1]), 0.0)
        gx, gy = (GRID_SECTION_M * round(float(c) / GRID_SECTION_M) for c in xy[:2])
        self.grid.position = (gx, gy, gx * self._grid_slope)
