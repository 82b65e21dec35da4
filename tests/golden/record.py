"""Record the golden outputs of ``cpgait walk`` listed in ``tests/golden/cases.toml``.

The goldens pin the behaviour of one version of cpgait (re-recorded from commit 733a78d after issue
12's default changes; first recorded from 9d21193, before the CPG walking pipeline became one
compiled step loop); ``tests/test_golden.py`` checks
that the code under test reproduces them. Record from a frozen copy of the reference code, never
from a working tree others are editing::

    git worktree add /work/golden_wt 733a78d
    PYTHONPATH=/work/golden_wt/src python tests/golden/record.py                 # every case
    PYTHONPATH=/work/golden_wt/src python tests/golden/record.py kin_acpo mj_quad_bfp   # some cases
    PYTHONPATH=/work/golden_wt/src python tests/golden/record.py --check         # record, then run
                                                                                 # again and compare
    PYTHONPATH=/work/golden_wt/src python tests/golden/record.py --fixtures      # re-make the fixtures
                                                                                 # first (new networks
                                                                                 # and CTRNN: new goldens)

It prints which ``cpgait`` it imports: check that it is the copy you meant.

How a case runs (:func:`run_case`, shared with the test): in a fresh working directory holding
``fixtures/<file>`` for the case's fixtures, ``cpgait.cli.main(args + ["--out", "out", "--quiet"])``
with two changes that do not touch the results:

* ``trace.csv`` is written at full precision (``%.17g``, exact round trip) instead of the CLI's
  ``%.6g``, by wrapping :func:`cpgait.io.write_csv`; at six digits a 1e-9 tolerance would compare
  rounded text, blind to any change below 1e-6 and tripped by a last-digit flip. The wrapper
  reports whether it saw the trace, so a CLI that stops writing it through ``cpgait.io.write_csv``
  fails loudly instead of comparing six-digit values.
* the figures (``gait.png``, ``feet.png``, ``ssm.png``) are not drawn: ``cpgait.plots.plot_*``
  become no-ops (matplotlib takes ~2.5 s of a 3 s kinematic case; nothing compares the figures).

Each case's folder ``tests/golden/<name>/`` gets ``trace.csv.gz`` (gzip, no timestamp, so a
re-recording of the same code gives the same bytes), ``metrics.json`` and its ``bytes`` files;
``tests/golden/versions.json`` gets the MuJoCo version a MuJoCo case was recorded with (the test
compares exactly on that version, at physical tolerances on another: ``tests/test_golden.py``).
"""

from __future__ import annotations

import argparse
import contextlib
import gzip
import json
import os
import shutil
import sys
import tempfile
import tomllib
from pathlib import Path

GOLDEN = Path(__file__).resolve().parent
MANIFEST = GOLDEN / "cases.toml"
FIXTURES = GOLDEN / "fixtures"
VERSIONS = GOLDEN / "versions.json"
TRACE_PRECISION = 17


def load_manifest(path: Path = MANIFEST) -> tuple[list[dict], list[dict]]:
    """``(cases, fixtures)`` of the manifest, each case with its defaults filled in."""
    data = tomllib.loads(path.read_text())
    cases = []
    for c in data.get("case", []):
        c = {"mujoco": False, "fast": False, "fixtures": [], "bytes": [], **c}
        unknown = set(c) - {"name", "args", "mujoco", "fast", "fixtures", "bytes"}
        if unknown:
            raise ValueError(f"case {c.get('name')!r}: unknown keys {sorted(unknown)}")
        cases.append(c)
    names = [c["name"] for c in cases]
    if len(set(names)) != len(names):
        raise ValueError("case names must be unique")
    return cases, data.get("fixture", [])


def load_versions(path: Path = VERSIONS) -> dict:
    """``case -> {"mujoco": version}`` of the MuJoCo cases (empty before the first recording)."""
    return json.loads(path.read_text()) if path.exists() else {}


def _store_version(case: dict) -> None:
    if not case["mujoco"]:
        return
    import mujoco
    versions = load_versions()
    versions[case["name"]] = {"mujoco": mujoco.__version__}
    VERSIONS.write_text(json.dumps(dict(sorted(versions.items())), indent=1) + "\n")


@contextlib.contextmanager
def _chdir(path: Path):
    old = os.getcwd()
    os.chdir(path)
    try:
        yield
    finally:
        os.chdir(old)


@contextlib.contextmanager
def _patched(module, name: str, value):
    old = getattr(module, name)
    setattr(module, name, value)
    try:
        yield
    finally:
        setattr(module, name, old)


@contextlib.contextmanager
def cli_hooks():
    """Full-precision ``trace.csv`` and no figures while the CLI runs (module docstring).

    Yields a list that receives the path of every ``trace.csv`` written at full precision.
    """
    import cpgait.io as cio
    import cpgait.plots as cplots

    original = cio.write_csv
    seen: list[Path] = []

    def write_csv(path, columns, precision: int = 6, *args, **kw):
        if Path(path).name.endswith("trace.csv"):   # the CLI writes it under a temporary name, then renames it
            seen.append(Path(path).resolve())
            precision = TRACE_PRECISION
        return original(path, columns, precision, *args, **kw)

    def no_figure(path, *args, **kw):   # an empty file where the figure would be
        Path(path).touch()

    with contextlib.ExitStack() as stack:
        # the module attribute, and any cpgait module that imported the function by name
        for mod in [m for n, m in list(sys.modules.items()) if n == "cpgait" or n.startswith("cpgait.")]:
            if getattr(mod, "write_csv", None) is original:
                stack.enter_context(_patched(mod, "write_csv", write_csv))
        for name in [n for n in dir(cplots) if n.startswith("plot_") and callable(getattr(cplots, n))]:
            stack.enter_context(_patched(cplots, name, no_figure))
        yield seen


def run_case(case: dict, workdir: Path) -> Path:
    """Run ``case`` in ``workdir`` (created, must not exist); return its output folder ``workdir/out``."""
    from cpgait.cli import main

    workdir = Path(workdir)
    workdir.mkdir(parents=True)
    if case["fixtures"]:
        (workdir / "fixtures").mkdir()
        for f in case["fixtures"]:
            shutil.copy2(FIXTURES / f, workdir / "fixtures" / f)
    with _chdir(workdir), cli_hooks() as seen:
        rc = main([*case["args"], "--out", "out", "--quiet"])
    if rc != 0:
        raise RuntimeError(f"case {case['name']!r}: cpgait {' '.join(case['args'])} exited with {rc}")
    if not (workdir / "out" / "trace.csv").exists() or not seen:
        raise RuntimeError(f"case {case['name']!r}: trace.csv was not written through cpgait.io.write_csv, so it "
                           f"is not at full precision; update cli_hooks() in {Path(__file__).name}")
    return workdir / "out"


def store(case: dict, workdir: Path, dest: Path) -> None:
    """Copy the outputs of a run of ``case`` in ``workdir`` into the golden folder ``dest``."""
    if dest.exists():
        shutil.rmtree(dest)
    dest.mkdir(parents=True)
    raw = (workdir / "out" / "trace.csv").read_bytes()
    with open(dest / "trace.csv.gz", "wb") as f, gzip.GzipFile(filename="", fileobj=f, mode="wb",
                                                                compresslevel=9, mtime=0) as gz:
        gz.write(raw)
    shutil.copy2(workdir / "out" / "metrics.json", dest / "metrics.json")
    for name in case["bytes"]:
        shutil.copy2(workdir / name, dest / name)
    _store_version(case)


def make_fixtures(fixtures: list[dict]) -> None:
    from cpgait.cli import main

    FIXTURES.mkdir(exist_ok=True)
    for fx in fixtures:
        out = FIXTURES / fx["file"]
        args = [a.replace("{out}", str(out)) for a in fx["args"]]
        print(f"fixture {fx['file']}: cpgait {' '.join(args)}", flush=True)
        if out.exists():
            out.unlink()
        rc = main(args)
        if rc != 0:
            raise RuntimeError(f"fixture {fx['file']}: exited with {rc}")


def main(argv=None) -> int:
    import time

    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("cases", nargs="*", help="case names (default: every case of the manifest)")
    p.add_argument("--fixtures", action="store_true", help="re-make the fixtures first")
    p.add_argument("--check", action="store_true",
                   help="after recording, run each case again and compare it with what was recorded")
    args = p.parse_args(argv)

    import cpgait
    print(f"recording from {Path(cpgait.__file__).parent}", flush=True)
    cases, fixtures = load_manifest()
    if args.fixtures:
        make_fixtures(fixtures)
    chosen = cases if not args.cases else [c for c in cases if c["name"] in args.cases]
    missing = set(args.cases) - {c["name"] for c in chosen}
    if missing:
        p.error(f"unknown cases: {sorted(missing)}")
    with tempfile.TemporaryDirectory(prefix="cpgait-golden-") as tmp:
        for case in chosen:
            t0 = time.perf_counter()
            work = Path(tmp) / case["name"]
            run_case(case, work)
            store(case, work, GOLDEN / case["name"])
            print(f"{case['name']:45s} {time.perf_counter() - t0:5.1f} s", flush=True)
        if args.check:
            sys.path.insert(0, str(GOLDEN.parent))
            from test_golden import compare_case
            for case in chosen:
                problems = compare_case(case, run_case(case, Path(tmp) / f"{case['name']}.again"))
                print(f"{case['name']:45s} {'reproducible' if not problems else 'NOT REPRODUCIBLE'}", flush=True)
                for line in problems:
                    print("    " + line)
    return 0


if __name__ == "__main__":
    sys.exit(main())
