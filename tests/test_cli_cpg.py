"""``cpgait cpg`` and ``cpgait gaits``: outputs and bad input."""

import numpy as np
import pytest

from cpgait.cli import main
from cpgait.io import read_csv
from cpgait.legs import leg_names


def test_cpg_writes_csv_and_png(tmp_path):
    out = tmp_path / "run"
    assert main(["cpg", "--legs", "6", "--gait", "wave", "--beta", "0.5", "--duration", "4", "--out", str(out)]) == 0
    cols = read_csv(out / "oscillators.csv")
    for leg in leg_names(6):
        for p in ("x", "y", "phase", "cphase", "stance", "beta"):
            assert f"{p}_{leg}" in cols
    assert len(cols["t"]) == 401
    assert set(np.unique(cols["stance_LF"])) <= {0.0, 1.0}
    assert (out / "phases.png").stat().st_size > 10000


def test_cpg_switch(tmp_path):
    out = tmp_path / "sw"
    rc = main(["cpg", "--gait", "trot", "--switch-to", "wave", "--switch-at", "3", "--switch-beta", "0.8",
               "--transition", "1", "--duration", "8", "--out", str(out)])
    assert rc == 0
    cols = read_csv(out / "oscillators.csv")
    # after the switch the support fraction of every leg is the new beta
    late = cols["t"] > 6
    assert cols["stance_LF"][late].mean() == pytest.approx(0.8, abs=0.03)
    # the walk's rule: each leg takes the new beta at its own first touch-down after the switch
    # (raw phase wrapping to 0, where the companded phase is 0 whatever beta), not all at once
    firsts = []
    for leg in leg_names(4):
        beta, phase = cols[f"beta_{leg}"], cols[f"phase_{leg}"]
        k = int(np.argmax(beta == 0.8))
        assert np.all(beta[:k] == 0.5) and np.all(beta[k:] == 0.8) and cols["t"][k] >= 3.0
        assert phase[k] < phase[k - 1] - 0.5   # a touch-down
        assert not np.any(np.diff(phase[(cols["t"] >= 3.0) & (np.arange(len(phase)) < k)]) < -0.5)
        assert cols["cphase_" + leg][k] < 0.05    # companded phase continuous through 0
        firsts.append(cols["t"][k])
    assert len(set(firsts)) > 1   # the trot's two pairs touch down half a cycle apart


@pytest.mark.parametrize("argv,needle", [
    (["--beta", "1.5"], "beta"),
    (["--beta", "0"], "beta"),
    (["--gait", "crawl", "--beta", "0.6"], "range"),
    (["--frequency", "0"], "--frequency"),
    (["--dt", "-1"], "--dt"),
    (["--frequency", "inf"], "not finite"),
    (["--gait", "nope"], "known: wave"),
    (["--legs", "5"], "legs"),
    (["--legs", "2"], "legs"),
    (["--gait", "tripod"], "6 legs"),
    (["--switch-to", "trot"], "together"),
    (["--switch-beta", "0.6"], "needs a gait switch"),
    (["--duration", "1e5", "--dt", "0.001"], "at most"),
    (["--temporal", "uv", "--switch-to", "trot", "--switch-at", "1"], "coupled"),
])
def test_bad_input_is_one_line_and_writes_nothing(tmp_path, capsys, argv, needle):
    out = tmp_path / "never"
    assert main(["cpg", *argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert needle in err and "\n" not in err
    assert not out.exists()


def test_existing_folder_needs_force(tmp_path, capsys):
    out = tmp_path / "o"
    out.mkdir()
    (out / "keep.txt").write_text("x")
    assert main(["cpg", "--duration", "1", "--out", str(out)]) == 2
    assert (out / "keep.txt").exists()
    assert main(["cpg", "--duration", "1", "--out", str(out), "--force"]) == 0
    assert not (out / "keep.txt").exists()


def test_unwritable_folder(tmp_path, capsys):
    import os
    if os.geteuid() == 0:
        target = "/proc/cpgait-out"  # not writable even for root
    else:
        ro = tmp_path / "ro"
        ro.mkdir()
        ro.chmod(0o500)
        target = str(ro / "x")
    assert main(["cpg", "--duration", "1", "--out", target]) == 2
    assert "not writable" in capsys.readouterr().err


def test_gaits_lists_every_gait(capsys):
    from cpgait.gaits import gait_names
    assert main(["gaits"]) == 0
    out = capsys.readouterr().out
    for g in gait_names():
        assert g in out
