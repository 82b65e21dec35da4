"""Golden outputs: ``cpgait walk`` reproduces what commit 9d21193 wrote, case by case.

The cases, their CLI arguments and fixtures are in ``tests/golden/cases.toml``; the outputs of the
reference code in ``tests/golden/<case>/`` (``record.py`` there re-creates them, see its docstring;
:func:`run_case` there is how both the recording and this test run a case). For each case the
current code runs ``cpgait.cli.main([*args, "--out", DIR, "--quiet"])`` and:

* ``trace.csv``: every golden column exists, with the same number of rows, and every value is
  within ``ABS_TOL + REL_TOL * |golden|`` (NaN matches NaN). New columns are allowed. Both traces
  are written at full precision (``record.cli_hooks``), not the CLI's six digits.
* ``metrics.json``: every number, bool and string of the golden (nested dicts by dotted path,
  lists element by element) is equal, numbers to the same tolerance, except
  :data:`VOLATILE_METRICS`; a golden null is not compared. New keys are allowed.
* ``metrics.json["config"]``: compared by field NAME after flattening nested dicts, so a config
  with sections (``{"gait": {"beta": 0.75}}``) matches the flat one (``{"beta": 0.75}``); a name
  that appears in several sections matches if any of them does. Golden nulls are skipped (the new
  code may store resolved values where the old one stored null). A golden name missing from the
  new config fails unless :data:`RENAMED_CONFIG_KEYS` maps it (to its new name, or to None for a
  field that is gone).
* the case's ``bytes`` files (the SSC-32 dry-run stream): identical bytes.

MuJoCo cases are marked ``physics`` except the one with ``fast = true`` in the manifest, so the
default suite runs the compiled MuJoCo path once.
"""

from __future__ import annotations

import gzip
import importlib.util
import io
import json
import math
from pathlib import Path

import numpy as np
import pytest

GOLDEN = Path(__file__).resolve().parent / "golden"

_spec = importlib.util.spec_from_file_location("golden_record", GOLDEN / "record.py")
record = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(record)
run_case = record.run_case

ABS_TOL = 1e-9
REL_TOL = 1e-9

#: metrics.json keys not compared: they measure the machine, not the walk, or count how the steps
#: were executed (which the redesign changes by construction).
VOLATILE_METRICS = frozenset({
    "compiled_steps",    # steps run by the compiled kernel instead of the Python step
    "wall_time_s",       # real-time loop (SSC-32): wall-clock duration of the run
    "max_lateness_ms",   # real-time loop: worst start delay of a step past its deadline
    "deadline_misses",   # real-time loop: steps that overran their period
    "video_render_fps",  # MuJoCo video: frames rendered per wall-clock second
})

#: Config fields of the golden that the new config calls differently: old name -> new name, or
#: None for a field that no longer exists. Empty: every old field must still be there.
RENAMED_CONFIG_KEYS: dict[str, str | None] = {}

#: How many differences a failure message lists.
MAX_REPORTED = 12

CASES, _ = record.load_manifest()


def _close(a: float, b: float) -> bool:
    """``a`` (new) equals ``b`` (golden) within the tolerance; NaN equals NaN."""
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return a == b or abs(a - b) <= ABS_TOL + REL_TOL * abs(b)


# ---- trace.csv ----------------------------------------------------------------------------------------

def read_trace(data: bytes) -> tuple[list[str], np.ndarray]:
    """Header and values ``(rows, columns)`` of a trace CSV."""
    text = data.decode()
    header, _, body = text.partition("\n")
    names = header.strip().split(",")
    values = np.loadtxt(io.StringIO(body), delimiter=",", ndmin=2) if body.strip() else np.zeros((0, len(names)))
    return names, values


def compare_trace(golden: bytes, new: bytes) -> list[str]:
    g_names, g = read_trace(golden)
    n_names, n = read_trace(new)
    problems = []
    missing = [c for c in g_names if c not in n_names]
    if missing:
        problems.append(f"trace.csv: {len(missing)} golden columns missing from the new trace: {', '.join(missing)}")
    if g.shape[0] != n.shape[0]:
        problems.append(f"trace.csv: {n.shape[0]} rows, golden {g.shape[0]}")
        return problems
    index = {c: i for i, c in enumerate(n_names)}
    t_col = g[:, g_names.index("t")] if "t" in g_names else None
    for j, col in enumerate(g_names):
        if col not in index:
            continue
        a, b = n[:, index[col]], g[:, j]
        both_nan = np.isnan(a) & np.isnan(b)
        ok = both_nan | (a == b) | (np.abs(a - b) <= ABS_TOL + REL_TOL * np.abs(b))
        if not ok.all():
            bad = np.flatnonzero(~ok)
            i = int(bad[0])
            with np.errstate(invalid="ignore"):
                worst = np.nanmax(np.abs(a - b)[bad]) if np.isfinite(np.abs(a - b)[bad]).any() else float("nan")
            at = f" (t = {t_col[i]:.6g} s)" if t_col is not None else ""
            problems.append(f"trace.csv column {col!r}: first difference at row {i}{at}: golden {float(b[i])!r}, "
                            f"new {float(a[i])!r}; {bad.size} of {a.size} rows differ, max |diff| {worst:.3g}")
    return problems


# ---- metrics.json ---------------------------------------------------------------------------------------

def _compare_value(path: str, g, n, problems: list[str]) -> None:
    """Compare golden ``g`` with new ``n`` at ``path`` (dicts by key, lists by element)."""
    if g is None:
        return
    if isinstance(g, dict):
        if not isinstance(n, dict):
            problems.append(f"metrics.json {path}: golden is a dict, new is {n!r}")
            return
        for k, v in g.items():
            if k in VOLATILE_METRICS:
                continue
            if k not in n:
                if v is not None and v != {} and v != []:
                    problems.append(f"metrics.json {path}.{k}: missing from the new metrics (golden {v!r})")
                continue
            _compare_value(f"{path}.{k}", v, n[k], problems)
    elif isinstance(g, list):
        if not isinstance(n, list) or len(n) != len(g):
            problems.append(f"metrics.json {path}: golden {g!r}, new {n!r}")
            return
        for i, (gv, nv) in enumerate(zip(g, n)):
            _compare_value(f"{path}[{i}]", gv, nv, problems)
    elif isinstance(g, bool):
        if not isinstance(n, bool) or n != g:
            problems.append(f"metrics.json {path}: golden {g!r}, new {n!r}")
    elif isinstance(g, (int, float)):
        if isinstance(n, bool) or not isinstance(n, (int, float)) or not _close(float(n), float(g)):
            problems.append(f"metrics.json {path}: golden {g!r}, new {n!r}")
    elif isinstance(g, str):
        if n != g:
            problems.append(f"metrics.json {path}: golden {g!r}, new {n!r}")


def flatten_config(d: dict) -> dict[str, list]:
    """Leaf name -> every value under that name, at any depth (a list of one for a flat config)."""
    out: dict[str, list] = {}

    def walk(x: dict) -> None:
        for k, v in x.items():
            if isinstance(v, dict):
                walk(v)
            else:
                out.setdefault(k, []).append(v)

    walk(d)
    return out


def compare_config(golden: dict, new: dict) -> list[str]:
    problems = []
    g_flat, n_flat = flatten_config(golden), flatten_config(new)
    for name, values in g_flat.items():
        for g in values:
            if g is None:
                continue
            new_name = RENAMED_CONFIG_KEYS.get(name, name)
            if new_name is None:
                continue
            if new_name not in n_flat:
                problems.append(f"metrics.json config.{name}: missing from the new config (golden {g!r}); "
                                f"if it was renamed or dropped, say so in RENAMED_CONFIG_KEYS")
                continue
            candidates = n_flat[new_name]
            tries = []
            for n in candidates:
                p: list[str] = []
                _compare_value(f"config.{new_name}", g, n, p)
                tries.append(p)
            if all(tries):
                shown = candidates[0] if len(candidates) == 1 else candidates
                problems.append(f"metrics.json config.{name}: golden {g!r}, new {shown!r}")
    return problems


def compare_metrics(golden: dict, new: dict) -> list[str]:
    problems: list[str] = []
    g = {k: v for k, v in golden.items() if k != "config"}
    n = {k: v for k, v in new.items() if k != "config"}
    _compare_value("", g, n, problems)
    problems = [p.replace("metrics.json .", "metrics.json ", 1) for p in problems]
    if "config" in golden:
        if not isinstance(new.get("config"), dict):
            problems.append("metrics.json config: missing from the new metrics")
        else:
            problems += compare_config(golden["config"], new["config"])
    return problems


# ---- byte streams ---------------------------------------------------------------------------------------

def compare_bytes(name: str, golden: bytes, new: bytes) -> list[str]:
    if golden == new:
        return []
    i = next((k for k, (a, b) in enumerate(zip(golden, new)) if a != b), min(len(golden), len(new)))
    line = golden.count(b"\n", 0, i) + 1

    def line_at(data: bytes) -> str:
        lines = data.split(b"\n")
        return lines[line - 1].decode(errors="replace") if line - 1 < len(lines) else "<end of file>"

    return [f"{name}: bytes differ from offset {i} (line {line}; golden {len(golden)} bytes, new {len(new)}): "
            f"golden line {line_at(golden)!r}, new line {line_at(new)!r}"]


# ---- one case -------------------------------------------------------------------------------------------

def compare_case(case: dict, out: Path) -> list[str]:
    """Every difference of the run of ``case`` in ``out`` (its working directory: ``out.parent``)
    from the golden, as readable lines (empty: it reproduces the golden)."""
    gdir = GOLDEN / case["name"]
    problems = []
    new_trace = out / "trace.csv"
    if not new_trace.exists():
        problems.append("trace.csv: not written")
    else:
        problems += compare_trace(gzip.decompress((gdir / "trace.csv.gz").read_bytes()), new_trace.read_bytes())
    new_metrics = out / "metrics.json"
    if not new_metrics.exists():
        problems.append("metrics.json: not written")
    else:
        problems += compare_metrics(json.loads((gdir / "metrics.json").read_text()),
                                    json.loads(new_metrics.read_text()))
    for name in case["bytes"]:
        f = out.parent / name
        if not f.exists():
            problems.append(f"{name}: not written")
        else:
            problems += compare_bytes(name, (gdir / name).read_bytes(), f.read_bytes())
    return problems


def _param(case: dict):
    marks = [pytest.mark.physics] if case["mujoco"] and not case["fast"] else []
    return pytest.param(case, id=case["name"], marks=marks)


@pytest.mark.parametrize("case", [_param(c) for c in CASES])
def test_golden(case, tmp_path):
    if case["mujoco"]:
        pytest.importorskip("mujoco")
    out = run_case(case, tmp_path / "run")
    problems = compare_case(case, out)
    if problems:
        shown = problems[:MAX_REPORTED]
        more = f"\n  ... and {len(problems) - MAX_REPORTED} more" if len(problems) > MAX_REPORTED else ""
        pytest.fail(f"case {case['name']!r} (cpgait {' '.join(case['args'])}) differs from its golden "
                    f"in {len(problems)} places:\n  " + "\n  ".join(shown) + more, pytrace=False)


def test_manifest():
    """Every case has its golden files and fixtures; exactly one MuJoCo case runs in the fast suite."""
    fast = [c["name"] for c in CASES if c["mujoco"] and c["fast"]]
    assert len(fast) == 1, fast
    assert not [c["name"] for c in CASES if c["fast"] and not c["mujoco"]]
    for c in CASES:
        d = GOLDEN / c["name"]
        assert (d / "trace.csv.gz").is_file() and (d / "metrics.json").is_file(), c["name"]
        for f in c["bytes"]:
            assert (d / f).is_file(), (c["name"], f)
        for f in c["fixtures"]:
            assert (record.FIXTURES / f).is_file(), (c["name"], f)
        assert "--out" not in c["args"] and "--quiet" not in c["args"], c["name"]
