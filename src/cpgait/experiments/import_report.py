"""The import report of a robot from a model file (``cpgait robots --import``, ``--check``): what the
importer found and chose, and a short check walk in MuJoCo, the way a setup assistant (CHAMP's)
shows a ROS user what it made of their robot.

Sections: the legs (each joint's model name, axis in the base frame at the model's reference pose,
limits in the model's angles, and the foot); the masses; the actuators (the model's own on each leg
joint, and the position servo the walk drives it with: force limit, kp, kv); the neutral stance and
its least joint margin; the gait defaults that follow the robot's size
(:mod:`cpgait.robots.similarity`), the leg compliance measured at import and the robot's own
default betas (the import's search of them, :mod:`cpgait.experiments.gait_beta`); the check walk: a crawl
(wave, beta :data:`CHECK_BETA`) on flat ground at the robot's defaults for :data:`CHECK_S` s or
:data:`CHECK_CYCLES` gait cycles, whichever is longer (the metrics start after the first cycle, so
the speed is measured over whole cycles), with docs/physics-walk.md's checks (:data:`CHECKS`).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..legs import JOINTS

#: The check walk: its shortest duration [s], its fewest gait cycles and the crawl's beta.
CHECK_S = 5.0
CHECK_CYCLES = 3
CHECK_BETA = 0.8
#: docs/physics-walk.md's checks of a physics walk: swing contact at most 2 %, stance unloaded at most 5
#: points over statics, the body within 5 mm of its planned height, the speed within 10 % of
#: stroke x frequency / beta (the bounds of issue 24's corpus table).
CHECKS = {"swing_contact_max": 0.02, "stance_unloaded_over_statics_max": 0.05, "body_height_error_mm_max": 5.0,
          "speed_error_max": 0.10}


def check_walk(robot_file: str) -> dict:
    """The metrics of the check walk of the robot TOML ``robot_file`` (module docstring)."""
    from ..pipeline.config import WalkConfig
    from ..pipeline.walk import run_walk
    from ..robots import get_robot
    from ..robots.similarity import gait_defaults
    f = gait_defaults(get_robot(str(robot_file)))["frequency_hz"]
    duration = round(max(CHECK_S, CHECK_CYCLES / f), 2)
    cfg = WalkConfig(robot=str(robot_file), backend="mujoco", gait="wave", beta=CHECK_BETA, duration_s=duration)
    return run_walk(cfg).metrics


def verdicts(m: dict) -> list[tuple[str, str, bool]]:
    """``(check, measured, passed)`` of :data:`CHECKS` on check-walk metrics ``m``."""
    c = CHECKS
    speed = m["speed_mps"] / m["expected_speed_mps"] if m["expected_speed_mps"] else float("nan")
    over = m["stance_unloaded_fraction"] - m["statics_unloaded_fraction"]
    return [
        ("no fall", "fell" if m["fell"] else "stood", not m["fell"]),
        (f"swing contact <= {100 * c['swing_contact_max']:g} %", f"{100 * m['swing_contact_fraction']:.1f} %",
         m["swing_contact_fraction"] <= c["swing_contact_max"]),
        (f"stance unloaded <= statics + {100 * c['stance_unloaded_over_statics_max']:g} points",
         f"{100 * m['stance_unloaded_fraction']:.1f} % (statics {100 * m['statics_unloaded_fraction']:.1f} %)",
         over <= c["stance_unloaded_over_statics_max"]),
        (f"body height within {c['body_height_error_mm_max']:g} mm of plan", f"{m['body_height_error_mm']:+.1f} mm",
         abs(m["body_height_error_mm"]) <= c["body_height_error_mm_max"]),
        (f"speed within {100 * c['speed_error_max']:g} % of plan",
         f"{1e3 * m['speed_mps']:.1f} of {1e3 * m['expected_speed_mps']:.1f} mm/s ({speed:.2f})",
         abs(speed - 1.0) <= c["speed_error_max"]),
    ]


def _servos(robot):
    """The model's actuated joints and the servos the walk drives them with (the imported scene)."""
    from ..backends.mujoco.model_file import read_tree
    from ..backends.mujoco.scene import imported_scene
    from ..robots.mjcf import DEFAULT_TIMESTEP_S
    tree = read_tree(robot.model.file)
    sc = imported_scene(robot, DEFAULT_TIMESTEP_S, robot.stance_height_m + 0.1, robot.neutral_q())
    return tree, sc


def import_report(robot, robot_file, notes=(), walk: bool = True, searches=()) -> tuple[str, dict]:
    """``(text, data)``: the report of the imported ``robot`` (a
    :class:`~cpgait.robots.spec.RobotSpec` with a ``model``) written at ``robot_file``, with the
    importer's ``notes``, the gait-beta ``searches`` of the import
    (:class:`cpgait.experiments.gait_beta.BetaSearch`) and, with ``walk``, the check walk (module
    docstring)."""
    from ..kinematics import joint_margin_rad
    from ..robots.similarity import gait_defaults, size_factor
    m = robot.model
    tree, sc = _servos(robot)
    lines = [f"# Import report: {robot.name}", "",
             f"model {m.file} (base body {m.base!r}), robot file {robot_file}", ""]
    lines += (["## Notes of the import", ""] + [f"- {n}" for n in notes] + [""]) if notes else []
    lines += [f"## Legs: {robot.n_legs} {robot.leg.topology} legs", "",
              "| leg | joint | model joint | axis (base frame, model's 0) | limits [deg, model] | actuator | "
              "servo force limit [N m] | kp [N m/rad] | kv [N m s/rad] |", "|---|---|---|---|---|---|---|---|---|"]
    legs = []
    for i, (name, leg) in enumerate(zip(robot.leg_names, m.legs)):
        for k, joint in enumerate(JOINTS):
            j = tree.joint_name.index(leg.joints[k])
            rng = tree.joint_range[j]
            limits = "none" if np.isnan(rng).any() else f"{math.degrees(rng[0]):.1f} .. {math.degrees(rng[1]):.1f}"
            axis = ", ".join(f"{v:+.3f}" for v in tree.joint_axis[j])
            kind = tree.actuated.get(leg.joints[k], "none")
            a = 3 * i + k
            lines.append(f"| {name} | {joint} | {leg.joints[k]} | ({axis}) | {limits} | {kind} | {sc.tau_max[a]:.3g} | "
                         f"{sc.kp[a]:.4g} | {sc.kv[a]:.3g} |")
            legs.append({"leg": name, "joint": joint, "model_joint": leg.joints[k], "axis": tree.joint_axis[j].tolist(),
                         "limits_rad": [None if np.isnan(v) else float(v) for v in rng], "actuator": kind,
                         "force_limit_nm": float(sc.tau_max[a]), "kp": float(sc.kp[a]), "kv": float(sc.kv[a])})
    lines += ["", "| leg | foot | in its body's frame [mm] |", "|---|---|---|"]
    for name, leg in zip(robot.leg_names, m.legs):
        at = "-" if leg.foot_xyz_m is None else ", ".join(f"{1e3 * v:.1f}" for v in leg.foot_xyz_m)
        lines.append(f"| {name} | {leg.foot} | {at} |")
    from ..backends.mujoco.scene import DAMPING_RATIO, SAG_RAD, SATURATION_RAD
    lines += ["", f"foot radius {1e3 * m.foot_radius_m:.1f} mm; the servos: force limit the model's; kp: half the "
                  f"weight at half the leg length bends a joint {math.degrees(SAG_RAD):g} deg, at most the force limit "
                  f"at {math.degrees(SATURATION_RAD):g} deg; kv: damping ratio {DAMPING_RATIO:g} with half the mass at "
                  f"half the leg length; the references followed as a trajectory "
                  f"(cpgait.backends.mujoco.scene.servo_gains)", ""]
    lines += ["## Masses", "",
              f"total {robot.total_mass_kg:.3f} kg: body {robot.body_mass_kg:.3f} kg, per leg coxa "
              f"{robot.coxa_mass_kg:.3f}, femur {robot.femur_mass_kg:.3f}, tibia {robot.tibia_mass_kg:.3f} kg", ""]
    q = robot.neutral_q()
    margin = float(np.degrees(joint_margin_rad(robot.leg, q).min()))
    com = 1e3 * np.asarray(m.com_offset_m)
    lines += ["## Neutral stance", "",
              f"body origin {1e3 * robot.stance_height_m:.1f} mm above the ground, feet {1e3 * robot.foot_reach_m:.1f} mm "
              f"out ({robot.description.split('neutral stance: ')[-1].rstrip(')')}); least joint margin "
              f"{margin:.1f} deg",
              f"centre of mass {com[0]:+.1f} mm ahead, {com[1]:+.1f} mm left of the feet's centre (measured standing "
              f"in MuJoCo; the walk's displacement factor starts there, the feet's centre under it)", ""]
    g = gait_defaults(robot)
    lines += ["## Gait defaults and leg compliance", "",
              f"size factor {size_factor(robot):.3f} (femur + tibia over the built-ins' 183 mm): stroke {g['stroke_mm']:g} mm, "
              f"step height {g['step_height_mm']:g} mm, frequency {g['frequency_hz']:g} Hz (cpgait.robots.similarity)",
              f"leg compliance {m.leg_compliance_mm_n:.4g} mm/N at {m.leg_compliance_load_n:.4g} N, exponent "
              f"{m.leg_compliance_exponent:.3g} (measured standing in MuJoCo)",
              "own default beta: " + (", ".join(f"{g} {b:g}" for g, b in robot.gait_beta) or "none (the registry's)")
              + " ([gait_beta] of the robot file)", ""]
    from .gait_beta import report_lines
    for search in searches:
        lines += report_lines(search)
    data = {"robot": robot.name, "model": m.file, "legs": legs, "mass_kg": robot.total_mass_kg,
            "stance": {"height_m": robot.stance_height_m, "foot_reach_m": robot.foot_reach_m,
                       "joint_margin_deg": margin, "com_offset_mm": com.tolist()}, "gait_defaults": g,
            "compliance": {"mm_n": m.leg_compliance_mm_n, "load_n": m.leg_compliance_load_n,
                           "exponent": m.leg_compliance_exponent}, "gait_beta": dict(robot.gait_beta),
            "beta_searches": [{"gait": s.gait, "beta": s.beta, "met": s.met, "candidates": s.rows} for s in searches]}
    if walk:
        metrics = check_walk(robot_file)
        checks = verdicts(metrics)
        lines += [f"## Check walk: crawl (wave, beta {CHECK_BETA:g}), {metrics['duration_s']:g} s in MuJoCo, after the "
                  f"first cycle", "",
                  "| check | measured | |", "|---|---|---|"]
        lines += [f"| {c} | {v} | {'pass' if ok else 'MISS'} |" for c, v, ok in checks]
        passed = all(ok for _c, _v, ok in checks)
        lines += ["", "all checks pass" if passed else
                  "a check misses: see docs/import.md (stance, servos, stroke) before trusting a walk of this robot", ""]
        data["check_walk"] = {"metrics": {k: metrics[k] for k in ("fell", "swing_contact_fraction",
                                                                  "stance_unloaded_fraction", "statics_unloaded_fraction",
                                                                  "body_height_error_mm", "speed_mps", "expected_speed_mps")},
                              "checks": [{"check": c, "measured": v, "pass": ok} for c, v, ok in checks],
                              "pass": passed}
    return "\n".join(lines), data


def report_path(robot_file) -> Path:
    """Where the report of robot file ``X.toml`` goes: ``X.report.md`` beside it."""
    p = Path(robot_file)
    return p.with_name(p.stem + ".report.md")
