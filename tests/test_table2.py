"""``cpgait reproduce table2`` at reduced duration: the chapter's qualitative findings in MuJoCo."""

import csv

import pytest

from cpgait.cli import main


def _table(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return {(r["condition"], r["controller"]): r for r in rows}


@pytest.fixture(scope="module")
def table2(tmp_path_factory):
    out = tmp_path_factory.mktemp("t2") / "table2"
    assert main(["reproduce", "table2", "--quick", "--duration", "6", "--workers", "2", "--out", str(out)]) == 0
    return out, _table(out / "table2.csv")


@pytest.mark.physics
def test_table2_writes_its_files(table2):
    out, rows = table2
    for f in ("table2.csv", "table2.md", "table2.png", "summary.md", "results.sqlite"):
        assert (out / f).exists()
    assert len(rows) == 7 * 5
    md = (out / "table2.md").read_text()
    assert "31.7" in md and "78.3" in md  # the published values stand beside ours
    assert "95% CI" in md and "share of bound" in md


@pytest.mark.physics
def test_table2_gains_intervals_and_targets(table2):
    from cpgait.experiments.table2 import DEFAULT_TARGET_PCT
    _, rows = table2
    for (cond, k), r in rows.items():
        if k == "none":
            assert r["gain_pct"] in ("", "nan")
            continue
        g, lo, hi, target = (float(r[c]) for c in ("gain_pct", "gain_lo_pct", "gain_hi_pct", "target_pct"))
        assert lo <= g <= hi
        met = float(r["target_met"]) == 1.0
        assert met == (g >= target and lo > 0), (cond, k)
        share = float(r["bound_share"])
        assert 0.0 < share < 1.0   # no loop reaches the bound of the planned support
    # the chapter's gain where it gives one (AC at beta 0.75: 31.66 / 28.76 - 1), else the default
    bound_gain = float(rows[("Quadruped beta = 0.75", "ac")]["bound_gain_pct"])
    assert bound_gain > 10.1
    assert float(rows[("Quadruped beta = 0.75", "ac")]["target_pct"]) == pytest.approx(100 * (31.66 / 28.76 - 1), rel=1e-4)
    assert float(rows[("Quadruped beta = 0.75", "bfp")]["target_pct"]) == DEFAULT_TARGET_PCT


@pytest.mark.physics
def test_no_controller_makes_the_robot_fall(table2):
    _, rows = table2
    assert all(float(r["fell"]) == 0.0 for r in rows.values())


@pytest.mark.physics
def test_every_loop_raises_the_mean_margin_in_every_condition(table2):
    _, rows = table2
    conditions = {c for c, _ in rows}
    for cond in conditions:
        base = float(rows[(cond, "none")]["ssm_mean_mm"])
        for k in ("bfp", "ac", "cc"):
            assert float(rows[(cond, k)]["ssm_mean_mm"]) > base, (cond, k)


@pytest.mark.physics
def test_margin_grows_with_beta(table2):
    _, rows = table2
    for lo, hi in (("Quadruped beta = 0.75", "Quadruped beta = 0.85"), ("Hexapod beta = 0.5", "Hexapod beta = 0.8")):
        for k in ("bfp", "ac", "cc", "none"):
            assert float(rows[(hi, k)]["ssm_mean_mm"]) > float(rows[(lo, k)]["ssm_mean_mm"]), (lo, hi, k)


def test_table2_flags_are_refused_elsewhere(tmp_path, capsys):
    assert main(["reproduce", "fig9", "--repeats", "2", "--out", str(tmp_path / "x")]) == 2
    assert "only for reproduce table2" in capsys.readouterr().err


def test_table2_bad_repeats(tmp_path, capsys):
    assert main(["reproduce", "table2", "--repeats", "0", "--out", str(tmp_path / "x")]) == 2
    assert "--repeats" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


@pytest.mark.physics
def test_every_loop_raises_the_margin_of_the_marginal_crawl(table2):
    # the condition the loop exists for: the quadruped crawl at beta 0.75 sits at McGhee's limit and
    # rocks onto its diagonals without control
    _, rows = table2
    base = float(rows[("Quadruped beta = 0.75", "none")]["ssm_mean_mm"])
    for k in ("bfp", "ac", "cc"):
        assert float(rows[("Quadruped beta = 0.75", k)]["ssm_mean_mm"]) > 1.05 * base, k
