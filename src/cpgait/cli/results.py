"""``cpgait results DIR``: print the table of a sweep's results store.

    cpgait results results/small                                  # one line per trial
    cpgait results results/small --group-by robot,beta            # mean ± std (n) per group
    cpgait results results/small --csv > small.csv                # one CSV row per trial, for scripts
    cpgait results results/t2 --group-by beta,pcrg --baseline pcrg=none   # and each group's change from none
    cpgait results results/fast_crawl --sort speed_mps --desc --top 10    # the ten fastest trials
    cpgait results results/fast_crawl --columns frequency_hz,beta,speed_mps,objective
    cpgait results results/fast_crawl --best > best.toml                 # a --config file of the best trial
    cpgait results results/front --pareto                                # a Pareto search's front
    cpgait results results/front --pareto --sort speed_mps --desc --best > fastest.toml   # one front point

The text table shows the configuration keys that vary between trials and the chosen metrics
(default ``ssm_mean_mm, ssm_min_mm, speed_mps, fell``), or the ``--columns`` given (configuration
keys and metrics). The results of ``cpgait optimize`` add each trial's ``objective`` and whether it
is ``feasible`` (its constraints met), sorted best first. ``--sort KEY`` orders the rows (ascending,
``--desc`` for descending; trials without the value last), ``--top N`` keeps the first N, and
``--best`` prints the best trial (the optimisation's best feasible one, or the first by ``--sort``)
as a TOML configuration for ``cpgait walk --config``. A Pareto search (lists of objectives) adds
``feasible`` and ``pareto`` (no other feasible trial dominates it) and sorts the front first;
``--pareto`` keeps only the front, and ``--best`` then needs ``--sort`` (which front point). Numbers are printed at 4 significant digits,
and a value below what the column's largest shows at that precision (or below 1e-9) as 0. ``--csv`` writes every
configuration key and every metric (see :func:`cpgait.experiments.tables.flat_row` for the column
names).
"""

from __future__ import annotations

import csv
import sys

from ..errors import CpgaitError

NAME = "results"
HELP = "print the results of a sweep (a table, grouped on request, or CSV)"


def add_arguments(p) -> None:
    from ..experiments.tables import DEFAULT_METRICS

    p.add_argument("dir", metavar="DIR", help="a sweep's --out folder (or its results.sqlite)")
    p.add_argument("--group-by", default=None, metavar="KEYS",
                   help="comma-separated keys (e.g. robot,beta): mean ± std and count per group")
    p.add_argument("--metrics", default=",".join(DEFAULT_METRICS), metavar="M1,M2",
                   help=f"metrics to show, default {','.join(DEFAULT_METRICS)}")
    p.add_argument("--baseline", default=None, metavar="KEY=VALUE",
                   help="with --group-by: add the change [%%] of the first metric from the group with KEY=VALUE "
                        "and the same other keys (e.g. pcrg=none)")
    p.add_argument("--columns", default=None, metavar="K1,K2",
                   help="the columns of the per-trial table: configuration keys and metrics (and objective, "
                        "feasible for an optimisation); default the keys that vary and --metrics")
    p.add_argument("--sort", default=None, metavar="KEY",
                   help="order the trials by KEY (a configuration key or a metric); default: an optimisation's "
                        "objective, best first; else the trial order")
    order = p.add_mutually_exclusive_group()
    order.add_argument("--desc", action="store_true", help="with --sort: largest first")
    order.add_argument("--asc", action="store_true", help="with --sort: smallest first (the default)")
    p.add_argument("--top", type=int, default=None, metavar="N", help="only the first N trials (after --sort)")
    p.add_argument("--best", action="store_true",
                   help="print the best trial's configuration as TOML (for cpgait walk --config): an optimisation's "
                        "best feasible trial, or the first by --sort")
    p.add_argument("--pareto", action="store_true",
                   help="a Pareto search's front only: the trials no other feasible trial dominates")
    p.add_argument("--csv", action="store_true", help="one CSV row per trial (all configuration and metrics) on stdout")


def _split(flag: str, text: str | None) -> list[str]:
    if text is None:
        return []
    items = [s.strip() for s in text.split(",")]
    if not all(items):
        raise CpgaitError(f"{flag} = {text!r} has an empty name; give comma-separated names")
    return items


def run(args) -> int:
    from ..experiments.store import Store
    from ..experiments.tables import (change_from_baseline, check_keys, flat_row, fmt, group_table, text_table,
                                      value_of, varying_keys)

    keys = _split("--group-by", args.group_by)
    metrics = _split("--metrics", args.metrics)
    baseline = None
    if args.baseline is not None:
        key, sep, value = args.baseline.partition("=")
        if not sep or not key.strip() or not value.strip():
            raise CpgaitError(f"--baseline = {args.baseline!r} must be KEY=VALUE, e.g. pcrg=none")
        if not keys:
            raise CpgaitError("--baseline needs --group-by (the groups to compare), e.g. --group-by beta,pcrg")
        baseline = (key.strip(), value.strip())
    with Store.read(args.dir) as store:
        rows = store.rows()
        total, counts, meta = store.n_trials(), store.status_counts(), store.meta()
        definition = store.definition()
    space = _optimisation_space(definition)
    if space is not None:
        _add_objective(rows, space)
    multi = space is not None and space.multi
    if args.pareto and not multi:
        raise CpgaitError(f"--pareto: {args.dir} is not a Pareto search (its [objective] has no lists of metrics, "
                          f"e.g. maximize = [\"speed_mps\"], minimize = [\"cost_of_transport\"])")
    if args.top is not None and args.top < 1:
        raise CpgaitError(f"--top {args.top}: out of range; must be an integer >= 1")
    if (args.desc or args.asc) and args.sort is None:
        raise CpgaitError(f"--{'desc' if args.desc else 'asc'} orders by --sort KEY; give --sort too, e.g. --sort speed_mps")
    if args.sort is not None:
        check_keys(rows, [args.sort], "--sort key")
        rows = _sorted(rows, args.sort, descending=args.desc)
    elif multi:   # the front first, then the other feasible trials, each by the first objective in its sense
        (m, sense), = space.objectives[:1]
        rows = _sorted(rows, m, descending=sense > 0,
                       first=lambda r: (not r["metrics"].get("pareto"), not r["metrics"].get("feasible")))
    elif space is not None:   # best first: feasible trials by the objective in its sense, then the rest
        rows = _sorted(rows, "objective", descending=space.sense > 0, first=lambda r: not r["metrics"].get("feasible"))
    if args.pareto:
        rows = [r for r in rows if r["metrics"].get("pareto")]
    if args.best:
        return _print_best(rows, args, space)
    if args.top is not None:
        rows = rows[:args.top]
    if args.csv:
        flat = [flat_row(r) for r in rows]
        names = list(dict.fromkeys(k for f in flat for k in f))
        w = csv.DictWriter(sys.stdout, fieldnames=names, lineterminator="\n")
        try:
            w.writeheader()
            w.writerows({k: ("" if v is None else v) for k, v in f.items()} for f in flat)
            sys.stdout.flush()
        except BrokenPipeError:   # `| head`: the reader has what it wanted
            import os
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    check_keys(rows, keys, "--group-by key")
    check_keys(rows, metrics, "--metrics name")
    status = ", ".join(f"{k} {v}" for k, v in sorted(counts.items())) or "none yet"
    what = "optimisation" if space is not None else "sweep"
    shown = f"; showing {len(rows)}" if args.top is not None else ""
    print(f"{args.dir}: {sum(counts.values())} of {total} trials done ({status}); {what} {meta.get('sweep_id')}{shown}")
    if not rows:
        return 0
    if keys:
        groups = group_table(rows, keys, metrics)
        header = keys + ["n", "ok/fell/error"] + metrics
        changes = None
        if baseline is not None:
            changes = change_from_baseline(groups, baseline[0], baseline[1], metrics[0])
            header.append(f"{metrics[0]} vs {baseline[0]}={baseline[1]}")
        body = []
        for i, g in enumerate(groups):
            s = g["status"]
            cells = [fmt(g["key"][k]) for k in keys] + [str(g["n"]),
                                                         f"{s.get('ok', 0)}/{s.get('fell', 0)}/{s.get('error', 0)}"]
            for m in metrics:
                st = g["stats"][m]
                cells.append("-" if st["mean"] is None else
                             fmt(st["mean"]) + (f" ± {fmt(st['std'], 2)}" if st["std"] is not None else ""))
            if changes is not None:
                cells.append("-" if changes[i] is None else f"{changes[i]:+.1f} %")
            body.append(cells)
        print(text_table(header, body))
        return 0
    if args.columns is not None:
        columns = _split("--columns", args.columns)
        check_keys(rows, columns, "--columns name")
    else:
        scored = (space.goal_names + ["feasible", "pareto"] if multi else ["objective", "feasible"]) if space else []
        columns = varying_keys(rows) + scored + [m for m in metrics if m not in scored]
    any_error = any(r["error"] for r in rows)
    header = ["id", "status"] + columns + (["error"] if any_error else [])
    values = [[value_of(r, k) for k in columns] for r in rows]
    scale = [max((abs(v) for v in col if _finite(v)), default=0.0) for col in zip(*values)] if values else []
    body = []
    for r, vals in zip(rows, values):
        cells = [r["id"], r["status"]] + [fmt(_shown(v, top)) for v, top in zip(vals, scale)]
        if any_error:
            e = r["error"] or ""
            cells.append(e if len(e) <= 80 else e[:77] + "...")
        body.append(cells)
    print(text_table(header, body))
    return 0


#: Significant digits of the table's numbers (:func:`cpgait.experiments.tables.fmt`).
DIGITS = 4


def _finite(v) -> bool:
    """A finite float (not a bool or an int: those print as they are)."""
    from ..experiments.tables import as_number
    return isinstance(v, float) and as_number(v) is not None


#: Magnitudes below this print as 0 whatever the column: rounding noise of a quantity that is 0
#: (a straight walk's heading drift of -8e-14 rad); every metric's unit makes 1e-9 of it nothing.
NOISE = 1e-9


def _shown(v, column_max: float):
    """``v``, or 0.0 where it is below what the column's largest value shows at :data:`DIGITS`, or
    below :data:`NOISE`."""
    if _finite(v) and v != 0.0 and abs(v) < max(NOISE, 0.5 * column_max * 10.0 ** (1 - DIGITS)):
        return 0.0
    return v


def _optimisation_space(definition: dict):
    """The search space of an optimisation's store (its definition's ``optimize``), else None."""
    if not isinstance(definition, dict) or "optimize" not in definition:
        return None
    from ..experiments.search_space import load_space
    return load_space(definition["optimize"], "the optimisation's search file")


def _add_objective(rows: list[dict], space) -> None:
    """Each finished trial's ``objective`` and ``feasible`` (its constraints met), as metrics; for a
    Pareto search ``feasible`` and ``pareto`` (no other feasible trial dominates it: each walk on its
    own, where ``pareto.csv`` aggregates a candidate's ``[[case]]`` walks)."""
    from ..experiments.search_score import evaluate
    scored = []
    for r in rows:
        if r["status"] in ("ok", "fell") and r["metrics"]:
            ev = evaluate(space, [r["metrics"]])
            if space.multi:
                r["metrics"]["feasible"], r["metrics"]["pareto"] = bool(ev["feasible"]), False
                if ev["feasible"]:
                    scored.append((r, ev["objectives"]))
            else:
                r["metrics"]["objective"], r["metrics"]["feasible"] = ev["objective"], bool(ev["feasible"])
    if scored:
        from ..experiments.pareto import minimised, non_dominated
        for i in non_dominated([minimised(space, o) for _r, o in scored]):
            scored[i][0]["metrics"]["pareto"] = True


def _sorted(rows: list[dict], key: str, descending: bool, first=None) -> list[dict]:
    """``rows`` by ``key`` (numbers by value, others by text), rows without a value last; ``first``:
    a row -> bool that puts the rows it is False for first (stable)."""
    from ..experiments.tables import as_number, value_of

    def order(r):
        v = value_of(r, key)
        num = as_number(v)
        if num is not None:
            return (first(r) if first else False, False, 0, -num if descending else num, "")
        return (first(r) if first else False, not isinstance(v, str), 1, 0.0, str(v))
    return sorted(rows, key=order)


def _print_best(rows: list[dict], args, space) -> int:
    from ..experiments.tables import fmt, value_of
    from ..io import sections_to_toml
    from ..pipeline.config import from_dict

    if space is None and args.sort is None:
        raise CpgaitError("--best needs --sort KEY for a sweep (what 'best' means), e.g. --sort speed_mps --desc; "
                          "an optimisation's best is its objective's")
    if space is not None and space.multi and args.sort is None:
        raise CpgaitError(f"--best: {args.dir} is a Pareto search, with no single best: give --sort METRIC to pick a "
                          f"point, e.g. --pareto --sort {space.objectives[0][0]} --desc --best "
                          f"(or run one of {args.dir}/pareto/*.toml)")
    done = [r for r in rows if r["status"] in ("ok", "fell")]
    if space is not None:
        done = [r for r in done if r["metrics"].get("feasible")]
    if not done:
        raise CpgaitError(f"{args.dir}: no {'feasible ' if space is not None else ''}finished trial to print")
    best = done[0]
    cfg = from_dict(dict(best["config"]))
    by = "objective" if args.sort is None else args.sort
    print(sections_to_toml(cfg.to_dict(), header=f"the best trial of {args.dir} by {by} "
                                                  f"({fmt(value_of(best, by))}): trial {best['id']}\n"))
    return 0
