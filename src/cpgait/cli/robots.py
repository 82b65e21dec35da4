"""``cpgait robots``: list the built-in and example robots, show one, or print it as TOML.

    cpgait robots                      # one line per robot
    cpgait robots --show hexapod       # geometry, masses, neutral stance (mm, deg)
    cpgait robots --toml quadruped > my_robot.toml   # a file to edit, then --robot my_robot.toml
    cpgait robots --import dog.xml --out dog.toml    # a robot from a MuJoCo MJCF or a URDF file
    cpgait robots --check dog.toml                   # its import report again, with a check walk

An import of a quadruped measures the default beta of its trot in MuJoCo (a few dozen seconds of
walks, :mod:`cpgait.experiments.gait_beta`; the robot file's ``[gait_beta]``), prints its report (the
legs, masses, actuators and servos, the stance, the gait defaults, the beta search and a 5 s check
walk in MuJoCo: :mod:`cpgait.experiments.import_report`) and writes it beside the robot file
(``dog.report.md``); ``--no-check-walk`` leaves the walks out.
"""

from __future__ import annotations

import numpy as np

from ..errors import CpgaitError
from ..legs import JOINTS
from ..robots import example_robots, get_robot, list_robots, robot_to_toml
from ..kinematics import joint_margin_rad

NAME = "robots"
HELP = "list the built-in robots, show one (--show), print it as TOML (--toml) or import a model file (--import)"


def add_arguments(parser) -> None:
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--show", metavar="ROBOT",
                       help="print the geometry, masses and neutral stance of ROBOT (a name or a .toml path)")
    group.add_argument("--toml", metavar="ROBOT", help="print ROBOT as a TOML file (to edit and load with --robot)")
    group.add_argument("--import", dest="import_file", metavar="FILE",
                       help="find the legs of a MuJoCo MJCF (.xml) or URDF (.urdf) model and write a robot TOML "
                            "(--out) that names the file, each leg's joints and foot and the neutral stance, and "
                            "its import report beside it")
    group.add_argument("--check", metavar="ROBOT.toml",
                       help="the import report of an imported robot again (a 5 s check walk in MuJoCo), printed and "
                            "written beside the file")
    imp = parser.add_argument_group("import (with --import)")
    imp.add_argument("--out", metavar="ROBOT.toml", help="where to write the robot file")
    imp.add_argument("--base", metavar="BODY", help="the base body the legs hang from; default: the body with "
                                                    "the free joint, else the world's only child")
    imp.add_argument("--legs", metavar="LF=J1,J2,J3:FOOT,...",
                     help="name the legs explicitly: per leg its 3 joints, base to foot, and its foot (a site, "
                          "body or geom); default: found from the tree")
    imp.add_argument("--knee", choices=("up", "down"), help="knee branch; default: the home keyframe's, else "
                                                            "up for yaw legs, down (knees back) for roll legs")
    imp.add_argument("--stance-height-mm", type=float, metavar="MM",
                     help="neutral stance: body origin above the ground [mm]; default: the home keyframe's, "
                          "else 0.8 x tibia (yaw legs) or 0.8 x leg length (roll legs)")
    imp.add_argument("--foot-reach-mm", type=float, metavar="MM",
                     help="neutral stance: foot out from the coxa axis (yaw legs) or sideways from the hip "
                          "(roll legs) [mm]; default: the home keyframe's, else coxa + femur (yaw), 0 (roll)")
    imp.add_argument("--name", help="the robot's name; default: the output file's name")
    imp.add_argument("--force", action="store_true", help="overwrite an existing --out file")
    imp.add_argument("--no-check-walk", action="store_true",
                     help="leave the walks out: the import report's 5 s check walk and the measurement of the "
                          "trot's default beta (a quadruped's, [gait_beta] of the robot file; without it the "
                          "registry's 0.5)")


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
    if spec.model is not None:
        m = spec.model
        lines += [f"  model       {m.file} (base {m.base}, {spec.leg.topology} legs, foot radius "
                  f"{1e3 * m.foot_radius_m:.0f} mm, leg compliance {m.leg_compliance_mm_n:.3g} mm/N)",
                  "  leg   joints (coxa, femur, tibia) : foot      q_cpgait = sign q_model + offset [deg]"]
        for name, leg in zip(spec.leg_names, m.legs):
            terms = ", ".join(f"{s:+d} q {np.degrees(o):+.1f}" for s, o in zip(leg.sign, leg.offset_rad))
            lines.append(f"  {name:<5} {', '.join(leg.joints)} : {leg.foot}    {terms}")
    return "\n".join(lines)


_IMPORT_ONLY = ("out", "base", "legs", "knee", "stance_height_mm", "foot_reach_mm", "name")


def _report(spec, robot_file, notes=(), walk: bool = True, searches=()) -> None:
    """Print the import report of ``spec`` (with the gait-beta ``searches`` of its import) and write
    it beside ``robot_file`` (atomically)."""
    from ..experiments.import_report import import_report, report_path
    from .common import output_file
    text, _data = import_report(spec, robot_file, notes, walk=walk, searches=searches)
    with output_file(str(report_path(robot_file)), True, ".md") as work:
        work.write_text(text + "\n")
    print(text)
    print(f"report -> {report_path(robot_file)}")


def _stance_advice(solved, standing) -> str:
    """What to pass instead of a stance that failed: the first of the ``solved`` stance (``(height,
    reach)`` [m], :func:`cpgait.robots.imported.solve_stance`: the middle of the joint limits, no
    keyframe) and it 10, 20 and 30 % lower that ``standing`` accepts (stands in MuJoCo), as the
    flags; else which flags to change."""
    h0, r = solved
    for h in (h0, 0.9 * h0, 0.8 * h0, 0.7 * h0):
        try:
            standing(stance_height_m=h, foot_reach_m=r)
        except CpgaitError:
            continue
        return f"this stance stands: --stance-height-mm {1e3 * h:.0f} --foot-reach-mm {1e3 * r:.0f}"
    return ("no stance tried stands (the solved one and lower; check the model's actuators and masses): pass "
            "--stance-height-mm and --foot-reach-mm")


def _import(args) -> int:
    from ..backends.mujoco.backend import measure_compliance
    from ..backends.mujoco.model_file import read_tree
    from ..errors import check_positive, check_range
    from ..robots import imported
    from ..robots.toml_io import robot_data_to_toml, robot_from_dict
    from .common import output_file

    if args.out is None:
        raise CpgaitError("--import needs --out ROBOT.toml: where to write the robot file")
    out = output_file(args.out, args.force, ".toml")
    height = None if args.stance_height_mm is None else 1e-3 * check_positive("--stance-height-mm", args.stance_height_mm)
    reach = None if args.foot_reach_mm is None else 1e-3 * check_range("--foot-reach-mm", args.foot_reach_mm, 0.0)
    legs = imported.parse_legs(args.legs) if args.legs is not None else None
    tree = read_tree(args.import_file)
    for note in tree.notes:
        print(f"note: {note}")
    base = imported.find_base(tree, args.base)
    if legs is None:
        named = imported.order_chains(tree.path, imported.detect_chains(tree, base))
    else:
        named = imported.explicit_chains(tree, base, legs)
    folder = out.path.absolute().parent
    common = dict(name=args.name or out.path.stem, toml_dir=folder, knee=args.knee)

    def standing(**stance) -> dict:
        """The robot data of this stance, with the leg compliance measured standing in MuJoCo;
        raises for feet out of reach, or a robot that cannot stand."""
        data = imported.robot_data(tree, base, named, **common, **stance)
        spec = robot_from_dict(data, source=str(args.import_file), base_dir=folder)
        law = measure_compliance(spec)
        data["model"].update({k: [float(f"{x:.4g}") for x in v] if isinstance(v, list) else float(f"{v:.4g}")
                              for k, v in law.items()})
        return data

    try:
        data = standing(stance_height_m=height, foot_reach_m=reach)
    except CpgaitError as exc:
        try:
            stance = imported.robot_data(tree, base, named, **common, use_keyframe=False)["stance"]
        except CpgaitError:   # no stance reaches the ground: the message says which flags
            raise exc from None
        raise CpgaitError(f"{exc}; {_stance_advice((stance['height_m'], stance['foot_reach_m']), standing)}") from None
    spec = robot_from_dict(data, source=str(args.import_file), base_dir=folder)
    searches = []
    with out as work:
        work.write_text(robot_data_to_toml(data))
        if not args.no_check_walk:   # the robot's own beta of its dynamic gaits, walked from the file as written
            from ..experiments.gait_beta import SEARCHED_GAITS, search_beta
            from ..gaits import get_gait
            searches = [search_beta(str(work), g) for g in SEARCHED_GAITS if get_gait(g).allows(spec.n_legs)]
            if searches:
                data = {**data, "gait_beta": {s.gait: s.beta for s in searches}}
                work.write_text(robot_data_to_toml(data))
    print(f"{spec.name}: {spec.n_legs} {spec.leg.topology} legs ({', '.join(spec.leg_names)}), "
          f"{spec.total_mass_kg:.2f} kg, stance {1e3 * spec.stance_height_m:.0f} mm high, stands in MuJoCo "
          f"(leg compliance {spec.model.leg_compliance_mm_n:.3g} mm/N) -> {out.path}")
    _report(get_robot(str(out.path)), out.path, tree.notes, walk=not args.no_check_walk, searches=searches)
    return 0


def run(args) -> int:
    if args.import_file is None:
        given = [k for k in _IMPORT_ONLY if getattr(args, k) is not None]
        if given:
            raise CpgaitError(f"--{given[0].replace('_', '-')} is only allowed with --import FILE")
    else:
        return _import(args)
    if args.check:
        spec = get_robot(args.check)
        if spec.model is None:
            raise CpgaitError(f"--check {args.check}: robot {spec.name!r} was not imported from a model file; "
                              f"--check takes a robot file written by --import")
        _report(spec, args.check, walk=not args.no_check_walk)
        return 0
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
