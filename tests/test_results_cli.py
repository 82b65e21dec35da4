"""``cpgait results`` and ``cpgait optimize`` / ``sweep`` as an Optuna user expects them (issue 28):
sorting, the top trials, chosen columns, an optimisation's objective and feasibility, the best trial
as a ``--config`` file, ``--set`` over the base, and the messages of a refused or finished folder.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from cpgait.cli import main

SEARCH = """
[base]
robot = "quadruped"
duration_s = 3.0

[space]
frequency_hz = [0.3, 1.5]
stroke_mm = [20.0, 90.0]

[objective]
maximize = "speed_mps"

[[constraint]]
metric = "ssm_min_mm"
op = ">="
value = 0.0
"""


@pytest.fixture(scope="module")
def search(tmp_path_factory) -> tuple[Path, Path]:
    folder = tmp_path_factory.mktemp("opt")
    space = folder / "search.toml"
    space.write_text(SEARCH)
    out = folder / "out"
    assert main(["optimize", str(space), "--out", str(out), "--budget", "8", "--workers", "1", "--quiet"]) == 0
    return space, out


def _table(text: str) -> tuple[list[str], list[list[str]]]:
    lines = [ln for ln in text.strip().splitlines() if ln.strip()]
    i = next(k for k, ln in enumerate(lines) if ln.startswith("id "))
    header = lines[i].split()
    return header, [ln.split() for ln in lines[i + 2:]]


def test_an_optimisation_shows_its_objective_and_feasibility_best_first(search, capsys):
    _space, out = search
    assert main(["results", str(out)]) == 0
    text = capsys.readouterr().out
    assert "optimisation" in text.splitlines()[0] and "sweep" not in text.splitlines()[0]
    header, rows = _table(text)
    assert {"objective", "feasible"} <= set(header) and len(rows) == 8
    obj = [float(r[header.index("objective")]) for r in rows if r[header.index("feasible")] == "True"]
    assert obj == sorted(obj, reverse=True) and obj   # maximize: the best first


def test_sort_desc_top_and_columns(search, capsys):
    _space, out = search
    assert main(["results", str(out), "--sort", "stroke_mm", "--desc", "--top", "3",
                 "--columns", "stroke_mm,speed_mps"]) == 0
    header, rows = _table(capsys.readouterr().out)
    assert header == ["id", "status", "stroke_mm", "speed_mps"] and len(rows) == 3
    strokes = [float(r[2]) for r in rows]
    assert strokes == sorted(strokes, reverse=True)
    assert main(["results", str(out), "--sort", "stroke_mm", "--asc"]) == 0
    _h, rows = _table(capsys.readouterr().out)
    assert [float(r[_h.index("stroke_mm")]) for r in rows] == sorted(float(r[_h.index("stroke_mm")]) for r in rows)
    assert main(["results", str(out), "--desc"]) == 2
    assert "--sort" in capsys.readouterr().err
    assert main(["results", str(out), "--sort", "nope"]) == 2
    assert main(["results", str(out), "--top", "0"]) == 2


def test_a_value_below_the_column_s_precision_prints_as_zero(search, capsys):
    from cpgait.cli.results import _shown
    assert _shown(-8.3e-14, 0.05) == 0.0 and _shown(0.0499, 0.05) == 0.0499 and _shown(-3e-5, 0.05) == -3e-5 and _shown(-2e-6, 0.05) == 0.0
    _space, out = search
    assert main(["results", str(out), "--columns", "heading_drift_rad,speed_mps"]) == 0
    header, rows = _table(capsys.readouterr().out)
    assert not any(re.search(r"e-1\d", r[2]) for r in rows)   # a straight walk's drift: 0, not -8e-14


def test_best_prints_a_config_that_reruns_the_best_trial(search, tmp_path, capsys):
    _space, out = search
    assert main(["results", str(out), "--best"]) == 0
    toml = tmp_path / "best.toml"
    toml.write_text(capsys.readouterr().out)
    best = json.loads((out / "summary.json").read_text())
    assert main(["walk", "--config", str(toml), "--out", str(tmp_path / "run"), "--quiet"]) == 0
    speed = json.loads((tmp_path / "run" / "metrics.json").read_text())["speed_mps"]
    assert speed == pytest.approx(best["best"]["objective"], abs=1e-12)


def test_set_overrides_the_base_of_a_search_and_of_a_sweep(search, tmp_path, capsys):
    space, _out = search
    out = tmp_path / "opt"
    assert main(["optimize", str(space), "--out", str(out), "--budget", "4", "--workers", "1", "--quiet",
                 "--set", "robot=hexapod", "--set", "duration_s=1.5"]) == 0
    assert main(["results", str(out), "--columns", "robot,duration_s"]) == 0
    _h, rows = _table(capsys.readouterr().out)
    assert {(r[2], r[3]) for r in rows} == {("hexapod", "1.5")}
    grid = tmp_path / "grid.toml"
    grid.write_text('[base]\nduration_s = 1.0\n\n[grid]\nbeta = [0.8, 0.9]\n')
    assert main(["sweep", str(grid), "--out", str(tmp_path / "sw"), "--workers", "1", "--quiet",
                 "--set", "robot=hexapod"]) == 0
    assert main(["results", str(tmp_path / "sw"), "--columns", "robot,beta"]) == 0
    _h, rows = _table(capsys.readouterr().out)
    assert sorted((r[2], r[3]) for r in rows) == [("hexapod", "0.8"), ("hexapod", "0.9")]
    for bad, words in ((["--set", "durration_s=1"], "did you mean duration_s"), (["--set", "duration_s=-1"], "out of range"),
                       (["--set", "duration_s"], "KEY=VALUE")):
        assert main(["optimize", str(space), "--out", str(tmp_path / "never"), *bad]) == 2
        assert words in capsys.readouterr().err
    assert not (tmp_path / "never").exists()


def test_a_folder_of_another_optimisation_is_refused_naming_force_and_nothing_is_written(search, tmp_path, capsys):
    space, out = search
    other = tmp_path / "other.toml"
    other.write_text(SEARCH.replace("[0.3, 1.5]", "[0.3, 1.4]"))
    before = sorted((p.name, p.stat().st_mtime_ns) for p in out.iterdir())
    assert main(["optimize", str(other), "--out", str(out), "--budget", "8", "--workers", "1", "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert "different optimisation" in err and "--force" in err and "nothing was written" in err
    assert "what was written" not in err
    assert sorted((p.name, p.stat().st_mtime_ns) for p in out.iterdir()) == before


def test_a_budget_below_what_is_done_says_so(search, capsys):
    space, out = search
    assert main(["optimize", str(space), "--out", str(out), "--budget", "4", "--workers", "1"]) == 0
    err = capsys.readouterr().err
    assert "holds 8 evaluations already, --budget 4: nothing to run" in err
    assert "0/4" not in err and "eval/s" not in err   # no empty progress bar


def test_the_convergence_plot_counts_generations_in_whole_numbers(tmp_path, monkeypatch):
    import cpgait.plots as plots
    from matplotlib.ticker import MaxNLocator

    seen = {}
    monkeypatch.setattr(plots, "_save", lambda fig, path, *a, **k: seen.setdefault("fig", fig))
    plots.plot_convergence(tmp_path / "c.png", [0, 1, 2], [0.1, 0.2, 0.25], [0.05, 0.1, 0.2])
    ax = seen["fig"].axes[0]
    seen["fig"].canvas.draw()
    locator = ax.xaxis.get_major_locator()
    assert isinstance(locator, MaxNLocator)
    assert all(float(t).is_integer() for t in ax.get_xticks())


def test_the_examples_ship_in_the_package_and_copy_out(tmp_path, capsys):
    from cpgait.cli.examples import FOLDER, example_files

    assert "cpgait" in FOLDER.parts and FOLDER.is_dir()   # inside the installed package
    names = {str(f) for f in example_files()}
    assert {"sweep_small.toml", "optimize_fast_crawl.toml", "rl/train_cma_linear.py", "rl/train_ppo.py"} <= names
    assert main(["examples", "--list"]) == 0
    listing = capsys.readouterr().out
    assert all(n in listing for n in names)
    assert main(["examples", "--copy", str(tmp_path / "ex")]) == 0
    assert {str(p.relative_to(tmp_path / "ex")) for p in (tmp_path / "ex").rglob("*") if p.is_file()} == names
    (tmp_path / "ex" / "sweep_small.toml").write_text("# mine\n")
    assert main(["examples", "--copy", str(tmp_path / "ex")]) == 2   # nothing overwritten without --force
    assert (tmp_path / "ex" / "sweep_small.toml").read_text() == "# mine\n"
    assert main(["sweep", str(tmp_path / "ex" / "sweep_conditions.toml"), "--out", str(tmp_path / "s"), "--dry-run"]) == 0
