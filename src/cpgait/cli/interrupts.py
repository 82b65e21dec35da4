"""Ctrl-C and SIGTERM of a command: the first starts the orderly stop, later ones cannot cut it.

:func:`install` (called by :func:`cpgait.cli.main` before anything else) makes SIGINT and SIGTERM
raise :class:`KeyboardInterrupt` once: the command stops what it runs and writes what ran. Every
later SIGINT or SIGTERM is ignored, with one line on stderr saying so, so that a second Ctrl-C
50 ms after the first does not cut the writing (SIGKILL, or Ctrl-\\ = SIGQUIT, still ends the
process at once). Inside :func:`deferred` (moving finished results into place) even the first
signal waits: it is raised when the section ends.
"""

from __future__ import annotations

import os
import signal
import threading
from contextlib import contextmanager

SIGNALS = (signal.SIGINT, signal.SIGTERM)


class _State:
    def __init__(self):
        self.command = "cpgait"
        self.received: list[int] = []   # every SIGINT / SIGTERM received, in order
        self.raised = False             # the KeyboardInterrupt of the first one was raised
        self.depth = 0                  # nesting of deferred() sections
        self.told = False               # the message of an ignored signal was printed
        self.previous: dict = {}


_state = _State()


def _say(text: str) -> None:
    try:   # not print(): the handler may run inside a print to stderr (a reentrant buffered write)
        os.write(2, f"{_state.command}: {text}\n".encode())
    except OSError:
        pass


def _handler(signum, frame):
    _state.received.append(signum)
    name = "Ctrl-C" if signum == signal.SIGINT else signal.Signals(signum).name
    if not _state.raised:
        if _state.depth == 0:
            _state.raised = True
            raise KeyboardInterrupt
        _say(f"{name}: stopping once the results being moved are in place")
    elif not _state.told:
        _state.told = True
        _say(f"{name} ignored: stopping and writing what ran (kill -9 ends it now, losing that)")


def install(command: str = "cpgait") -> bool:
    """Route SIGINT and SIGTERM through the handler of the module docstring; False (nothing done)
    outside the main thread, where Python delivers no signals."""
    if threading.current_thread() is not threading.main_thread():
        return False
    _state.__init__()
    _state.command = command
    _state.previous = {s: signal.signal(s, _handler) for s in SIGNALS}
    return True


def set_command(command: str) -> None:
    """Name the command in the handler's messages (``cpgait walk``)."""
    _state.command = command


def uninstall() -> None:
    """Restore the handlers :func:`install` replaced."""
    for s, h in _state.previous.items():
        signal.signal(s, h)
    _state.previous = {}


def received() -> list[int]:
    """The SIGINT / SIGTERM numbers received since :func:`install`."""
    return list(_state.received)


@contextmanager
def deferred():
    """A section no SIGINT / SIGTERM interrupts; a first one that arrives inside is raised at its end."""
    _state.depth += 1
    try:
        yield
    finally:
        _state.depth -= 1
    if _state.depth == 0 and _state.received and not _state.raised and _state.previous:
        _state.raised = True
        raise KeyboardInterrupt
