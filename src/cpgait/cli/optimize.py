"""``cpgait optimize SPACE.toml --out DIR``: find the best gait for a robot by CMA-ES (:mod:`cpgait.experiments.optimize`),
or the Pareto front of two or more objectives by NSGA-II (:mod:`cpgait.experiments.pareto`).

    cpgait optimize examples/optimize_fast_crawl.toml --out results/fast --budget 200
    cpgait optimize examples/pareto_crawl.toml --out results/front --budget 160
    cpgait optimize space.toml --out results/big --backend ray --address auto

Every evaluation is committed to ``DIR/results.sqlite`` at once and the optimiser's state is saved
after every generation's ask and tell: running the same command again (or with ``--resume``) after
an interruption (Ctrl-C, a kill, a reboot) continues the same search and evaluates nothing twice.
``cpgait results DIR`` reads the store as it reads a sweep's.
"""

from __future__ import annotations

import sys

from ..errors import CpgaitError, WriteError
from .common import add_executor_arguments, add_set_argument

NAME = "optimize"
HELP = ("find the best gait parameters by CMA-ES, or a Pareto front by NSGA-II (local processes or Ray), "
        "into a resumable results store")


def add_arguments(p) -> None:
    p.add_argument("space", metavar="SPACE.toml", help="search file: [base], [space], [objective], [[constraint]], "
                   "optional [[case]] (docs/optimize.md)")
    p.add_argument("--out", required=True, metavar="DIR", help="results folder (re-run the same command to continue)")
    p.add_argument("--budget", type=int, default=200, metavar="N", help="candidates to evaluate (default 200)")
    p.add_argument("--popsize", type=int, default=None, metavar="N",
                   help="candidates per generation (default CMA-ES's 4 + 3 ln d; NSGA-II's 4 d, at least 8)")
    add_executor_arguments(p, "walks")
    p.add_argument("--seed", type=int, default=0, metavar="N", help="seed of the search (default 0)")
    p.add_argument("--resume", action="store_true",
                   help="continue the search in --out (the default when --out holds the same search)")
    add_set_argument(p, "search file")
    p.add_argument("--force", action="store_true", help="discard whatever is in --out and start over")
    p.add_argument("--quiet", action="store_true", help="no progress bar, no summary")


def run(args) -> int:
    from ..errors import check_int, check_seed
    from ..experiments.executors import make_executor
    from ..experiments.optimize import MAX_BUDGET, optimize
    from ..experiments.search_space import check_corners, check_metrics, load_space
    from ..experiments.store import STORE_FILE
    from .common import holds_finished_trials, output_folder, parse_sets

    check_int("budget", args.budget, lo=1, hi=MAX_BUDGET)
    check_seed("seed", args.seed)
    if args.popsize is not None:
        check_int("popsize", args.popsize, lo=2, hi=10_000)
    if args.resume and args.force:
        raise CpgaitError("--resume and --force exclude each other")
    sets = parse_sets(args.set_values)
    if sets:   # over the search file's [base], checked as it is
        from ..io import read_toml
        spec = read_toml(args.space, "search file")
        spec["base"] = {**spec.get("base", {}), **sets}
        space = load_space(spec, args.space)
    else:
        space = load_space(args.space)
    make_executor(args.backend, args.workers, args.address)   # Ray missing, a bad --workers: before anything
    from pathlib import Path
    if args.resume and not (Path(args.out) / STORE_FILE).exists():
        raise CpgaitError(f"--resume: {args.out!r} holds no results store of an earlier cpgait optimize run")
    check_corners(space)
    check_metrics(space)
    out = output_folder(args.out, args.force, in_place=not args.force, worth_keeping=holds_finished_trials,
                        replace_partial=True)
    try:
        with out as work:
            record = optimize(space, work, budget=args.budget, workers=args.workers, backend=args.backend,
                              address=args.address, seed=args.seed, popsize=args.popsize, progress=not args.quiet)
    except (KeyboardInterrupt, WriteError) as exc:
        what = f"error: {exc}" if isinstance(exc, WriteError) else "interrupted"
        where = out.kept if out.kept is not None else None
        kept = (f"the finished evaluations are safe in {where / STORE_FILE}; run the same command again to continue"
                if where is not None else "no evaluation had finished: nothing was kept")
        print(f"cpgait optimize: {what}; {kept}", file=sys.stderr)
        return getattr(exc, "exit_status", 130)
    if not args.quiet and "best_trials" in record:
        front = record["best_trials"]
        ranges = "; ".join(f"{m} {min(p['objectives'][m] for p in front):.4g} .. {max(p['objectives'][m] for p in front):.4g}"
                           for m in record["objectives"]) if front else "no feasible candidate"
        print(f"optimize: {record['evaluations']} evaluations, {record['feasible']} feasible, {len(front)} on the "
              f"Pareto front ({ranges}) -> {out.path}/pareto.csv, pareto.png, pareto/*.toml")
    elif not args.quiet:
        best = record["best"]
        res = "no feasible candidate" if best is None else (
            f"best {record['objective']} = {best['objective']:.4g} at " +
            ", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in best["values"].items()))
        print(f"optimize: {record['evaluations']} evaluations, {record['feasible']} feasible, {res} -> "
              f"{out.path}/best.toml, summary.md")
    return 0
