"""A one-line notice while numba compiles: the first run on a machine compiles the step loop, and a
call that would otherwise sit silent says why it waits.

The notice is driven by numba's own event API (``numba.core.event``): numba fires its
``numba:compile`` event only when it compiles, never when it loads a kernel from its cache, so a
notice is printed exactly when the wait is real, at the start of the first compile inside
:func:`compile_notice`. Each message is printed at most once per process, on a line of its own.
"""

from __future__ import annotations

import sys
from contextlib import contextmanager

#: The messages printed in this process (each at most once).
_PRINTED: set[str] = set()


def _say(message: str) -> None:
    if message in _PRINTED:
        return
    _PRINTED.add(message)
    try:   # a progress bar may hold the line: start a fresh one
        from tqdm import tqdm
        tqdm.write(f"cpgait: {message}", file=sys.stderr)
    except ImportError:   # pragma: no cover - tqdm is a dependency
        print(f"cpgait: {message}", file=sys.stderr, flush=True)


@contextmanager
def compile_notice(message: str):
    """Within the block, print ``message`` (prefixed ``cpgait: ``, to stderr) when numba starts to
    compile a kernel; nothing when everything comes from numba's cache (or the JIT is disabled)."""
    try:
        from numba.core import event
    except ImportError:   # pragma: no cover - numba is a dependency
        yield
        return
    if message in _PRINTED:
        yield
        return

    class _Listener(event.Listener):
        def on_start(self, ev):
            _say(message)

        def on_end(self, ev):
            pass

    listener = _Listener()
    event.register("numba:compile", listener)
    try:
        yield
    finally:
        event.unregister("numba:compile", listener)
