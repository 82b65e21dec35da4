"""Compiling ahead on another core: kernels a cold start will need next, compiled by a helper process
while this one compiles the step loop.

On a fresh install numba compiles in the process that needs the kernel, one kernel at a time, on
one core. Some kernels a walk needs are independent of each other: the step loop
(:func:`cpgait.pipeline.step.run_chunk`) and the maker of its argument
(:func:`cpgait.pipeline.robot.new_robot`) share no code. :class:`CompileAhead` hands such kernels,
with their exact signatures, to a helper process (``python -m cpgait.pipeline.ahead``) that
compiles them into numba's on-disk cache, the same cache this process reads, while this process
compiles the rest. The helper starts only when numba really compiles (its ``numba:compile``
event: on a warm cache nothing starts) and only where there is a second core; it writes nothing
but numba's cache files (numba writes them whole or not at all), so a helper that fails, or is
killed, costs nothing but the time: this process then compiles the kernel itself, as it would
have without it. ``CPGAIT_COMPILE_AHEAD=0`` turns it off.
"""

from __future__ import annotations

import importlib
import os
import pickle
import subprocess
import sys

from numba.core import event

#: The environment variable that turns compiling ahead off ("0").
SWITCH = "CPGAIT_COMPILE_AHEAD"
#: How long [s] to wait for the helper before compiling its kernels here instead.
WAIT_S = 300.0


def _enabled() -> bool:
    return os.environ.get(SWITCH, "1") != "0" and (os.cpu_count() or 1) > 1


class CompileAhead(event.Listener):
    """``with CompileAhead([(dispatcher, signature), ...]) as ahead: <compile something>`` starts
    the helper process that compiles those kernels when numba starts its first compile inside the
    block; :meth:`wait` then waits for it (their overloads load from the cache afterwards)."""

    def __init__(self, kernels: list[tuple]):
        super().__init__()
        self.kernels = [(d.py_func.__module__, d.py_func.__qualname__, tuple(sig)) for d, sig in kernels]
        self.process: subprocess.Popen | None = None
        self._on = False        # listening for numba's compile events (within the block)
        self._tried = False     # the helper was started, or could not be: once per block

    def __enter__(self):
        self._on = _enabled()
        if self._on:
            event.register("numba:compile", self)
        return self

    def __exit__(self, *exc):
        if self._on:
            event.unregister("numba:compile", self)
            self._on = False
        return False

    def on_start(self, ev):
        if self._tried:
            return
        self._tried = True
        try:
            # numba's own pickler (what its cache writes signatures with): a signature may hold
            # ctypes function types (a plant's simulator entry points) that pickle cannot
            from numba.core.serialize import dumps
            payload = dumps(self.kernels)
            self.process = subprocess.Popen([sys.executable, "-m", __name__], stdin=subprocess.PIPE,
                                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            self.process.stdin.write(payload)
            self.process.stdin.close()
        except (OSError, pickle.PicklingError, TypeError, AttributeError):   # not ahead, then: compiled here
            self.wait(timeout_s=0.0)
            self.process = None

    def on_end(self, ev):
        pass

    def wait(self, timeout_s: float = WAIT_S) -> None:
        """Wait for the helper, if it started, at most ``timeout_s`` (default :data:`WAIT_S`); it is
        stopped after that, or when this wait is interrupted (Ctrl-C)."""
        if self.process is None:
            return
        try:
            self.process.wait(timeout=timeout_s)
        except BaseException as exc:
            self.process.kill()
            self.process.wait()
            if not isinstance(exc, subprocess.TimeoutExpired):
                raise


def main() -> int:
    """The helper: compile each ``(module, function, signature)`` read (pickled) from stdin."""
    kernels = pickle.loads(sys.stdin.buffer.read())
    for module, name, sig in kernels:
        dispatcher = importlib.import_module(module)
        for part in name.split("."):
            dispatcher = getattr(dispatcher, part)
        dispatcher.compile(sig)
    return 0


if __name__ == "__main__":
    sys.exit(main())
