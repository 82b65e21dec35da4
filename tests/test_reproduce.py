"""`cpgait reproduce` at reduced size (quick=True): every reproduction writes its CSV, PNG and a
summary that quotes the chapter's claim from the data file; the figures are consistent with the
CSVs; table1's ripple falls with iterations at K = 25."""

from __future__ import annotations

import json

import numpy as np
import pytest

from cpgait.cli import main
from cpgait.cli.reproduce import REGISTRY, experiment
from cpgait.errors import CpgaitError
from cpgait.experiments.common import chapter_claims
from cpgait.io import read_csv


def _check_outputs(out, rec, name):
    claims = chapter_claims()
    assert rec["claim"] == claims[name]["claim"]
    md = (out / "summary.md").read_text()
    assert claims[name]["claim"] in md and "**Ours:**" in md and "**Verdict:**" in md
    assert json.loads((out / "summary.json").read_text())["name"] == name
    for f in rec["files"]:
        assert (out / f).stat().st_size > 0, f
    assert any(f.endswith(".png") for f in rec["files"]) and any(f.endswith(".csv") for f in rec["files"])
    assert rec["verdict"].split(":")[0] in ("agrees", "partly", "disagrees", "inconclusive")


def test_every_registered_reproduction_has_a_claim_and_a_run():
    claims = chapter_claims()
    for name in REGISTRY:
        mod = experiment(name)
        assert callable(mod.run)
        assert mod.NAME in claims
    with pytest.raises(CpgaitError, match="unknown reproduction"):
        experiment("fig99")


def test_table1_quick(tmp_path):
    from cpgait.experiments import table1

    rec = table1.run(tmp_path, quick=True, seeds=2)
    _check_outputs(tmp_path, rec, "table1")
    t = read_csv(tmp_path / "table1.csv")
    assert list(t["K"]) == [6, 8, 18, 25, 25]
    assert t["iterations"][4] == 4 * t["iterations"][3]
    assert t["rms_mm"][4] < t["rms_mm"][3]                 # ripple falls from "2M" to "8M" at K = 25
    assert np.all(t["ripple_harmonic"] >= 2)
    paths = read_csv(tmp_path / "fig8_paths.csv")
    for k in range(1, 6):                                   # every network's path stays near the target
        dev = np.hypot(paths[f"NN{k}_x_mm"] - paths["target_x_mm"], paths[f"NN{k}_z_mm"] - paths["target_z_mm"])
        assert np.sqrt(np.mean(dev ** 2)) == pytest.approx(t["rms_mm"][k - 1], rel=0.5)
        assert dev.max() < 10.0


def test_ripple_metrics_find_an_injected_ripple():
    from cpgait.experiments.table1 import ripple_metrics

    s = np.arange(1000) / 1000
    target = np.stack([np.cos(2 * np.pi * s), np.sin(2 * np.pi * s)], -1) * 0.02
    ripple = 0.001 * np.stack([np.sin(2 * np.pi * 11 * s), np.zeros_like(s)], -1)
    m = ripple_metrics(target + ripple, target)
    assert m["ripple_harmonic"] == 11
    assert m["rms_mm"] == pytest.approx(1e3 * 0.001 / np.sqrt(2), rel=1e-6)


def test_fig5_quick(tmp_path):
    from cpgait.experiments import fig5

    rec = fig5.run(tmp_path, quick=True)
    _check_outputs(tmp_path, rec, "fig5")
    c = read_csv(tmp_path / "fig5.csv")
    for k in ("uv", "ctrnn", "ramp"):
        assert c[f"lms_pct_{k}"][-1] < c[f"lms_pct_{k}"][0]    # every reference trains
        assert rec["final_lms_pct"][k] == pytest.approx(c[f"lms_pct_{k}"][-1], rel=1e-5)
    assert rec["ranking"][-1] == "ramp"                       # the ramp is slowest (the chapter's finding)


def test_fig6_quick(tmp_path):
    from cpgait.experiments import fig6

    rec = fig6.run(tmp_path, quick=True)
    _check_outputs(tmp_path, rec, "fig6")
    c = read_csv(tmp_path / "fig6.csv")
    assert c["mode"][0] == 1.0 and c["mode"][-1] == 3.0
    nets = rec["networks"]
    assert nets["low error"]["training_lms_pct"] < nets["fit"]["training_lms_pct"]
    assert np.all(c["modulation_error_fit"] >= 0)


def test_fig9_quick(tmp_path):
    from cpgait.experiments import fig9

    rec = fig9.run(tmp_path, quick=True)
    _check_outputs(tmp_path, rec, "fig9")
    c = read_csv(tmp_path / "fig9.csv")
    np.testing.assert_allclose(c["mag_normalised_LF"], 1.0, atol=1e-9)
    assert rec["magnitude"]["raw"]["max_relative_excursion"] > 0.01
    assert rec["final_lock_error_cycles"] < 0.01


@pytest.mark.physics
def test_fig10_quick(tmp_path):
    from cpgait.experiments import fig10

    rec = fig10.run(tmp_path, quick=True)
    _check_outputs(tmp_path, rec, "fig10")
    c = read_csv(tmp_path / "fig10.csv")
    assert "acc_ffnn_LF_z" in c and "acc_parametric_RH_z" in c


def test_cli_reproduce_and_bad_input(tmp_path, capsys):
    out = tmp_path / "f9"
    assert main(["reproduce", "fig9", "--out", str(out), "--quick"]) == 0
    assert (out / "summary.md").exists()
    assert main(["reproduce", "fig9", "--out", str(out), "--quick"]) == 2          # not empty, no --force
    assert "--force" in capsys.readouterr().err
    assert main(["reproduce", "fig9", "--out", str(out), "--quick", "--force"]) == 0
    assert main(["reproduce", "nope", "--out", str(tmp_path / "x")]) == 2
    assert "unknown reproduction" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()
