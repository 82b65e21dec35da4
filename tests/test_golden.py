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

**Another physics engine.** ``tests/golden/versions.json`` holds the MuJoCo version each case was
recorded with. Where the installed MuJoCo is that version, a MuJoCo case compares as above, to
1e-9. Where it is another one, a new engine release may move contacts by a hair (MuJoCo 4.2's
height-field collision flips a few contacts on the uneven ground), so the case compares at the
physical tolerances of :data:`ENGINE_TRACE_TOLERANCES` and :data:`ENGINE_METRIC_TOLERANCES`
instead, and the test says so (docs/testing.md explains each tolerance and the measurements behind
it). What the engine does not touch stays exact: the planned columns (the oscillators, the
companding and the reference forces do not read the plant), the row count (a fall at another step
is another walk), the configuration, booleans and strings (``fell``, ``stop_reason``).
"""

from __future__ import annotations

import gzip
import importlib.util
import io
import json
import math
from pathlib import Path
from typing import NamedTuple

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

#: ``case -> {"mujoco": version}``: the engine each MuJoCo case was recorded with (record.py writes it).
RECORDED_VERSIONS: dict = record.load_versions()


class Tolerance(NamedTuple):
    """A bound on the difference new - golden of one kind of trace column, on another engine version.

    ``max_abs``: on every row; ``rms``: the root mean square over the rows; ``mean``: the mean (a
    systematic shift); ``fraction``: of the rows that may differ (flags). ``scale``: ``"weight"``
    for bounds in units of the robot's weight (forces), else 1. None: not bounded that way."""

    max_abs: float | None = None
    rms: float | None = None
    mean: float | None = None
    fraction: float | None = None
    scale: str | None = None


#: [rad] One SSC-32 pulse step (1 us of 500-2500 us over 180 deg): the smallest change a servo is commanded.
ANGLE_TOL_RAD = 1.6e-3

#: Column kind -> its tolerance on another MuJoCo version (docs/testing.md gives the reasons); None:
#: compared exactly, as on the recorded version.
ENGINE_TRACE_TOLERANCES: dict[str, Tolerance | None] = {
    "planned": None,                                  # the engine cannot change the plan
    "angle": Tolerance(max_abs=ANGLE_TOL_RAD),
    "position": Tolerance(max_abs=1.5e-3),            # m: under the 2 mm gap the robot starts above the ground
    "height": Tolerance(max_abs=1.5e-3, mean=2.5e-5),  # body z: as a position, and its mean over the run (the legs'
                                                       # sag under load) within 2 % of the built-ins' static sag
    "force": Tolerance(max_abs=0.10, rms=0.02, scale="weight"),  # foot forces: per row a tenth of the weight, 2 % rms
    "acceleration": Tolerance(rms=1.5),               # m/s^2: impacts differ per row; 0.15 g rms over the run
    "flag": Tolerance(fraction=0.05),                 # contact / clamp: 1 row in 20 (a force within the engine's
                                                      # difference of the 0.5 N threshold flips)
    "support": Tolerance(rms=2.0e-3),                 # m: COP and margins, on the rows with the same contact set
}

#: Metric kind -> ``(rel, abs)``: on another MuJoCo version a number may differ by ``rel * |golden| +
#: abs``; ``None``: not compared (an extreme of a contact-dependent margin moves with one flipped contact).
ENGINE_METRIC_TOLERANCES: dict[str, tuple[float, float] | None] = {
    "fraction": (0.0, 0.05),       # shares of the steps: as the flags
    "margin_extreme": None,        # ssm_min_mm, ssm_com_min_mm: one row's support polygon
    "mm": (0.0, 5.0),              # means in mm (margins, heights): 5 mm
    "angle": (0.0, ANGLE_TOL_RAD), # *_rad: as the angles of the trace
    "acceleration": (0.10, 0.0),   # acc_rms_*: 10 %
    "default": (0.02, 1e-6),       # energy, speed, distance, cost of transport, ...: 2 %
}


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


#: Leading name of a trace column -> its kind in :data:`ENGINE_TRACE_TOLERANCES`.
COLUMN_KINDS = {
    "t": "planned", "phase": "planned", "cphase": "planned", "stance": "planned", "ref_force": "planned",
    "q": "angle", "body_roll": "angle", "body_pitch": "angle", "body_yaw": "angle",
    "body_z": "height",
    "foot": "position", "cog": "position", "df": "position", "pcrg": "position", "body_x": "position",
    "body_y": "position", "foot_dz": "position",
    "force": "force", "acc": "acceleration", "contact": "flag", "clamped": "flag",
    "cop": "support", "ssm": "support",
}


def column_kind(name: str) -> str:
    """The kind of trace column ``name`` (:data:`COLUMN_KINDS`, longest leading name first)."""
    for lead in sorted(COLUMN_KINDS, key=len, reverse=True):
        if name == lead or name.startswith(lead + "_"):
            return COLUMN_KINDS[lead]
    raise KeyError(f"trace column {name!r} has no kind in COLUMN_KINDS: say how another engine may move it")


def _exact_problems(col: str, a: np.ndarray, b: np.ndarray, t_col) -> list[str]:
    both_nan = np.isnan(a) & np.isnan(b)
    ok = both_nan | (a == b) | (np.abs(a - b) <= ABS_TOL + REL_TOL * np.abs(b))
    if ok.all():
        return []
    bad = np.flatnonzero(~ok)
    i = int(bad[0])
    with np.errstate(invalid="ignore"):
        worst = np.nanmax(np.abs(a - b)[bad]) if np.isfinite(np.abs(a - b)[bad]).any() else float("nan")
    at = f" (t = {t_col[i]:.6g} s)" if t_col is not None else ""
    return [f"trace.csv column {col!r}: first difference at row {i}{at}: golden {float(b[i])!r}, "
            f"new {float(a[i])!r}; {bad.size} of {a.size} rows differ, max |diff| {worst:.3g}"]


def _engine_problems(col: str, a: np.ndarray, b: np.ndarray, rows: np.ndarray, weight_n: float) -> list[str]:
    """Where column ``col`` (new ``a``, golden ``b``) leaves its kind's :class:`Tolerance` (on ``rows``;
    a kind that has one)."""
    kind = column_kind(col)
    tol = ENGINE_TRACE_TOLERANCES[kind]
    a, b = a[rows], b[rows]
    if (np.isnan(a) != np.isnan(b)).any():
        return [f"trace.csv column {col!r}: NaN in one trace where the other has a number"]
    keep = ~np.isnan(a)
    d = (a - b)[keep]
    if d.size == 0:
        return []
    scale, unit = (weight_n, " x weight") if tol.scale == "weight" else (1.0, "")
    d = d / scale
    found = []
    checks = [("max |diff|", tol.max_abs, float(np.abs(d).max())),
              ("rms diff", tol.rms, float(np.sqrt(np.mean(d * d)))),
              ("mean diff", tol.mean, float(abs(d.mean()))),
              ("rows differing", tol.fraction, float(np.mean(np.abs(d) > 0.5)))]
    for what, limit, value in checks:
        if limit is not None and value > limit:
            found.append(f"trace.csv column {col!r} ({kind}): {what} {value:.3g}{unit} > {limit:.3g}{unit} "
                         f"allowed on another engine version")
    return found


def compare_trace(golden: bytes, new: bytes, engine: bool = False, weight_n: float = 1.0) -> list[str]:
    """Every difference of trace ``new`` from ``golden`` (CSV bytes): to 1e-9, or with ``engine``
    (recorded with another MuJoCo version) at :data:`ENGINE_TRACE_TOLERANCES`, forces in units
    of the robot's weight ``weight_n`` [N]."""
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
    all_rows = np.ones(g.shape[0], dtype=bool)
    same_contacts = all_rows.copy()   # rows where every foot's measured contact agrees
    for j, col in enumerate(g_names):
        if col.startswith("contact_") and col in index:
            same_contacts &= (g[:, j] > 0.5) == (n[:, index[col]] > 0.5)
    for j, col in enumerate(g_names):
        if col not in index:
            continue
        a, b = n[:, index[col]], g[:, j]
        kind = column_kind(col) if engine else None
        if kind is not None and ENGINE_TRACE_TOLERANCES[kind] is not None:
            problems += _engine_problems(col, a, b, same_contacts if kind == "support" else all_rows, weight_n)
        else:
            problems += _exact_problems(col, a, b, t_col)
    return problems


# ---- metrics.json ---------------------------------------------------------------------------------------

def metric_kind(path: str) -> str:
    """The kind of metric ``path`` in :data:`ENGINE_METRIC_TOLERANCES` (by its last name's unit)."""
    name = path.rsplit(".", 1)[-1].split("[", 1)[0]
    if name in ("ssm_min_mm", "ssm_com_min_mm"):
        return "margin_extreme"
    if name.startswith("acc_rms"):
        return "acceleration"
    for suffix, kind in (("_fraction", "fraction"), ("_mm", "mm"), ("_rad", "angle")):
        if name.endswith(suffix):
            return kind
    return "default"


def _engine_close(path: str, a: float, b: float) -> bool:
    tol = ENGINE_METRIC_TOLERANCES[metric_kind(path)]
    if tol is None or _close(a, b):
        return True
    return not (math.isnan(a) or math.isnan(b)) and abs(a - b) <= tol[0] * abs(b) + tol[1]


def _compare_value(path: str, g, n, problems: list[str], engine: bool = False) -> None:
    """Compare golden ``g`` with new ``n`` at ``path`` (dicts by key, lists by element); numbers to
    1e-9, or with ``engine`` (another MuJoCo version) at :data:`ENGINE_METRIC_TOLERANCES`."""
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
            _compare_value(f"{path}.{k}", v, n[k], problems, engine)
    elif isinstance(g, list):
        if not isinstance(n, list) or len(n) != len(g):
            problems.append(f"metrics.json {path}: golden {g!r}, new {n!r}")
            return
        for i, (gv, nv) in enumerate(zip(g, n)):
            _compare_value(f"{path}[{i}]", gv, nv, problems, engine)
    elif isinstance(g, bool):
        if not isinstance(n, bool) or n != g:
            problems.append(f"metrics.json {path}: golden {g!r}, new {n!r}")
    elif isinstance(g, (int, float)):
        if isinstance(n, bool) or not isinstance(n, (int, float)):
            problems.append(f"metrics.json {path}: golden {g!r}, new {n!r}")
        elif not (_engine_close(path, float(n), float(g)) if engine else _close(float(n), float(g))):
            problems.append(f"metrics.json {path}: golden {g!r}, new {n!r}"
                            + (f" (beyond the {metric_kind(path)} tolerance of another engine version)" if engine else ""))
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


def compare_metrics(golden: dict, new: dict, engine: bool = False) -> list[str]:
    problems: list[str] = []
    g = {k: v for k, v in golden.items() if k != "config"}
    n = {k: v for k, v in new.items() if k != "config"}
    _compare_value("", g, n, problems, engine)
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

def engine_versions(case: dict) -> tuple[str, str] | None:
    """``(recorded, installed)`` MuJoCo versions of a MuJoCo ``case`` when they differ, else None."""
    if not case["mujoco"]:
        return None
    import mujoco
    recorded = RECORDED_VERSIONS.get(case["name"], {}).get("mujoco")
    if recorded is None:
        raise KeyError(f"tests/golden/versions.json has no MuJoCo version for case {case['name']!r}: record it")
    return None if recorded == mujoco.__version__ else (recorded, mujoco.__version__)


def compare_case(case: dict, out: Path, engine: bool | None = None) -> list[str]:
    """Every difference of the run of ``case`` in ``out`` (its working directory: ``out.parent``)
    from the golden, as readable lines (empty: it reproduces the golden). ``engine``: compare at
    the tolerances of another engine version (None: where the installed MuJoCo is not the
    recorded one, :func:`engine_versions`)."""
    gdir = GOLDEN / case["name"]
    if engine is None:
        engine = engine_versions(case) is not None
    golden_metrics = json.loads((gdir / "metrics.json").read_text())
    weight_n = float(golden_metrics.get("mass_kg") or 1.0) * 9.81
    problems = []
    new_trace = out / "trace.csv"
    if not new_trace.exists():
        problems.append("trace.csv: not written")
    else:
        problems += compare_trace(gzip.decompress((gdir / "trace.csv.gz").read_bytes()), new_trace.read_bytes(),
                                  engine, weight_n)
    new_metrics = out / "metrics.json"
    if not new_metrics.exists():
        problems.append("metrics.json: not written")
    else:
        problems += compare_metrics(golden_metrics, json.loads(new_metrics.read_text()), engine)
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
    versions = engine_versions(case)
    if versions is not None:   # said in the output of `pytest -rA` / -v, and in a failure's message
        print(f"golden {case['name']}: recorded with MuJoCo {versions[0]}, running {versions[1]}: "
              f"compared at the tolerances of another engine version (docs/testing.md)")
    out = run_case(case, tmp_path / "run")
    problems = compare_case(case, out)
    if problems:
        shown = problems[:MAX_REPORTED]
        more = f"\n  ... and {len(problems) - MAX_REPORTED} more" if len(problems) > MAX_REPORTED else ""
        how = (f"recorded with MuJoCo {versions[0]}, run with {versions[1]}: at another engine version's tolerances"
               if versions else "to 1e-9")
        pytest.fail(f"case {case['name']!r} (cpgait {' '.join(case['args'])}) differs from its golden ({how}) "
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


def test_versions_file_names_every_mujoco_case():
    assert {c["name"] for c in CASES if c["mujoco"]} == set(RECORDED_VERSIONS)
    assert all(set(v) == {"mujoco"} for v in RECORDED_VERSIONS.values())


def test_every_golden_column_has_a_kind_on_another_engine():
    for c in [c for c in CASES if c["mujoco"]]:
        header = gzip.decompress((GOLDEN / c["name"] / "trace.csv.gz").read_bytes()).split(b"\n", 1)[0]
        for name in header.decode().strip().split(","):
            assert column_kind(name) in ENGINE_TRACE_TOLERANCES, (c["name"], name)


@pytest.fixture
def stiffer_servos(monkeypatch):
    """The generated models' servo gain kp 5 % higher (cpgait.robots.mjcf.servo_gains)."""
    import cpgait.robots.mjcf as mjcf
    original = mjcf.servo_gains

    def servo_gains(robot, options):
        gains = dict(original(robot, options))
        gains["kp"] *= 1.05
        return gains

    monkeypatch.setattr(mjcf, "servo_gains", servo_gains)


def _fast_case():
    return next(c for c in CASES if c["mujoco"] and c["fast"])


def test_the_engine_tolerances_pass_the_recorded_walk(tmp_path):
    """The fast MuJoCo case run as it is passes the looser comparison too (a check that the
    tolerances of another engine version are not tighter than the exact one, in any column)."""
    pytest.importorskip("mujoco")
    case = _fast_case()
    assert compare_case(case, run_case(case, tmp_path / "run"), engine=True) == []


def test_a_5_percent_servo_gain_fails_the_golden_on_another_engine(tmp_path, stiffer_servos):
    """A real change of the physics (the servos 5 % stiffer: the stance legs sag 5 % less) still
    fails the comparison at another engine version's tolerances: the body's mean height moves."""
    pytest.importorskip("mujoco")
    case = _fast_case()
    problems = compare_case(case, run_case(case, tmp_path / "run"), engine=True)
    assert any("'body_z' (height): mean diff" in p for p in problems), problems


def test_a_1_mm_longer_stroke_fails_the_golden_on_another_engine(tmp_path):
    """A real change of the controller (a stroke 1 mm longer: the feet's targets move by half a
    millimetre at the ends of the support) still fails the comparison at another engine
    version's tolerances: the joint references move by more than an SSC-32 pulse step."""
    pytest.importorskip("mujoco")
    case = _fast_case()
    longer = dict(case, args=[*case["args"], "--stroke-mm", "61"])
    out = run_case(longer, tmp_path / "run")
    trace = compare_trace(gzip.decompress((GOLDEN / case["name"] / "trace.csv.gz").read_bytes()),
                          (out / "trace.csv").read_bytes(), engine=True)
    assert any("(angle): max |diff|" in p and "'q_" in p for p in trace), trace
