"""``cpgait reproduce NAME --out DIR``: rerun one of the chapter's figures or tables.

    cpgait reproduce table1 --out results/table1
    cpgait reproduce fig5 --out results/fig5 --quick

Each reproduction writes a CSV, a PNG and ``summary.md`` (our result beside the chapter's
statement) plus ``summary.json`` into DIR. ``--quick`` runs it at reduced size (fewer epochs,
iterations, seconds), for tests and a first look. New reproductions register in :data:`REGISTRY`:
a name and the module path of a module exposing ``run(out_dir: Path, quick: bool, **kw) -> dict``.
"""

from __future__ import annotations

import importlib
import time

from ..errors import CpgaitError, check_choice, check_int, check_positive

NAME = "reproduce"
HELP = "reproduce one of the chapter's figures or tables (CSV, PNG and a markdown summary in DIR)"

#: Internal names -> the flags that set them (the table2 trials are walks: ``duration_s`` is ``--duration``).
LABELS = {"duration_s": "--duration"}

#: name -> module path; each module exposes ``run(out_dir: Path, quick: bool, **kw) -> dict``.
REGISTRY: dict[str, str] = {
    "fig5": "cpgait.experiments.fig5",
    "fig6": "cpgait.experiments.fig6",
    "table1": "cpgait.experiments.table1",
    "fig8": "cpgait.experiments.table1",
    "fig9": "cpgait.experiments.fig9",
    "fig10": "cpgait.experiments.fig10",
    "table2": "cpgait.experiments.table2",
    "gaits": "cpgait.experiments.gait_atlas",
}


def experiment(name: str):
    """The reproduction module registered as ``name`` (raises :class:`CpgaitError` for an unknown name)."""
    check_choice("reproduction", name, REGISTRY)
    return importlib.import_module(REGISTRY[name])


def add_arguments(parser) -> None:
    parser.add_argument("name", metavar="NAME", help="what to reproduce: " + ", ".join(REGISTRY)
                        + " (fig8 is written by table1)")
    parser.add_argument("--out", required=True, metavar="DIR", help="output folder")
    parser.add_argument("--force", action="store_true", help="overwrite a non-empty --out folder")
    parser.add_argument("--quick", action="store_true", help="reduced size (fewer epochs / iterations / seconds)")
    g = parser.add_argument_group("table2 and gaits (sweeps of MuJoCo trials)")
    g.add_argument("--repeats", type=int, default=None, help="trials per cell, default 5 (2 with --quick)")
    g.add_argument("--duration", type=float, default=None, metavar="S", help="seconds per trial, default 30 (8 quick)")
    g.add_argument("--workers", type=int, default=None, help="parallel trials, default: the number of cores")
    g.add_argument("--backend", default="local", choices=("local", "ray"), help="local process pool or Ray")
    g.add_argument("--address", default=None, help="Ray cluster address (default: a local Ray instance)")
    g.add_argument("--resume", action="store_true",
                   help="continue an interrupted table2 or gaits run in the same --out folder (finished trials "
                        "are kept)")
    g.add_argument("--rosbag", action="store_true",
                   help="each trial also writes its ROS 2 bag, DIR/rosbags/<trial id>/rosbag (pip install 'cpgait[ros]')")
    g.add_argument("--robots", default=None, metavar="A,B.toml",
                   help="gaits: the robots (names or robot files), default quadruped,hexapod")


def run(args) -> int:
    from .common import holds_finished_trials, output_folder

    module = experiment(args.name)
    sweep_flags = {k: getattr(args, k) for k in ("repeats", "duration", "workers", "address")
                   if getattr(args, k) is not None}
    if args.robots is not None:
        if args.name != "gaits":
            raise CpgaitError("--robots is only for reproduce gaits")
        sweep_flags["robots"] = [r.strip() for r in args.robots.split(",") if r.strip()]
    if args.backend != "local":
        sweep_flags["backend"] = args.backend
    if args.rosbag:
        from ..ros.bag import require_rosbags
        require_rosbags("--rosbag")
        sweep_flags["rosbag"] = True
    for flag in ("repeats", "workers"):
        if flag in sweep_flags:
            check_int(flag, sweep_flags[flag], lo=1)
    if "duration" in sweep_flags:
        check_positive("duration", sweep_flags["duration"], unit="s")
    sweep = getattr(module, "SWEEP", False)
    if not sweep and (sweep_flags or args.resume):
        raise CpgaitError(f"--{next(iter(sweep_flags), 'resume')} is only for reproduce table2 and gaits")
    if sweep:   # every trial validated (sizes included) before the folder is made
        from ..experiments.sweep import trials_from_configs
        trials_from_configs(module.trial_configs(args.quick, **sweep_flags))
    if args.resume:
        from pathlib import Path
        if not (Path(args.out) / "results.sqlite").exists():
            raise CpgaitError(f"--resume: {args.out!r} holds no results.sqlite of an earlier {args.name} run")
    # a reproduction's sweep store keeps its finished trials on an interrupt or a fault (--resume goes on)
    out = output_folder(args.out, args.force, in_place=args.resume, worth_keeping=holds_finished_trials,
                        replace_partial=True)
    if hasattr(module, "check_available"):
        module.check_available()          # e.g. a backend that is not installed: fail before writing
    if sweep:
        from ..experiments.executors import make_executor
        make_executor(args.backend, args.workers, args.address)   # Ray installed, --address with ray only
    start = time.perf_counter()
    with out as work:
        rec = module.run(work, args.quick, **sweep_flags)
        if not isinstance(rec, dict):
            raise CpgaitError(f"reproduction {args.name!r} returned {type(rec).__name__}, not a summary dict")
    print(f"reproduce {args.name}{' (quick)' if args.quick else ''}: {rec.get('verdict', '')} "
          f"[{time.perf_counter() - start:.1f} s] -> {out.path / 'summary.md'}")
    return 0
