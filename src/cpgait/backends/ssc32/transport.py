"""Byte transports for the SSC-32 backend: the serial port, and the ``--dry-run`` file.

A transport moves bytes and nothing else; every failure is a one-line
:class:`~cpgait.errors.CpgaitError`, and every read returns within ``timeout_s``:

    write(data: bytes) -> None
    read(n: int) -> bytes                 at most n bytes; fewer when the timeout expires
    read_until(terminator=b"\\r") -> bytes  up to and including the terminator, or what came in time
    reset_input() -> None                 drop unread input
    close() -> None                       idempotent

Dry-run file format (``--dry-run FILE``): one line per write, ``<t>\\t<bytes>\\n``, where ``<t>``
is the time in seconds since the transport was opened (six decimals) and ``<bytes>`` the exact
bytes that would go down the wire, including the terminating carriage return, e.g.::

    0.020000\\t#0P1500#1P1620#2P1380T20\\r\\n

The commands are pure ASCII without newlines, so each line holds exactly one write. The
dry-run plays an idle board: ``Q`` answers ``.``, ``QP`` the last pulse sent to the channel
(initially the pulses given at construction, else 0 = off), ``VER`` ``DRYRUN``.
:func:`read_dry_run` and :func:`dry_run_moves` parse the file back.
"""

from __future__ import annotations

import errno
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Protocol

from ...errors import CpgaitError
from .protocol import CR, GroupMove, check_baud, check_channel, parse_group_move


class Transport(Protocol):
    """What the SSC-32 backend needs from a byte channel (module docstring)."""

    name: str
    timeout_s: float

    def write(self, data: bytes) -> None: ...
    def read(self, n: int) -> bytes: ...
    def read_until(self, terminator: bytes = CR) -> bytes: ...
    def reset_input(self) -> None: ...
    def close(self) -> None: ...


class SerialTransport:
    """A pyserial port, opened exclusively, with a read and write timeout of ``timeout_s``."""

    def __init__(self, port: str, baud: int = 115200, timeout_s: float = 0.1):
        import serial  # pyserial; imported here so the rest of cpgait never needs it

        self._serial_mod = serial
        self.name = str(port)
        self.baud = check_baud(baud)
        self.timeout_s = float(timeout_s)
        try:
            self._ser = serial.Serial(self.name, self.baud, timeout=self.timeout_s,
                                      write_timeout=self.timeout_s, exclusive=True)
        except serial.SerialException as exc:
            raise CpgaitError(_open_error(self.name, exc)) from None
        except (OSError, ValueError) as exc:
            raise CpgaitError(f"cannot open serial port {self.name!r}: {exc}") from None

    def write(self, data: bytes) -> None:
        try:
            n = self._ser.write(data)
        except self._serial_mod.SerialTimeoutException:
            raise CpgaitError(f"write to serial port {self.name!r} timed out after {self.timeout_s:g} s "
                              f"(is the board powered and the cable connected?)") from None
        except (self._serial_mod.SerialException, OSError, TypeError) as exc:
            raise CpgaitError(f"write to serial port {self.name!r} failed (port disconnected?): {exc}") from None
        if n is not None and n != len(data):
            raise CpgaitError(f"write to serial port {self.name!r} sent {n} of {len(data)} bytes")

    def read(self, n: int) -> bytes:
        try:
            return self._ser.read(n)
        except (self._serial_mod.SerialException, OSError, TypeError) as exc:
            raise CpgaitError(f"read from serial port {self.name!r} failed (port disconnected?): {exc}") from None

    def read_until(self, terminator: bytes = CR) -> bytes:
        try:
            return self._ser.read_until(terminator, size=128)
        except (self._serial_mod.SerialException, OSError, TypeError) as exc:
            raise CpgaitError(f"read from serial port {self.name!r} failed (port disconnected?): {exc}") from None

    def reset_input(self) -> None:
        try:
            self._ser.reset_input_buffer()
        except (self._serial_mod.SerialException, OSError, TypeError) as exc:
            raise CpgaitError(f"serial port {self.name!r} failed (port disconnected?): {exc}") from None

    def close(self) -> None:
        try:
            self._ser.close()
        except Exception:  # closing a vanished port must never raise on the way out
            pass


def _open_error(port: str, exc: Exception) -> str:
    code = getattr(exc, "errno", None)
    text = str(exc)
    if code == errno.ENOENT or "No such file" in text:
        return f"serial port {port!r} does not exist (is the SSC-32 plugged in? try ls /dev/ttyUSB* /dev/ttyACM*)"
    if code in (errno.EACCES, errno.EPERM) or "Permission denied" in text:
        return f"no permission to open serial port {port!r} (add your user to the 'dialout' group)"
    if code in (errno.EBUSY, errno.EAGAIN) or "exclusively lock" in text or "busy" in text.lower():
        return f"serial port {port!r} is busy (another program has it open)"
    return f"cannot open serial port {port!r}: {text}"


class SimulatedClock:
    """A clock that only moves when slept on: a dry run (``--dry-run FILE``) writes the same byte
    stream as a real session, with the timestamps it would have had, without waiting for them."""

    def __init__(self):
        self.t = 0.0

    def now(self) -> float:
        return self.t

    def sleep(self, dt: float) -> None:
        self.t += max(0.0, dt)


class DryRunTransport:
    """Writes every command with a timestamp to ``path`` instead of a port (module docstring)."""

    def __init__(self, path: str | os.PathLike, clock: Callable[[], float] = time.monotonic,
                 initial_pulses_us: dict | None = None, timeout_s: float = 0.1):
        self.name = f"dry-run:{path}"
        self.timeout_s = float(timeout_s)
        self._clock = clock
        self._t0 = clock()
        try:
            self._file = open(path, "wb")
        except OSError as exc:
            raise CpgaitError(f"--dry-run file {str(path)!r} cannot be written: {exc.strerror}") from None
        self._pulses = {check_channel(c): int(p) for c, p in (initial_pulses_us or {}).items()}
        self._replies = bytearray()

    def write(self, data: bytes) -> None:
        if self._file.closed:
            raise CpgaitError(f"{self.name} is closed")
        for line in data.split(CR)[:-1] if data.endswith(CR) else [data]:
            self._file.write(f"{self._clock() - self._t0:.6f}\t".encode("ascii") + line + CR + b"\n")
            self._play(line)
        self._file.flush()

    def _play(self, line: bytes) -> None:
        move = parse_group_move(line)
        text = line.decode("ascii").strip().upper()
        if move is not None:
            self._pulses.update(move.pulses_us)
        elif text == "Q":
            self._replies += b"."
        elif text == "VER":
            self._replies += b"DRYRUN" + CR
        elif text.startswith("QP"):
            for tok in text.split("QP")[1:]:
                self._replies.append(self._pulses.get(int(tok), 0) // 10)

    def read(self, n: int) -> bytes:
        out, self._replies = bytes(self._replies[:n]), self._replies[n:]
        return out

    def read_until(self, terminator: bytes = CR) -> bytes:
        i = self._replies.find(terminator)
        return self.read(len(self._replies) if i < 0 else i + len(terminator))

    def reset_input(self) -> None:
        self._replies.clear()

    def close(self) -> None:
        if not self._file.closed:
            self._file.close()


@dataclass(frozen=True)
class DryRunRecord:
    """One line of a dry-run file: ``t_s`` [s since open] and the exact ``command`` bytes (with CR)."""

    t_s: float
    command: bytes


def read_dry_run(path: str | os.PathLike) -> list[DryRunRecord]:
    """Parse a ``--dry-run`` file back into its records, in order."""
    p = Path(path)
    try:
        raw = p.read_bytes()
    except OSError as exc:
        raise CpgaitError(f"dry-run file {str(p)!r} cannot be read: {exc.strerror}") from None
    records = []
    for i, line in enumerate(raw.split(b"\n")[:-1], start=1):
        t, sep, cmd = line.partition(b"\t")
        if not sep or not cmd.endswith(CR):
            raise CpgaitError(f"dry-run file {p.name!r} line {i} is not '<t>\\t<command>\\r'")
        try:
            records.append(DryRunRecord(float(t), cmd))
        except ValueError:
            raise CpgaitError(f"dry-run file {p.name!r} line {i}: time {t!r} is not a number") from None
    return records


def dry_run_moves(path: str | os.PathLike) -> list[tuple[float, GroupMove]]:
    """The group moves of a ``--dry-run`` file as ``(t_s, GroupMove)``, queries left out."""
    out = []
    for rec in read_dry_run(path):
        move = parse_group_move(rec.command)
        if move is not None:
            out.append((rec.t_s, move))
    return out
