"""``cpgait walk``: run the whole gait generator on a robot and write trace, metrics and figures."""

from __future__ import annotations

import math
import sys

from ..errors import CpgaitError, check_finite
from ..gaits import gait_names
from ..spatial.trajectories import SHAPES
from ..stability.geometry import PCRG_KINDS
from ..temporal.sources import SOURCE_KINDS
from ..terrain import TERRAINS
from ..pipeline.config import BACKENDS, WalkConfig
from .common import create_out_dir, parse_float_pair, prepare_out_dir

DEFAULT_VIDEO = "walk.mp4"

NAME = "walk"
HELP = "walk a robot (kinematic or physics backend) and write trace.csv, metrics.json and figures"


def add_arguments(p) -> None:
    d = WalkConfig()
    g = p.add_argument_group("robot and run")
    g.add_argument("--robot", default=d.robot, help="quadruped, hexapod, or a robot TOML file; default quadruped")
    g.add_argument("--backend", default=d.backend, choices=BACKENDS, help="default kinematic")
    g.add_argument("--duration", type=float, default=d.duration_s, metavar="S", help=f"seconds, default {d.duration_s:g}")
    g.add_argument("--control-hz", type=float, default=d.control_hz,
                   help=f"control rate [Hz], default {d.control_hz:g} (a hobby servo's 20 ms pulse frame)")
    g.add_argument("--seed", type=int, default=d.seed, help="seed (terrain, initial states), default 0")
    g = p.add_argument_group("temporal subsystem")
    g.add_argument("--gait", default=d.gait, help=f"{', '.join(gait_names())}; default wave (the crawl on 4 legs)")
    g.add_argument("--beta", type=float, default=None, help="support factor, default the gait's (wave 0.75)")
    g.add_argument("--frequency", type=float, default=d.frequency_hz, metavar="HZ", help=f"default {d.frequency_hz:g}")
    g.add_argument("--temporal", default=d.temporal, choices=SOURCE_KINDS, help="temporal source, default acpo")
    g.add_argument("--topology", default=d.topology, choices=("all", "ladder"), help="ACPO coupling, default all")
    g.add_argument("--ctrnn", default=None, metavar="FILE.json", help="CTRNN parameters (cpgait synthesize-ctrnn)")
    g.add_argument("--switch-to", default=None, metavar="GAIT", help="change gait at --switch-at")
    g.add_argument("--switch-at", type=float, default=None, metavar="S")
    g.add_argument("--switch-beta", type=float, default=None, help="beta after the switch")
    g.add_argument("--transition", type=float, default=0.0, metavar="S", help="soft transition time, default 0")
    g = p.add_argument_group("spatial subsystem")
    g.add_argument("--shape", default=d.shape, help=f"foot path: {', '.join(SHAPES)}; default {d.shape}")
    g.add_argument("--stroke-mm", type=float, default=d.stroke_mm, help=f"default {d.stroke_mm:g}")
    g.add_argument("--step-height-mm", type=float, default=d.step_height_mm, help=f"default {d.step_height_mm:g}")
    g.add_argument("--df-mm", default="0,0", metavar="X,Y", help="displacement factor [mm], default 0,0")
    g.add_argument("--turn-rate", type=float, default=0.0, help="turning in [-1, 1], + = left; default 0")
    g.add_argument("--spatial", default="parametric", choices=("parametric", "ffnn"),
                   help="parametric foot path (Model 3, default) or a trained FFNN (Models 1 and 2, needs --weights)")
    g.add_argument("--weights", default=None, metavar="FILE.npz", help="FFNN weights (cpgait train) for --spatial ffnn")
    g.add_argument("--mode", type=float, default=None,
                   help="the FFNN's shape input (Model 1 networks trained with --mode-shapes); outside the trained range is refused")
    g = p.add_argument_group("physics (--backend mujoco)")
    g.add_argument("--terrain", default=d.terrain, choices=TERRAINS, help="default flat")
    g.add_argument("--roughness-mm", type=float, default=None, help="uneven terrain: height range [mm] (default 10)")
    g.add_argument("--terrain-seed", type=int, default=None, help="uneven terrain: seed (default --seed)")
    g.add_argument("--slope-rad", type=float, default=None, help="slope terrain: rising along x [rad], e.g. 0.02")
    g.add_argument("--payload", default=None, metavar="KG@X_MM,Y_MM",
                   help="a mass fixed on the body, e.g. 0.3@40,30 (the chapter's uneven weight)")
    g.add_argument("--timestep", type=float, default=None, metavar="S", help="physics timestep, default 0.002")
    g.add_argument("--video", nargs="?", const=DEFAULT_VIDEO, default=None, metavar="FILE.mp4",
                   help=f"render a video (30 fps, camera following the robot); default file DIR/{DEFAULT_VIDEO}")
    g = p.add_argument_group("stability loop (section 5.1)")
    g.add_argument("--pcrg", default=d.pcrg, choices=PCRG_KINDS,
                   help="pressure-centre reference: balanced forces point, area or contour centroid; default none")
    g.add_argument("--pi-gains", default=f"{d.pi_kp:g},{d.pi_ki:g}", metavar="KP,KI",
                   help=f"PI gains on the displacement factor, default {d.pi_kp:g},{d.pi_ki:g}")
    g.add_argument("--df-limit-mm", type=float, default=d.df_limit_mm,
                   help=f"PI output limit around --df-mm on each axis, default {d.df_limit_mm:g}")
    g.add_argument("--cop-filter-s", type=float, default=d.cop_filter_s,
                   help=f"low-pass time constant of the measured COP [s], 0 = none; default {d.cop_filter_s:g}")
    g.add_argument("--feedforward", type=float, default=d.feedforward,
                   help=f"gain of the planned-COM feedforward onto the reference, 0 = none; default {d.feedforward:g}")
    g.add_argument("--df-rate-mm-s", type=float, default=d.df_rate_mm_s,
                   help=f"DF slew-rate limit [mm/s], 0 = none; default {d.df_rate_mm_s:g}")
    g.add_argument("--ref-window-s", type=float, default=d.ref_window_s,
                   help=f"track the planned reference averaged over this window [s], 0 = the current one; "
                        f"default {d.ref_window_s:g}")
    g.add_argument("--ref-lead-s", type=float, default=d.ref_lead_s,
                   help=f"how far ahead the window is centred [s]; default {d.ref_lead_s:g}")
    g.add_argument("--force-ki-mm-ns", type=float, default=d.force_ki_mm_ns,
                   help=f"leg admittance gain [mm/(N s)] on the internal foot-force error (physics, "
                        f">= {d.force_min_feet} feet down), 0 = off; default {d.force_ki_mm_ns:g}")
    g = p.add_argument_group("real robot (--backend ssc32)")
    g.add_argument("--port", default=None, help="serial port of the SSC-32, e.g. /dev/ttyUSB0")
    g.add_argument("--calibration", default=None, metavar="FILE.toml",
                   help="servo calibration (cpgait calibrate); default: the shipped one for the robot")
    g.add_argument("--baud", type=int, default=115200, help="9600, 38400 or 115200 (default)")
    g.add_argument("--dry-run", default=None, metavar="FILE",
                   help="write the exact byte stream with timestamps to FILE instead of opening a port")
    g.add_argument("--safe-mode", default=None, choices=("stance", "off"),
                   help="on stop: move to the stance pose or turn the servos off (default: the calibration's)")
    g = p.add_argument_group("output")
    g.add_argument("--out", required=True, help="output folder")
    g.add_argument("--force", action="store_true", help="overwrite a non-empty output folder")
    g.add_argument("--quiet", action="store_true", help="no progress bar, no summary")


def config_from_args(args) -> WalkConfig:
    """The validated :class:`WalkConfig` of the parsed flags."""
    hardware = {k: getattr(args, k) for k in ("port", "calibration", "baud", "dry_run", "safe_mode")
                if getattr(args, k) not in (None, 115200)}
    if args.backend != "ssc32" and hardware:
        raise CpgaitError(f"--{next(iter(hardware)).replace('_', '-')} is only for --backend ssc32")
    if args.backend == "ssc32":
        hardware["baud"] = args.baud
    if args.video is not None:
        if args.backend != "mujoco":
            raise CpgaitError("--video needs --backend mujoco")
        if not str(args.video).endswith(".mp4"):
            raise CpgaitError(f"--video {args.video!r}: an .mp4 file name is required")
        hardware["video"] = args.video
    for flag in ("duration", "control_hz", "frequency", "stroke_mm", "step_height_mm", "turn_rate", "transition",
                 "cop_filter_s", "feedforward", "df_rate_mm_s", "ref_window_s", "ref_lead_s", "force_ki_mm_ns"):
        v = getattr(args, flag)
        if v is not None and not math.isfinite(v):
            raise CpgaitError(f"--{flag.replace('_', '-')} = {v!r} is not finite; a finite number is required")
    for flag in ("beta", "switch_at", "switch_beta"):
        v = getattr(args, flag)
        if v is not None:
            check_finite(f"--{flag.replace('_', '-')}", v)
    if args.step_height_mm <= 0:
        raise CpgaitError(f"--step-height-mm = {args.step_height_mm:g} must be > 0")
    if args.stroke_mm <= 0:
        raise CpgaitError(f"--stroke-mm = {args.stroke_mm:g} must be > 0")
    kp, ki = parse_float_pair("--pi-gains", args.pi_gains)
    if kp < 0 or ki < 0:
        raise CpgaitError(f"--pi-gains = {args.pi_gains!r}: gains must be >= 0")
    check_finite("--df-limit-mm", args.df_limit_mm)
    if args.df_limit_mm <= 0:
        raise CpgaitError(f"--df-limit-mm = {args.df_limit_mm:g} must be > 0")
    return WalkConfig(
        pcrg=args.pcrg, pi_kp=kp, pi_ki=ki, df_limit_mm=args.df_limit_mm, cop_filter_s=args.cop_filter_s,
        feedforward=args.feedforward, df_rate_mm_s=args.df_rate_mm_s, ref_window_s=args.ref_window_s,
        ref_lead_s=args.ref_lead_s, force_ki_mm_ns=args.force_ki_mm_ns,
        robot=args.robot, gait=args.gait, beta=args.beta, frequency_hz=args.frequency, temporal=args.temporal,
        topology=args.topology, ctrnn_file=args.ctrnn, switch_to=args.switch_to, switch_at_s=args.switch_at,
        switch_beta=args.switch_beta, transition_s=args.transition, shape=args.shape, stroke_mm=args.stroke_mm,
        step_height_mm=args.step_height_mm, df_mm=parse_float_pair("--df-mm", args.df_mm),
        turn_rate=args.turn_rate, duration_s=args.duration, control_hz=args.control_hz, backend=args.backend,
        seed=args.seed, spatial=args.spatial, weights_file=args.weights, mode=args.mode,
        terrain=args.terrain, roughness_mm=args.roughness_mm, terrain_seed=args.terrain_seed,
        slope_rad=args.slope_rad, payload=args.payload, timestep_s=args.timestep, extra=hardware)


def write_walk_outputs(out, result) -> None:
    """Write ``trace.csv``, ``metrics.json``, ``gait.png``, ``feet.png`` and ``ssm.png`` of a run."""
    from ..io import write_csv, write_json
    from ..plots import plot_feet, plot_gait_diagram, plot_ssm
    from ..pipeline.walk import trace_columns

    a, names = result.arrays, result.robot.leg_names
    write_csv(out / "trace.csv", trace_columns(a, names))
    write_json(out / "metrics.json", result.metrics)
    m = result.metrics
    title = f"{m['robot']} {m['gait']} beta={m['beta']:g} ({m['backend']})"
    plot_gait_diagram(out / "gait.png", a["t"], a["stance"], names, "gait diagram: " + title)
    plot_feet(out / "feet.png", a["feet_body"], a["feet_world"], a["contact"], a["t"], names, title=title)
    series = {"SSM (COG)": a["ssm_m"]} if "ssm_com_m" not in a else {"SSM (measured COP)": a["ssm_m"],
                                                                     "SSM (true COM)": a["ssm_com_m"]}
    plot_ssm(out / "ssm.png", a["t"], series, "static stability margin: " + title, bound=a["ssm_best_m"])


def run(args) -> int:
    import dataclasses
    import shutil
    from pathlib import Path

    from ..pipeline.walk import build_controller, run_walk

    cfg = config_from_args(args)
    out = prepare_out_dir(args.out, args.force)
    built = build_controller(cfg)  # every check against the robot (workspace, gait range) before anything is written
    if "video" in cfg.extra:  # the backend renders while it runs: a bare name goes into the output folder
        video = Path(cfg.extra["video"])
        video = out / video if video.parent == Path(".") else video
        cfg = dataclasses.replace(cfg, extra={**cfg.extra, "video": str(video)})
    create_out_dir(out, args.force)
    try:
        result = run_walk(cfg, progress=not args.quiet, built=built)
        write_walk_outputs(out, result)
    except BaseException as exc:  # no half-written folder: a failed run leaves nothing behind
        if not isinstance(exc, KeyboardInterrupt):
            shutil.rmtree(out, ignore_errors=True)
        raise
    m = result.metrics
    if not args.quiet:
        print(f"{m['robot']} {m['gait']} beta={m['beta']:g}: {m['duration_s']:.1f} s, speed {m['speed_mps'] * 1e3:.1f} mm/s, "
              f"SSM mean {m['ssm_mean_mm']:.1f} mm, min {m['ssm_min_mm']:.1f} mm, fell {m['fell']} -> {out}")
    if m.get("stop_reason") == "interrupted":
        print("cpgait walk: interrupted; the trace so far and its metrics were written", file=sys.stderr)
        return 130
    return 0
