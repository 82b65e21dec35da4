"""A robot's own gait defaults by dynamic similarity (the Froude number) from the built-in robots.

Two walkers of similar shape move alike when their Froude numbers ``Fr = v^2 / (g L)`` are equal
(Alexander and Jayes, J. Zool. 1983: mammals from shrews to rhinoceroses walk at similar duty
factors and relative strides at equal ``Fr``). With the leg length ``L`` as the scale, a robot
``s = L / L_ref`` times the built-ins' leg walks like them with every length times ``s`` and every
time times ``sqrt(s)``:

* stroke and step height: the built-ins' 60 mm and 30 mm times ``s``;
* stepping frequency: the built-ins' 0.5 Hz divided by ``sqrt(s)``, so that the speed
  ``stroke x frequency / beta`` grows as ``sqrt(g L)`` and ``Fr`` stays the built-ins'.

``L`` is the femur plus the tibia (the two links a stance swings through; the coxa and a mammal's
abduction offset do not set the stride), ``L_ref`` the built-ins' Lynxmotion leg, 70 + 113 mm, so the
built-ins' own defaults are these values exactly. The body height is the robot's neutral stance.
"""

from __future__ import annotations

import math

#: The built-ins' femur + tibia [m] (the Lynxmotion 3-DOF leg, section 3.1 of the chapter).
REFERENCE_LEG_M = 0.183
#: The built-ins' defaults: stroke [mm], step height [mm], stepping frequency [Hz].
REFERENCE_STROKE_MM = 60.0
REFERENCE_STEP_HEIGHT_MM = 30.0
REFERENCE_FREQUENCY_HZ = 0.5


def size_factor(robot) -> float:
    """``s = (femur + tibia) / REFERENCE_LEG_M`` of a :class:`~cpgait.robots.spec.RobotSpec`."""
    return leg_size_factor(robot.leg.femur_m, robot.leg.tibia_m)


def leg_size_factor(femur_m: float, tibia_m: float) -> float:
    """``s`` of a leg with these links [m]."""
    return (femur_m + tibia_m) / REFERENCE_LEG_M


def gait_defaults(robot) -> dict:
    """``{"stroke_mm", "step_height_mm", "frequency_hz"}`` of ``robot`` (module docstring), rounded to
    0.1 mm and 3 significant digits (the built-ins' values exactly)."""
    return leg_gait_defaults(robot.leg.femur_m, robot.leg.tibia_m)


def leg_gait_defaults(femur_m: float, tibia_m: float) -> dict:
    """:func:`gait_defaults` of a leg with these links [m]."""
    s = leg_size_factor(femur_m, tibia_m)
    return {"stroke_mm": round(REFERENCE_STROKE_MM * s, 1), "step_height_mm": round(REFERENCE_STEP_HEIGHT_MM * s, 1),
            "frequency_hz": float(f"{REFERENCE_FREQUENCY_HZ / math.sqrt(s):.3g}")}
