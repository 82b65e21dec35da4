"""The SSC-32 backend against a pseudo-terminal that plays the board (tests/fake_ssc32.py)."""

from __future__ import annotations

import copy
import sys
import threading
import time
import warnings
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from fake_ssc32 import FakeSsc32  # noqa: E402

from cpgait.backends.ssc32.driver import SafetyClampWarning, Ssc32Backend, open_ssc32, ramp_pulses  # noqa: E402
from cpgait.backends.ssc32.protocol import group_move, parse_group_move, query_pulse  # noqa: E402
from cpgait.backends.ssc32.transport import dry_run_moves, read_dry_run  # noqa: E402
from cpgait.backends.ssc32.calibration import (Calibration, calibration_from_dict, calibration_to_toml,  # noqa: E402
                                default_calibration_path, load_calibration, save_calibration)
from cpgait.errors import CpgaitError  # noqa: E402
from cpgait.legs import JOINTS, leg_names  # noqa: E402
from cpgait.backends.ssc32.realtime import RealtimeAborted, run_realtime  # noqa: E402

TIMEOUT = 0.2   # read timeout: generous, so a loaded CI machine's slow fake board is no failure
HZ = 50.0
PERIOD = 1.0 / HZ


def simple_doc(n_legs=4, **safety):
    """A calibration document with round numbers: channel = 4*leg + joint, 1000 us/rad, neutral 1500 at 0 rad,
    right legs mirrored, range [1200, 1800]."""
    joints = {}
    for i, leg in enumerate(leg_names(n_legs)):
        joints[leg] = {j: dict(channel=4 * i + k, neutral_us=1500, neutral_rad=0.0, direction=1 if i % 2 == 0 else -1,
                               us_per_rad=1000.0, min_us=1200, max_us=1800) for k, j in enumerate(JOINTS)}
    s = dict(max_speed_rad_s=2.0, startup_speed_rad_s=0.5, watchdog_s=0.3, safe_mode="stance")
    s.update(safety)
    return {"robot": "quadruped" if n_legs == 4 else "hexapod", "safety": s, "joints": joints}


def simple_cal(**safety) -> Calibration:
    return calibration_from_dict(simple_doc(**safety), "test")


@pytest.fixture
def board():
    # servos already at 1500 us (the stance of the tests), so start() has nothing to ramp
    fake = FakeSsc32({4 * i + k: 1500 for i in range(4) for k in range(3)})
    yield fake
    fake.close()


def started(board, cal=None, **kw) -> Ssc32Backend:
    backend = open_ssc32(cal or simple_cal(), port=board.port, timeout_s=TIMEOUT, control_hz=HZ, **kw)
    backend.start(np.zeros((4, 3)))
    return backend


# ---- protocol ---------------------------------------------------------------------------------------

def test_group_move_bytes_and_parse_round_trip():
    move = {17: 1620, 0: 1500, 3: 0}
    data = group_move(move, 20)
    assert data == b"#0P1500#3P0#17P1620T20\r"
    parsed = parse_group_move(data)
    assert parsed.pulses_us == move and parsed.time_ms == 20
    assert parse_group_move(b"# 5 P 1200 # 6 P1300 T 100\r").pulses_us == {5: 1200, 6: 1300}
    assert parse_group_move(query_pulse(5)) is None
    with pytest.raises(CpgaitError, match="channel"):
        group_move({32: 1500})
    with pytest.raises(CpgaitError, match="outside"):
        group_move({1: 2600})


# ---- calibration: shipped files and bad input -------------------------------------------------------

@pytest.mark.parametrize("robot,n", [("quadruped", 4), ("hexapod", 6)])
def test_shipped_calibrations_load_and_round_trip(robot, n, tmp_path):
    cal = load_calibration(default_calibration_path(robot))
    assert cal.n_legs == n and len(set(cal.channels.ravel())) == 3 * n
    assert np.all(cal.min_us <= cal.neutral_us) and np.all(cal.neutral_us <= cal.max_us)
    q = cal.neutral_rad + 0.1
    assert np.allclose(cal.to_angles(cal.to_pulses(q)), q)
    again = load_calibration(save_calibration(cal, tmp_path / "c.toml"))
    assert again.joints == cal.joints and again.safety == cal.safety


def _broken(edit):
    doc = copy.deepcopy(simple_doc())
    edit(doc)
    return doc


@pytest.mark.parametrize("edit,pattern", [
    (lambda d: d["joints"]["RH"].pop("tibia"), r"joint RH\.tibia is missing"),
    (lambda d: d["joints"]["RH"]["tibia"].update(channel=0), r"LF\.coxa and RH\.tibia both use channel 0"),
    (lambda d: d["joints"]["LF"]["femur"].update(min_us=1800), r"LF\.femur: min_us = 1800 >= max_us = 1800"),
    (lambda d: d["joints"]["LH"]["coxa"].update(neutral_us=1900), r"LH\.coxa\.neutral_us = 1900 is outside"),
    (lambda d: d["joints"]["LF"]["coxa"].update(direction=2), r"direction = 2"),
    (lambda d: d["joints"]["LF"]["coxa"].pop("us_per_rad"), r"us_per_rad is missing"),
    (lambda d: d["joints"].update(LM=d["joints"]["LF"]), r"unknown leg joints\.LM"),
    (lambda d: d["safety"].update(safe_mode="limp"), r"safe_mode"),
])
def test_bad_calibration_is_one_line_error(edit, pattern):
    assert calibration_from_dict(_broken(lambda d: None), "ok").n_legs == 4  # the unbroken document loads
    with pytest.raises(CpgaitError, match=pattern) as info:
        calibration_from_dict(_broken(edit), "bad.toml")
    assert "\n" not in str(info.value) and "bad.toml" in str(info.value)


def test_bad_calibration_file_fails_before_any_servo_moves(board, tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(calibration_to_toml(simple_cal()).replace("channel = 5,", "channel = 1,"))
    with pytest.raises(CpgaitError, match="both use channel 1"):
        open_ssc32(path, port=board.port, timeout_s=TIMEOUT)
    with pytest.raises(CpgaitError, match="does not exist"):
        load_calibration(tmp_path / "nope.toml")
    with pytest.raises(CpgaitError, match="not valid TOML"):
        (tmp_path / "junk.toml").write_text("robot = [")
        load_calibration(tmp_path / "junk.toml")
    assert board.commands == []


def test_final_gate_refuses_pulses_outside_the_calibrated_range(board):
    with started(board) as backend:
        n = len(board.commands)
        bad = np.full((4, 3), 1500)
        bad[2, 1] = 1850  # LH femur, max 1800
        with pytest.raises(CpgaitError, match=r"LH\.femur pulse 1850 us is outside \[1200, 1800\]"):
            backend.move_pulses(bad, 100)
        with pytest.raises(CpgaitError, match="not finite"):
            backend.apply(np.full((4, 3), np.nan))
        with pytest.raises(CpgaitError, match="shape"):
            backend.apply(np.zeros((6, 3)))
        time.sleep(0.05)
        assert len(board.commands) == n  # nothing reached the board
        fields = backend.trace_fields()
        assert list(fields)[:2] == ["pulse_LF_coxa", "pulse_LF_femur"] and set(fields.values()) == {1500}


# ---- ports and boards that fail -----------------------------------------------------------------------

def test_missing_port_is_clear_error():
    with pytest.raises(CpgaitError, match="does not exist"):
        open_ssc32(simple_cal(), port="/dev/ttyNO_SUCH_cpgait", timeout_s=TIMEOUT)


def test_busy_port_is_clear_error(board):
    with open_ssc32(simple_cal(), port=board.port, timeout_s=TIMEOUT):
        with pytest.raises(CpgaitError, match="busy"):
            open_ssc32(simple_cal(), port=board.port, timeout_s=TIMEOUT)


def test_silent_board_is_clear_error_and_nothing_moves():
    with FakeSsc32(answer=False) as dead:
        t = time.monotonic()
        with pytest.raises(CpgaitError, match="no answer from an SSC-32"):
            open_ssc32(simple_cal(), port=dead.port, timeout_s=TIMEOUT)
        assert time.monotonic() - t < 1.0
        assert dead.moves == []


def test_link_too_slow_for_rate_is_refused(board):
    with pytest.raises(CpgaitError, match="9600 baud"):
        open_ssc32(simple_cal(), port=board.port, baud=9600, control_hz=50)
    assert board.commands == []


# ---- the byte stream, clamps and the start-up ramp ---------------------------------------------------

def test_byte_stream_of_known_pose_is_exact(board):
    with started(board) as backend:
        q = np.zeros((4, 3))
        q[0] = [0.01, 0.02, -0.03]  # LF: channels 0, 1, 2 at +1000 us/rad
        q[1] = [0.01, 0.0, 0.0]     # RF: mirrored, channels 4, 5, 6
        q[3, 2] = 0.005             # RH tibia: channel 14, mirrored
        n_before = len(board.commands)
        pulses = backend.apply(q)
        time.sleep(0.05)
        moves = [c for c in board.commands[n_before:] if c.startswith(b"#")]
        assert moves[0] == (
            b"#0P1510#1P1520#2P1470#4P1490#5P1500#6P1500#8P1500#9P1500#10P1500"
            b"#12P1500#13P1500#14P1495T20")
        assert pulses.tolist() == [[1510, 1520, 1470], [1490, 1500, 1500], [1500] * 3, [1500, 1500, 1495]]
        assert np.array_equal(backend.read().pulses_us, pulses)
        queried = backend.read(query=True).pulses_us  # the board agrees, to QP's 10 us resolution
        assert np.all((pulses - queried >= 0) & (pulses - queried < 10))


def test_out_of_range_references_are_clamped_counted_and_warned_once(board):
    with started(board, simple_cal(max_speed_rad_s=20.0)) as backend:
        q = np.zeros((4, 3))
        q[0, 1] = 5.0   # LF femur far above its range
        q[2, 0] = -5.0  # LH coxa far below
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            for _ in range(5):
                sent = backend.apply(q)
        clamp_warnings = [w for w in caught if issubclass(w.category, SafetyClampWarning)]
        assert len(clamp_warnings) == 2  # once per joint, not once per step
        assert backend.speed_clamps.sum() == 0  # 20 rad/s allows the 300 us step
        assert sent[0, 1] == 1800 and sent[2, 0] == 1200
        assert backend.range_clamps[0, 1] == 5 and backend.range_clamps[2, 0] == 5
        assert backend.range_clamps.sum() == 10
        assert backend.metrics()["ssc32_range_clamps_per_joint"] == {"LF.femur": 5, "LH.coxa": 5}
    time.sleep(0.05)
    cal = simple_cal()
    chan = {int(c): (lo, hi) for c, lo, hi in zip(cal.channels.ravel(), cal.min_us.ravel(), cal.max_us.ravel())}
    for move in board.move_list():  # nothing the board ever received lies outside the calibrated range
        assert all(chan[c][0] <= p <= chan[c][1] for c, p in move.items())


def test_speed_limit_clamps_each_step(board):
    cal = simple_cal(max_speed_rad_s=1.0)  # 1000 us/rad * 1 rad/s * 0.02 s = 20 us per step
    with started(board, cal) as backend:
        q = np.zeros((4, 3))
        q[1, 2] = 0.25  # RF tibia: 250 us away
        history = [backend.apply(q)[1, 2] for _ in range(15)]
        assert np.all(np.abs(np.diff([1500] + history)) <= 20)
        assert history[-1] == 1500 - 250  # arrives (mirrored joint) once the limit allows
        assert backend.speed_clamps[1, 2] == 12  # 250 us at 20 us per step: 12 clamped steps, then the last 10 us


def test_startup_ramp_respects_speed_limit():
    initial = {4 * i + k: 1700 if k == 1 else 1300 for i in range(4) for k in range(3)}
    initial[0] = 0  # LF coxa off since power-up: position unknown
    with FakeSsc32(initial) as fake:
        cal = simple_cal(startup_speed_rad_s=1.0)
        backend = open_ssc32(cal, port=fake.port, timeout_s=TIMEOUT, control_hz=HZ)
        with pytest.warns(SafetyClampWarning, match="LF.coxa"):
            stance = backend.start(np.full((4, 3), 0.05))
        time.sleep(0.05)
        moves = fake.move_list()
        step_limit = 1.0 * 1000.0 * PERIOD
        pulses = [np.array([m[4 * i + k] for i in range(4) for k in range(3)]) for m in moves]
        start = np.array([initial[4 * i + k] for i in range(4) for k in range(3)])
        start[0] = stance.ravel()[0]
        steps = np.abs(np.diff(np.vstack([start] + pulses), axis=0))
        assert steps.max() <= step_limit
        assert np.array_equal(pulses[-1], stance.ravel())
        assert len(moves) >= 250 / step_limit  # the longest way, 1300 -> 1550 us, took many steps
        assert all(t == 20 for _, _, t in fake.moves)
        backend.close()


def test_stance_outside_range_fails_before_anything_moves(board):
    backend = open_ssc32(simple_cal(), port=board.port, timeout_s=TIMEOUT)
    with pytest.raises(CpgaitError, match=r"stance pose LF\.femur"):
        backend.start(np.array([[0.0, 0.5, 0.0]] + [[0.0] * 3] * 3))
    with pytest.raises(CpgaitError, match="before start"):
        backend.apply(np.zeros((4, 3)))
    backend.close()
    assert board.moves == []


def test_ramp_pulses_property():
    rng = np.random.default_rng(3)
    for _ in range(20):
        a, b = rng.integers(500, 2500, 12), rng.integers(500, 2500, 12)
        limit = rng.uniform(3, 60, 12)
        path = ramp_pulses(a, b, limit)
        assert np.array_equal(path[-1], b)
        assert np.all(np.abs(np.diff(np.vstack([a] + path), axis=0)) <= limit)


# ---- the real-time loop: failure modes ----------------------------------------------------------------

def test_port_disappearing_mid_walk_stops_the_loop_quickly(board):
    backend = started(board)
    t_unplug = []

    def step(k, t):
        if k == 10:
            threading.Timer(0.0, lambda: (board.unplug(), t_unplug.append(time.monotonic()))).start()
        return np.zeros((4, 3))

    with pytest.raises(RealtimeAborted, match="port disconnected") as info, \
            pytest.warns(RuntimeWarning, match="safe pose could not be sent"):
        run_realtime(step, PERIOD, 10_000, backend)
    elapsed = time.monotonic() - t_unplug[0]
    assert elapsed < PERIOD + TIMEOUT + 0.1
    assert 10 <= info.value.stats.steps_done < 20
    assert backend.closed and "\n" not in str(info.value)


def test_brown_out_is_detected_by_the_heartbeat(board):
    backend = started(board, heartbeat_s=1e-6)  # every step
    step = lambda k, t: (board.brown_out() if k == 5 else None, np.zeros((4, 3)))[1]  # noqa: E731
    with pytest.raises(RealtimeAborted, match="board reset"):
        run_realtime(step, PERIOD, 200, backend)


def test_ctrl_c_sends_safe_pose_and_closes(board):
    backend = started(board)
    stance = backend.last_pulses_us

    def step(k, t):
        if k == 8:
            raise KeyboardInterrupt
        return np.full((4, 3), 0.02 * np.sin(t * 20))

    stats = run_realtime(step, PERIOD, 1000, backend)
    time.sleep(0.05)
    assert stats.stop_reason == "interrupted" and stats.steps_done == 8
    last = board.move_list()[-1]
    assert [last[c] for c in backend.calibration.channels.ravel()] == stance.ravel().tolist()
    assert backend.closed
    with pytest.raises(CpgaitError, match="stopped"):
        backend.apply(np.zeros((4, 3)))


def test_safe_mode_off_turns_servos_off_on_exception(board):
    backend = started(board, simple_cal(safe_mode="off"))

    def step(k, t):
        if k == 3:
            raise ZeroDivisionError("a bug")
        return np.zeros((4, 3))

    with pytest.raises(ZeroDivisionError):
        run_realtime(step, PERIOD, 100, backend)
    time.sleep(0.05)
    assert set(board.move_list()[-1].values()) == {0}


def test_watchdog_sends_safe_pose_while_the_step_hangs(board):
    backend = started(board, simple_cal(watchdog_s=0.3, safe_mode="off"))
    seen = {}

    def step(k, t):
        if k == 3:
            time.sleep(1.0)  # the controller hangs (the watchdog allows 0.3 s; a loaded machine's hiccups less)
            seen["off_during_hang"] = set(board.move_list()[-1].values()) == {0}
        return np.zeros((4, 3))

    with pytest.raises(RealtimeAborted, match="watchdog") as info:
        run_realtime(step, PERIOD, 100, backend)
    assert seen["off_during_hang"]
    assert info.value.stats.stop_reason.startswith("watchdog")


def test_deadline_misses_are_counted_on_a_simulated_clock():
    now = [0.0]

    from cpgait.backends.contract import Backend

    class Dummy(Backend):   # a real-time device of the contract that sends nothing
        realtime = True
        applied = 0

        def apply(self, q):
            self.applied += 1

        def close(self, reason="closed"):
            pass

    def step(k, t):
        if k in (4, 9):
            now[0] += 2.5 * PERIOD  # two slow steps
        return np.zeros((4, 3))

    dummy = Dummy()
    stats = run_realtime(step, PERIOD, 20, dummy, clock=lambda: now[0],
                         sleep=lambda dt: now.__setitem__(0, now[0] + dt))
    assert stats.deadline_misses == 2 and stats.steps_done == 20 and dummy.applied == 20
    assert stats.stop_reason == "completed"


# ---- dry run --------------------------------------------------------------------------------------------

def test_dry_run_parses_back_into_the_same_pulses(tmp_path):
    path = tmp_path / "dry.txt"
    cal = load_calibration(default_calibration_path("quadruped"))
    stance = cal.neutral_rad + 0.1
    sent = []
    with open_ssc32(cal, dry_run=path, control_hz=HZ) as backend:
        backend.start(stance)
        n_ramp = backend.n_commands
        ramp_end = backend.last_pulses_us
        stats = run_realtime(lambda k, t: stance + 0.2 * np.sin(2 * np.pi * 2 * t), PERIOD, 25, backend,
                             on_step=lambda k, t, q: sent.append(backend.last_pulses_us))
    assert stats.steps_done == 25
    moves = dry_run_moves(path)
    assert len(moves) == n_ramp + 25 + 1  # ramp, walk, safe pose
    ch = cal.channels.ravel()
    parsed = [np.array([m.pulses_us[c] for c in ch]).reshape(4, 3) for _, m in moves]
    assert np.array_equal(parsed[n_ramp - 1], ramp_end)
    assert all(np.array_equal(p, s) for p, s in zip(parsed[n_ramp:n_ramp + 25], sent))
    assert np.array_equal(parsed[-1], np.rint(cal.to_pulses(stance)))  # the safe pose is the stance
    times = [t for t, _ in moves]
    assert np.all(np.diff(times) >= 0)
    records = read_dry_run(path)
    assert records[0].command == b"VER\r" and all(r.command.endswith(b"\r") for r in records)


# ---- cpgait calibrate -----------------------------------------------------------------------------------

def test_calibrate_interactive_edits_and_saves(tmp_path, monkeypatch, capsys):
    import io

    from cpgait.cli import main

    out, dry = tmp_path / "mine.toml", tmp_path / "cal_dry.txt"
    keys = "++c\n+++++]\nn\n---[\nn r\ns\nq\n"
    monkeypatch.setattr(sys, "stdin", io.StringIO(keys))
    assert main(["calibrate", "--robot", "quadruped", "--dry-run", str(dry), "--out", str(out)]) == 0
    shipped = load_calibration(default_calibration_path("quadruped"))
    mine = load_calibration(out)
    coxa, femur, tibia = mine.joint("LF", "coxa"), mine.joint("LF", "femur"), mine.joint("LF", "tibia")
    assert (coxa.neutral_us, coxa.max_us, coxa.min_us) == (1520, 1570, shipped.joint("LF", "coxa").min_us)
    assert femur.min_us == 1470 and femur.neutral_us == shipped.joint("LF", "femur").neutral_us
    assert tibia.direction == -shipped.joint("LF", "tibia").direction
    assert mine.joints[3:] == shipped.joints[3:]
    moves = [m for _, m in dry_run_moves(dry)]
    lf_coxa = np.array([m.pulses_us[0] for m in moves])
    assert lf_coxa.max() == 1570 and np.count_nonzero(np.diff(lf_coxa) == 10) == 7  # the nudges
    us_per_ms = shipped.safety.max_speed_rad_s * shipped.joint("LF", "coxa").us_per_rad / 1000.0
    for a, b, move in zip(lf_coxa[:-1], lf_coxa[1:], moves[1:]):  # larger moves take the time they need
        assert abs(int(b) - int(a)) <= move.time_ms * us_per_ms + 1e-9
    assert "saved" in capsys.readouterr().out


def test_calibrate_refuses_bad_input_before_moving(tmp_path, capsys):
    from cpgait.cli import main

    dry = tmp_path / "d.txt"
    assert main(["calibrate", "--robot", "quadruped", "--dry-run", str(dry)]) == 2  # no --out
    assert main(["calibrate", "--robot", "hexapod", "--dry-run", str(dry), "--check",
                 "--calibration", str(default_calibration_path("quadruped"))]) == 2
    assert main(["calibrate", "--robot", "quadruped", "--port", "/dev/ttyNO_SUCH_cpgait", "--check"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 3 and "--out" in err[0] and "4-legged" in err[1] and "does not exist" in err[2]
    assert not dry.exists()


def test_calibrate_check_visits_each_range_within_limits(tmp_path):
    from cpgait.cli import main

    doc = simple_doc(max_speed_rad_s=3.0)
    for leg in doc["joints"].values():
        for jc in leg.values():
            jc.update(min_us=1470, max_us=1530)
    cal_path, dry = tmp_path / "small.toml", tmp_path / "check.txt"
    cal_path.write_text(calibration_to_toml(calibration_from_dict(doc, "small")))
    assert main(["calibrate", "--robot", "quadruped", "--dry-run", str(dry), "--check",
                 "--calibration", str(cal_path), "--speed-rad-s", "3"]) == 0
    moves = [m.pulses_us for _, m in dry_run_moves(dry)]
    assert all(1470 <= p <= 1530 for m in moves for p in m.values())
    per_step = 3.0 * 1000.0 * PERIOD
    for ch in range(12):
        trace = np.array([m[4 * (ch // 3) + ch % 3] for m in moves])
        assert trace.min() == 1470 and trace.max() == 1530  # every joint went to both limits
        assert np.all(np.abs(np.diff(trace)) <= per_step)


def test_a_dry_run_of_the_calibration_check_takes_seconds_on_a_simulated_clock(tmp_path, capsys):
    """The hexapod's joint check moves every joint through its range at the start-up speed: over
    two minutes of moves on the board. Its dry run writes the same stream, timestamped at the
    control period, in seconds."""
    import time as _time

    from cpgait.cli import main
    dry = tmp_path / "check.txt"
    t0 = _time.perf_counter()
    assert main(["calibrate", "--robot", "hexapod", "--check", "--dry-run", str(dry)]) == 0
    wall = _time.perf_counter() - t0
    rows = [ln.split("\t") for ln in dry.read_text().splitlines() if "\t" in ln]
    t = np.array([float(r[0]) for r in rows])
    moves = [r for r in rows if r[1].startswith("#") and "T20" in r[1]]
    assert t[-1] > 100.0 and wall < 30.0, f"{t[-1]:.0f} s of moves took {wall:.1f} s"
    dt = np.diff([float(r[0]) for r in moves])
    assert np.median(dt) == pytest.approx(0.02, abs=1e-9)   # one group move per control period
    assert "check done" in capsys.readouterr().out
