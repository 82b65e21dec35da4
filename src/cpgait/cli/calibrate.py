"""``cpgait calibrate``: find each servo's neutral and limits on the real robot, or check them.

    cpgait calibrate --port /dev/ttyUSB0 --robot quadruped --out my_quadruped.toml
    cpgait calibrate --port /dev/ttyUSB0 --robot quadruped --calibration my_quadruped.toml --check

Interactive mode starts from ``--calibration`` (default: the shipped file for ``--robot``; a robot
TOML's own, e.g. an imported one: :func:`~cpgait.backends.ssc32.calibration.starting_calibration`), ramps
slowly from the servos' queried pose to the neutral pose, then steps through the joints. Keys are
read from standard input **line by line** (type the keys, then Enter; ``+++`` nudges 30 us):

    +  -     nudge the current joint by +10 / -10 us        c      this pulse is the joint's neutral
    >  <     nudge by +1 / -1 us                            [  ]   this pulse is its min / max limit
    n  p     next / previous joint (the joint returns to     r      reverse the joint's direction
             its neutral when you leave it)                 s      save to --out
    ?        help                                           q      quit (twice if unsaved)

Put each joint at its ``neutral_rad`` pose (the file's comments: coxa along its mount direction,
femur horizontal, tibia straight down) and press ``c``; nudge to the mechanical limits and press
``[`` / ``]``. Finding the limits is the point of this mode, so a joint may travel the board's whole
500..2500 us range here, in 10 us nudges; keep the robot on a stand. ``--check`` moves each joint in
turn, slowly, neutral -> min -> max -> neutral, within its calibrated range only.
"""

from __future__ import annotations

import argparse
import sys
from contextlib import nullcontext
from dataclasses import replace
from pathlib import Path

import numpy as np

from ..backends.ssc32.driver import Ssc32Backend, open_ssc32
from ..backends.ssc32.protocol import BAUD_RATES, PULSE_MAX_US, PULSE_MIN_US
from ..backends.ssc32.calibration import (ROBOT_LEGS, Calibration, default_calibration_path, load_calibration,
                                          robot_leg_count, save_calibration, starting_calibration)
from ..errors import CpgaitError, check_positive
from ..legs import JOINTS
from .common import Output, output_file

NAME = "calibrate"
HELP = "Calibrate the servos of a robot on an SSC-32 board (interactive), or --check a calibration."

KEYS = {"+": 10, "-": -10, ">": 1, "<": -1}
HELP_TEXT = """keys (type them, then Enter; several per line are fine):
  + / -   nudge +10 / -10 us      > / <   nudge +1 / -1 us
  c       this pulse is the neutral    [ / ]   this pulse is the min / max limit
  r       reverse direction       n / p   next / previous joint
  s       save                    q       quit (twice if there are unsaved changes)   ?  this help"""


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--robot", required=True, help=f"robot name ({', '.join(ROBOT_LEGS)})")
    where = p.add_mutually_exclusive_group(required=True)
    where.add_argument("--port", help="serial port of the SSC-32, e.g. /dev/ttyUSB0 or COM3")
    where.add_argument("--dry-run", metavar="FILE", help="write the commands with timestamps to FILE instead "
                       "of a port (a simulated board whose servos sit at their neutral pulses)")
    p.add_argument("--baud", type=int, default=115200, choices=BAUD_RATES, help="the board's baud rate (default 115200)")
    p.add_argument("--calibration", metavar="FILE.toml",
                   help="calibration to start from / to check (default: the one shipped for --robot; for a "
                        "robot TOML, a starting calibration from its geometry: channels 0.. in leg order)")
    p.add_argument("--out", metavar="FILE.toml", help="where the interactive mode saves (required without --check)")
    p.add_argument("--force", action="store_true", help="overwrite an existing --out file")
    p.add_argument("--check", action="store_true", help="move each joint slowly through its calibrated range")
    p.add_argument("--speed-rad-s", type=float, default=None,
                   help="--check speed [rad/s] (default: the calibration's startup_speed_rad_s)")
    p.add_argument("--timeout-s", type=float, default=0.1, help="read timeout of every query [s] (default 0.1)")


def run(args: argparse.Namespace) -> int:
    n_legs = robot_leg_count(args.robot)
    path = Path(args.calibration) if args.calibration else None
    if path is None and args.robot not in ROBOT_LEGS:   # a robot of the user's: start from its geometry
        from ..robots import get_robot
        cal = starting_calibration(get_robot(args.robot))
        path = Path(cal.source)
    else:
        path = path or default_calibration_path(args.robot)
        cal = load_calibration(path)
    if cal.n_legs != n_legs:
        raise CpgaitError(f"--calibration {str(path)!r} is for a {cal.n_legs}-legged {cal.robot}; "
                          f"--robot {args.robot} has {n_legs} legs")
    out = None
    if not args.check:
        if not args.out:
            raise CpgaitError("--out FILE.toml is required (or pass --check)")
        out = output_file(args.out, args.force, ".toml")
    speed = cal.safety.startup_speed_rad_s if args.speed_rad_s is None else check_positive("--speed-rad-s",
                                                                                           args.speed_rad_s)
    if speed > cal.safety.max_speed_rad_s:
        raise CpgaitError(f"--speed-rad-s = {speed:g} exceeds the calibration's max_speed_rad_s = "
                          f"{cal.safety.max_speed_rad_s:g}")
    session_cal = cal if args.check else widened(cal)
    opened = []   # a dry-run stream is kept once the board was opened (what was sent)
    dry = output_file(args.dry_run, True, None, flag="--dry-run", worth_keeping=lambda p: bool(opened)) \
        if args.dry_run else None
    with dry or nullcontext():
        clock = {}
        if dry:   # a dry run's moves take their time on a simulated clock, not the wall's (the same bytes)
            from ..backends.ssc32.transport import SimulatedClock
            sim = SimulatedClock()
            clock = {"clock": sim.now, "sleep": sim.sleep}
        backend = open_ssc32(session_cal, port=args.port, dry_run=dry.work if dry else None, baud=args.baud,
                             timeout_s=args.timeout_s, heartbeat_s=0.0, **clock)
        opened.append(True)
        with backend:
            print(f"SSC-32 {backend.version or '(no version)'} on {backend.transport.name}; moving slowly to the "
                  f"neutral pose", flush=True)
            backend.start(cal.neutral_rad)
            if args.check:
                check_joints(backend, cal, speed, log=lambda m: print(m, flush=True))
                print("check done", flush=True)
                return 0
            return interactive(backend, cal, out, sys.stdin)


def widened(cal: Calibration) -> Calibration:
    """A copy of ``cal`` whose every joint may use the board's whole pulse range (interactive mode only)."""
    joints = tuple(replace(jc, min_us=PULSE_MIN_US, max_us=PULSE_MAX_US) for jc in cal.joints)
    return replace(cal, joints=joints)


def check_joints(backend: Ssc32Backend, cal: Calibration, speed_rad_s: float, log=print) -> list[tuple]:
    """Move each joint in turn neutral -> min -> max -> neutral at ``speed_rad_s``; return the visited pulses.

    Returns ``[(joint name, [pulses visited]), ...]``; the others hold their neutral pulses.
    """
    neutral = cal.neutral_us
    visited = []
    for i in range(cal.n_legs):
        for j in range(3):
            jc = cal.joints[3 * i + j]
            name = cal.joint_name(i, j)
            log(f"{name} (channel {jc.channel}): {jc.neutral_us} -> {jc.min_us} -> {jc.max_us} -> {jc.neutral_us} us")
            path = []
            for p in (jc.min_us, jc.max_us, jc.neutral_us):
                goal = neutral.copy()
                goal[i, j] = p
                backend.ramp_to(goal, speed_rad_s)
                path.append(int(backend.last_pulses_us[i, j]))
            visited.append((name, path))
    return visited


def interactive(backend: Ssc32Backend, cal: Calibration, out, stream) -> int:
    """The key loop of the module docstring, reading ``stream`` line by line; returns the exit status.

    ``out``: the :class:`~cpgait.cli.common.Output` (or a path) that ``s`` saves to, each save whole."""
    if not isinstance(out, Output):
        out = output_file(out, True, None)
    n = 3 * cal.n_legs
    k = 0
    pulses = cal.neutral_us.copy()
    dirty, quit_armed = False, False
    print(HELP_TEXT, flush=True)

    def status():
        i, j = divmod(k, 3)
        jc = cal.joints[k]
        print(f"[{k + 1}/{n}] {cal.joint_name(i, j)} channel {jc.channel}: pulse {pulses[i, j]} us "
              f"(neutral {jc.neutral_us}, range [{jc.min_us}, {jc.max_us}], direction {jc.direction:+d})> ",
              end="", flush=True)

    def move():
        backend.move_pulses(pulses, 100)

    status()
    for line in stream:
        for key in "".join(line.split()):
            i, j = divmod(k, 3)
            jc = cal.joints[k]
            leg, joint = jc.leg, JOINTS[j]
            if key != "q":
                quit_armed = False
            if key in KEYS:
                pulses[i, j] = int(np.clip(pulses[i, j] + KEYS[key], PULSE_MIN_US, PULSE_MAX_US))
                move()
            elif key in "c[]r":
                field = {"c": "neutral_us", "[": "min_us", "]": "max_us"}.get(key)
                changes = {"direction": -jc.direction} if key == "r" else {field: int(pulses[i, j])}
                try:
                    cal = cal.with_joint(leg, joint, **changes)
                    dirty = True
                except CpgaitError as exc:
                    print(f"\nnot changed: {exc}", flush=True)
            elif key in "np":
                pulses[i, j] = cal.joints[k].neutral_us
                move()
                k = (k + (1 if key == "n" else -1)) % n
            elif key == "s":
                with out as work:
                    save_calibration(cal, work, header=f"cpgait calibration of a {cal.robot}, written by "
                                                       f"`cpgait calibrate`.\nFormat: see cpgait/data/calibration/"
                                                       f"{cal.robot if cal.robot in ROBOT_LEGS else 'quadruped'}.toml")
                dirty = False
                print(f"\nsaved {out.path}", flush=True)
            elif key == "q":
                if dirty and not quit_armed:
                    print("\nunsaved changes: s saves, q again quits without saving", flush=True)
                    quit_armed = True
                    continue
                return 0
            elif key in "?h":
                print("\n" + HELP_TEXT, flush=True)
            else:
                print(f"\nunknown key {key!r} (? for help)", flush=True)
        status()
    print(flush=True)
    if dirty:
        print(f"input ended with unsaved changes; {out.path} not written", file=sys.stderr)
        return 1
    return 0
