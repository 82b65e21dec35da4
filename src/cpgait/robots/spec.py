"""Robot descriptions: the 3-DOF leg (:class:`LegSpec`), servos (:class:`ServoSpec`) and the whole
robot (:class:`RobotSpec`), frozen and validated on construction.

Frames (docs/conventions.md): the **body frame** has x forward, y left, z up, origin at the body's
geometric centre. Leg ``i`` is mounted at ``mount_xyz_m[i]`` with its coxa pointing along
``mount_yaw_rad[i]`` at coxa angle 0; its **hip frame** is the body frame moved there and turned by
that yaw (see :mod:`cpgait.kinematics` for the joint convention). Legs are ordered as
:func:`cpgait.legs.leg_names`: even indices left (y > 0), odd right, front to back.

The **neutral stance** is the standing posture gaits are planned around: the body origin
``stance_height_m`` above flat ground, every foot on the ground ``foot_reach_m`` out from its coxa axis
along the mount direction. Its joint angles (``neutral_q()``) are the MuJoCo ``home`` keyframe.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass, field

import numpy as np

from .. import kinematics
from ..errors import CpgaitError, check_choice, check_finite, check_positive, check_range, show_value
from ..kinematics.frames import _transforms
from ..legs import JOINTS, check_leg_count, leg_names, leg_side


def _triple(name: str, value) -> tuple[float, float, float]:
    try:
        vals = tuple(float(v) for v in value)
    except (TypeError, ValueError):
        raise CpgaitError(f"{name} = {value!r} is not a list of 3 numbers (coxa, femur, tibia)") from None
    if len(vals) != 3:
        raise CpgaitError(f"{name} = {value!r} has {len(vals)} values; 3 are required (coxa, femur, tibia)")
    check_finite(name, vals)
    return vals


@dataclass(frozen=True)
class LegSpec:
    """One 3-DOF leg: link lengths [m], joint limits [rad] and the knee branch.

    ``coxa_m``, ``femur_m``, ``tibia_m`` are the chapter's L1, L2, L3 (33, 70, 113 mm for the Lynxmotion
    leg, section 3.1). ``lower_rad`` / ``upper_rad`` are (coxa, femur, tibia) limits in the convention of
    :mod:`cpgait.kinematics` (tibia relative to femur, all zero = leg stretched horizontally).
    ``knee = "up"`` (default) keeps the knee above the femur-joint -> foot line, the chapter's
    reptile-like sprawled posture (Fig. 3); it needs tibia angles < 0.

    ``topology``: ``"yaw-pitch-pitch"`` (default; the coxa axis vertical, hip frame z up) or
    ``"roll-pitch-pitch"`` (a mammal's leg: the coxa axis along the body x, abduction; hip frame z
    forward, x down, so ``q = 0`` is the leg straight down and ``knee = "down"`` bends the knee
    back). Same joint angles, FK and IK in the hip frame (:mod:`cpgait.kinematics`).
    ``"generic"``: any other 3-hinge chain of an imported model, one chain per leg in its
    :class:`ModelLeg` (FK by rotations, IK by damped least squares); the lengths are then the
    norms of the chain's links (``coxa_m`` may be 0: the first two axes meet) and ``knee`` unused.
    """

    coxa_m: float = 0.033
    femur_m: float = 0.070
    tibia_m: float = 0.113
    lower_rad: tuple[float, float, float] = (-math.pi / 2, -math.pi / 2, math.radians(-170.0))
    upper_rad: tuple[float, float, float] = (math.pi / 2, math.pi / 2, math.radians(-10.0))
    knee: str = "up"
    topology: str = "yaw-pitch-pitch"

    def __post_init__(self):
        for f in ("coxa_m", "femur_m", "tibia_m"):
            if f == "coxa_m" and self.topology == "generic":
                object.__setattr__(self, f, check_range(f"leg.{f}", getattr(self, f), 0.0))
            else:
                object.__setattr__(self, f, check_positive(f"leg.{f}", getattr(self, f)))
        lo = _triple("leg.lower_rad", self.lower_rad)
        hi = _triple("leg.upper_rad", self.upper_rad)
        for j, name in enumerate(JOINTS):
            if not lo[j] < hi[j]:
                raise CpgaitError(f"leg {name} limits: lower = {math.degrees(lo[j]):g} deg is not below "
                                  f"upper = {math.degrees(hi[j]):g} deg; lower < upper is required")
            for side, v in (("lower_rad", lo[j]), ("upper_rad", hi[j])):
                check_range(f"leg.{side}[{name}]", v, -math.pi, math.pi)
        object.__setattr__(self, "lower_rad", lo)
        object.__setattr__(self, "upper_rad", hi)
        check_choice("leg.knee", self.knee, ("up", "down"))
        check_choice("leg.topology", self.topology, kinematics.TOPOLOGIES)

    @property
    def reach_m(self) -> float:
        """Maximum horizontal reach from the coxa axis, leg stretched out [m]."""
        return self.coxa_m + self.femur_m + self.tibia_m


@dataclass(frozen=True)
class ServoSpec:
    """Joint actuator, the same at every joint (values for the physics backend).

    Default: Hitec HS-485HB at 6 V, the Lynxmotion kit's servo (datasheet: 6.0 kg·cm = 0.588 N·m stall
    torque, 0.18 s/60° = 5.82 rad/s no-load speed, 45 g). The smaller HS-422 is 0.40 N·m, 6.5 rad/s.
    """

    model: str = "HS-485HB"
    stall_torque_nm: float = 0.588
    speed_rad_s: float = 5.82
    mass_kg: float = 0.045

    def __post_init__(self):
        if not isinstance(self.model, str):
            raise CpgaitError(f"servo.model = {self.model!r} is not a string")
        for f in ("stall_torque_nm", "speed_rad_s", "mass_kg"):
            object.__setattr__(self, f, check_positive(f"servo.{f}", getattr(self, f)))


@dataclass(frozen=True)
class ModelLeg:
    """One leg of a robot imported from a model file: its model ``joints`` (coxa, femur, tibia
    names), ``foot`` (site, body or geom name; with ``foot_xyz_m`` (3,) [m] a body, the foot that
    point of its frame: an unnamed foot geom's centre), and per joint ``sign``, ``offset_rad`` with
    ``q_cpgait = sign * q_model + offset_rad`` [rad].

    A leg of the ``generic`` topology adds its chain in its hip frame at ``q_cpgait = 0``: ``axes``
    (9 numbers: the unit coxa, femur and tibia axes), ``links_m`` (9 numbers [m]: hip origin ->
    femur joint, femur -> tibia joint, tibia joint -> foot) and ``seed_rad`` (3,) [rad], the angles
    its IK starts from without previous ones (the neutral stance at import); None otherwise."""

    joints: tuple
    foot: str
    sign: tuple
    offset_rad: tuple
    axes: tuple | None = None
    links_m: tuple | None = None
    seed_rad: tuple | None = None
    foot_xyz_m: tuple | None = None

    def __post_init__(self):
        if self.foot_xyz_m is not None:
            xyz = np.asarray(self.foot_xyz_m, dtype=float).ravel()
            if xyz.shape != (3,):
                raise CpgaitError(f"model leg foot_xyz_m = {self.foot_xyz_m!r}; 3 numbers [m] are required")
            check_finite("model leg foot_xyz_m", xyz)
            object.__setattr__(self, "foot_xyz_m", tuple(float(v) for v in xyz))
        if len(self.joints) != 3 or not all(isinstance(j, str) and j for j in self.joints):
            raise CpgaitError(f"model leg joints = {self.joints!r}; 3 joint names are required")
        object.__setattr__(self, "joints", tuple(self.joints))
        sign = tuple(int(v) for v in self.sign)
        if len(sign) != 3 or any(v not in (-1, 1) for v in sign):
            raise CpgaitError(f"model leg sign = {self.sign!r}; 3 values of 1 or -1 are required")
        object.__setattr__(self, "sign", sign)
        object.__setattr__(self, "offset_rad", _triple("model leg offset_rad", self.offset_rad))
        chain = (self.axes, self.links_m, self.seed_rad)
        if any(v is not None for v in chain):
            if any(v is None for v in chain):
                raise CpgaitError("model leg axes, links_m, seed_rad: all three or none are required")
            for name, n in (("axes", 9), ("links_m", 9), ("seed_rad", 3)):
                vals = np.asarray(getattr(self, name), dtype=float).ravel()
                if vals.shape != (n,):
                    raise CpgaitError(f"model leg {name} has {vals.size} values; {n} are required")
                check_finite(f"model leg {name}", vals)
                object.__setattr__(self, name, tuple(float(v) for v in vals))
            norms = np.linalg.norm(np.reshape(self.axes, (3, 3)), axis=1)
            if np.any(np.abs(norms - 1.0) > 1e-6):
                raise CpgaitError(f"model leg axes have lengths {show_value(norms)}; unit vectors are required")


@dataclass(frozen=True)
class ModelRef:
    """The model file a robot was imported from (:mod:`cpgait.robots.imported`): ``file`` (path),
    ``base`` body, ``foot_radius_m`` [m], ``legs`` (one :class:`ModelLeg` per leg, in leg order),
    ``leg_compliance_mm_n`` [mm/N] the vertical leg compliance measured on the robot standing in
    MuJoCo at import (:func:`cpgait.backends.mujoco.backend.measure_compliance`; the default of the
    walk's servo-compliance feedforward on MuJoCo and SSC-32): the secant at ``leg_compliance_load_n``
    [N] (the standing foot load), with the deflection growing as the load to the power
    ``leg_compliance_exponent`` (1: a linear leg; below 1 a leg that stiffens, a soft contact);
    ``com_offset_m`` ``(x, y)`` [m, body frame] of the centre of mass from the centre of the feet,
    measured standing at import alike (the start of the walk's displacement factor: the feet centred
    under the centre of mass; ``(0, 0)`` for a robot file without it)."""

    file: str
    base: str
    foot_radius_m: float
    legs: tuple
    leg_compliance_mm_n: float = 0.0
    leg_compliance_load_n: float = 1.0
    leg_compliance_exponent: float = 1.0
    com_offset_m: tuple = (0.0, 0.0)

    def __post_init__(self):
        object.__setattr__(self, "leg_compliance_mm_n",
                           check_range("model.leg_compliance_mm_n", self.leg_compliance_mm_n, 0.0, 10.0))
        object.__setattr__(self, "leg_compliance_load_n",
                           check_range("model.leg_compliance_load_n", self.leg_compliance_load_n, 1e-6, 1e6,
                                       lo_open=True))
        object.__setattr__(self, "leg_compliance_exponent",
                           check_range("model.leg_compliance_exponent", self.leg_compliance_exponent, 0.05, 1.0))
        object.__setattr__(self, "legs", tuple(self.legs))
        com = tuple(float(v) for v in self.com_offset_m)
        if len(com) != 2 or not all(math.isfinite(v) and abs(v) <= 1.0 for v in com):
            raise CpgaitError(f"model.com_offset_m = {show_value(self.com_offset_m)}: two numbers within +-1 m are "
                              f"required")
        object.__setattr__(self, "com_offset_m", com)
        object.__setattr__(self, "foot_radius_m", check_range("model.foot_radius_m", self.foot_radius_m, 0.0, 1.0))


def _checked_gait_betas(value, n_legs: int) -> tuple:
    """``gait_beta`` as ``((gait, beta), ...)`` sorted by gait, each gait registered for ``n_legs``
    legs and its beta within the gait's range (:meth:`cpgait.gaits.GaitSpec.check`)."""
    from ..gaits import gait_names, get_gait
    pairs = value.items() if isinstance(value, dict) else value
    try:
        pairs = [(str(g), b) for g, b in pairs]
    except (TypeError, ValueError):
        raise CpgaitError(f"gait_beta = {value!r}: a table of gait = beta is required") from None
    for g, _b in pairs:
        if g not in gait_names():
            raise CpgaitError(f"gait_beta.{g}: unknown gait; known: {', '.join(gait_names())}")
        if not get_gait(g).allows(n_legs):
            raise CpgaitError(f"gait_beta.{g}: gait {g!r} is for {', '.join(map(str, get_gait(g).legs))} legs, not "
                              f"this robot's {n_legs}")
    return tuple(sorted((g, get_gait(g).check(b, n_legs, f"gait_beta.{g}")) for g, b in pairs))


def evenly_spaced_mounts(n_legs: int, body_length_m: float, body_width_m: float, *,
                         corner_splay_rad: float = math.pi / 4, mount_z_m: float = 0.0):
    """Mounts of an ``n_legs`` robot spaced evenly along the body's long sides.

    Pair ``k`` (0 = front) sits at ``x = L/2 - k L/(pairs-1)``, ``y = ±W/2``, ``z = mount_z_m``: the
    front and hind pairs at the body's corners, middle pairs between them. Middle legs point straight
    sideways (yaw ±90°); corner legs are splayed ``corner_splay_rad`` from the sideways direction
    towards the front (front pair) or back (hind pair). Returns ``xyz (n, 3)`` [m], ``yaw (n,)`` [rad].
    """
    n = check_leg_count(n_legs)
    length = check_positive("body_length_m", body_length_m)
    width = check_positive("body_width_m", body_width_m)
    splay = check_range("corner_splay_rad", corner_splay_rad, 0.0, math.pi / 2)
    pairs = n // 2
    xyz = np.zeros((n, 3))
    yaw = np.zeros(n)
    for k in range(pairs):
        x = length / 2 - k * length / (pairs - 1)
        turn = splay if k == 0 else (-splay if k == pairs - 1 else 0.0)   # towards +x at the front
        for i, side in ((2 * k, 1), (2 * k + 1, -1)):
            xyz[i] = (x, side * width / 2, mount_z_m)
            yaw[i] = side * (math.pi / 2 - turn)
    return xyz, yaw


@dataclass(frozen=True)
class RobotSpec:
    """A legged robot with ``n_legs`` identical 3-DOF legs (any even number >= 4).

    Fields (SI units): ``name``, ``description`` (one line), ``n_legs``; body box ``body_length_m`` (x) ×
    ``body_width_m`` (y) × ``body_thickness_m`` (z), centred on the body-frame origin; ``mount_xyz_m``
    ``(n_legs, 3)`` coxa-axis positions and ``mount_yaw_rad`` ``(n_legs,)`` coxa directions at angle 0;
    ``leg``; the neutral stance ``stance_height_m`` (body origin above flat ground) and ``foot_reach_m``
    (coxa axis -> foot, horizontally along the mount direction); masses ``body_mass_kg`` (chassis,
    electronics, battery and the coxa servos), ``coxa_mass_kg``, ``femur_mass_kg``, ``tibia_mass_kg``
    (per link, each link carrying the servo that drives the next joint); ``servo``; ``gait_beta``
    ``((gait, beta), ...)`` the robot's own default beta of those gaits (the registry's default
    elsewhere; an import measures the trot's, :mod:`cpgait.experiments.gait_beta`), each checked
    against its gait's range on this robot.

    Validation: leg count, positive sizes and masses, left legs at y > 0 and right legs at y < 0, pairs
    ordered front to back, the body clear of the ground, and the neutral stance inside every leg's
    workspace and joint limits.
    """

    name: str
    description: str
    n_legs: int
    body_length_m: float
    body_width_m: float
    body_thickness_m: float
    mount_xyz_m: tuple
    mount_yaw_rad: tuple
    leg: LegSpec
    stance_height_m: float
    foot_reach_m: float
    body_mass_kg: float
    coxa_mass_kg: float
    femur_mass_kg: float
    tibia_mass_kg: float
    servo: ServoSpec = field(default_factory=ServoSpec)
    model: ModelRef | None = None
    gait_beta: tuple = ()

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name.strip():
            raise CpgaitError(f"name = {self.name!r} is not allowed; a non-empty string is required")
        if not isinstance(self.description, str):
            raise CpgaitError(f"description = {self.description!r} is not a string")
        n = check_leg_count(self.n_legs)
        object.__setattr__(self, "n_legs", n)
        roll = self.leg.topology == "roll-pitch-pitch" if isinstance(self.leg, LegSpec) else False
        generic = self.leg.topology == "generic" if isinstance(self.leg, LegSpec) else False
        if generic and (self.model is None or any(getattr(ml, "axes", None) is None for ml in self.model.legs)):
            raise CpgaitError("leg.topology = 'generic' needs a [model] whose every leg gives its chain "
                              "(axes, links_m, seed_deg); an imported model is required")
        if roll or generic:   # feet under (0) or beside the hips
            object.__setattr__(self, "foot_reach_m", check_range("foot_reach_m", self.foot_reach_m, 0.0))
        for f in ("body_length_m", "body_width_m", "body_thickness_m", "stance_height_m",
                  *(() if roll else ("foot_reach_m",)), "body_mass_kg", "coxa_mass_kg", "femur_mass_kg", "tibia_mass_kg"):
            object.__setattr__(self, f, check_positive(f, getattr(self, f)))
        if not isinstance(self.leg, LegSpec):
            raise CpgaitError(f"leg = {self.leg!r} is not a LegSpec")
        if not isinstance(self.servo, ServoSpec):
            raise CpgaitError(f"servo = {self.servo!r} is not a ServoSpec")
        xyz = self._mount_array("mount_xyz_m", self.mount_xyz_m, (n, 3))
        yaw = self._mount_array("mount_yaw_rad", self.mount_yaw_rad, (n,))
        object.__setattr__(self, "mount_xyz_m", tuple(tuple(float(v) for v in row) for row in xyz))
        object.__setattr__(self, "mount_yaw_rad", tuple(float(v) for v in yaw))
        names = leg_names(n)
        if roll and np.any(yaw != 0.0):
            raise CpgaitError(f"mount_yaw_rad = {show_value(yaw)}: roll-pitch-pitch legs have their hip frames "
                              f"aligned with the body; 0 for every leg is required")
        if self.model is not None and (not isinstance(self.model, ModelRef) or len(self.model.legs) != n):
            raise CpgaitError(f"model = {self.model!r}: a ModelRef with one leg per leg ({n}) is required")
        for i in range(n):
            if leg_side(i) * xyz[i, 1] <= 0:
                side = "left" if leg_side(i) > 0 else "right"
                need = "y > 0" if leg_side(i) > 0 else "y < 0"
                raise CpgaitError(f"mount_xyz_m of leg {names[i]} has y = {xyz[i, 1]:g} m; a {side} leg "
                                  f"needs {need}")
        for i in range(n - 2):
            if xyz[i + 2, 0] > xyz[i, 0]:
                raise CpgaitError(f"mount_xyz_m of leg {names[i + 2]} (x = {xyz[i + 2, 0]:g} m) is in front "
                                  f"of leg {names[i]} (x = {xyz[i, 0]:g} m); legs go front to back")
        object.__setattr__(self, "gait_beta", _checked_gait_betas(self.gait_beta, n))
        if self.stance_height_m <= self.body_thickness_m / 2:
            raise CpgaitError(f"stance_height_m = {self.stance_height_m:g} leaves the body on the ground; "
                              f"more than body_thickness_m / 2 = {self.body_thickness_m / 2:g} is required")
        try:
            kinematics.check_reachable(self, self.neutral_feet_body(), what="neutral stance foot")
        except kinematics.WorkspaceError as exc:
            raise CpgaitError(f"the neutral stance (stance height / foot reach): {exc}") from None

    def own_beta(self, gait: str) -> float | None:
        """This robot's own default beta of ``gait`` (``gait_beta``), else None."""
        return dict(self.gait_beta).get(gait)

    @staticmethod
    def _mount_array(name, value, shape):
        try:
            arr = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise CpgaitError(f"{name} = {value!r} is not an array of numbers of shape {shape}") from None
        if arr.shape != shape:
            raise CpgaitError(f"{name} has shape {arr.shape}; {shape} (one per leg) is required")
        check_finite(name, arr)
        return arr

    # ---- derived quantities ---------------------------------------------------------------

    @property
    def leg_names(self) -> tuple[str, ...]:
        """Leg names in order, e.g. ``('LF', 'RF', 'LH', 'RH')``."""
        return leg_names(self.n_legs)

    @property
    def leg_mass_kg(self) -> float:
        """Mass of one leg's moving links [kg]."""
        return self.coxa_mass_kg + self.femur_mass_kg + self.tibia_mass_kg

    @property
    def total_mass_kg(self) -> float:
        """Body plus all legs [kg]."""
        return self.body_mass_kg + self.n_legs * self.leg_mass_kg

    def leg_index(self, name: str) -> int:
        """0-based index of the leg called ``name``."""
        check_choice("leg", name, self.leg_names)
        return self.leg_names.index(name)

    def mounts(self) -> tuple[np.ndarray, np.ndarray]:
        """``(mount_xyz (n_legs, 3) [m], mount_yaw (n_legs,) [rad])`` as arrays."""
        return np.array(self.mount_xyz_m), np.array(self.mount_yaw_rad)

    def mount_transforms(self) -> np.ndarray:
        """Homogeneous transforms ``(n_legs, 4, 4)`` mapping hip-frame points to the body frame."""
        return _transforms(self.mount_xyz_m, self.mount_yaw_rad, self.leg.topology)

    @functools.cached_property
    def hip_frames(self) -> tuple[np.ndarray, np.ndarray]:
        """``(mount_xyz (n_legs, 3) [m], rotation (n_legs, 3, 3))`` hip -> body, read-only, cached."""
        t = self.mount_transforms()
        xyz, rot = t[:, :3, 3].copy(), t[:, :3, :3].copy()
        xyz.flags.writeable = False
        rot.flags.writeable = False
        return xyz, rot

    def neutral_feet_hip(self) -> np.ndarray:
        """Neutral-stance foot positions ``(n_legs, 3)`` [m], each in its own hip frame: the foot
        ``stance_height_m`` below the body origin and ``foot_reach_m`` out from the coxa axis along the
        mount direction (yaw-pitch-pitch legs), or sideways out from the hip (roll-pitch-pitch)."""
        xyz, _ = self.mounts()
        out = np.zeros((self.n_legs, 3))
        if self.leg.topology == "roll-pitch-pitch":    # hip frame: x down, y left, z forward
            out[:, 0] = self.stance_height_m + xyz[:, 2]
            out[:, 1] = [leg_side(i) * self.foot_reach_m for i in range(self.n_legs)]
            return out
        out[:, 0] = self.foot_reach_m
        out[:, 2] = -self.stance_height_m - xyz[:, 2]
        return out

    def neutral_feet_body(self) -> np.ndarray:
        """Neutral-stance foot positions ``(n_legs, 3)`` [m] in the body frame (z = -stance_height_m)."""
        return kinematics.body_from_hip(self, self.neutral_feet_hip())

    def neutral_q(self) -> np.ndarray:
        """Joint angles ``(n_legs, 3)`` [rad] of the neutral stance (knee branch of ``leg``; a generic
        leg's damped least squares from its seed angles)."""
        if self.leg.topology == "generic":
            return kinematics.q_from_foot_body(self, self.neutral_feet_body())
        return kinematics.ik_hip(self.leg, self.neutral_feet_hip(), leg_name="(neutral)")

    def replace(self, **changes) -> "RobotSpec":
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)
