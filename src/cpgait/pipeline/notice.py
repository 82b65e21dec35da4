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

from numba.core import event
from tqdm import tqdm

#: The messages printed in this process (each at most once).
_PRINTED: set[str] = set()


class _Notice(event.Listener):
    """Prints its message (once per process, on a fresh line: a progress bar may hold the line)
    when numba starts a compile."""

    def __init__(self, message: str):
        super().__init__()
        self.message = message

    def on_start(self, ev):
        if self.message not in _PRINTED:
            _PRINTED.add(self.message)
            tqdm.write(f"cpgait: {self.message}", file=sys.stderr)

    def on_end(self, ev):
        pass


@contextmanager
def compile_notice(message: str):
    """Within the block, print ``message`` (prefixed ``cpgait: ``, to stderr) when numba starts to
    compile a kernel; nothing when everything comes from numba's cache (or the JIT is disabled)."""
    if message in _PRINTED:
        yield
        return
    listener = _Notice(message)
    event.register("numba:compile", listener)
    try:
        yield
    finally:
        event.unregister("numba:compile", listener)
