"""``cpgait optimize`` with lists of objectives (issue 28): NSGA-II finds the Pareto front, written as
pareto.csv (checked against a brute-force dominance test of history.csv), pareto.png and one
``--config`` file per front point (each re-runs to the same metrics); ``cpgait results --pareto``;
resuming gives what an uninterrupted search gives; bad objective tables are refused in one line."""

import csv
import json
import sys
from pathlib import Path

import pytest

import cpgait
from cpgait.cli import main
from cpgait.experiments.search_space import load_space
from cpgait.experiments.store import Store

SPACE = """
[base]
robot = "quadruped"
backend = "kinematic"
duration_s = 4.0
[space]
frequency_hz = [0.3, 1.2]
stroke_mm = [20.0, 90.0]
[objective]
maximize = ["speed_mps", "ssm_mean_mm"]
[[constraint]]
metric = "ssm_min_mm"
op = ">="
value = 5.0
"""
OBJECTIVES = {"speed_mps": 1.0, "ssm_mean_mm": 1.0}   # metric -> +1 maximised
ARGS = ["--budget", "16", "--popsize", "8", "--workers", "2", "--quiet"]


def write(tmp_path, text, name="space.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def dominates(a: dict, b: dict) -> bool:
    """``a`` at least as good as ``b`` in every objective and better in one (each in its direction)."""
    ge = [OBJECTIVES[m] * (a[m] - b[m]) >= 0 for m in OBJECTIVES]
    gt = [OBJECTIVES[m] * (a[m] - b[m]) > 0 for m in OBJECTIVES]
    return all(ge) and any(gt)


@pytest.fixture(scope="module")
def search(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("pareto")
    out = tmp / "front"
    assert main(["optimize", str(write(tmp, SPACE)), "--out", str(out), *ARGS]) == 0
    return tmp, out


def test_pareto_csv_is_the_non_dominated_feasible_set_of_the_history(search):
    _tmp, out = search
    history = read_csv(out / "history.csv")
    assert len(history) == 16 and {"speed_mps", "ssm_mean_mm", "constraint:ssm_min_mm"} <= set(history[0])
    feasible = [{**h, **{m: float(h[m]) for m in OBJECTIVES}} for h in history if h["feasible"] == "1"]
    assert all(float(h["constraint:ssm_min_mm"]) >= 5.0 for h in feasible)
    expected = {int(h["evaluation"]) for h in feasible if not any(dominates(o, h) for o in feasible)}
    front = read_csv(out / "pareto.csv")
    assert list(front[0])[:5] == ["evaluation", "generation", "trial", "frequency_hz", "stroke_mm"]
    got = {int(r["evaluation"]) for r in front}
    rows = {int(h["evaluation"]): h for h in history}
    point = lambda e: (rows[e]["frequency_hz"], rows[e]["stroke_mm"])   # noqa: E731
    # equal configurations share a trial: the front keeps one evaluation of each
    assert got <= expected and {point(e) for e in got} == {point(e) for e in expected} and len(got) >= 2
    assert len({r["trial"] for r in front}) == len(front)
    speeds = [float(r["speed_mps"]) for r in front]
    assert speeds == sorted(speeds, reverse=True)   # by the first objective, best first
    for r in front:   # the front's values are the history's, at more digits
        for m in OBJECTIVES:
            assert float(r[m]) == pytest.approx(float(rows[int(r["evaluation"])][m]), rel=1e-5)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["directions"] == ["maximize", "maximize"] and summary["objectives"] == list(OBJECTIVES)
    assert [t["evaluation"] for t in summary["best_trials"]] == [int(r["evaluation"]) for r in front]
    png = (out / "pareto.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000
    assert not (out / "best.toml").exists()
    assert sorted(p.name for p in (out / "pareto").iterdir()) == sorted(Path(r["config"]).name for r in front)


def test_each_front_point_reruns_with_walk_config_to_the_same_metrics(search):
    tmp, out = search
    front = read_csv(out / "pareto.csv")
    with Store.read(out) as s:
        stored = {r["id"]: r["metrics"] for r in s.rows()}
    for r in (front[0], front[-1]):
        run = tmp / f"rerun_{r['evaluation']}"
        assert main(["walk", "--config", str(out / r["config"]), "--out", str(run), "--quiet"]) == 0
        m = json.loads((run / "metrics.json").read_text())
        want = stored[r["trial"]]
        assert {k: m[k] for k in want} == want   # every metric, to the last digit
        assert m["speed_mps"] == pytest.approx(float(r["speed_mps"]), rel=1e-11)


def test_results_lists_the_front_and_picks_one_point_by_sort(search, capsys):
    tmp, out = search
    front = read_csv(out / "pareto.csv")
    capsys.readouterr()
    assert main(["results", str(out), "--pareto", "--csv"]) == 0
    listed = list(csv.DictReader(capsys.readouterr().out.splitlines()))
    assert {r["id"] for r in listed} == {r["trial"] for r in front}
    assert all(r["pareto"] == "True" and r["feasible"] == "True" for r in listed)
    assert main(["results", str(out)]) == 0
    table = capsys.readouterr().out.splitlines()
    assert "pareto" in table[1] and "speed_mps" in table[1] and len(table) == 3 + 16   # title, header, rule
    col = table[1].split().index("pareto")
    marks = [line.split()[col] for line in table[3:]]
    assert marks == ["True"] * len(front) + ["False"] * (16 - len(front))   # the front first
    assert main(["results", str(out), "--best"]) == 2
    assert "Pareto search" in capsys.readouterr().err
    assert main(["results", str(out), "--pareto", "--sort", "ssm_mean_mm", "--desc", "--best"]) == 0
    toml = tmp / "safest.toml"
    toml.write_text(capsys.readouterr().out)
    safest = max(front, key=lambda r: float(r["ssm_mean_mm"]))
    from cpgait.pipeline.config import load_config, resolve
    assert resolve(load_config(toml)) == resolve(load_config(out / safest["config"]))


def test_a_resumed_search_is_the_uninterrupted_one_and_runs_nothing_twice(search, tmp_path):
    _tmp, whole = search
    space = write(tmp_path, SPACE)
    out = tmp_path / "halves"
    assert main(["optimize", str(space), "--out", str(out), "--budget", "8", "--popsize", "8", "--workers", "2",
                 "--quiet"]) == 0
    with Store.read(out) as s:
        before = {r["id"]: r["finished_utc"] for r in s.rows()}
    assert main(["optimize", str(space), "--out", str(out), *ARGS]) == 0
    with Store.read(out) as s:
        after = {r["id"]: r["finished_utc"] for r in s.rows()}
    assert all(after[k] == v for k, v in before.items()) and len(after) > len(before)
    assert (out / "history.csv").read_text() == (whole / "history.csv").read_text()
    assert (out / "pareto.csv").read_text() == (whole / "pareto.csv").read_text()


def test_an_interruption_inside_a_generation_resumes_with_its_asked_candidates(search, tmp_path, monkeypatch):
    """Ctrl-C after NSGA-II asked the second generation (saved) and before it ran: the same command
    runs those candidates, and the search ends as the uninterrupted one."""
    import cpgait.experiments.optimize as opt
    _tmp, whole = search
    real = opt._evaluate_generation

    def interrupted(space, cands, store, executor, first_index, gen):
        if gen == 1:
            raise KeyboardInterrupt
        return real(space, cands, store, executor, first_index, gen)

    space, out = write(tmp_path, SPACE), tmp_path / "interrupted"
    monkeypatch.setattr(opt, "_evaluate_generation", interrupted)
    with pytest.raises(KeyboardInterrupt):
        cpgait.optimize(space, out, budget=16, popsize=8, workers=2, progress=False)
    assert len(read_csv(out / "history.csv")) == 8 and (out / "pareto.csv").exists()   # the first generation's outputs
    monkeypatch.setattr(opt, "_evaluate_generation", real)
    record = cpgait.optimize(space, out, budget=16, popsize=8, workers=2, progress=False)
    assert record["evaluations"] == 16
    assert (out / "history.csv").read_text() == (whole / "history.csv").read_text()


def png_width(path) -> int:
    return int.from_bytes(Path(path).read_bytes()[16:20], "big")   # the IHDR chunk's width


def test_three_objectives_through_the_library_one_field_allowed(search, tmp_path):
    import tomllib
    spec = tomllib.loads(SPACE.replace("stroke_mm = [20.0, 90.0]\n", "").replace(
        'maximize = ["speed_mps", "ssm_mean_mm"]', 'maximize = ["speed_mps", "ssm_mean_mm"]\nminimize = ["distance_m"]'))
    record = cpgait.optimize(spec, tmp_path / "three", budget=8, popsize=8, workers=1, progress=False)
    assert record["directions"] == ["maximize", "maximize", "minimize"] and record["evaluations"] == 8
    front = read_csv(tmp_path / "three" / "pareto.csv")
    assert {"speed_mps", "ssm_mean_mm", "distance_m"} <= set(front[0]) and len(front) == len(record["best_trials"])
    # one panel per pair of objectives: three side by side, each as wide as the two-objective plot's one
    assert png_width(tmp_path / "three" / "pareto.png") > 2.5 * png_width(search[1] / "pareto.png")


@pytest.mark.parametrize("edit,needle", [
    (('maximize = ["speed_mps", "ssm_mean_mm"]', 'maximize = ["sped_mps", "ssm_mean_mm"]'),
     "[objective] maximize 'sped_mps': not a metric of this walk; known:"),
    (('maximize = ["speed_mps", "ssm_mean_mm"]', 'metric = "speed_mps"\nmaximize = ["speed_mps", "ssm_mean_mm"]'),
     "[objective] metric: unknown key; known: maximize, minimize, aggregate"),
    (('maximize = ["speed_mps", "ssm_mean_mm"]', 'maximize = []\nminimize = ["ssm_mean_mm", "distance_m"]'),
     "[objective] maximize = []: an empty list"),
    (('maximize = ["speed_mps", "ssm_mean_mm"]', 'maximize = ["speed_mps"]\nminimize = ["speed_mps"]'),
     "[objective] minimize: 'speed_mps' is in both maximize and minimize"),
    (('maximize = ["speed_mps", "ssm_mean_mm"]', 'maximize = ["speed_mps", "speed_mps"]'),
     "[objective] maximize: 'speed_mps' is twice in maximize"),
    (('maximize = ["speed_mps", "ssm_mean_mm"]', 'maximize = ["speed_mps"]'),
     "[objective]: a Pareto front needs at least 2 objectives, 1 given (speed_mps)"),
    (('maximize = ["speed_mps", "ssm_mean_mm"]', 'maximize = ["speed_mps"]\nminimize = "distance_m"'),
     "[objective] minimize = 'distance_m': with a list in the other, minimize is a list of metric names too"),
    (('maximize = ["speed_mps", "ssm_mean_mm"]', 'maximize = ["speed_mps", 3]'),
     "[objective] maximize = ['speed_mps', 3]: 3 is not a metric name"),
])
def test_bad_objective_lists_get_one_line_and_write_nothing(tmp_path, capsys, edit, needle):
    assert edit[0] in SPACE
    p = write(tmp_path, SPACE.replace(*edit))
    out = tmp_path / "out"
    assert main(["optimize", str(p), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("cpgait optimize: error:") and needle in err, err
    assert not out.exists()


def test_without_pymoo_a_pareto_search_says_which_extra_to_install(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "pymoo", None)   # `import pymoo` raises ImportError
    out = tmp_path / "out"
    assert main(["optimize", str(write(tmp_path, SPACE)), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "needs pymoo" in err and "cpgait[pareto]" in err and not out.exists()


def test_the_pareto_example_parses_as_speed_against_cost_of_transport():
    s = load_space(Path(__file__).resolve().parents[1] / "examples" / "pareto_crawl.toml")
    assert s.multi and s.objectives == (("speed_mps", 1.0), ("cost_of_transport", -1.0)) and s.constraints


def test_a_single_objective_search_and_the_cli_never_import_pymoo(tmp_path):
    import subprocess
    single = write(tmp_path, SPACE.replace('maximize = ["speed_mps", "ssm_mean_mm"]', 'maximize = "speed_mps"'))
    code = ("import sys, cpgait.cli, cpgait.experiments.optimize as o; cpgait.cli.build_parser(); "
            f"s = o.load_space({str(single)!r}); o.evaluate(s, [{{'speed_mps': 1.0, 'ssm_min_mm': 9.0}}]); "
            "print(sorted(m for m in sys.modules if m.split('.')[0] == 'pymoo'))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
