"""``cpgait walk --backend ssc32 --dry-run``: the same walk, sent to a (simulated) servo board."""

import json


from cpgait.backends.ssc32.transport import dry_run_moves
from cpgait.backends.ssc32.calibration import default_calibration_path, load_calibration
from cpgait.cli import main
from cpgait.io import read_csv
from cpgait.legs import JOINTS, leg_names


def test_dry_run_walk_writes_the_pulses_it_traces(tmp_path):
    dry = tmp_path / "bytes.txt"
    out = tmp_path / "walk"
    rc = main(["walk", "--backend", "ssc32", "--dry-run", str(dry), "--duration", "2", "--quiet", "--out", str(out)])
    assert rc == 0
    m = json.loads((out / "metrics.json").read_text())
    assert m["backend"] == "ssc32" and m["ssc32_range_clamps"] == 0 and m["steps_done"] == 101
    assert m["config"]["run"]["control_hz"] == 50.0  # the ssc32 default rate
    assert m["config"]["hardware"]["baud"] == 115200 and m["config"]["hardware"]["dry_run"] == str(dry)  # resolved
    cols = read_csv(out / "trace.csv")
    cal = load_calibration(default_calibration_path("quadruped"))
    moves = [mv for _, mv in dry_run_moves(dry) if mv.time_ms == 20]  # the walk's group moves
    assert len(moves) >= 100
    last = moves[-1].pulses_us
    for leg in leg_names(4):
        for joint in JOINTS:
            ch = cal.joint(leg, joint).channel
            assert last[ch] == cols[f"pulse_{leg}_{joint}"][-1]
    # every pulse sent lies inside the calibrated range
    for mv in moves:
        for leg in leg_names(4):
            for joint in JOINTS:
                jc = cal.joint(leg, joint)
                assert jc.min_us <= mv.pulses_us[jc.channel] <= jc.max_us


def test_ssc32_walk_bad_port_is_one_line(tmp_path, capsys):
    out = tmp_path / "x"
    assert main(["walk", "--backend", "ssc32", "--port", "/dev/does-not-exist", "--quiet", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert "does not exist" in err and "\n" not in err
    assert not out.exists()
