"""``cpgait results DIR``: print the table of a sweep's results store.

    cpgait results results/small                                  # one line per trial
    cpgait results results/small --group-by robot,beta            # mean ± std (n) per group
    cpgait results results/small --csv > small.csv                # one CSV row per trial, for scripts
    cpgait results results/t2 --group-by beta,pcrg --baseline pcrg=none   # and each group's change from none

The text table shows the configuration keys that vary between trials and the chosen metrics
(default ``ssm_mean_mm, ssm_min_mm, speed_mps, fell``). ``--csv`` writes every configuration key and
every metric (see :func:`cpgait.experiments.tables.flat_row` for the column names).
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
                                      varying_keys)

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
    print(f"{args.dir}: {len(rows)} of {total} trials done ({status}); sweep {meta.get('sweep_id')}")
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
    vary = varying_keys(rows)
    any_error = any(r["error"] for r in rows)
    header = ["id", "status"] + vary + metrics + (["error"] if any_error else [])
    body = []
    for r in rows:
        cells = [r["id"], r["status"]] + [fmt(r["config"].get(k)) for k in vary]
        cells += [fmt(r["metrics"].get(m)) for m in metrics]
        if any_error:
            e = r["error"] or ""
            cells.append(e if len(e) <= 80 else e[:77] + "...")
        body.append(cells)
    print(text_table(header, body))
    return 0
