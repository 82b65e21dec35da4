"""Writing results: CSV tables with named columns and JSON metrics (the only file writer of the library)."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Mapping

import numpy as np


def write_csv(path: Path, columns: Mapping[str, np.ndarray], precision: int = 6) -> None:
    """Write equal-length 1-D columns as a CSV with a header row (bools and integers as such).

    Numeric tables (traces: many rows) go through :func:`numpy.savetxt`; a table with a text column
    (a summary: a few rows) through the :mod:`csv` module, numbers in the same ``%.{precision}g`` format.
    """
    names = list(columns)
    arrays = [np.asarray(columns[n]) for n in names]
    lengths = {a.shape[0] for a in arrays}
    if len(lengths) != 1:
        raise ValueError(f"columns of unequal length: {sorted(lengths)}")
    integral = [a.dtype == bool or np.issubdtype(a.dtype, np.integer) for a in arrays]
    if all(np.issubdtype(a.dtype, np.number) or a.dtype == bool for a in arrays):
        data = np.column_stack([a.astype(float) for a in arrays])
        fmt = ["%d" if i else f"%.{precision}g" for i in integral]
        np.savetxt(path, data, delimiter=",", header=",".join(names), comments="", fmt=fmt)
        return
    import csv

    def cell(v):
        if isinstance(v, (bool, np.bool_)):
            return int(v)
        if isinstance(v, (float, np.floating)):
            return f"%.{precision}g" % v
        return v

    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(names)
        for i in range(lengths.pop()):
            w.writerow([cell(a[i]) for a in arrays])


def read_csv(path: Path) -> dict[str, np.ndarray]:
    """Read a CSV written by :func:`write_csv` into columns."""
    with open(path) as f:
        names = f.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return {n: data[:, i] for i, n in enumerate(names)}


def _jsonable(obj):
    if isinstance(obj, Mapping):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        f = float(obj)
        return f if math.isfinite(f) else None
    if isinstance(obj, Path):
        return str(obj)
    return obj


def write_json(path: Path, obj) -> None:
    """Write ``obj`` as indented JSON; numpy scalars and arrays become plain numbers and lists, NaN becomes null."""
    Path(path).write_text(json.dumps(_jsonable(obj), indent=2, sort_keys=False) + "\n")


def read_toml(path, what: str) -> dict:
    """Read and parse a TOML file; a missing, unreadable or malformed file is a one-line
    :class:`~cpgait.errors.CpgaitError` naming ``what`` (e.g. "robot file") and the path."""
    import tomllib

    from .errors import CpgaitError

    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise CpgaitError(f"{what} {str(p)!r} does not exist") from None
    except OSError as exc:
        raise CpgaitError(f"{what} {str(p)!r} cannot be read: {exc.strerror}") from None
    except UnicodeDecodeError as exc:
        raise CpgaitError(f"{p}: the {what} is not a text file (byte {exc.start} is not UTF-8); "
                          f"a TOML file is required") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise CpgaitError(f"{p}: the {what} is not valid TOML: {exc}") from None


def toml_value(v) -> str:
    """A TOML value of a string, bool, int, float or list of them (floats exact: ``repr``)."""
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {v!r} to TOML")


def sections_to_toml(data: dict, header: str = "") -> str:
    """TOML text of ``{section: {key: value}}`` (None values left out), after ``header`` comment lines."""
    lines = [f"# {h}" for h in header.splitlines()] if header else []
    for sec, table in data.items():
        items = [(k, v) for k, v in table.items() if v is not None]
        if items:
            lines += ["", f"[{sec}]"] + [f"{k} = {toml_value(v)}" for k, v in items]
    return "\n".join(lines).lstrip("\n") + "\n"
