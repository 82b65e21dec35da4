"""A robot's own gait defaults by dynamic similarity (the Froude number) from the built-in robots.

Two walkers of similar shape move alike when their Froude numbers ``Fr = v^2 / (g L)`` are equal
(Alexander and Jayes, J. Zool. 1983: mammals from shrews to rhinoceroses walk at similar duty
factors and relative strides at equal ``Fr``). With the leg length ``L`` as the scale, a robot
``s = L / L_ref`` times the built-ins' leg walks like them with every length times ``s`` and every
time times ``sqrt(s)``:

* stroke and step height: the built-ins' 60 mm and 30 mm times ``s``;
* stepping frequency: the built-ins' 0.5 Hz divided by ``sqrt(s)``, so that the speed
  ``stroke x frequency / beta`` grows as ``sqrt(g L)`` and ``Fr`` stays the built-ins';
* every other walk parameter whose built-in value was chosen on the built-ins, by its unit
  (:data:`UNIT_EXPONENT`): the stability loop's lengths (the DF limit, the admittance's bound)
  times ``s``, its times (filters, windows, leads, decays) times ``sqrt(s)``, its rates (the PI's
  integral gain) over ``sqrt(s)``, its slew rates in mm/s times ``sqrt(s)``, and the admittance's
  gain in mm/(N s) times ``s^-2.5`` (a length over a force, ``s^3`` for a similar body, and a time).

``L`` is the femur plus the tibia (the two links a stance swings through; the coxa and a mammal's
abduction offset do not set the stride), ``L_ref`` the built-ins' Lynxmotion leg, 70 + 113 mm, so the
built-ins' own defaults are these values exactly. The body height is the robot's neutral stance.
"""

from __future__ import annotations

import math

#: Exponent of ``s`` by which a quantity of each unit scales between similar walkers (module docstring).
UNIT_EXPONENT = {"mm": 1.0, "s": 0.5, "Hz": -0.5, "1/s": -0.5, "mm/s": 0.5, "mm/(N s)": -2.5}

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
    """``{"stroke_mm", "step_height_mm", "frequency_hz"}`` of ``robot`` (module docstring), to 4
    significant digits (the built-ins' values exactly)."""
    return leg_gait_defaults(robot.leg.femur_m, robot.leg.tibia_m)


def scaled(value: float, unit: str, s: float) -> float:
    """The built-ins' ``value`` of a quantity in ``unit`` on a robot ``s`` times their size, to 4
    significant digits (the value itself at ``s`` = 1)."""
    if unit not in UNIT_EXPONENT:
        raise ValueError(f"no similarity rule for unit {unit!r}; known: {', '.join(UNIT_EXPONENT)}")
    return float(f"{value * s ** UNIT_EXPONENT[unit]:.4g}")


def leg_gait_defaults(femur_m: float, tibia_m: float) -> dict:
    """:func:`gait_defaults` of a leg with these links [m]."""
    s = leg_size_factor(femur_m, tibia_m)
    return {"stroke_mm": scaled(REFERENCE_STROKE_MM, "mm", s), "step_height_mm": scaled(REFERENCE_STEP_HEIGHT_MM, "mm", s),
            "frequency_hz": scaled(REFERENCE_FREQUENCY_HZ, "Hz", s)}
