"""The built-in robots (the chapter's Lynxmotion quadruped and its hexapod) and the N-leg generator.

Every number below is either the chapter's or a documented choice for a real Lynxmotion-style kit:

* **Legs** (both robots, "exactly the same", section 5): L1 = 33 mm, L2 = 70 mm, L3 = 113 mm
  (section 3.1). Joint limits, in the convention of :mod:`cpgait.kinematics`: coxa ±90° and femur
  ±90° (a hobby servo's ±90° around the horn's centre, with the coxa centred on the mount direction and
  the femur centred horizontal); tibia [-170°, -10°]: the tibia servo centred at -90° (tibia
  perpendicular to the femur, the Lynxmotion leg's rest pose), ±80° so that the IK never reaches the
  stretched (0°) or folded (-180°) singular poses. Knee up (the reptile-like posture of Fig. 3).
* **Mounts**: the coxa axes at the body's corners (hexapod: the middle pair at the side centres), at
  the body's mid-plane height (z = 0). Corner legs splayed 45° from sideways towards the front / back,
  middle legs straight sideways; this keeps adjacent feet far apart (see below).
* **Neutral stance**: body origin 90 mm above the ground, feet 120 mm out from the coxa axes. Joint
  angles (coxa, femur, tibia) = (0°, 17.6°, -97.3°): the femur raised, the tibia 80° below horizontal,
  near the tibia servo's centre. A crawl box of 80 mm stroke × 40 mm step height around it keeps
  every joint >= 31° inside its limits (femur 31°, tibia 35°, coxa 71°), so the chapter-sized
  60 mm × 30 mm step has ample room. Body clearance 90 - 22.5 = 67.5 mm > the 30-40 mm step height.
* **Adjacent feet**: quadruped LF/LH neutral feet 410 mm apart in x; hexapod corner/middle feet
  252 mm apart in x (stroke 60-80 mm): no collision while stepping.
* **Body**: 240 × 190 mm (quadruped, section 3.1) and 335 × 150 mm (hexapod, section 5); 45 mm thick
  (an HS-422/485 servo is 36-40 mm tall, between two plates).
* **Masses** (the kit totals 1.5-2 kg): servo 45 g (HS-485HB 45 g, HS-422 45.5 g datasheets).
  Body = 0.45 kg (6 V NiMH pack ~0.25 kg, SSC-32 board, wiring, fasteners ~0.2 kg) + the coxa servos
  + two 4 mm polycarbonate plates (9.6 kg/m² × L × W): quadruped 1.07 kg, hexapod 1.20 kg. Per leg:
  coxa link 60 g (femur servo + bracket), femur link 60 g (tibia servo + brackets), tibia 25 g (tube
  + foot). Totals: quadruped 1.65 kg, hexapod 2.07 kg.
"""

from __future__ import annotations

import math
from importlib import resources

from ..errors import CpgaitError, check_choice, check_positive
from ..legs import check_leg_count
from .spec import LegSpec, RobotSpec, ServoSpec, evenly_spaced_mounts

LYNXMOTION_LEG = LegSpec(
    coxa_m=0.033, femur_m=0.070, tibia_m=0.113,
    lower_rad=(-math.pi / 2, -math.pi / 2, math.radians(-170.0)),
    upper_rad=(math.pi / 2, math.pi / 2, math.radians(-10.0)),
    knee="up",
)
"""The chapter's 3-DOF leg (section 3.1), limits as documented in the module docstring."""

BATTERY_ELECTRONICS_KG = 0.45
PLATE_AREAL_DENSITY_KG_M2 = 9.6     # two 4 mm polycarbonate plates, 1200 kg/m^3
DEFAULT_THICKNESS_M = 0.045
DEFAULT_STANCE_HEIGHT_M = 0.09
DEFAULT_FOOT_REACH_M = 0.12
DEFAULT_CORNER_SPLAY_RAD = math.pi / 4
DEFAULT_LINK_MASSES_KG = (0.060, 0.060, 0.025)


def body_mass_model_kg(n_legs: int, body_length_m: float, body_width_m: float,
                       servo_mass_kg: float = 0.045) -> float:
    """Body mass [kg] of a Lynxmotion-style kit: battery + electronics, the coxa servos, the plates."""
    return (BATTERY_ELECTRONICS_KG + n_legs * servo_mass_kg
            + PLATE_AREAL_DENSITY_KG_M2 * body_length_m * body_width_m)


def make_robot(n_legs: int, body_length_m: float, body_width_m: float, *, name: str | None = None,
               description: str | None = None, leg: LegSpec = LYNXMOTION_LEG,
               corner_splay_rad: float = DEFAULT_CORNER_SPLAY_RAD, mount_z_m: float = 0.0,
               body_thickness_m: float = DEFAULT_THICKNESS_M,
               stance_height_m: float = DEFAULT_STANCE_HEIGHT_M,
               foot_reach_m: float = DEFAULT_FOOT_REACH_M, body_mass_kg: float | None = None,
               coxa_mass_kg: float = DEFAULT_LINK_MASSES_KG[0],
               femur_mass_kg: float = DEFAULT_LINK_MASSES_KG[1],
               tibia_mass_kg: float = DEFAULT_LINK_MASSES_KG[2],
               servo: ServoSpec | None = None) -> RobotSpec:
    """An ``n_legs`` robot from a few numbers: mounts spaced evenly along the long sides
    (:func:`~cpgait.robots.spec.evenly_spaced_mounts`), every other value defaulting to the Lynxmotion
    kit (module docstring). ``body_mass_kg=None`` uses :func:`body_mass_model_kg`."""
    n = check_leg_count(n_legs)
    length = check_positive("body_length_m", body_length_m)
    width = check_positive("body_width_m", body_width_m)
    servo = ServoSpec() if servo is None else servo
    xyz, yaw = evenly_spaced_mounts(n, length, width, corner_splay_rad=corner_splay_rad, mount_z_m=mount_z_m)
    if body_mass_kg is None:
        body_mass_kg = body_mass_model_kg(n, length, width, servo.mass_kg)
    return RobotSpec(
        name=name or f"robot{n}",
        description=description or (f"{n}-legged robot, body {1e3 * length:.0f} x {1e3 * width:.0f} mm, "
                                    f"Lynxmotion legs"),
        n_legs=n, body_length_m=length, body_width_m=width, body_thickness_m=body_thickness_m,
        mount_xyz_m=xyz, mount_yaw_rad=yaw, leg=leg, stance_height_m=stance_height_m,
        foot_reach_m=foot_reach_m, body_mass_kg=body_mass_kg, coxa_mass_kg=coxa_mass_kg,
        femur_mass_kg=femur_mass_kg, tibia_mass_kg=tibia_mass_kg, servo=servo,
    )


def _quadruped() -> RobotSpec:
    return make_robot(4, 0.240, 0.190, name="quadruped",
                      description="The chapter's Lynxmotion 3-DOF quadruped: body 240 x 190 mm, "
                                  "legs 33/70/113 mm, 1.65 kg")


def _hexapod() -> RobotSpec:
    return make_robot(6, 0.335, 0.150, name="hexapod",
                      description="The chapter's simulated hexapod: body 335 x 150 mm, the quadruped's "
                                  "legs, 2.07 kg")


_BUILTINS = {"quadruped": _quadruped, "hexapod": _hexapod}
_CACHE: dict[str, RobotSpec] = {}


def list_robots() -> tuple[str, ...]:
    """Names of the built-in robots."""
    return tuple(_BUILTINS)


def builtin_robot(name: str) -> RobotSpec:
    """The built-in robot called ``name`` (raises listing the known ones)."""
    check_choice("robot", name, _BUILTINS)
    if name not in _CACHE:
        _CACHE[name] = _BUILTINS[name]()
    return _CACHE[name]


def _examples_dir():
    return resources.files("cpgait") / "data" / "robots"


def example_robots() -> tuple[str, ...]:
    """Names of the example robot files shipped in ``cpgait/data/robots/`` (e.g. ``octopod``)."""
    try:
        entries = [e.name for e in _examples_dir().iterdir()]
    except (FileNotFoundError, NotADirectoryError):
        return ()
    return tuple(sorted(n[:-5] for n in entries if n.endswith(".toml")))


def example_robot_path(name: str):
    """Path of the shipped example file ``name.toml``."""
    check_choice("example robot", name, example_robots())
    return _examples_dir() / f"{name}.toml"
