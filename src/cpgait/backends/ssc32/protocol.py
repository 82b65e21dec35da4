"""The SSC-32 / SSC-32U wire protocol: pure functions from numbers to bytes and back.

The Lynxmotion SSC-32 servo controller takes ASCII commands terminated by a carriage return
(``\\r``, 0x0D). The subset cpgait uses:

=========================================  ==================================================
command (bytes sent)                       meaning, reply
=========================================  ==================================================
``#0P1500#1P1620#2P1380T20\\r``              group move: every listed channel reaches its pulse
                                           width [us] at the same instant, ``T`` ms from now.
                                           No reply. ``P0`` turns that servo off.
``Q\\r``                                    movement status: one byte, ``+`` moving, ``.`` done.
``QP 5\\r``                                 pulse width of channel 5: one byte = pulse / 10
                                           (0 when the servo is off / never commanded).
``VER\\r``                                  firmware version, e.g. ``SSC32-V2.50USB\\r``.
=========================================  ==================================================

Channels are 0..31, pulses 500..2500 us (0 = off), ``T`` 1..65535 ms. The board's baud rates
are 9600, 38400 and 115200 (2400 on the old SSC-32 too; cpgait does not offer it).

cpgait always writes the compact form (no spaces, channels in ascending order), so a pose has
exactly one byte string, and every joint of one control step goes in one group move so that they
move together. This module imports nothing but the standard library.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Mapping

from ...errors import CpgaitError

N_CHANNELS = 32
"""Channels of an SSC-32 / SSC-32U: 0..31."""
PULSE_MIN_US = 500
"""Shortest pulse the board generates [us]."""
PULSE_MAX_US = 2500
"""Longest pulse the board generates [us]."""
PULSE_OFF = 0
"""``P0`` stops the pulse train: the servo goes limp."""
TIME_MAX_MS = 65535
"""Longest ``T`` a group move accepts [ms]."""
BAUD_RATES = (9600, 38400, 115200)
"""Baud rates cpgait accepts (the SSC-32U's settings)."""
CR = b"\r"
BITS_PER_BYTE = 10
"""Start bit + 8 data bits + stop bit: how many bit times one byte costs on the wire."""


def check_channel(channel) -> int:
    """Return ``channel`` as an int in 0..31 or raise."""
    try:
        ok = not isinstance(channel, bool) and int(channel) == channel and 0 <= int(channel) < N_CHANNELS
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise CpgaitError(f"channel = {channel!r} is not allowed; an integer in 0..{N_CHANNELS - 1} is required")
    return int(channel)


def check_pulse(name: str, pulse_us, allow_off: bool = False) -> int:
    """Return ``pulse_us`` as an int in 500..2500 (or 0 if ``allow_off``) or raise."""
    try:
        p = int(pulse_us)
    except (TypeError, ValueError):
        raise CpgaitError(f"{name} = {pulse_us!r} is not an integer pulse width [us]") from None
    if p != pulse_us:
        raise CpgaitError(f"{name} = {pulse_us!r} is not an integer pulse width [us]")
    if allow_off and p == PULSE_OFF:
        return p
    if not PULSE_MIN_US <= p <= PULSE_MAX_US:
        off = " (or 0 = off)" if allow_off else ""
        raise CpgaitError(f"{name} = {p} us is outside the board's range [{PULSE_MIN_US}, {PULSE_MAX_US}]{off}")
    return p


def check_baud(baud) -> int:
    """Return ``baud`` if it is one of :data:`BAUD_RATES`, else raise."""
    if baud not in BAUD_RATES:
        raise CpgaitError(f"baud = {baud!r} is not allowed; the SSC-32 runs at {', '.join(map(str, BAUD_RATES))}")
    return int(baud)


def group_move(pulses_us: Mapping[int, int], time_ms: int | None = None) -> bytes:
    """The group-move command for ``{channel: pulse_us}``, e.g. ``b"#0P1500#1P1620T20\\r"``.

    Channels are written in ascending order; ``time_ms`` (1..65535) is omitted when None, in which
    case the board moves at full speed. Pulses must be 500..2500 or 0 (off).
    """
    if not pulses_us:
        raise CpgaitError("a group move needs at least one channel")
    parts = []
    for ch in sorted(pulses_us):
        c = check_channel(ch)
        p = check_pulse(f"pulse of channel {c}", pulses_us[ch], allow_off=True)
        parts.append(f"#{c}P{p}")
    if time_ms is not None:
        t = int(time_ms)
        if t != time_ms or not 1 <= t <= TIME_MAX_MS:
            raise CpgaitError(f"time_ms = {time_ms!r} is not allowed; an integer in 1..{TIME_MAX_MS} is required")
        parts.append(f"T{t}")
    return ("".join(parts)).encode("ascii") + CR


def query_status() -> bytes:
    """``b"Q\\r"``: the board answers ``+`` (moving) or ``.`` (done)."""
    return b"Q" + CR


def query_pulse(channel: int) -> bytes:
    """``b"QP <ch>\\r"``: the board answers one byte, the pulse width / 10."""
    return f"QP {check_channel(channel)}".encode("ascii") + CR


def query_version() -> bytes:
    """``b"VER\\r"``: the board answers its firmware version, terminated by ``\\r``."""
    return b"VER" + CR


def decode_pulse_byte(reply: bytes) -> int:
    """Pulse width [us] from the one-byte answer to ``QP`` (0 = servo off)."""
    if len(reply) != 1:
        raise CpgaitError(f"QP reply {reply!r} is not one byte")
    return 10 * reply[0]


def command_bytes_per_second(n_channels: int, control_hz: float) -> float:
    """Upper bound of the bytes per second a stream of ``n_channels`` group moves needs.

    The longest move is ``#31P2500`` (8 bytes) per channel plus ``T65535\\r`` (7 bytes).
    """
    return (8 * n_channels + 7) * control_hz


_MOVE_TOKEN = re.compile(r"#\s*(\d+)\s*P\s*(\d+)(?:\s*S\s*(\d+))?|T\s*(\d+)", re.IGNORECASE)


@dataclass(frozen=True)
class GroupMove:
    """One parsed group move: ``pulses_us`` {channel: pulse [us]} and ``time_ms`` (None = no T)."""

    pulses_us: dict
    time_ms: int | None


def parse_group_move(command: bytes | str) -> GroupMove | None:
    """Parse one command (with or without the trailing ``\\r``) into a :class:`GroupMove`.

    Returns None for a command that is not a group move (``Q``, ``QP 3``, ``VER``); raises for a
    command that starts with ``#`` but does not parse.
    """
    text = command.decode("ascii") if isinstance(command, (bytes, bytearray)) else command
    text = text.strip().rstrip("\r")
    if not text.startswith("#"):
        return None
    pos, pulses, time_ms = 0, {}, None
    while pos < len(text):
        m = _MOVE_TOKEN.match(text, pos)
        if m is None:
            raise CpgaitError(f"cannot parse group move {text!r} at character {pos}")
        if m.group(4) is not None:
            time_ms = int(m.group(4))
        else:
            pulses[int(m.group(1))] = int(m.group(2))
        pos = m.end()
        while pos < len(text) and text[pos] == " ":
            pos += 1
    return GroupMove(pulses, time_ms)
