"""Bad input, tried as a hostile user would, for every command, by kind: numbers, names, files, sizes
and combinations.

Each case calls the CLI's ``main(argv)`` in-process and checks the contract of docs/cli.md
("Errors"): exit status 2, exactly one line on standard error starting ``cpgait <command>: error:``,
no traceback, the message naming the input the user gave (the flag, or the file and its table and
key) and what is wrong, and nothing written (the ``--out`` path does not exist afterwards). A few
cases run as real subprocesses, to check the console entry point and the process's exit status.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from cpgait.cli import main

ROOT = Path(__file__).resolve().parents[1]
QUADRUPED_CAL = ROOT / "src" / "cpgait" / "data" / "calibration" / "quadruped.toml"
SWEEP_SMALL = ROOT / "examples" / "sweep_small.toml"


# ---- the files a hostile user hands over ----------------------------------------------------------

@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """Files that are not what they claim, made once for the module."""
    d = tmp_path_factory.mktemp("bad_files")
    f = {}
    f["binary.toml"] = d / "binary.toml"
    f["binary.toml"].write_bytes(bytes(range(256)) * 4)
    f["random.toml"] = d / "random.toml"
    f["random.toml"].write_bytes(np.random.default_rng(0).integers(0, 256, 2000, dtype=np.uint8).tobytes())
    f["empty.npz"] = d / "empty.npz"
    f["empty.npz"].write_bytes(b"")
    f["zip.npz"] = d / "zip.npz"
    f["zip.npz"].write_bytes(b"PK\x03\x04garbage" * 10)
    f["other.npz"] = d / "other.npz"
    np.savez(f["other.npz"], a=np.zeros(3))
    # a real weights file with one NaN weight
    good = d / "good.npz"
    assert main(["train", "--input", "uv", "--shape", "rounded", "--method", "batch", "--iterations", "2",
                 "--points", "50", "--no-progress", "--out", str(good)]) == 0
    arrays = dict(np.load(good, allow_pickle=False))
    arrays["w1"] = arrays["w1"].copy()
    arrays["w1"][0, 0] = np.nan
    f["nan.npz"] = d / "nan.npz"
    np.savez(f["nan.npz"], **arrays)
    # robots
    from cpgait.robots import get_robot, robot_to_toml
    text = robot_to_toml(get_robot("quadruped"))
    many = text.replace("n_legs = 4", "n_legs = 100000")
    f["legs100k.toml"] = d / "legs100k.toml"
    f["legs100k.toml"].write_text(many[:many.index("[[mount]]")])
    f["legs_string.toml"] = d / "legs_string.toml"
    f["legs_string.toml"].write_text(text.replace("n_legs = 4", 'n_legs = "four"'))
    # calibrations with a number where a table belongs
    cal = QUADRUPED_CAL.read_text()
    f["cal_joint.toml"] = d / "cal_joint.toml"
    f["cal_joint.toml"].write_text(re.sub(r"^coxa  = \{ channel = 0,.*$", "coxa = 5", cal, count=1, flags=re.M))
    f["cal_safety.toml"] = d / "cal_safety.toml"
    f["cal_safety.toml"].write_text(re.sub(r"\[safety\]\n(?:.+\n)+", "safety = 3\n", cal, count=1))
    # sweep files
    f["sweep_long.toml"] = d / "sweep_long.toml"
    f["sweep_long.toml"].write_text("[base]\nduration_s = 1e12\n[grid]\nbeta = [0.75, 0.8]\n")
    f["sweep_big.toml"] = d / "sweep_big.toml"
    f["sweep_big.toml"].write_text("[base]\nduration_s = 2\n[grid]\nseed = %s\nbeta = [0.75, 0.8]\n"
                                   % list(range(50_000)))
    f["sweep_base_only.toml"] = d / "sweep_base_only.toml"
    f["sweep_base_only.toml"].write_text("[base]\nduration_s = 2\n")
    f["sweep_empty.toml"] = d / "sweep_empty.toml"
    f["sweep_empty.toml"].write_text("")
    f["sweep_robot.toml"] = d / "sweep_robot.toml"
    f["sweep_robot.toml"].write_text(f"[base]\nduration_s = 2\n[grid]\nrobot = [{str(f['legs100k.toml'])!r}]\n")
    f["sweep_type.toml"] = d / "sweep_type.toml"
    f["sweep_type.toml"].write_text("[base]\nbeta = 'high'\n[grid]\nseed = [0, 1]\n")
    f["config_bad.toml"] = d / "config_bad.toml"
    f["config_bad.toml"].write_text("[run]\nduration_s = 1e12\n")
    # a results store with garbage in its middle (a real store, damaged)
    store_dir = d / "store"
    store_dir.mkdir()
    import sqlite3
    con = sqlite3.connect(store_dir / "results.sqlite")
    con.executescript("CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT);"
                      "CREATE TABLE trials (id TEXT PRIMARY KEY, idx INTEGER, status TEXT, error TEXT, "
                      "config TEXT, metrics TEXT, wall_s REAL, finished_utc TEXT);")
    con.execute("INSERT INTO meta VALUES ('format', 'cpgait-results-1')")
    con.executemany("INSERT INTO trials VALUES (?, ?, 'ok', NULL, ?, '{}', 1.0, 'now')",
                    [(f"t{i}", i, "{" + '"x": "' + "y" * 500 + '"}') for i in range(200)])
    con.commit()
    con.close()
    raw = bytearray((store_dir / "results.sqlite").read_bytes())
    mid = len(raw) // 2
    raw[mid:mid + 3000] = b"\x13\x37garbage!" * 300
    (store_dir / "results.sqlite").write_bytes(bytes(raw))
    f["store"] = store_dir
    return f


def run_bad(argv, capsys, out: Path | None = None) -> str:
    """Run ``main(argv)``; check exit 2, one ``cpgait CMD: error:`` line, no traceback, nothing at
    ``out``; return the line."""
    command = argv[0] if argv else ""
    try:
        rc = main([str(a) for a in argv])
    except SystemExit as exc:   # argparse
        rc = exc.code
    cap = capsys.readouterr()
    lines = cap.err.strip().splitlines()
    assert rc == 2, (argv, rc, cap.err)
    assert len(lines) == 1, (argv, cap.err)
    assert lines[0].startswith(f"cpgait {command}: error: ".replace("cpgait : ", "cpgait: ")), lines[0]
    assert "Traceback" not in cap.err and "Traceback" not in cap.out
    if out is not None:
        assert not out.exists(), f"{argv} wrote {out}"
    return lines[0]


def _argv(template, tmp_path, files):
    """Fill ``{out}``, ``{file:NAME}`` and ``{tmp}`` in a case's argv."""
    out = tmp_path / "out"
    argv = []
    for a in template:
        a = str(a).replace("{out}", str(out)).replace("{tmp}", str(tmp_path))
        m = re.fullmatch(r"\{file:(.+)\}", a)
        argv.append(str(files[m[1]]) if m else a)
    return argv, out


W = ["walk", "--quiet", "--out", "{out}"]          # a walk that would write {out}
C = ["cpg", "--out", "{out}"]

# (argv, regexes the one line must match: the input's name and what is wrong)
NUMBERS = [
    (W + ["--beta", "2"], [r"--beta 2: out of range; must be in \(0, 1\)"]),
    (W + ["--beta", "nan"], [r"--beta nan: not finite"]),
    (W + ["--beta", "high"], [r"--beta 'high': not a number"]),
    (W + ["--duration", "-1"], [r"--duration -1: out of range; must be > 0 \[s\]"]),
    (W + ["--duration", "inf"], [r"--duration inf: not finite"]),
    (W + ["--seed", "-1"], [r"--seed -1: out of range; must be an integer >= 0"]),
    (W + ["--seed", "1.5"], [r"--seed '1.5': not an integer"]),
    (W + ["--frequency", "1e9"], [r"--frequency 1e\+09: out of range; must be in \(0, 20\] \[Hz\]"]),
    (W + ["--frequency", "20"], [r"--frequency 20 Hz at --control-hz 50 Hz: 2.5 control steps per cycle",
                                 r"lower --frequency to at most 12.5 Hz or raise --control-hz"]),
    (W + ["--control-hz", "1e9"], [r"--control-hz 1e\+09: out of range; must be in \(0, 10000\] \[Hz\]"]),
    (W + ["--timestep", "0.015", "--backend", "mujoco"], [r"--timestep 0.015: out of range; must be in \[0.0001, 0.01\]"]),
    (W + ["--timestep", "1e-5", "--backend", "mujoco"], [r"--timestep 1e-05: out of range"]),
    (W + ["--timestep", "0.003", "--backend", "mujoco"], [r"--control-hz 50: .*not an integer multiple.*--timestep"]),
    (W + ["--pi-gains", "1,x"], [r"--pi-gains '1,x': not of the form X,Y"]),
    (C + ["--seed", "-5"], [r"--seed -5: out of range; must be an integer >= 0"]),
    (C + ["--frequency", "1e9"], [r"--frequency 1e\+09: out of range; must be in \(0, 20\] \[Hz\]"]),
    (C + ["--frequency", "20", "--dt", "0.1"], [r"--frequency 20 Hz .* 0.5 control steps per cycle; at least 4"]),
    (C + ["--frequency", "-1"], [r"--frequency -1: out of range"]),
    (C + ["--dt", "0"], [r"--dt 0: out of range; must be > 0 \[s\]"]),
    (C + ["--legs", "5"], [r"--legs 5: not even; an even number in \[4, 64\]"]),
    (C + ["--legs", "four"], [r"--legs 'four': not an integer"]),
    (C + ["--transition", "-1"], [r"--transition -1: out of range"]),
    (["train", "--input", "uv", "--shape", "rounded", "--seed", "-3", "--out", "{tmp}/w.npz"],
     [r"--seed -3: out of range; must be an integer >= 0"]),
    (["train", "--input", "uv", "--shape", "rounded", "--hidden", "0", "--out", "{tmp}/w.npz"], [r"--hidden 0: out of range"]),
    (["train", "--input", "uv", "--shape", "rounded", "--stroke-mm", "-4", "--out", "{tmp}/w.npz"],
     [r"--stroke-mm -4: out of range; must be > 0 \[mm\]"]),
    (["synthesize-ctrnn", "--frequency", "0", "--out", "{tmp}/c.json"], [r"--frequency 0: out of range; must be > 0 \[Hz\]"]),
    (["synthesize-ctrnn", "--frequency", "1", "--seed", "-1", "--out", "{tmp}/c.json"], [r"--seed -1: out of range"]),
    (["synthesize-ctrnn", "--frequency", "1", "--tau-range", "1", "--out", "{tmp}/c.json"], [r"--tau-range '1'"]),
    (["model", "--timestep", "0.5", "--out", "{tmp}/m.xml"], [r"--timestep 0.5: out of range; must be in \[0.0001, 0.01\]"]),
    (["model", "--terrain", "uneven", "--terrain-seed", "-1", "--out", "{tmp}/m.xml"], [r"--terrain-seed -1: out of range"]),
    (["export", "--format", "ros2-trajectory", "{tmp}", "--out", "{tmp}/g.yaml", "--lead-in-s", "-1"],
     [r"--lead-in-s -1.0: out of range; must be in \[0, 60\] s"]),
    (["export", "--format", "ros2-trajectory", "{tmp}", "--out", "{tmp}/g.yaml", "--lead-in-s", "1e9"],
     [r"--lead-in-s 1e\+?0?9|--lead-in-s 1000000000.0: out of range"]),
    (["export", "--format", "ros2-trajectory", "{tmp}/nowhere", "--out", "{tmp}/g.yaml"],
     [r"RUN_DIR .*nowhere: no metrics.json; give the --out folder of a cpgait walk"]),
    (["examples"], [r"one of the arguments --list --copy is required"]),
    (["examples", "--list", "--copy", "{tmp}/ex"], [r"--copy: not allowed with argument --list"]),
    (["export", "--format", "csv", "{tmp}", "--out", "{tmp}/g.yaml"], [r"--format 'csv': unknown value; one of 'ros2-trajectory'"]),
    (["sweep", str(SWEEP_SMALL), "--out", "{out}", "--workers", "0"], [r"--workers 0: out of range; must be an integer >= 1"]),
    (["sweep", str(SWEEP_SMALL), "--out", "{out}", "--max-trials", "0"], [r"--max-trials 0: out of range"]),
    (["reproduce", "table2", "--out", "{out}", "--repeats", "0"], [r"--repeats 0: out of range; must be an integer >= 1"]),
    (["reproduce", "table2", "--out", "{out}", "--duration", "-1"], [r"--duration -1: out of range; must be > 0"]),
    (["calibrate", "--robot", "quadruped", "--dry-run", "{tmp}/d.txt", "--check", "--speed-rad-s", "-1"],
     [r"--speed-rad-s"]),
]

NAMES = [
    (W + ["--gait", "gallop"], [r"--gait 'gallop': unknown gait; known: .*wave"]),
    (W + ["--robot", "spider"], [r"spider"]),
    (W + ["--backend", "ode"], [r"--backend 'ode': unknown backend; known: kinematic"]),
    (W + ["--bogus"], [r"unrecognized argument: --bogus; see cpgait walk --help"]),
    (W + ["--frequency-hz", "1"], [r"unrecognized arguments: --frequency-hz 1"]),
    (C + ["--temporal", "foo"], [r"--temporal 'foo': unknown value; one of 'acpo'"]),
    (C + ["--gait", "gallop"], [r"gallop"]),
    (["cpg"], [r"the following arguments are required: --out"]),
    (["walk", "--out"], [r"--out: expected one argument"]),
    (["robots", "--show", "spider"], [r"spider"]),
    (["model", "--robot", "spider", "--out", "{tmp}/m.xml"], [r"spider"]),
    (["model", "--terrain", "lava", "--out", "{tmp}/m.xml"], [r"lava"]),
    (["train", "--input", "uv", "--shape", "blob", "--out", "{tmp}/w.npz"], [r"--shape 'blob': unknown value"]),
    (["train", "--input", "uv", "--shape", "rounded", "--leg", "XX", "--out", "{tmp}/w.npz"], [r"--leg 'XX': unknown"]),
    (["reproduce", "fig99", "--out", "{out}"], [r"'fig99': unknown reproduction; known: .*table2"]),
    (["results", "{tmp}/nowhere"], [r"holds no results store"]),
    (["gaits", "--bogus"], [r"unrecognized argument: --bogus; see cpgait gaits --help"]),
    (["view", "--bogus"], [r"unrecognized argument: --bogus; see cpgait view --help"]),
    (["calibrate", "--robot", "spider", "--dry-run", "{tmp}/d.txt", "--check"], [r"spider"]),
]

FILES = [
    (W + ["--robot", "{file:binary.toml}"], [r"binary.toml: the robot file is not a text file"]),
    (["robots", "--show", "{file:random.toml}"], [r"random.toml: the robot file is not a text file"]),
    (["robots", "--toml", "{file:binary.toml}"], [r"binary.toml: the robot file is not a text file"]),
    (["model", "--robot", "{file:binary.toml}", "--out", "{tmp}/m.xml"], [r"the robot file is not a text file"]),
    (["train", "--input", "uv", "--shape", "rounded", "--robot", "{file:binary.toml}", "--out", "{tmp}/w.npz"],
     [r"the robot file is not a text file"]),
    (W + ["--robot", "{file:legs_string.toml}"], [r"legs_string.toml: n_legs = 'four' is a str; an integer"]),
    (W + ["--config", "{file:binary.toml}"], [r"the config file is not a text file"]),
    (W + ["--config", "{file:config_bad.toml}"], [r"config_bad.toml \[run\] duration_s = 1e\+12 s at --control-hz"]),
    (W + ["--spatial", "ffnn", "--weights", "{file:empty.npz}"], [r"empty.npz' cannot be read as .npz \(it is empty\)"]),
    (W + ["--spatial", "ffnn", "--weights", "{file:zip.npz}"], [r"zip.npz' cannot be read as .npz"]),
    (W + ["--spatial", "ffnn", "--weights", "{file:other.npz}"], [r"other.npz' is not a cpgait FFNN file"]),
    (W + ["--spatial", "ffnn", "--weights", "{file:nan.npz}"],
     [r"nan.npz': w1 = <array of shape \(18, 2\), 1 not finite>: not finite"]),
    (["train", "--input", "uv", "--shape", "rounded", "--method", "batch", "--resume", "{file:empty.npz}",
      "--out", "{tmp}/w.npz"], [r"empty.npz' cannot be read as .npz \(it is empty\)"]),
    (["train", "--input", "uv", "--shape", "rounded", "--method", "batch", "--resume", "{file:nan.npz}",
      "--out", "{tmp}/w.npz"], [r"nan.npz': w1 .*not finite"]),
    (["calibrate", "--robot", "quadruped", "--dry-run", "{tmp}/d.txt", "--check", "--calibration",
      "{file:cal_joint.toml}"], [r"cal_joint.toml: \[joints.LF\] coxa = 5 is a int; a table is required"]),
    (["calibrate", "--robot", "quadruped", "--dry-run", "{tmp}/d.txt", "--check", "--calibration",
      "{file:cal_safety.toml}"], [r"cal_safety.toml: \[safety\] = 3 is a int; a table is required"]),
    (["calibrate", "--robot", "quadruped", "--dry-run", "{tmp}/d.txt", "--check", "--calibration",
      "{file:binary.toml}"], [r"the calibration file is not a text file"]),
    (W + ["--backend", "ssc32", "--dry-run", "{tmp}/d.txt", "--calibration", "{file:cal_joint.toml}"],
     [r"cal_joint.toml: \[joints.LF\] coxa = 5 is a int; a table is required"]),
    (["results", "{file:store}"], [r"results.sqlite' is damaged"]),
    (["sweep", str(SWEEP_SMALL), "--out", "{file:store}"], [r"results.sqlite' is damaged"]),
    (["sweep", "{file:binary.toml}", "--out", "{out}"], [r"the sweep file is not a text file"]),
    (["sweep", "{file:sweep_type.toml}", "--out", "{out}"], [r"sweep_type.toml \[base\] beta = 'high': not a number"]),
    (["walk", "--temporal", "ctrnn", "--ctrnn", "{file:binary.toml}", "--quiet", "--out", "{out}"],
     [r"binary.toml"]),
]

SIZES = [
    (W + ["--duration", "1e12"], [r"--duration 1e\+12 s at --control-hz 50 Hz: 5e\+13 control steps; at most 1000000",
                                  r"lower --duration or --control-hz"]),
    (W + ["--control-hz", "10000", "--duration", "1000"], [r"1e\+07 control steps"]),
    (W + ["--robot", "{file:legs100k.toml}"], [r"legs100k.toml: n_legs = 100000: out of range; an even number in \[4, 64\]"]),
    (C + ["--legs", "1000000"], [r"--legs 1000000: out of range; an even number in \[4, 64\]"]),
    (C + ["--legs", "64", "--duration", "1e5", "--dt", "0.1"], [r"would need 4.77 GiB of memory; at most 4 GiB",
                                                               r"--duration, --legs"]),
    (C + ["--duration", "1e12"], [r"--duration 1e\+12 s .* control steps; at most 1000000"]),
    (["train", "--input", "uv", "--shape", "rounded", "--points", "1000000000", "--out", "{tmp}/w.npz"],
     [r"--points 1000000000: out of range; must be an integer in \[2, 1e\+06\]"]),
    (["sweep", "{file:sweep_long.toml}", "--out", "{out}"],
     [r"sweep_long.toml \[base\] duration_s = 1e\+12 s .*5e\+13 control steps"]),
    (["sweep", "{file:sweep_big.toml}", "--out", "{out}"],
     [r"the grid has 100,000 trials; at most 20,000 are allowed \(raise --max-trials to run more\)"]),
    (["sweep", "{file:sweep_base_only.toml}", "--out", "{out}"], [r"\[grid\] is missing or empty .*nothing to sweep"]),
    (["sweep", "{file:sweep_empty.toml}", "--out", "{out}", "--dry-run"], [r"nothing to sweep"]),
    (["optimize", "{tmp}/space.toml", "--out", "{out}", "--budget", "0"], [r"--budget 0: out of range"]),
    (["optimize", "{tmp}/nope.toml", "--out", "{out}"], [r"search file '.*nope.toml' does not exist"]),
    (["sweep", "{file:sweep_robot.toml}", "--out", "{out}"], [r"n_legs = 100000: out of range"]),
    (["reproduce", "table2", "--out", "{out}", "--duration", "1e12"],
     [r"--duration 1e\+12 s .* control steps; at most 1000000"]),
]

COMBINATIONS = [
    (W + ["--switch-to", "trot"], [r"--switch-to and --switch-at must be given together"]),
    (W + ["--spatial", "ffnn"], [r"--spatial ffnn and --weights FILE.npz go together"]),
    (W + ["--terrain", "uneven"], [r"--terrain needs the physics backend \(--backend mujoco\)"]),
    (W + ["--port", "/dev/null"], [r"--port is only for --backend ssc32"]),
    (W + ["--backend", "ssc32"], [r"--backend ssc32 needs --port PORT or --dry-run FILE"]),
    (W + ["--gait", "crawl", "--beta", "0.6"], [r"--beta .*0.6.* outside the range"]),
    (C + ["--switch-to", "trot", "--switch-at", "1", "--temporal", "uv"], [r"a gait change needs coupled oscillators"]),
    (C + ["--switch-at", "20"], [r"--switch-at 20: out of range"]),
    (["train", "--input", "uv", "--out", "{tmp}/w.npz"], [r"--shape or --mode-shapes is required"]),
    (["reproduce", "fig5", "--out", "{out}", "--repeats", "2"], [r"--repeats is only for reproduce table2"]),
    (["results", str(ROOT), "--baseline", "pcrg=none"], [r"--baseline needs --group-by"]),
    (["calibrate", "--robot", "quadruped", "--dry-run", "{tmp}/d.txt"], [r"--out FILE.toml is required"]),
    (["view", "--port", "0", "--switch-to", "trot", "--switch-at", "1"], [r"--switch-to trot: a live view switches gaits"]),
]

CASES = [pytest.param(argv, pats, id=f"{kind}:{' '.join(map(str, argv))[:80]}")
         for kind, table in (("numbers", NUMBERS), ("names", NAMES), ("files", FILES), ("sizes", SIZES),
                             ("combinations", COMBINATIONS))
         for argv, pats in table]


@pytest.mark.parametrize("template, patterns", CASES)
def test_bad_input_is_one_line_exit_2_and_writes_nothing(template, patterns, files, tmp_path, capsys):
    argv, out = _argv(template, tmp_path, files)
    line = run_bad(argv, capsys, out)
    for pat in patterns:
        assert re.search(pat, line), f"{line!r} does not match {pat!r}"
    assert not list(tmp_path.iterdir()), f"{argv} wrote {[p.name for p in tmp_path.iterdir()]}"


def test_every_command_has_cases():
    """The battery covers every sub-command."""
    from cpgait.cli import COMMAND_MODULES
    import importlib
    names = {importlib.import_module(f"cpgait.cli.{m}").NAME for m in COMMAND_MODULES}
    covered = {c.values[0][0] for c in CASES}
    assert names <= covered, names - covered


def test_seeds_follow_one_rule(capsys, tmp_path):
    """Every command's seed: an integer >= 0, refused with the same words."""
    cases = [W + ["--seed", "-1"], C + ["--seed", "-1"],
             ["train", "--input", "uv", "--shape", "rounded", "--seed", "-1", "--out", "{tmp}/w.npz"],
             ["synthesize-ctrnn", "--frequency", "1", "--seed", "-1", "--out", "{tmp}/c.json"],
             ["model", "--terrain", "uneven", "--terrain-seed", "-1", "--out", "{tmp}/m.xml"]]
    tails = set()
    for template in cases:
        argv, out = _argv(template, tmp_path, {})
        line = run_bad(argv, capsys, out)
        tails.add(line.split("-seed ", 1)[1])
    assert tails == {"-1: out of range; must be an integer >= 0"}


def test_a_sweep_of_thousands_of_trials_warns_with_its_time(monkeypatch, tmp_path, capsys):
    """Above WARN_TRIALS the sweep says how many trials and roughly how long before it starts."""
    import cpgait.experiments.sweep as sweep

    grid = tmp_path / "g.toml"
    grid.write_text("[base]\nduration_s = 2\n[grid]\nseed = [0, 1, 2, 3, 4, 5]\n")
    monkeypatch.setattr(sweep, "WARN_TRIALS", 5)
    started = []

    def fake_run_sweep(trials, *a, **kw):
        started.append(len(trials))
        raise KeyboardInterrupt

    monkeypatch.setattr(sweep, "run_sweep", fake_run_sweep)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        rc = main(["sweep", str(grid), "--out", str(tmp_path / "out"), "--workers", "2", "--quiet"])
    assert rc == 130 and started == [6]
    text = " ".join(str(w.message) for w in caught)
    assert re.search(r"6 trials on 2 workers: roughly [0-9.e+-]+ h", text), text


def test_the_trial_limit_is_the_flag(tmp_path, capsys):
    """--max-trials raises the limit: the same grid then expands (here: a dry run of 6 trials)."""
    grid = tmp_path / "g.toml"
    grid.write_text("[base]\nduration_s = 2\n[grid]\nseed = [0, 1, 2, 3, 4, 5]\n")
    line = run_bad(["sweep", str(grid), "--out", str(tmp_path / "o"), "--max-trials", "5"], capsys)
    assert "the grid has 6 trials; at most 5 are allowed (raise --max-trials to run more)" in line
    assert main(["sweep", str(grid), "--out", str(tmp_path / "o"), "--max-trials", "6", "--dry-run"]) == 0
    assert capsys.readouterr().out.strip().endswith("6 trials")


def test_timestep_range_is_defined_once():
    from cpgait.pipeline.config import FIELD_BY_NAME
    from cpgait.robots.mjcf import TIMESTEP_RANGE_S, PhysicsOptions
    from cpgait.errors import CpgaitError
    spec = FIELD_BY_NAME["timestep_s"]
    assert (spec.lo, spec.hi) == TIMESTEP_RANGE_S
    for bad in (TIMESTEP_RANGE_S[0] / 2, TIMESTEP_RANGE_S[1] * 2):
        with pytest.raises(CpgaitError):
            PhysicsOptions(timestep_s=bad)
        with pytest.raises(CpgaitError):
            spec.coerce(bad)
    PhysicsOptions(timestep_s=TIMESTEP_RANGE_S[1])


@pytest.mark.parametrize("argv, pattern", [
    (["walk", "--beta", "2", "--out", "{out}"], r"^cpgait walk: error: --beta 2: out of range; must be in \(0, 1\)$"),
    (["cpg", "--bogus", "--out", "{out}"], r"^cpgait cpg: error: unrecognized argument: --bogus; see cpgait cpg --help$"),
    (["robots", "--show", "{file:binary.toml}"], r"^cpgait robots: error: .*binary.toml: the robot file is not a text"),
])
def test_the_console_script_as_a_process(argv, pattern, files, tmp_path):
    """A real process: exit status 2, one line, nothing written."""
    args, out = _argv(argv, tmp_path, files)
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    p = subprocess.run([sys.executable, "-m", "cpgait.cli", *args], capture_output=True, text=True, env=env,
                       timeout=120)
    assert p.returncode == 2, p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and re.search(pattern, lines[0]), p.stderr
    assert not out.exists()
