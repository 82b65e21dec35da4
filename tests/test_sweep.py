"""Sweeps: grid expansion and ids, the results store (resume, refusal), executors, Ray (SIGKILL + resume: test_faults)."""

from __future__ import annotations

import json
import math
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from cpgait.cli import main
from cpgait.errors import CpgaitError
from cpgait.experiments import executors
from cpgait.experiments.executors import LocalExecutor, run_trial
from cpgait.experiments.store import STORE_FILE, Store
from cpgait.experiments.sweep import expand_grid, load_sweep_file, run_sweep, sweep_id, trial_id
from cpgait.experiments.tables import flat_row, group_table
from cpgait.pipeline.config import WalkConfig, from_dict, resolve

QUICK = {"duration_s": 1.0, "backend": "kinematic"}


def _write(tmp_path: Path, text: str, name: str = "grid.toml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def _final(store_dir) -> dict:
    """id -> (status, error, config, metrics): everything of a store except timings."""
    with Store.read(store_dir) as s:
        return {r["id"]: (r["status"], r["error"], r["config"], r["metrics"]) for r in s.rows()}


def _id_counts(store_dir) -> list[int]:
    con = sqlite3.connect(str(Path(store_dir) / STORE_FILE))
    try:
        return [n for _, n in con.execute("SELECT id, COUNT(*) FROM trials GROUP BY id")]
    finally:
        con.close()


# --- grid expansion ----------------------------------------------------------------------------
def test_grid_is_the_cartesian_product_with_resolved_configs_and_stable_ids():
    grid = {"robot": ["quadruped", "hexapod"], "beta": [0.75, 0.8, 0.85], "seed": [0, 1]}
    trials = expand_grid(QUICK, grid)
    assert len(trials) == 2 * 3 * 2
    assert len({t.id for t in trials}) == len(trials)
    combos = {(t.config["robot"], t.config["beta"], t.config["seed"]) for t in trials}
    assert len(combos) == 12
    for t in trials:
        assert t.config == resolve(from_dict({**QUICK, **t.varied})).to_flat_dict()     # full resolved config
        assert set(t.config) >= {"robot", "gait", "beta", "frequency_hz", "shape", "seed"}
        assert t.id == trial_id(t.config)
    # the id is the config's, not the grid's: the same trial from another grid, key order or table
    other = expand_grid({"robot": "hexapod", "seed": 1, **QUICK}, {"beta": [0.8]})
    match = [t for t in trials if t.varied == {"robot": "hexapod", "beta": 0.8, "seed": 1}]
    assert other[0].id == match[0].id
    assert sweep_id([t.id for t in trials]) == sweep_id([t.id for t in reversed(trials)])
    assert expand_grid({"duration_s": 1}, {"seed": [2]})[0].id == expand_grid({"duration_s": 1.0}, {"seed": [2]})[0].id
    assert expand_grid(QUICK, {"seed": [2]})[0].id != expand_grid(QUICK, {"seed": [3]})[0].id


def test_sectioned_tables_and_resolved_defaults(tmp_path):
    """Sweep tables may group fields by the config's sections (as a ``--config`` TOML file does);
    a trial's config is resolved, so beta = the gait's default is the same trial as no beta."""
    p = _write(tmp_path, '[base.run]\nduration_s = 1.0\n[base]\nrobot = "hexapod"\n'
                         '[grid.gait]\nbeta = [0.5, 0.8]\n[grid]\nseed = [0]\n', "sections.toml")
    base, grid, _ = load_sweep_file(p)
    trials = expand_grid(base, grid)
    assert [(t.config["robot"], t.config["beta"], t.config["duration_s"]) for t in trials] == [
        ("hexapod", 0.5, 1.0), ("hexapod", 0.8, 1.0)]
    wave = {**QUICK, "robot": "hexapod"}
    assert expand_grid(wave, {"seed": [0]})[0].id == expand_grid({**wave, "beta": 0.85}, {"seed": [0]})[0].id
    with pytest.raises(CpgaitError, match="'beta' belongs in section \\[gait\\], not \\[run\\]"):
        expand_grid({"run": {"beta": 0.8}}, {"seed": [0]})
    uneven = expand_grid({**QUICK, "backend": "mujoco", "terrain": "uneven"}, {"seed": [3]})[0].config
    assert uneven["terrain_seed"] == 3 and uneven["timestep_s"] == 0.002 and uneven["roughness_mm"] == 10.0
    # a beta outside the gait's range is the trial's own error (recorded when it runs), not the sweep's
    odd = expand_grid(QUICK, {"gait": ["crawl"], "beta": [0.6]})[0]
    assert odd.config["beta"] == 0.6 and run_trial(odd.config)["error"].startswith("beta = 0.6 is outside")


def test_duplicate_combinations_run_once():
    with pytest.warns(UserWarning, match="distinct"):
        trials = expand_grid(QUICK, {"beta": [0.8, 0.8], "seed": [3]})
    assert len(trials) == 1


def test_grid_accepts_any_walk_parameter_including_pairs():
    from cpgait.pipeline.config import parameter_names
    trials = expand_grid(QUICK, {"df_mm": [[0, 0], [5, -3]], "frequency_hz": [0.4, 0.6]})
    assert {tuple(t.config["df_mm"]) for t in trials} == {(0.0, 0.0), (5.0, -3.0)}
    assert "df_mm" in parameter_names() and "frequency_hz" in parameter_names()


@pytest.mark.parametrize("base, grid, match", [
    (QUICK, {"beta": []}, "zero trials"),
    (QUICK, {"betta": [0.8]}, "'betta' is not a walk parameter"),
    ({"durration_s": 1.0}, {"beta": [0.8]}, "'durration_s' is not a walk parameter"),
    (QUICK, {"beta": 0.8}, "must be a list"),
    ({**QUICK, "beta": 0.8}, {"beta": [0.8]}, "both in \\[base\\] and in \\[grid\\]"),
    (QUICK, {"beta": [0.8, 1.5]}, "trial \\(beta=1.5\\).*beta"),
    (QUICK, {"gait": ["wave", "wavy"]}, "gait = 'wavy': unknown gait"),
    (QUICK, {"robot": ["quadruped", "nosuchbot"]}, "unknown robot 'nosuchbot'"),
])
def test_bad_grids_fail_before_anything_runs(base, grid, match):
    with pytest.raises(CpgaitError, match=match):
        expand_grid(base, grid)


def test_sweep_file_tables(tmp_path):
    p = _write(tmp_path, '[base]\nduration_s = 1.0\n[grid]\nbeta = [0.75, 0.85]\n')
    base, grid, _ = load_sweep_file(p)
    assert base == {"duration_s": 1.0} and grid == {"beta": [0.75, 0.85]}
    with pytest.raises(CpgaitError, match="'beta'.*put fixed fields under \\[base\\]"):
        load_sweep_file(_write(tmp_path, 'beta = 0.8\n[grid]\nseed = [0]\n', "b.toml"))
    with pytest.raises(CpgaitError, match="not valid TOML"):
        load_sweep_file(_write(tmp_path, '[grid\n', "c.toml"))
    with pytest.raises(CpgaitError, match="does not exist"):
        load_sweep_file(tmp_path / "missing.toml")


def test_cases_times_the_grid(tmp_path):
    """[[case]] tables: conditions that are not a product, each crossed with the grid, each overriding [base]."""
    p = _write(tmp_path, '[base]\nduration_s = 1.0\nbeta = 0.8\n[grid]\npcrg = ["none", "ac"]\n'
                         '[[case]]\nrobot = "quadruped"\nbeta = 0.85\n'
                         '[[case]]\nrobot = "hexapod"\nstroke_mm = 40.0\n', "cases.toml")
    base, grid, cases = load_sweep_file(p)
    assert len(cases) == 2
    trials = expand_grid(base, grid, cases)
    got = [(t.config["robot"], t.config["beta"], t.config["stroke_mm"], t.config["pcrg"]) for t in trials]
    assert got == [("quadruped", 0.85, 60.0, "none"), ("quadruped", 0.85, 60.0, "ac"),
                   ("hexapod", 0.8, 40.0, "none"), ("hexapod", 0.8, 40.0, "ac")]
    assert trials[2].varied == {"robot": "hexapod", "stroke_mm": 40.0, "pcrg": "none"}
    assert load_sweep_file(_write(tmp_path, '[grid]\nbeta = [0.8]\n', "nocase.toml"))[2] is None
    with pytest.raises(CpgaitError, match="'pcrg' is both in \\[\\[case\\]\\] 2 and in \\[grid\\]"):
        expand_grid(base, grid, [{"robot": "hexapod"}, {"pcrg": "bfp"}])
    with pytest.raises(CpgaitError, match="\\[\\[case\\]\\] 1 key 'robott' is not a walk parameter"):
        expand_grid(base, grid, [{"robott": "hexapod"}])
    with pytest.raises(CpgaitError, match="zero trials"):
        expand_grid(base, grid, [])
    with pytest.raises(CpgaitError, match="array of tables"):
        load_sweep_file(_write(tmp_path, 'case = 3\n[grid]\nbeta = [0.8]\n', "badcase.toml"))


# --- the trial function -------------------------------------------------------------------------
def test_run_trial_statuses(monkeypatch):
    ok = run_trial(WalkConfig(duration_s=1.0).to_dict())
    assert ok["status"] == "ok" and ok["error"] is None and ok["wall_s"] > 0
    assert "config" not in ok["metrics"] and math.isfinite(ok["metrics"]["ssm_mean_mm"])
    bad = run_trial(WalkConfig(duration_s=1.0, stroke_mm=400.0).to_dict())   # beyond the legs' reach
    assert bad["status"] == "error" and "workspace" in bad["error"] and bad["metrics"] == {}

    import cpgait.pipeline.walk as walk
    real = walk.run_walk

    def fell(cfg, **kw):
        r = real(cfg, **kw)
        r.metrics["fell"] = True
        return r

    def boom(cfg, **kw):
        raise ZeroDivisionError("kaboom")

    monkeypatch.setattr(walk, "run_walk", fell)
    assert run_trial(WalkConfig(duration_s=1.0).to_dict())["status"] == "fell"
    monkeypatch.setattr(walk, "run_walk", boom)
    r = run_trial(WalkConfig(duration_s=1.0).to_dict())
    assert r["status"] == "error" and r["error"].startswith("ZeroDivisionError: kaboom")


# --- the store ----------------------------------------------------------------------------------
def test_store_round_trip_and_refusals(tmp_path):
    trials = expand_grid(QUICK, {"beta": [0.75, 0.85]})
    ids = [t.id for t in trials]
    s = Store.open_for_sweep(tmp_path / "s", sweep_id(ids), 2, {"grid": {"beta": [0.75, 0.85]}})
    res = {"status": "ok", "metrics": {"ssm_mean_mm": 1.5, "fell": False, "x": float("nan"), "config": {}},
           "error": None, "wall_s": 0.1}
    s.write(trials[1].id, 1, trials[1].config, res)
    with pytest.raises(CpgaitError, match="already in the store"):
        s.write(trials[1].id, 1, trials[1].config, res)
    s.close()
    again = Store.open_for_sweep(tmp_path / "s", sweep_id(ids), 2, {"grid": {"beta": [0.75, 0.85]}})
    assert again.done_ids() == {trials[1].id} and len(again) == 1
    (row,) = again.rows()
    assert row["config"] == trials[1].config and row["metrics"]["ssm_mean_mm"] == 1.5
    assert math.isnan(row["metrics"]["x"]) and "config" not in row["metrics"]
    again.close()
    other = expand_grid(QUICK, {"beta": [0.75, 0.8]})
    with pytest.raises(CpgaitError, match=r"different sweep.*\[grid\] beta: stored \[0.75, 0.85\], now \[0.75, 0.8\]"
                                          r".*refusing to mix.*new output folder"):
        Store.open_for_sweep(tmp_path / "s", sweep_id([t.id for t in other]), 2, {"grid": {"beta": [0.75, 0.8]}})
    (tmp_path / "busy").mkdir()
    (tmp_path / "busy" / "notes.txt").write_text("x")
    with pytest.raises(CpgaitError, match="other files but no results store"):
        Store.open_for_sweep(tmp_path / "busy", "abc", 1, {})
    with pytest.raises(CpgaitError, match="holds no results store"):
        Store.read(tmp_path / "busy")


def test_one_writer_at_a_time(tmp_path):
    first = Store.open_for_sweep(tmp_path / "s", "abc", 1, {})
    with pytest.raises(CpgaitError, match=f"another sweep \\(pid {os.getpid()}\\) is writing"):
        Store.open_for_sweep(tmp_path / "s", "abc", 1, {})
    Store.read(tmp_path / "s").close()   # readers are welcome
    first.close()
    Store.open_for_sweep(tmp_path / "s", "abc", 1, {}).close()


def test_store_killed_while_being_created_starts_again(tmp_path):
    (tmp_path / "s").mkdir()
    sqlite3.connect(str(tmp_path / "s" / STORE_FILE)).close()   # an empty file, as if killed at once
    s = Store.open_for_sweep(tmp_path / "s", "abc", 3, {})
    assert s.meta()["sweep_id"] == "abc" and s.n_trials() == 3
    s.close()


def test_group_table_matches_numpy():
    rng = np.random.default_rng(5)
    rows = []
    for i in range(40):
        robot, beta = ["quadruped", "hexapod"][i % 2], [0.75, 0.85][(i // 2) % 2]
        status = "error" if i % 13 == 0 else ("fell" if i % 7 == 0 else "ok")
        m = {} if status == "error" else {"ssm_mean_mm": float(rng.normal(10, 3)), "fell": status == "fell"}
        rows.append({"id": str(i), "status": status, "error": None, "wall_s": 0.0,
                     "config": {"robot": robot, "beta": beta, "df_mm": [0.0, 1.0]}, "metrics": m})
    table = group_table(rows, ["robot", "beta"], ["ssm_mean_mm", "fell"])
    assert len(table) == 4 and sum(g["n"] for g in table) == 40
    for g in table:
        members = [r for r in rows if r["config"]["robot"] == g["key"]["robot"] and r["config"]["beta"] == g["key"]["beta"]]
        x = np.array([r["metrics"]["ssm_mean_mm"] for r in members if r["status"] != "error"])
        st = g["stats"]["ssm_mean_mm"]
        assert st["count"] == len(x) and g["n"] == len(members)
        assert st["mean"] == pytest.approx(x.mean()) and st["std"] == pytest.approx(x.std(ddof=1))
        fell = [r["metrics"]["fell"] for r in members if r["status"] != "error"]
        assert g["stats"]["fell"]["mean"] == pytest.approx(np.mean(fell))
        assert g["status"].get("error", 0) == sum(r["status"] == "error" for r in members)
    flat = flat_row({**rows[1], "metrics": {"beta": 0.5, "ssm_mean_mm": 2.0}})
    assert flat["df_mm_0"] == 0.0 and flat["df_mm_1"] == 1.0
    assert flat["beta"] == rows[1]["config"]["beta"] and flat["metric_beta"] == 0.5 and flat["ssm_mean_mm"] == 2.0


# --- running ------------------------------------------------------------------------------------
def test_sweep_records_errors_goes_on_and_resumes_without_rerunning(tmp_path):
    trials = expand_grid(QUICK, {"stroke_mm": [40.0, 400.0], "beta": [0.75, 0.85]})   # 400 mm is unreachable
    store = run_sweep(trials, tmp_path / "r", workers=2, progress=False)
    rows = store.rows()
    store.close()
    assert [r["id"] for r in rows] == [t.id for t in trials]                           # each once, grid order
    by_stroke = {(r["config"]["stroke_mm"], r["config"]["beta"]): r for r in rows}
    assert all(by_stroke[(40.0, b)]["status"] == "ok" for b in (0.75, 0.85))
    assert all(by_stroke[(400.0, b)]["status"] == "error" and "workspace" in by_stroke[(400.0, b)]["error"]
               for b in (0.75, 0.85))
    stamps = {r["id"]: r["finished_utc"] for r in rows}

    def no_run(items):   # resuming a finished sweep must submit nothing
        items = list(items)
        assert items == []
        yield from ()

    ex = LocalExecutor(2)
    ex.run = no_run
    orig = executors.make_executor
    executors.make_executor = lambda *a, **k: ex
    try:
        again = run_sweep(trials, tmp_path / "r", workers=2, progress=False)
    finally:
        executors.make_executor = orig
    assert {r["id"]: r["finished_utc"] for r in again.rows()} == stamps
    again.close()


def crash_on_big_beta(config):
    """A trial function whose worker dies (as on a segfault) for beta > 0.8."""
    if config["beta"] > 0.8:
        os._exit(3)
    return run_trial(config)


def test_a_trial_that_kills_its_worker_is_an_error_and_the_rest_run():
    items = [(str(i), from_dict({**QUICK, "beta": b}).to_flat_dict()) for i, b in enumerate([0.75, 0.85, 0.78, 0.76])]
    got = dict(LocalExecutor(2, fn=crash_on_big_beta).run(items))
    assert set(got) == {"0", "1", "2", "3"}
    assert got["1"]["status"] == "error" and "worker process died" in got["1"]["error"]
    assert all(got[k]["status"] == "ok" for k in ("0", "2", "3"))


def test_a_stopped_pool_leaves_nothing_for_the_exit_handler():
    """A consumer that stops mid-sweep (a full disk, Ctrl-C) ends the pool, and its manager thread
    leaves concurrent.futures' exit list: Python 3.11 would write to its closed wake-up pipe at exit."""
    import concurrent.futures.process as cfp
    items = [(str(i), from_dict({**QUICK, "beta": b}).to_flat_dict()) for i, b in enumerate([0.75, 0.8, 0.85, 0.9])]
    before = set(cfp._threads_wakeups)
    run = LocalExecutor(2).run(items)
    next(run)
    run.close()   # GeneratorExit inside run(): the pool is terminated
    assert set(cfp._threads_wakeups) <= before


def test_ray_backend_matches_local(tmp_path):
    pytest.importorskip("ray")
    trials = expand_grid(QUICK, {"beta": [0.75, 0.85], "shape": ["bezier", "triangle"]})
    run_sweep(trials, tmp_path / "local", workers=2, progress=False).close()
    run_sweep(trials, tmp_path / "ray", workers=2, backend="ray", progress=False).close()
    assert _final(tmp_path / "ray") == _final(tmp_path / "local")


# --- the commands -------------------------------------------------------------------------------
def test_cli_sweep_results_and_refusal(tmp_path, capsys):
    grid = _write(tmp_path, '[base]\nduration_s = 1.0\n[grid]\nbeta = [0.75, 0.85]\nrobot = ["quadruped", "hexapod"]\n')
    out = tmp_path / "out"
    assert main(["sweep", str(grid), "--out", str(out), "--workers", "2", "--quiet"]) == 0
    capsys.readouterr()
    assert main(["results", str(out), "--group-by", "robot"]) == 0
    text = capsys.readouterr().out
    assert "4 of 4 trials done" in text and "quadruped" in text and "hexapod" in text
    assert main(["results", str(out), "--csv"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    header = lines[0].split(",")
    assert len(lines) == 5 and {"id", "status", "beta", "robot", "ssm_mean_mm", "metric_beta"} <= set(header)
    assert main(["results", str(out), "--group-by", "colour"]) == 2
    assert "'colour' is neither a configuration key nor a metric" in capsys.readouterr().err

    other = _write(tmp_path, '[base]\nduration_s = 1.0\n[grid]\nbeta = [0.75]\n', "other.toml")
    assert main(["sweep", str(other), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "different sweep" in err and "new output folder" in err and "--force" in err
    assert main(["sweep", str(_write(tmp_path, '[grid]\nbeta = []\n', "z.toml")), "--out", str(tmp_path / "z")]) == 2
    assert "zero trials" in capsys.readouterr().err and not (tmp_path / "z").exists()
    assert main(["sweep", str(grid), "--out", str(out), "--dry-run"]) == 0
    assert capsys.readouterr().out.strip().endswith("4 trials")


def test_change_from_baseline_matches_the_other_keys():
    from cpgait.experiments.tables import change_from_baseline, group_table
    rows = [{"status": "ok", "config": {"beta": b, "pcrg": c}, "metrics": {"ssm_mean_mm": m}}
            for b, c, m in [(0.75, "none", 50.0), (0.75, "ac", 60.0), (0.75, "ac", 62.0),
                            (0.85, "none", 100.0), (0.85, "ac", 103.0), (0.9, "ac", 7.0)]]
    groups = group_table(rows, ["beta", "pcrg"], ["ssm_mean_mm"])
    got = change_from_baseline(groups, "pcrg", "none", "ssm_mean_mm")
    assert [g["key"] for g in groups][:2] == [{"beta": 0.75, "pcrg": "none"}, {"beta": 0.75, "pcrg": "ac"}]
    assert got == [0.0, pytest.approx(22.0), 0.0, pytest.approx(3.0), None]   # beta 0.9 has no baseline
    assert change_from_baseline(groups, "beta", "0.75", "ssm_mean_mm")[2:4] == [pytest.approx(100.0), pytest.approx(4200 / 61)]
    with pytest.raises(CpgaitError, match="no group has pcrg = 'bfp'; its values: none, ac"):
        change_from_baseline(groups, "pcrg", "bfp", "ssm_mean_mm")
    with pytest.raises(CpgaitError, match="'robot' is not one of the --group-by keys"):
        change_from_baseline(groups, "robot", "quadruped", "ssm_mean_mm")


def test_cli_results_baseline(tmp_path, capsys):
    grid = _write(tmp_path, '[base]\nduration_s = 2.0\n[grid]\nbeta = [0.75, 0.85]\npcrg = ["none", "ac"]\n')
    out = tmp_path / "out"
    assert main(["sweep", str(grid), "--out", str(out), "--workers", "2", "--quiet"]) == 0
    capsys.readouterr()
    assert main(["results", str(out), "--group-by", "beta,pcrg", "--baseline", "pcrg=none"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[1].split()[-3:] == ["ssm_mean_mm", "vs", "pcrg=none"]
    cells = {(ln.split()[0], ln.split()[1]): ln.split() for ln in lines[3:7]}   # (beta, pcrg) -> cells
    for beta in ("0.75", "0.85"):
        none, ac = float(cells[beta, "none"][4]), float(cells[beta, "ac"][4])   # the ssm_mean_mm column
        assert cells[beta, "none"][-2] == "+0.0"
        assert float(cells[beta, "ac"][-2]) == pytest.approx(100 * (ac - none) / none, abs=0.2)
    for argv, needle in ((["--baseline", "pcrg=none"], "needs --group-by"),
                         (["--group-by", "beta,pcrg", "--baseline", "pcrg"], "KEY=VALUE"),
                         (["--group-by", "beta", "--baseline", "pcrg=none"], "not one of the --group-by keys")):
        assert main(["results", str(out), *argv]) == 2
        assert needle in capsys.readouterr().err


@pytest.mark.parametrize("name", ["sweep_small.toml", "sweep_conditions.toml"])
def test_example_grids_are_valid(name):
    p = Path(__file__).resolve().parents[1] / "examples" / name
    base, grid, cases = load_sweep_file(p)
    n_cases = 1 if cases is None else len(cases)
    assert len(expand_grid(base, grid, cases)) == n_cases * math.prod(len(v) for v in grid.values())
    json.dumps(grid)
