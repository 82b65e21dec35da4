"""A pseudo-terminal that plays an SSC-32, for the tests (independent of cpgait's own parser).

The board runs in a thread on the master end of ``os.openpty()``; pyserial opens the slave by
name (``board.port``). It parses group moves (``#<ch> P<us> ... T<ms>``), answers ``Q`` with
``+`` while the last move's ``T`` has not elapsed and ``.`` after, ``QP <ch>`` with one byte =
pulse / 10 (0 for a channel never commanded), and ``VER`` with a version string. ``answer=False``
plays a dead board (reads everything, answers nothing); :meth:`unplug` makes the port vanish.
"""

from __future__ import annotations

import os
import re
import select
import threading
import time
import tty

_MOVE = re.compile(r"#\s*(\d+)\s*P\s*(\d+)")
_TIME = re.compile(r"T\s*(\d+)\s*$")
_QP = re.compile(r"QP\s*(\d+)")


class FakeSsc32:
    def __init__(self, initial_pulses: dict | None = None, answer: bool = True, version: bytes = b"SSC32-V2.50USB"):
        self.master, self.slave = os.openpty()
        tty.setraw(self.slave)
        self.port = os.ttyname(self.slave)
        self.pulses = dict(initial_pulses or {})
        self.answer = answer
        self.version = version
        self.moves: list[tuple[float, dict, int | None]] = []  # (monotonic time, {ch: us}, T ms)
        self.commands: list[bytes] = []  # every command received, without the CR
        self._move_end = 0.0
        self._buf = b""
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()
        self.unplugged = False

    # ---- the board ------------------------------------------------------------------------------
    def _run(self):
        while not self._stop.is_set():
            r, _, _ = select.select([self.master], [], [], 0.01)
            if not r:
                continue
            try:
                data = os.read(self.master, 4096)
            except OSError:
                return
            self._buf += data
            while b"\r" in self._buf:
                line, self._buf = self._buf.split(b"\r", 1)
                self._handle(line)

    def _handle(self, line: bytes):
        text = line.decode("ascii").strip()
        with self._lock:
            self.commands.append(line)
        reply = b""
        if text.startswith("#"):
            pulses = {int(c): int(p) for c, p in _MOVE.findall(text)}
            m = _TIME.search(text)
            t_ms = int(m.group(1)) if m else None
            now = time.monotonic()
            with self._lock:
                self.pulses.update(pulses)
                self.moves.append((now, pulses, t_ms))
                self._move_end = now + (t_ms or 0) / 1000.0
        elif text == "Q":
            reply = b"+" if time.monotonic() < self._move_end else b"."
        elif text.startswith("QP"):
            reply = bytes(self.pulses.get(int(c), 0) // 10 for c in _QP.findall(text))
        elif text == "VER":
            reply = self.version + b"\r"
        if reply and self.answer:
            os.write(self.master, reply)

    # ---- test controls ----------------------------------------------------------------------------
    def move_list(self) -> list[dict]:
        with self._lock:
            return [dict(p) for _, p, _ in self.moves]

    def brown_out(self):
        """The board resets: every servo off."""
        with self._lock:
            self.pulses = {}

    def unplug(self):
        """The port vanishes: the other end's reads and writes fail from now on."""
        self.unplugged = True
        self._stop.set()
        self._thread.join(timeout=1.0)
        for fd in (self.master, self.slave):
            try:
                os.close(fd)
            except OSError:
                pass

    def close(self):
        if not self.unplugged:
            self.unplug()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
