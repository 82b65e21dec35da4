"""``cpgait robots``: list the built-in and example robots, show one, or print it as TOML.

    cpgait robots                      # one line per robot
    cpgait robots --show hexapod       # geometry, masses, neutral stance (mm, deg)
    cpgait robots --toml quadruped > my_robot.toml   # a file to edit, then --robot my_robot.toml
"""

from __future__ import annotations

import numpy as np

from ..legs import JOINTS
from ..robots import example_robots, get_robot, list_robots, robot_to_toml
from ..kinematics import joint_margin_rad

NAME = "robots"
HELP = "list the built-in robots, show one (--show) or print it as TOML (--toml)"


def add_arguments(parser) -> None:
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--show", metavar="ROBOT",
                       help="print the geometry, masses and neutral stance of ROBOT (a name or a .toml path)")
    group.add_argument("--toml", metavar="ROBOT", help="print ROBOT as a TOML file (to edit and load with --robot)")


def _summary(spec) -> str:
    return f"{spec.name:<10} {spec.n_legs} legs  {spec.description}"


def _show(spec) -> str:
    lines = [f"{spec.name}: {spec.description}",
             f"  legs        {spec.n_legs}: {' '.join(spec.leg_names)}",
             f"  body        {1e3 * spec.body_length_m:.0f} x {1e3 * spec.body_width_m:.0f} x "
             f"{1e3 * spec.body_thickness_m:.0f} mm, {spec.body_mass_kg:.3f} kg",
             f"  leg links   coxa {1e3 * spec.leg.coxa_m:.0f}, femur {1e3 * spec.leg.femur_m:.0f}, "
             f"tibia {1e3 * spec.leg.tibia_m:.0f} mm; knee {spec.leg.knee}; "
             f"{1e3 * spec.coxa_mass_kg:.0f}/{1e3 * spec.femur_mass_kg:.0f}/{1e3 * spec.tibia_mass_kg:.0f} g",
             "  limits      " + ", ".join(f"{j} [{np.degrees(lo):.0f}, {np.degrees(hi):.0f}] deg"
                                         for j, lo, hi in zip(JOINTS, spec.leg.lower_rad, spec.leg.upper_rad)),
             f"  servo       {spec.servo.model}: {spec.servo.stall_torque_nm:.3f} N m, "
             f"{spec.servo.speed_rad_s:.2f} rad/s",
             f"  total mass  {spec.total_mass_kg:.3f} kg",
             f"  stance      height {1e3 * spec.stance_height_m:.0f} mm, foot reach {1e3 * spec.foot_reach_m:.0f} mm",
             "  leg   mount x, y, z [mm]     yaw [deg]   neutral foot x, y, z [mm]   q [deg]        margin [deg]"]
    feet = spec.neutral_feet_body()
    q = spec.neutral_q()
    margin = joint_margin_rad(spec.leg, q)
    for i, name in enumerate(spec.leg_names):
        m = spec.mount_xyz_m[i]
        lines.append(f"  {name:<5} {1e3 * m[0]:7.1f} {1e3 * m[1]:7.1f} {1e3 * m[2]:6.1f}   "
                     f"{np.degrees(spec.mount_yaw_rad[i]):7.1f}    "
                     f"{1e3 * feet[i, 0]:7.1f} {1e3 * feet[i, 1]:7.1f} {1e3 * feet[i, 2]:6.1f}    "
                     + " ".join(f"{v:6.1f}" for v in np.degrees(q[i])) + "  "
                     + f"{np.degrees(margin[i].min()):6.1f}")
    return "\n".join(lines)


def run(args) -> int:
    if args.show:
        print(_show(get_robot(args.show)))
        return 0
    if args.toml:
        print(robot_to_toml(get_robot(args.toml)), end="")
        return 0
    for name in list_robots():
        print(_summary(get_robot(name)))
    for name in example_robots():
        if name not in list_robots():
            print(_summary(get_robot(name)) + "  (example file)")
    return 0
