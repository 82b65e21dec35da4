"""Tables of a sweep's results (pandas-free): grouping with mean / std / count, flat CSV rows, text layout.

The rows are those of :meth:`cpgait.experiments.store.Store.rows`: ``{"id", "status", "error",
"config" (dict), "metrics" (dict), "wall_s", ...}``. A key is looked up in ``config`` first, then in
``metrics`` (so ``--group-by robot,beta`` groups by the configured values; a metric such as
``stop_reason`` works too).
"""

from __future__ import annotations

import json
import math

from ..errors import CpgaitError

#: The metrics ``cpgait results`` shows unless told otherwise.
DEFAULT_METRICS = ("ssm_mean_mm", "ssm_min_mm", "speed_mps", "fell")


def value_of(row: dict, key: str):
    """``row``'s value of ``key``: the configuration's, else the metric's, else None."""
    if key in row["config"]:
        return row["config"][key]
    return row["metrics"].get(key)


def as_number(v) -> float | None:
    """A finite number (a bool as 0 / 1) as a float; None for anything else (NaN, text, None)."""
    if isinstance(v, bool):
        return float(v)
    if isinstance(v, (int, float)) and math.isfinite(v):
        return float(v)
    return None


def check_keys(rows: list[dict], keys, what: str) -> None:
    """Raise naming a key that no row has (in its config or metrics)."""
    known = sorted({k for r in rows for k in r["config"]} | {k for r in rows for k in r["metrics"]})
    for k in keys:
        if rows and k not in known:
            raise CpgaitError(f"{what} {k!r} is neither a configuration key nor a metric of this store; "
                              f"known: {', '.join(known)}")


def group_table(rows: list[dict], keys, metrics) -> list[dict]:
    """Group ``rows`` by the values of ``keys``; per group the mean, std and count of each metric.

    Returns one dict per group, in order of first appearance: ``{"key": {k: value}, "n": trials,
    "status": {status: count}, "stats": {metric: {"mean", "std", "count"}}}``. Only rows with
    metrics (``ok`` and ``fell``) enter the statistics; booleans count as 0/1 (``fell`` gives the
    fraction that fell); NaN and non-numbers are left out of ``count``. ``std`` is the sample
    standard deviation (ddof 1), None for fewer than two values; ``mean`` None for none.
    """
    keys, metrics = list(keys), list(metrics)
    groups: dict[str, dict] = {}
    for r in rows:
        kv = {k: value_of(r, k) for k in keys}
        g = groups.setdefault(json.dumps(kv, sort_keys=True, default=str),
                              {"key": kv, "n": 0, "status": {}, "values": {m: [] for m in metrics}})
        g["n"] += 1
        g["status"][r["status"]] = g["status"].get(r["status"], 0) + 1
        if r["status"] == "error":
            continue
        for m in metrics:
            x = as_number(r["metrics"].get(m))
            if x is not None:
                g["values"][m].append(x)
    out = []
    for g in groups.values():
        stats = {}
        for m, xs in g.pop("values").items():
            n = len(xs)
            mean = sum(xs) / n if n else None
            std = math.sqrt(sum((x - mean) ** 2 for x in xs) / (n - 1)) if n > 1 else None
            stats[m] = {"mean": mean, "std": std, "count": n}
        out.append({**g, "stats": stats})
    return out


def percent_change(value: float | None, base: float | None) -> float | None:
    """``100 (value - base) / |base|`` [%]; None when either is None or ``base`` is 0."""
    if value is None or base is None or base == 0:
        return None
    return 100.0 * (value - base) / abs(base)


def paired_change(values, baseline, level: float = 0.95) -> dict | None:
    """The relative change [%] of paired samples over their baseline, with a ``level`` t-interval.

    values, baseline: equal-length sequences, pair ``r`` measured under the same conditions (the
    same repeat: seed, start perturbation, terrain). Per pair the change ``100 (v_r / b_r - 1)``;
    returns ``{"mean", "lo", "hi", "std", "n"}`` of those changes (Student's t interval on their
    mean; ``lo`` = ``hi`` = ``mean`` for one pair, where no interval exists), or None without a
    usable pair (a missing value or a zero baseline drops the pair).
    """
    from scipy import stats

    ch = [100.0 * (v / b - 1.0) for v, b in zip(values, baseline)
          if v is not None and b is not None and math.isfinite(v) and math.isfinite(b) and b != 0]
    n = len(ch)
    if n == 0:
        return None
    mean = sum(ch) / n
    if n == 1:
        return {"mean": mean, "lo": mean, "hi": mean, "std": None, "n": 1}
    std = math.sqrt(sum((c - mean) ** 2 for c in ch) / (n - 1))
    half = float(stats.t.ppf(0.5 + level / 2.0, n - 1)) * std / math.sqrt(n)
    return {"mean": mean, "lo": mean - half, "hi": mean + half, "std": std, "n": n}


def change_from_baseline(groups: list[dict], key: str, value: str, metric: str) -> list[float | None]:
    """Per group, the change [%] of ``metric``'s mean from the baseline group: the one with the same
    values of every other key and ``key`` equal to ``value`` (compared as text, as the table shows it).

    groups: :func:`group_table` output grouped by keys that include ``key``. None where the
    baseline or the group has no mean, or the baseline's mean is 0. Raises when ``key`` is not a
    group key or no group has ``key = value``.
    """
    if not groups or key not in groups[0]["key"]:
        known = ", ".join(groups[0]["key"]) if groups else ""
        raise CpgaitError(f"--baseline key {key!r} is not one of the --group-by keys ({known})")

    def matches(v) -> bool:
        return value in (str(v), fmt(v))

    def rest(g) -> str:
        return json.dumps({k: v for k, v in g["key"].items() if k != key}, sort_keys=True, default=str)

    base = {rest(g): g["stats"][metric]["mean"] for g in groups if matches(g["key"][key])}
    if not base:
        seen = ", ".join(dict.fromkeys(fmt(g["key"][key]) for g in groups))
        raise CpgaitError(f"--baseline {key}={value}: no group has {key} = {value!r}; its values: {seen}")
    return [percent_change(g["stats"][metric]["mean"], base.get(rest(g))) for g in groups]


def varying_keys(rows: list[dict]) -> list[str]:
    """The configuration keys whose values differ between rows (in config order)."""
    if not rows:
        return []
    keys = list(rows[0]["config"])
    seen = {k: {json.dumps(r["config"].get(k), sort_keys=True) for r in rows} for k in keys}
    return [k for k in keys if len(seen[k]) > 1]


def _flatten(prefix: str, v, out: dict) -> None:
    if isinstance(v, dict):
        for k, x in v.items():
            _flatten(f"{prefix}.{k}", x, out)
    elif isinstance(v, (list, tuple)):
        for i, x in enumerate(v):
            _flatten(f"{prefix}_{i}", x, out)
    else:
        out[prefix] = v


def flat_row(row: dict) -> dict:
    """One CSV row: ``id``, ``status``, ``error``, ``wall_s``, every configuration key, every metric.

    Pairs become ``key_0``, ``key_1`` (``df_mm_0``, ``df_mm_1``), nested tables ``key.sub``; a metric
    whose name is also a configuration key (``beta``: the resolved one) is written ``metric_<name>``.
    """
    out = {"id": row["id"], "status": row["status"], "error": row["error"], "wall_s": row["wall_s"]}
    cfg: dict = {}
    for k, v in row["config"].items():
        _flatten(k, v, cfg)
    out.update(cfg)
    for k, v in row["metrics"].items():
        name = f"metric_{k}" if k in row["config"] or k in out else k
        _flatten(name, v, out)
    return out


def fmt(v, digits: int = 4) -> str:
    """A cell: floats with ``digits`` significant digits, None as ``-``."""
    if v is None:
        return "-"
    if isinstance(v, bool):
        return str(v)
    if isinstance(v, float):
        return f"{v:.{digits}g}" if math.isfinite(v) else str(v)
    if isinstance(v, (list, tuple)):
        return ",".join(fmt(x, digits) for x in v)
    return str(v)


def text_table(header: list[str], rows: list[list[str]]) -> str:
    """Columns padded to width, a rule under the header; numbers right-aligned."""
    widths = [max(len(h), *(len(r[i]) for r in rows)) if rows else len(h) for i, h in enumerate(header)]

    def numeric(s: str) -> bool:
        try:
            float(s.split(" ")[0])
            return True
        except ValueError:
            return False

    def line(cells):
        return "  ".join(c.rjust(w) if numeric(c) else c.ljust(w) for c, w in zip(cells, widths)).rstrip()

    return "\n".join([line(header), "  ".join("-" * w for w in widths)] + [line(r) for r in rows])
