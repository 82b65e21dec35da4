"""A one-line notice while numba compiles: the first run on a machine compiles the step loop (a
minute or two), and a call that would otherwise sit silent says why it waits."""

from __future__ import annotations

import sys
import threading

#: Seconds a call may take before its notice is printed (a load from numba's cache takes less).
NOTICE_DELAY_S = 2.0


def compile_notice(message: str, delay_s: float = NOTICE_DELAY_S) -> threading.Timer:
    """A started daemon timer that prints ``message`` (prefixed ``cpgait: ``) to stderr after
    ``delay_s`` [s] unless it is cancelled first: start it before a call that may compile, cancel
    it after."""
    timer = threading.Timer(delay_s, lambda: print(f"cpgait: {message}", file=sys.stderr, flush=True))
    timer.daemon = True
    timer.start()
    return timer
