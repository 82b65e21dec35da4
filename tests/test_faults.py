"""Faults produced for real: signals to a running command, a SIGKILL of a sweep's parent, a full and a
read-only filesystem, ``--force`` over old results with a failing check.

Each test runs the CLI in a subprocess (it inherits PYTHONPATH) on the kinematic backend and polls for
the moment it targets instead of sleeping. The filesystem faults need a small tmpfs (root with
``mount``) or chmod (not root: root ignores permissions); where neither works the test skips saying why.
"""

from __future__ import annotations

import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
from contextlib import contextmanager
from pathlib import Path

import pytest

from cpgait.backends.ssc32.calibration import default_calibration_path
from cpgait.cli import main
from cpgait.experiments.store import STORE_FILE, Store
from cpgait.experiments.sweep import expand_grid, load_sweep_file, run_sweep
from cpgait.io import read_csv

CLI = [sys.executable, "-m", "cpgait.cli"]
WALK_FILES = {"metrics.json", "trace.csv", "gait.png", "feet.png", "ssm.png"}


def _wait_for(predicate, proc, timeout: float = 120.0, what: str = "") -> None:
    deadline = time.monotonic() + timeout
    while not predicate():
        assert proc.poll() is None, f"the command ended (status {proc.returncode}) before {what}"
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        time.sleep(0.005)


#: ``python -c`` program: the CLI as ``python -m cpgait.cli`` runs it, instrumented to print RUNNING on
#: stdout once the step loop has run its first chunk, so a test signals a running walk without waiting.
RUNNING_CLI = [sys.executable, "-c", """
import sys
import cpgait.pipeline.walk as w
from cpgait.cli import main
run_to = w.Walk.run_to
def told_run_to(self, k_end):
    run_to(self, k_end)
    if not getattr(w, "told", False):
        w.told = True
        print("RUNNING", flush=True)
w.Walk.run_to = told_run_to
sys.exit(main(sys.argv[1:]))
"""]


def _running_walk(out: Path, *flags: str):
    """A ``cpgait walk`` subprocess whose step loop is running (the walk is long: it runs until signalled)."""
    proc = subprocess.Popen([*RUNNING_CLI, "walk", "--duration", "3600", "--out", str(out), *flags],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    line = proc.stdout.readline()
    assert line == b"RUNNING\n", (line, proc.poll())
    return proc


def _last_line(stderr: bytes) -> str:
    """The last stderr line (after the progress bar's carriage returns)."""
    return stderr.decode().replace("\r", "\n").strip().splitlines()[-1]


def _siblings(out: Path) -> list[str]:
    return sorted(p.name for p in out.parent.iterdir() if p.name.startswith(f".{out.name}."))


def _valid_walk(out: Path, stop_reason: str) -> dict:
    assert {p.name for p in out.iterdir()} == WALK_FILES
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["stop_reason"] == stop_reason
    assert len(read_csv(out / "trace.csv")["t"]) == metrics["steps"] > 0
    return metrics


def _old_results(out: Path) -> Path:
    out.mkdir(parents=True)
    (out / "metrics.json").write_text('{"old": true}\n')
    return out


def _old_untouched(out: Path) -> None:
    assert [p.name for p in out.iterdir()] == ["metrics.json"]
    assert json.loads((out / "metrics.json").read_text()) == {"old": True}
    assert _siblings(out) == []   # no partial folder left beside it


# ---- signals --------------------------------------------------------------------------------------
def test_sigterm_during_startup_exits_130_and_keeps_the_old_results(tmp_path):
    out = _old_results(tmp_path / "walk")
    proc = subprocess.Popen([*CLI, "walk", "--duration", "5", "--out", str(out), "--force"], stderr=subprocess.PIPE)
    # the run has made its temporary sibling folder: it is starting (loading the step loop), no step ran
    _wait_for(lambda: _siblings(out), proc, what="the walk started")
    proc.send_signal(signal.SIGTERM)
    err = proc.communicate(timeout=60)[1]
    assert proc.returncode == 130, err
    line = _last_line(err)
    assert line.startswith("cpgait walk: interrupted (SIGTERM)") and "Traceback" not in err.decode()
    if "nothing was kept" in line:   # stopped before its first step: the old results stay
        _old_untouched(out)
    else:                            # the loop had started: what ran replaced them
        _valid_walk(out, "interrupted")
        assert _siblings(out) == []


def test_sigterm_mid_run_writes_what_ran(tmp_path):
    out = tmp_path / "walk"
    proc = _running_walk(out)
    proc.send_signal(signal.SIGTERM)
    err = proc.communicate(timeout=60)[1]
    assert proc.returncode == 130, err[-500:]
    assert "interrupted" in _last_line(err)
    assert 0 < _valid_walk(out, "interrupted")["duration_s"] < 3600


def test_two_ctrl_c_50_ms_apart_keep_the_walk(tmp_path):
    out = tmp_path / "walk"
    proc = _running_walk(out)
    proc.send_signal(signal.SIGINT)
    time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    err = proc.communicate(timeout=60)[1]
    assert proc.returncode == 130, err[-500:]
    text = err.decode()
    assert "Ctrl-C ignored: stopping and writing what ran" in text and "Traceback" not in text
    _valid_walk(out, "interrupted")


# ---- a killed sweep ---------------------------------------------------------------------------------
def _session_processes(sid: int) -> list[str]:
    """``pid: command`` of every live process in session ``sid`` (a /proc scan; zombies ignored)."""
    found = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            stat = (d / "stat").read_text()
            cmd = (d / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:   # gone meanwhile
            continue
        fields = stat[stat.rindex(")") + 2:].split()   # after "pid (comm) ": state, ppid, pgrp, session
        if int(fields[3]) == sid and fields[0] != "Z":
            found.append(f"{d.name}: {cmd[:120]}")
    return found


def _store_rows(out: Path) -> list[tuple]:
    con = sqlite3.connect(str(out / STORE_FILE))
    try:
        assert con.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
        return con.execute("SELECT id, COUNT(*) FROM trials GROUP BY id").fetchall()
    finally:
        con.close()


def _count_rows(out: Path) -> int:
    try:
        return len(_store_rows(out))
    except sqlite3.OperationalError:   # the schema is not there yet
        return 0


GRID = ('[base]\nduration_s = 4.0\nbackend = "kinematic"\n'
        '[grid]\nbeta = [0.75, 0.8, 0.85]\nstroke_mm = [50.0, 60.0]\n')


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc to find the processes left behind")
def test_sigkill_of_a_sweeps_parent_leaves_no_process_and_resume_completes(tmp_path):
    grid = tmp_path / "grid.toml"
    grid.write_text(GRID)
    out = tmp_path / "sweep"
    cmd = [*CLI, "sweep", str(grid), "--out", str(out), "--workers", "2", "--quiet"]
    proc = subprocess.Popen(cmd, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        _wait_for(lambda: (out / STORE_FILE).exists() and _count_rows(out) >= 1, proc, what="a finished trial")
        assert len(_session_processes(proc.pid)) >= 3   # the sweep, its forkserver, workers (and the tracker)
        os.kill(proc.pid, signal.SIGKILL)              # the parent only: its children must notice
        proc.wait(timeout=10)
        deadline = time.monotonic() + 5
        while _session_processes(proc.pid) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert _session_processes(proc.pid) == []
    finally:
        try:
            os.killpg(proc.pid, signal.SIGKILL)   # whatever is left, so a failure does not leak processes
        except ProcessLookupError:
            pass
    n_killed = _count_rows(out)
    assert 1 <= n_killed < 6, f"the kill did not land mid-sweep ({n_killed} of 6 done)"
    resumed = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert resumed.returncode == 0, resumed.stderr
    assert sorted(n for _, n in _store_rows(out)) == [1] * 6   # every trial once: the lost ones ran again
    base, g, _ = load_sweep_file(grid)
    run_sweep(expand_grid(base, g), tmp_path / "clean", workers=2, progress=False).close()
    assert _final(out) == _final(tmp_path / "clean")            # the same results as an uninterrupted sweep


OPTIMIZE = ('[base]\nrobot = "quadruped"\nbackend = "kinematic"\nduration_s = 4.0\n'
            '[space]\nfrequency_hz = [0.3, 1.0]\nbeta = [0.75, 0.9]\n[objective]\nmaximize = "speed_mps"\n')


@pytest.mark.parametrize("command", ["sweep", "optimize"])
def test_sigterm_of_a_process_pool_mid_run_prints_only_cpgait_s_line(tmp_path, command):
    """The workers terminated mid-trial leave no semaphore behind: after the command's one line,
    multiprocessing's resource tracker has nothing to warn about ("resource_tracker: There appear
    to be 2 leaked semaphore objects to clean up at shutdown": numba's thread-launch lock in each
    worker, before the workers took the 'spawn' start method)."""
    spec = tmp_path / "spec.toml"
    spec.write_text(GRID if command == "sweep" else OPTIMIZE)
    out = tmp_path / "out"
    budget = ["--budget", "16"] if command == "optimize" else []
    proc = subprocess.Popen([*CLI, command, str(spec), "--out", str(out), "--workers", "2", "--quiet", *budget],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _wait_for(lambda: (out / STORE_FILE).exists() and _count_rows(out) >= 1, proc, what="a finished trial")
    proc.send_signal(signal.SIGTERM)   # trials of both workers in flight: the pool terminates them
    # read to the end of the pipe: the tracker, which writes its warning once the command has exited, holds it too
    err = proc.communicate(timeout=120)[1].decode()
    assert proc.returncode == 130, err
    assert "leaked" not in err and "resource_tracker" not in err and "Traceback" not in err, err
    assert _last_line(err.encode()).startswith(f"cpgait {command}: interrupted"), err
    assert [ln for ln in err.splitlines() if not ln.startswith("cpgait: compiling")] == [_last_line(err.encode())]


def _final(store_dir) -> dict:
    """id -> (status, error, config, metrics): everything of a store except timings."""
    with Store.read(store_dir) as s:
        return {r["id"]: (r["status"], r["error"], r["config"], r["metrics"]) for r in s.rows()}


# ---- --force and a failing check -------------------------------------------------------------------
@pytest.mark.parametrize("flags, says", [
    (["--backend", "ssc32", "--port", "/dev/ttyNO_SUCH_cpgait"], "does not exist"),
    (["--backend", "ssc32", "--dry-run", "DRY", "--robot", "hexapod", "--calibration",
      str(default_calibration_path("quadruped"))], "is for 4 legs"),
    (["--backend", "mujoco", "--timestep", "0.003"], "integer multiple"),
])
def test_force_with_a_failing_backend_check_keeps_the_old_results(tmp_path, capsys, flags, says):
    out = _old_results(tmp_path / "walk")
    dry = tmp_path / "dry.txt"
    flags = [str(dry) if f == "DRY" else f for f in flags]
    assert main(["walk", *flags, "--duration", "1", "--out", str(out), "--force", "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and says in err[0]   # checked before anything was created
    _old_untouched(out)
    assert not dry.exists() and _siblings(dry) == []


# ---- full and read-only filesystems ---------------------------------------------------------------
@contextmanager
def _tmpfs(mnt: Path, size: str):
    """A tmpfs of ``size`` mounted at ``mnt`` (root with mount only; else the test skips saying why)."""
    mnt.mkdir(exist_ok=True)
    if os.geteuid() != 0:
        pytest.skip("a small full filesystem needs root to mount a tmpfs")
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(mnt)], capture_output=True, text=True)
    if r.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {r.stderr.strip()}")
    try:
        yield mnt
    finally:
        subprocess.run(["umount", "-l", str(mnt)], capture_output=True)


@pytest.fixture
def small_fs(tmp_path):
    """A 256 KiB filesystem: room for a walk's metrics, not for its trace."""
    with _tmpfs(tmp_path / "fs", "256k") as mnt:
        yield mnt


def test_a_full_disk_keeps_the_walks_metrics_and_says_so(small_fs):
    out = small_fs / "walk"
    r = subprocess.run([*CLI, "walk", "--duration", "20", "--out", str(out), "--quiet"], capture_output=True, timeout=120)
    assert r.returncode == 1, r.stderr
    err = r.stderr.decode().strip().splitlines()
    assert len(err) == 1 and "No space left on device" in err[0] and "Traceback" not in err[0]
    assert "written: metrics.json" in err[0] and f"in {str(out)!r}" in err[0]
    assert [p.name for p in out.iterdir()] == ["metrics.json"]        # whole files only, no partial one
    assert json.loads((out / "metrics.json").read_text())["stop_reason"] == "completed"
    assert _siblings(out) == []


def test_a_disk_that_fills_mid_sweep_keeps_the_store_and_resume_completes(tmp_path):
    grid = tmp_path / "grid.toml"
    grid.write_text(GRID)
    with _tmpfs(tmp_path / "fs", "4m") as fs:
        out = fs / "sweep"
        cmd = [*CLI, "sweep", str(grid), "--out", str(out), "--workers", "1", "--quiet"]
        filler = os.open(fs / "filler", os.O_WRONLY | os.O_CREAT)   # made now: a full disk has no room for it
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        _wait_for(lambda: (out / STORE_FILE).exists() and _count_rows(out) >= 1, proc, what="a finished trial")
        try:   # fill the rest of the filesystem
            while os.write(filler, b"\0" * 65536):
                pass
        except OSError:
            pass
        err = proc.communicate(timeout=120)[1].decode()
        assert proc.returncode == 1, err   # 6 trials x 4 s on one worker: it cannot have finished
        lines = [ln for ln in err.strip().splitlines() if not ln.startswith("cpgait: compiling")]
        assert len(lines) == 1 and "disk is full" in lines[0] and "trials are safe in" in lines[0], err
        assert "Traceback" not in err and "resource_tracker" not in err   # no leaked semaphore of a terminated worker
        n = _count_rows(out)   # the store is consistent and keeps what finished
        assert 1 <= n < 6 and f"{n} of 6 trials are safe" in lines[0]
        os.close(filler)
        (fs / "filler").unlink()
        resumed = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
        assert resumed.returncode == 0, resumed.stderr
        assert sorted(c for _, c in _store_rows(out)) == [1] * 6


def test_an_output_place_that_becomes_read_only_mid_run_says_what_was_kept(tmp_path):
    root = os.geteuid() == 0
    parent = tmp_path / "place"
    parent.mkdir()
    if root:   # root ignores permissions: make the filesystem itself read-only
        r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=8m", "tmpfs", str(parent)], capture_output=True,
                           text=True)
        if r.returncode != 0:
            pytest.skip(f"root ignores chmod and no tmpfs can be mounted to remount read-only: {r.stderr.strip()}")
    out = parent / "walk"
    try:
        proc = _running_walk(out)
        if root:
            r = subprocess.run(["mount", "-o", "remount,ro", str(parent)], capture_output=True, text=True)
            assert r.returncode == 0, r.stderr
        else:
            parent.chmod(0o555)
        proc.send_signal(signal.SIGTERM)
        err = proc.communicate(timeout=60)[1]
        assert proc.returncode == 1, err[-500:]
        line = _last_line(err)
        assert line.startswith("cpgait walk: error:") and "Traceback" not in err.decode()
        if root:   # nothing can be written on a read-only filesystem
            assert "Read-only file system" in line and "nothing was kept" in line
            assert not out.exists()
        else:      # the results are complete in the temporary sibling, which could not be renamed
            partial = _siblings(out)
            assert len(partial) == 1 and "Permission denied" in line and partial[0] in line
            _valid_walk(parent / partial[0], "interrupted")
    finally:
        if root:
            subprocess.run(["umount", "-l", str(parent)], capture_output=True)
        else:
            parent.chmod(0o755)


def test_a_signal_while_the_output_folder_is_made_removes_it_and_says_nothing_was_kept(tmp_path, monkeypatch):
    """The window between making the temporary folder and entering the run: the interrupt is raised
    from the folder's own set-up (no ``__exit__`` runs), which must undo it and say so."""
    from cpgait.cli import interrupts
    from cpgait.cli.common import output_folder

    out = _old_results(tmp_path / "walk")
    real_mkdir = Path.mkdir

    def mkdir_then_signal(self, *a, **k):
        real_mkdir(self, *a, **k)
        if self.name.startswith(".walk.partial"):
            os.kill(os.getpid(), signal.SIGTERM)   # deferred by the folder's set-up, raised at its end

    installed = interrupts.install()
    try:
        monkeypatch.setattr(Path, "mkdir", mkdir_then_signal)
        with pytest.raises(KeyboardInterrupt) as exc:
            with output_folder(str(out), True, worth_keeping=lambda d: (d / "metrics.json").exists()):
                pytest.fail("the run must not start after the interrupt")
    finally:
        monkeypatch.undo()
        if installed:
            interrupts.uninstall()
    assert any("nothing was kept" in n and "untouched" in n for n in getattr(exc.value, "__notes__", []))
    _old_untouched(out)
    assert _siblings(out) == []
