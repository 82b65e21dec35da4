"""``cpgait walk``: run the whole gait generator on a robot and write trace, metrics and figures.

The configuration flags are generated from the field table of :mod:`cpgait.pipeline.config` (one
flag per field, grouped by section, with its unit, range and default; ``--pi-gains KP,KI`` sets two
fields). Only the flags the user typed are read: they override ``--config FILE`` (a metrics.json of
an earlier run, or a TOML file with the same sections), whose values override the defaults. An
optional value typed as ``default`` is left to the run (``--beta default``: the gait's).
"""

from __future__ import annotations

import argparse
import sys

from ..pipeline.config import (DEFAULT_WORD, FIELD_BY_NAME, FIELDS, SECTIONS, from_dict, parse_pair,
                               read_config_file, resolve)
from .common import output_file, output_folder, write_files

NAME = "walk"
HELP = "walk a robot (kinematic or physics backend) and write trace.csv, metrics.json and figures"


def _flags() -> dict[str, list]:
    """CLI flag -> the field specs it sets (two for a pair flag, in order), in table order."""
    out: dict[str, list] = {}
    for spec in FIELDS:
        if spec.flag is not None:
            out.setdefault(spec.flag, []).append(spec)
    for specs in out.values():
        specs.sort(key=lambda s: s.part or 0)
    return out


#: Every configuration flag of ``cpgait walk`` and the fields it sets.
FLAGS: dict[str, list] = _flags()
#: Field name -> its flag: how every message of ``cpgait walk`` names a field (:mod:`cpgait.cli`).
LABELS: dict[str, str] = {s.name: s.flag for specs in FLAGS.values() for s in specs if s.flag}
#: Flags of ``cpgait walk`` that are not configuration fields.
CLI_ONLY_FLAGS = ("--config", "--out", "--force", "--quiet")


def _dest(flag: str) -> str:
    return "cfg_" + flag[2:].replace("-", "_")


def _pair_help(specs) -> str:
    names = (specs[0].metavar or "X,Y").split(",")
    parts = [f"{n} {s.help_text()}" for n, s in zip(names, specs)]
    return "; ".join(parts)


def add_config_arguments(p, skip_sections=()) -> dict:
    """``--config FILE`` and every configuration flag, in their sections' groups (``cpgait walk``;
    ``cpgait view`` without the ``hardware`` section, ``skip_sections``); returns the groups by section."""
    p.add_argument("--config", default=None, metavar="FILE",
                   help="start from a configuration file: a metrics.json of an earlier run (re-runs it) or a TOML "
                        f"file with the sections [{'], ['.join(SECTIONS)}]; the flags given here override it; "
                        f"'{DEFAULT_WORD}' resets an optional value (e.g. --beta {DEFAULT_WORD})")
    groups = {sec: p.add_argument_group(title) for sec, title in SECTIONS.items() if sec not in skip_sections}
    for flag, specs in FLAGS.items():
        spec = specs[0]
        if spec.section in skip_sections:
            continue
        g = groups[spec.section]
        kw = dict(dest=_dest(flag), default=argparse.SUPPRESS)
        if len(specs) > 1:
            g.add_argument(flag, metavar=spec.metavar, help=_pair_help(specs).replace("%", "%%"), **kw)
            continue
        text = spec.help_text().replace("%", "%%")
        if spec.kind == "bool":
            g.add_argument(flag, action=argparse.BooleanOptionalAction, help=text, **kw)
        elif spec.const is not None:
            g.add_argument(flag, nargs="?", const=spec.const, metavar=spec.cli_metavar(), help=text, **kw)
        else:
            g.add_argument(flag, metavar=spec.cli_metavar(), help=text, **kw)
    return groups


def add_arguments(p) -> None:
    groups = add_config_arguments(p)
    g = groups["output"]
    g.add_argument("--out", required=True, metavar="DIR", help="output folder")
    g.add_argument("--force", action="store_true", help="overwrite a non-empty output folder")
    g.add_argument("--quiet", action="store_true", help="no progress bar, no summary")


def typed_values(args) -> tuple[dict, dict]:
    """The field values of the flags the user typed, and their labels for messages (field -> flag)."""
    values, labels = {}, {}
    for flag, specs in FLAGS.items():
        dest = _dest(flag)
        if not hasattr(args, dest):
            continue
        text = getattr(args, dest)
        if len(specs) > 1:   # a pair flag: --pi-gains KP,KI
            names = (specs[0].metavar or "X,Y").split(",")
            pair = parse_pair(text, flag, specs[0].metavar or "X,Y")
            for spec, n, v in zip(specs, names, pair):
                values[spec.name], labels[spec.name] = v, f"{flag} {n}"
        else:
            spec = specs[0]
            values[spec.name], labels[spec.name] = spec.parse_text(text, flag), flag
    return values, labels


def config_from_args(args):
    """The resolved :class:`~cpgait.pipeline.config.WalkConfig` of ``--config FILE`` and the typed flags.

    Messages name a value by the flag when it was typed or is a default, by the file, section and key
    when it came from the file."""
    values, labels = typed_values(args)
    base = read_config_file(args.config) if getattr(args, "config", None) else {}
    names = dict(LABELS)
    names.update({k: f"{args.config} [{FIELD_BY_NAME[k].section}] {k}" for k in base})
    names.update(labels)
    return resolve(from_dict({**base, **values}, names), names)


def write_walk_outputs(out, result) -> None:
    """Write ``metrics.json``, ``trace.csv``, ``gait.png``, ``feet.png`` and ``ssm.png`` of a run, in
    that order, each whole or not at all (:func:`~cpgait.cli.common.write_files`)."""
    from ..io import write_csv, write_json
    from ..plots import plot_feet, plot_gait_diagram, plot_ssm
    from ..pipeline.trace import TRACE_DIGITS, trace_columns

    a, names = result.arrays, result.robot.leg_names
    m = result.metrics
    title = f"{m['robot']} {m['gait']} beta={m['beta']:g} ({m['backend']})"
    series = {"SSM (COG)": a["ssm_m"]} if "ssm_com_m" not in a else {"SSM (measured COP)": a["ssm_m"],
                                                                     "SSM (true COM)": a["ssm_com_m"]}
    write_files(out, {
        "metrics.json": lambda p: write_json(p, m),
        "trace.csv": lambda p: write_csv(p, trace_columns(a, names), precision=TRACE_DIGITS),
        "gait.png": lambda p: plot_gait_diagram(p, a["t"], a["stance"], names, "gait diagram: " + title),
        "feet.png": lambda p: plot_feet(p, a["feet_body"], a["feet_world"], a["contact"], a["t"], names, title=title),
        "ssm.png": lambda p: plot_ssm(p, a["t"], series, "static stability margin: " + title, bound=a["ssm_best_m"],
                                      stance=a["stance"], contact=a["contact"], leg_names=names),
    })


def run(args) -> int:
    import dataclasses
    from contextlib import nullcontext
    from pathlib import Path

    from ..pipeline import walk as pipeline_walk
    from ..pipeline.build import build

    cfg = config_from_args(args)   # validated and resolved: what metrics.json records
    out = output_folder(args.out, args.force, worth_keeping=lambda d: (d / "metrics.json").exists())
    # the SSC-32 dry-run stream is kept exactly when the walk's results are
    dry = output_file(cfg.dry_run, True, None, flag="--dry-run",
                      worth_keeping=lambda p: out.kept is not None) if cfg.dry_run else None
    run_cfg = dataclasses.replace(cfg, dry_run=str(dry.work) if dry else None)
    if cfg.video is not None:  # the backend renders while it runs: a bare name goes into the output folder
        video = Path(cfg.video)
        run_cfg = dataclasses.replace(run_cfg, video=str(out.work / video if video.parent == Path(".") else video))
    if cfg.rosbag is not None:  # written when the walk ends: a bare name goes into the output folder too
        from ..ros.bag import check_bag_path, require_rosbags
        require_rosbags()
        bag = Path(cfg.rosbag)
        run_cfg = dataclasses.replace(run_cfg, rosbag=str(out.work / bag if bag.parent == Path(".") else
                                                          check_bag_path(bag)))
    built = build(run_cfg)   # the checks against the robot's geometry (workspace) before anything is written
    with dry or nullcontext():
        # every backend check (calibration, port, timestep, control rate) before --out is created
        backend = pipeline_walk.make_backend(run_cfg, built.robot)
        try:
            with out as work:
                result = pipeline_walk.run_walk(run_cfg, backend=backend, progress=not args.quiet, built=built)
                result.metrics["config"] = cfg.to_dict()   # the video as given: relative to --out, for --config re-runs
                staged = {str(work): str(out.path), **({str(dry.work): str(dry.path)} if dry else {})}
                for k, v in result.metrics.items():   # the video, the dry-run port: named by where they end up
                    if isinstance(v, str):
                        for tmp, final in staged.items():
                            v = v.replace(tmp, final)
                        result.metrics[k] = v
                write_walk_outputs(work, result)
        finally:
            if backend is not None:
                backend.close()   # idempotent; run_walk closed it unless --out could not be made
    m = result.metrics
    if not args.quiet:
        print(f"{m['robot']} {m['gait']} beta={m['beta']:g}: {m['duration_s']:.1f} s, speed {m['speed_mps'] * 1e3:.1f} mm/s, "
              f"SSM mean {m['ssm_mean_mm']:.1f} mm, min {m['ssm_min_mm']:.1f} mm, fell {m['fell']} -> {out.path}")
    if m.get("stop_reason") == "interrupted":
        print(f"cpgait walk: interrupted; the trace so far and its metrics were written to {out.path}", file=sys.stderr)
        return 130
    return 0
