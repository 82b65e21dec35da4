"""``cpgait model``: write a robot's MuJoCo model (MJCF) to open in MuJoCo's own viewer, or its URDF.

    cpgait model --robot quadruped --out quadruped.xml
    python -m mujoco.viewer --mjcf quadruped.xml
    cpgait model --robot hexapod --terrain uneven --roughness-mm 15 --payload 0.3@40,20 --out hex.xml
    cpgait model --robot quadruped --format urdf --out quadruped.urdf
    cpgait model --robot my_a1.toml --format urdf --out a1.urdf   # an imported robot: its model's own tree
"""

from __future__ import annotations

from ..errors import CpgaitError, check_seed
from .common import output_file

NAME = "model"
HELP = "write the MuJoCo model (MJCF, with terrain and payload) or the URDF of a robot"

_SUFFIX = {"mjcf": ".xml", "urdf": ".urdf"}


def add_arguments(parser) -> None:
    parser.add_argument("--robot", default="quadruped", help="quadruped, hexapod, or a robot TOML file; default quadruped")
    parser.add_argument("--out", required=True, metavar="FILE", help="where to write it (.xml for MJCF, .urdf for URDF)")
    parser.add_argument("--format", default="mjcf", choices=tuple(_SUFFIX),
                        help="mjcf (the robot in its scene, what --backend mujoco runs) or urdf (the robot "
                             "alone: links, joints, inertias, shapes); default mjcf")
    parser.add_argument("--terrain", default="flat", help="flat, uneven or slope; default flat (MJCF only)")
    parser.add_argument("--roughness-mm", type=float, default=None, help="uneven terrain height range [mm], default 10")
    parser.add_argument("--terrain-seed", type=int, default=None, help="uneven terrain seed, default 0")
    parser.add_argument("--slope-rad", type=float, default=None, help="slope rising along +x [rad], default 0.02")
    parser.add_argument("--payload", default=None, metavar="KG@X_MM,Y_MM", help="a mass fixed on the body (MJCF only)")
    parser.add_argument("--timestep", dest="timestep_s", type=float, default=None, metavar="S",
                        help="physics timestep [s], default 0.002 (MJCF only)")
    parser.add_argument("--force", action="store_true", help="overwrite an existing file")


def _scene_flags(args) -> list[str]:
    given = {"--terrain": args.terrain != "flat", "--roughness-mm": args.roughness_mm is not None,
             "--terrain-seed": args.terrain_seed is not None, "--slope-rad": args.slope_rad is not None,
             "--payload": args.payload is not None, "--timestep": args.timestep_s is not None}
    return [flag for flag, on in given.items() if on]


def run(args) -> int:
    from ..robots import get_robot
    from ..robots.mjcf import PhysicsOptions, build_mjcf
    from ..robots.urdf import robot_urdf
    from ..terrain import make_terrain, parse_payload

    out = output_file(args.out, args.force, _SUFFIX[args.format])
    if args.format == "urdf" and _scene_flags(args):
        raise CpgaitError(f"{_scene_flags(args)[0]} is not allowed with --format urdf: a URDF holds the robot "
                          f"alone; terrain, payload and timestep belong to the MJCF scene (--format mjcf)")
    if args.terrain_seed is not None:
        check_seed("terrain_seed", args.terrain_seed)
    robot = get_robot(args.robot)
    if robot.model is not None and args.format == "mjcf":   # an imported robot's MJCF is its own file
        raise CpgaitError(f"--robot {args.robot}: robot {robot.name!r} was imported from {robot.model.file}, which "
                          f"is its model (cpgait's scene adds the servos, sensors and ground in memory); "
                          f"--format urdf writes its URDF")
    if args.format == "urdf":
        text = robot_urdf(robot)   # an imported robot: the model's own tree, masses and geometry
        with out as work:
            work.write_text(text)
        print(f"{robot.name}: {robot.n_legs} legs, {3 * robot.n_legs} revolute joints, URDF -> {out.path}")
        return 0
    terrain = make_terrain(args.terrain, roughness_mm=args.roughness_mm, terrain_seed=args.terrain_seed,
                           slope_rad=args.slope_rad)
    payload = parse_payload(args.payload) if args.payload is not None else None
    options = PhysicsOptions(timestep_s=args.timestep_s) if args.timestep_s is not None else PhysicsOptions()
    text = build_mjcf(robot, terrain=terrain, payload=payload, options=options)
    with out as work:
        work.write_text(text)
    print(f"{robot.name}: {robot.n_legs} legs, {3 * robot.n_legs} position servos, terrain {terrain.describe()} -> {out.path}")
    return 0
