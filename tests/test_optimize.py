"""``cpgait optimize``: the search file, the scoring, a small search on the kinematic walker, its
best.toml re-run, resuming after a SIGKILL without running an evaluation twice."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from cpgait.cli import main
from cpgait.experiments.search_score import evaluate
from cpgait.experiments.search_space import Space, load_space
from cpgait.experiments.store import Store

SPACE = """
[base]
robot = "quadruped"
backend = "kinematic"
duration_s = 4.0
[space]
frequency_hz = [0.3, 1.2]
stroke_mm = [20.0, 90.0]
shape = ["bezier", "rectangle"]
[objective]
maximize = "speed_mps"
[[constraint]]
metric = "ssm_min_mm"
op = ">="
value = 5.0
"""


def write(tmp_path, text, name="space.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


@pytest.mark.parametrize("edit,needle", [
    (("frequency_hz = [0.3, 1.2]", "frequenzy_hz = [0.3, 1.2]"), "[space] key 'frequenzy_hz' is not a walk parameter"),
    (("frequency_hz = [0.3, 1.2]", "frequency_hz = [0.3, 99.0]"), "[space] frequency_hz"),
    (("frequency_hz = [0.3, 1.2]", "frequency_hz = [1.2, 0.3]"), "lower must be below upper"),
    (("stroke_mm = [20.0, 90.0]", "stroke_mm = [20.0, nan]"), "finite numbers"),
    (("shape = [\"bezier\", \"rectangle\"]", "shape = [\"bezier\", \"oval\"]"), "[space] shape"),
    (("maximize = \"speed_mps\"", "maximize = \"sped_mps\""), "[objective] 'sped_mps': not a metric"),
    (("maximize = \"speed_mps\"", "maximize = 3"), "[objective] maximize = 3"),
    (("metric = \"ssm_min_mm\"", "metric = \"ssm_minn_mm\""), "[[constraint]] 0 metric = 'ssm_minn_mm': not a metric"),
    (("op = \">=\"", "op = \">\""), "op = '>': must be one of >=, <=, =="),
    (("[space]\nfrequency_hz = [0.3, 1.2]\nstroke_mm = [20.0, 90.0]\nshape = [\"bezier\", \"rectangle\"]\n", "[space]\n"),
     "[space] is missing or empty"),
    (("frequency_hz = [0.3, 1.2]\nstroke_mm = [20.0, 90.0]\nshape = [\"bezier\", \"rectangle\"]\n",
      "frequency_hz = [0.3, 1.2]\n"), "[space] searches 1 field (frequency_hz); CMA-ES needs at least 2"),
    (("duration_s = 4.0", "duration_s = -4.0"), "[base] duration_s"),
    (("[space]\n", "[space]\nduration_s = [1.0, 1e9]\n"), "[space] duration_s = 1e+09 s"),
    (("[space]\n", "[space]\nduration_s = [2.0, 10000.0]\ncontrol_hz = [50.0, 1000.0]\n"),
     "the upper corner"),   # each bound alone runs; both at once would be 1e7 control steps
])
def test_bad_search_files_get_one_line_naming_table_and_key(tmp_path, capsys, edit, needle):
    p = write(tmp_path, SPACE.replace(*edit))
    out = tmp_path / "out"
    assert main(["optimize", str(p), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("cpgait optimize: error:") and needle in err, err
    assert not out.exists()


def test_evaluate_ranks_infeasible_and_failed_behind_every_feasible(tmp_path):
    space = load_space(write(tmp_path, SPACE))
    ok = evaluate(space, [{"speed_mps": 0.01, "ssm_min_mm": 6.0}])
    bad = evaluate(space, [{"speed_mps": 0.5, "ssm_min_mm": 4.0}])
    worse = evaluate(space, [{"speed_mps": 0.5, "ssm_min_mm": -40.0}])
    failed = evaluate(space, [None])
    assert ok["feasible"] and ok["loss"] == -0.01 and not bad["feasible"]
    assert ok["loss"] < bad["loss"] < worse["loss"] < failed["loss"]
    two = Space(space.base, space.dims, space.objective, space.sense, space.constraints, ({}, {}), "worst")
    w = evaluate(two, [{"speed_mps": 0.02, "ssm_min_mm": 9.0}, {"speed_mps": 0.01, "ssm_min_mm": 4.0}])
    assert w["objective"] == 0.01 and w["constraints"]["ssm_min_mm"] == 4.0 and not w["feasible"]


def test_a_small_search_improves_on_its_start_and_best_toml_reruns_it(tmp_path):
    out = tmp_path / "opt"
    assert main(["optimize", str(write(tmp_path, SPACE)), "--out", str(out), "--budget", "14", "--workers", "2",
                 "--quiet"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["evaluations"] == 14 and summary["best"]["objective"] >= summary["start"]["objective"]
    assert summary["best"]["constraints"]["ssm_min_mm"] >= 5.0
    assert summary["start"]["values"]["frequency_hz"] == pytest.approx(0.5)   # the base's own values first
    history = (out / "history.csv").read_text().splitlines()
    assert history[0].startswith("evaluation,generation,frequency_hz,stroke_mm,shape,objective") and len(history) == 15
    rerun = tmp_path / "rerun"
    assert main(["walk", "--config", str(out / "best.toml"), "--out", str(rerun), "--quiet"]) == 0
    m = json.loads((rerun / "metrics.json").read_text())
    assert m["speed_mps"] == pytest.approx(summary["best"]["objective"], rel=1e-9)
    assert main(["results", str(out), "--quiet"] if False else ["results", str(out)]) == 0   # read as a sweep
    # the same command with a larger budget continues: the 14 finished evaluations are not run again
    with Store.read(out) as s:
        before = {r["id"]: r["finished_utc"] for r in s.rows()}
    assert main(["optimize", str(write(tmp_path, SPACE)), "--out", str(out), "--budget", "21", "--workers", "2",
                 "--quiet"]) == 0
    with Store.read(out) as s:
        after = {r["id"]: r["finished_utc"] for r in s.rows()}
    assert all(after[k] == v for k, v in before.items()) and len(after) > len(before)
    assert json.loads((out / "summary.json").read_text())["evaluations"] == 21


def test_a_different_search_in_the_same_folder_is_refused(tmp_path, capsys):
    out = tmp_path / "opt"
    assert main(["optimize", str(write(tmp_path, SPACE)), "--out", str(out), "--budget", "7", "--quiet"]) == 0
    other = write(tmp_path, SPACE.replace("stroke_mm = [20.0, 90.0]", "stroke_mm = [30.0, 90.0]"), "b.toml")
    assert main(["optimize", str(other), "--out", str(out), "--budget", "7", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "different" in err and "stroke_mm" in err


def test_sigkill_mid_generation_loses_nothing_and_runs_nothing_twice(tmp_path):
    space = write(tmp_path, SPACE.replace("duration_s = 4.0", "duration_s = 5.0"))
    out = tmp_path / "opt"
    cmd = [sys.executable, "-m", "cpgait.cli", "optimize", str(space), "--out", str(out), "--budget", "21",
           "--popsize", "7", "--workers", "1", "--quiet"]
    proc = subprocess.Popen(cmd, start_new_session=True)
    store = out / "results.sqlite"
    deadline = time.time() + 240
    n = 0
    while time.time() < deadline and proc.poll() is None:   # kill inside the second generation
        if store.exists():
            try:
                with Store.read(out) as s:
                    n = len(s)
            except Exception:
                n = 0
            if n >= 8:   # the second generation has started: kill now (waiting for a window could miss it)
                break
        time.sleep(0.1)
    if proc.poll() is not None:
        pytest.skip("the search finished before it could be killed")
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    with Store.read(out) as s:
        before = {r["id"]: r["finished_utc"] for r in s.rows()}
    assert 8 <= len(before) < 21
    assert subprocess.run(cmd, timeout=300).returncode == 0
    with Store.read(out) as s:
        rows = s.rows()
    after = {r["id"]: r["finished_utc"] for r in rows}
    assert all(after[k] == v for k, v in before.items())        # no finished evaluation ran again
    summary = json.loads((out / "summary.json").read_text())
    assert summary["evaluations"] == 21 and len(after) <= 21     # each candidate once (equal ones share a trial)


def test_a_state_saved_before_the_search_was_wrapped_continues(tmp_path):
    """An optimizer.pkl of the earlier layout (the bare ``cma`` object as ``es``) continues."""
    import pickle
    out = tmp_path / "opt"
    args = ["optimize", str(write(tmp_path, SPACE)), "--out", str(out), "--popsize", "7", "--workers", "1", "--quiet"]
    assert main([*args, "--budget", "7"]) == 0
    state = pickle.loads((out / "optimizer.pkl").read_bytes())
    state["es"] = state["es"].es
    state.pop("asked", None)
    (out / "optimizer.pkl").write_bytes(pickle.dumps(state))
    assert type(state["es"]).__name__ == "CMAEvolutionStrategy"
    assert main([*args, "--budget", "14"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["evaluations"] == 14 and summary["generations"] == 2


def test_the_example_search_files_parse():
    root = Path(__file__).resolve().parents[1] / "examples"
    files = sorted(root.glob("optimize_*.toml"))
    assert len(files) >= 3
    for f in files:
        s = load_space(f)
        assert s.dims and s.objective
