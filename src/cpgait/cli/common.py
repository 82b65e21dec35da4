"""Argument helpers shared by the sub-commands: output folders, number parsing."""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

from ..errors import CpgaitError, check_finite


def prepare_out_dir(path: str | os.PathLike, force: bool) -> Path:
    """Check that ``path`` can be written; return it as a Path, without creating anything.

    Refuses an existing folder unless ``force`` (then it is emptied only when the run starts
    writing, see :func:`create_out_dir`), and an unwritable parent. Call this during argument
    validation so that nothing is written when any argument is invalid.
    """
    out = Path(path)
    if out.exists():
        if not out.is_dir():
            raise CpgaitError(f"--out {str(out)!r} exists and is not a folder")
        if any(out.iterdir()) and not force:
            raise CpgaitError(f"--out {str(out)!r} already exists and is not empty; pass --force to overwrite it")
    parent = out.resolve().parent
    probe = parent
    while not probe.exists():
        probe = probe.parent
    try:  # os.access is not enough (root, read-only mounts, /proc): really try
        os.rmdir(tempfile.mkdtemp(prefix=".cpgait-probe-", dir=probe))
    except OSError:
        raise CpgaitError(f"--out {str(out)!r} is not writable (cannot create anything in {str(probe)!r})") from None
    return out


def create_out_dir(out: Path, force: bool) -> Path:
    """Create the folder checked by :func:`prepare_out_dir` (emptying it first if ``force``)."""
    if out.exists() and force:
        shutil.rmtree(out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise CpgaitError(f"--out {str(out)!r} cannot be created: {exc.strerror}") from None
    return out


def parse_float_pair(name: str, text: str) -> tuple[float, float]:
    """Parse ``"X,Y"`` into two finite floats, or raise naming the flag."""
    from ..pipeline.config import parse_pair

    pair = parse_pair(text, name)
    check_finite(name, pair)
    return pair


def prepare_out_file(path: str | os.PathLike, force: bool, suffix: str, flag: str = "--out") -> Path:
    """Check that the output file ``path`` (ending in ``suffix``) can be written, without writing it:
    not a folder, not existing unless ``force``, and its folder writable (really tried)."""
    out = Path(path)
    if out.suffix != suffix:
        raise CpgaitError(f"{flag} {str(out)!r} must end in {suffix}")
    if out.is_dir():
        raise CpgaitError(f"{flag} {str(out)!r} is a folder")
    if out.exists() and not force:
        raise CpgaitError(f"{flag} {str(out)!r} already exists; pass --force to overwrite it")
    probe = out.resolve().parent
    while not probe.exists():
        probe = probe.parent
    try:
        os.rmdir(tempfile.mkdtemp(prefix=".cpgait-probe-", dir=probe))
    except OSError:
        raise CpgaitError(f"{flag} {str(out)!r} is not writable (cannot create anything in {str(probe)!r})") from None
    return out
