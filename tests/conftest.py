"""Process state that no test may leave changed for the next one.

Every test runs inside :func:`process_state_guard` (autouse): it takes a snapshot of the state
that a test, or the code under test, can change for the whole process, and after the test puts
back whatever changed. A test that changed something and did not restore it itself fails, naming
what leaked, so that the suite's result never depends on the order of its tests (issue 23; the
suite is also run in reverse and in seeded random orders with ``pytest-random-order``:
``python -m pytest --random-order-bucket=global --random-order-seed=N``).

The state:

* the Python-level handlers of SIGINT, SIGTERM, SIGPIPE and SIGCHLD, the kernel's handlers of
  SIGINT and SIGTERM (native code can replace them behind Python's back) and the main thread's
  blocked signals;
* ``os.environ`` (``MUJOCO_GL``, ``NUMBA_*``, ...) and the working directory;
* numba's thread count and ``warnings.formatwarning`` (``cpgait.cli.main`` sets it);
* the state of :mod:`cpgait.cli.interrupts`;
* threads and child processes: a non-daemon thread (still running a second after the test) or a
  child process a test started and left running is reported (it cannot be put back).
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import sys
import threading
import time
import warnings

import pytest

_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGPIPE, signal.SIGCHLD)

#: Environment variables not restored: pytest sets the first per test; MuJoCo's EGL / OSMesa module
#: sets the second for the process when the first offscreen renderer loads it (PyOpenGL has read it
#: by then: it cannot be taken back).
_PROCESS_ENV = frozenset({"PYTEST_CURRENT_TEST", "PYOPENGL_PLATFORM"})


#: Modules that set environment variables for their process when they are imported:
#: ``cpgait.backends.mujoco`` picks ``MUJOCO_GL`` before MuJoCo is loaded, ``ray`` sets ``RAY_CLIENT_MODE``.
_SET_AT_IMPORT = ("cpgait.backends.mujoco", "gymnasium", "ray")   # gymnasium: PYGAME_HIDE_SUPPORT_PROMPT


def pytest_sessionstart(session):
    """Import :data:`_SET_AT_IMPORT` before the first test, so that the first test that imports
    one of them does not change the process for the tests after it."""
    import importlib

    for name in _SET_AT_IMPORT:
        try:
            importlib.import_module(name)
        except ImportError:   # an optional package that is not installed: its tests are skipped
            pass


def _kernel_handlers() -> dict:
    """The handlers of SIGINT and SIGTERM as the kernel has them (``sigaction``; Linux with glibc,
    where ``sa_handler`` is the struct's first field): a native library can replace Python's own
    behind ``signal.getsignal``'s back. Empty elsewhere."""
    if not sys.platform.startswith("linux"):
        return {}
    import ctypes
    libc = ctypes.CDLL(None, use_errno=True)
    out = {}
    for s in (signal.SIGINT, signal.SIGTERM):
        buf = ctypes.create_string_buffer(512)
        if libc.sigaction(int(s), None, buf) == 0:
            out[s] = int.from_bytes(buf.raw[:ctypes.sizeof(ctypes.c_void_p)], sys.byteorder)
    return out


def _numba_threads() -> int | None:
    numba = sys.modules.get("numba")
    if numba is None:
        return None
    try:
        return numba.get_num_threads()
    except Exception:   # no threading layer loaded yet
        return None


def _interrupt_state():
    mod = sys.modules.get("cpgait.cli.interrupts")
    return None if mod is None else (bool(mod._state.previous), mod._state.depth)


def _environ() -> dict:
    return {k: v for k, v in os.environ.items() if k not in _PROCESS_ENV}


def _snapshot() -> dict:
    return {
        "signals": {s: signal.getsignal(s) for s in _SIGNALS},
        "blocked": signal.pthread_sigmask(signal.SIG_BLOCK, []),
        "kernel_handlers": _kernel_handlers(),
        "environ": _environ(),
        "cwd": os.getcwd(),
        "numba_threads": _numba_threads(),
        "formatwarning": warnings.formatwarning,
        "interrupts": _interrupt_state(),
        "threads": set(threading.enumerate()),
        "children": {p.pid for p in multiprocessing.active_children()},
    }


def _restore(before: dict) -> list[str]:
    """Put back what changed since ``before``; what was put back, one phrase each."""
    leaked: list[str] = []
    for s, h in before["signals"].items():
        if signal.getsignal(s) != h:
            leaked.append(f"the {signal.Signals(s).name} handler ({signal.getsignal(s)!r}, was {h!r})")
            signal.signal(s, h)
    kernel = _kernel_handlers()
    if kernel != before["kernel_handlers"]:
        names = [signal.Signals(s).name for s in kernel if kernel[s] != before["kernel_handlers"].get(s)]
        leaked.append(f"the kernel's handler of {', '.join(names)} (replaced by native code; Python's "
                      f"signal.getsignal still shows its own)")
        for s in names:   # re-installing Python's handler puts Python's C handler back in the kernel
            num = signal.Signals[s]
            signal.signal(num, signal.getsignal(num))
    blocked = signal.pthread_sigmask(signal.SIG_BLOCK, [])
    if blocked != before["blocked"]:
        leaked.append(f"the blocked signals ({sorted(s.name for s in blocked)})")
        signal.pthread_sigmask(signal.SIG_SETMASK, before["blocked"])
    env = _environ()
    if env != before["environ"]:
        changed = sorted(k for k in set(env) | set(before["environ"]) if env.get(k) != before["environ"].get(k))
        leaked.append(f"environment variables {', '.join(changed)}")
        for k in changed:
            if k in before["environ"]:
                os.environ[k] = before["environ"][k]
            else:
                del os.environ[k]
    if os.getcwd() != before["cwd"]:
        leaked.append(f"the working directory ({os.getcwd()})")
        os.chdir(before["cwd"])
    n = before["numba_threads"]
    if n is not None and _numba_threads() != n:
        leaked.append(f"numba's thread count ({_numba_threads()}, was {n})")
        sys.modules["numba"].set_num_threads(n)
    if warnings.formatwarning is not before["formatwarning"]:
        leaked.append("warnings.formatwarning")
        warnings.formatwarning = before["formatwarning"]
    if before["interrupts"] is not None and _interrupt_state() != before["interrupts"]:
        state = sys.modules["cpgait.cli.interrupts"]._state
        if state.previous:
            leaked.append("cpgait.cli.interrupts installed")
        state.__init__()
    deadline = time.monotonic() + 1.0   # a non-daemon thread of the test's may still be ending
    while True:
        left = [t for t in threading.enumerate() if t not in before["threads"] and t.is_alive() and not t.daemon]
        if not left or time.monotonic() > deadline:
            break
        time.sleep(0.02)
    if left:
        leaked.append(f"running non-daemon threads {', '.join(t.name for t in left)}")
    children = [p for p in multiprocessing.active_children() if p.pid not in before["children"]]
    if children:
        leaked.append(f"running child processes {', '.join(str(p.pid) for p in children)}")
    return leaked


@pytest.fixture(autouse=True)
def process_state_guard(request):
    """Restore the process state of the module docstring after each test; fail a test that leaked it."""
    before = _snapshot()
    yield
    leaked = _restore(before)
    if leaked:
        pytest.fail(f"{request.node.nodeid} left changed: {'; '.join(leaked)} (restored for the next test; "
                    f"restore it in the test, with a fixture such as monkeypatch)", pytrace=False)


def pytest_report_header(config):
    """The versions the results depend on, and whether the physics goldens compare exactly."""
    import importlib.metadata as md
    import json
    from pathlib import Path

    versions = []
    for name in ("numpy", "numba", "mujoco", "gymnasium", "ray", "stable-baselines3", "torch"):
        try:
            versions.append(f"{name} {md.version(name)}")
        except md.PackageNotFoundError:
            versions.append(f"{name} absent")
    lines = ["cpgait versions: " + ", ".join(versions)]
    recorded = json.loads((Path(__file__).parent / "golden" / "versions.json").read_text())
    engines = sorted({v["mujoco"] for v in recorded.values()})
    try:
        installed = md.version("mujoco")
    except md.PackageNotFoundError:
        installed = None
    if installed is not None:
        how = ("exactly" if engines == [installed] else
               "at the tolerances of another engine version (tests/test_golden.py, docs/testing.md)")
        lines.append(f"physics goldens recorded with MuJoCo {', '.join(engines)}, compared {how}")
    return lines


@pytest.fixture
def sigint_raises():
    """SIGINT raises ``KeyboardInterrupt`` during the test, as in an interactive shell, and the
    handler the process had is back afterwards. The suite may run with SIGINT ignored: a job a
    shell starts in the background (a CI runner's, ``cmd &``) inherits ``SIG_IGN``, and Python
    then keeps it, so a test that sends itself a SIGINT must install the handler it relies on."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
