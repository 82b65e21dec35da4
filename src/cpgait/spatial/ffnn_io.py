"""Weights files of the FFNN: ``.npz`` with a JSON metadata record (the only file I/O of the network).

Layout: arrays ``w1 b1 w2 b2 in_offset in_scale out_offset out_scale`` (float64) and ``meta``, a
0-d unicode array holding JSON::

    {"format": "cpgait-ffnn", "version": 1,
     "architecture": {"n_inputs", "n_hidden", "n_outputs", "output", "input_kind", "input_norm", "has_mode"},
     "mode_range": [lo, hi] | null, "robot": str | null, "leg": str | null,
     "training": {...}}

Loading never unpickles (``allow_pickle=False``). :func:`load_ffnn` checks the file against the
caller's expectations (architecture, input kind and normalisation, robot, leg) and raises
:class:`CpgaitError` naming the mismatch, so weights trained for one robot or input refuse to load
into another. Arrays round-trip bit for bit.
"""

from __future__ import annotations

import json
import os
import zipfile
from pathlib import Path

import numpy as np

from ..errors import CpgaitError
from .ffnn import FFNN, check_compatible

FORMAT = "cpgait-ffnn"
VERSION = 1
_ARRAYS = ("w1", "b1", "w2", "b2", "in_offset", "in_scale", "out_offset", "out_scale")


def save_ffnn(net: FFNN, path: str | os.PathLike) -> Path:
    """Write ``net`` to ``path`` (``.npz`` is appended if missing); returns the path written."""
    path = Path(path)
    if path.suffix != ".npz":
        path = path.with_name(path.name + ".npz")
    meta = {"format": FORMAT, "version": VERSION, "architecture": net.architecture(),
            "mode_range": None if net.mode_range is None else list(net.mode_range),
            "robot": net.robot, "leg": net.leg, "training": net.training}
    arrays = {name: np.asarray(getattr(net, name)) for name in _ARRAYS}
    try:
        with open(path, "wb") as fh:
            np.savez(fh, meta=np.array(json.dumps(meta)), **arrays)
    except OSError as exc:
        raise CpgaitError(f"weights file {str(path)!r} cannot be written: {exc.strerror}") from None
    return path


def load_ffnn(path: str | os.PathLike, **expected) -> FFNN:
    """Read a weights file; ``expected`` fields (see :func:`~cpgait.spatial.ffnn.check_compatible`:
    ``n_inputs n_hidden n_outputs output input_kind input_norm has_mode robot leg``) must match."""
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as data:
            files = set(data.files)
            missing = [k for k in ("meta",) + _ARRAYS if k not in files]
            if missing:
                raise CpgaitError(f"weights file {str(path)!r} is not a cpgait FFNN file "
                                  f"(missing {', '.join(missing)})")
            meta = json.loads(str(data["meta"][()]))
            arrays = {k: np.array(data[k]) for k in _ARRAYS}
    except FileNotFoundError:
        raise CpgaitError(f"weights file {str(path)!r} does not exist") from None
    except (OSError, EOFError, ValueError, zipfile.BadZipFile, json.JSONDecodeError) as exc:
        if isinstance(exc, CpgaitError):
            raise
        why = "it is empty" if isinstance(exc, EOFError) else str(exc)
        raise CpgaitError(f"weights file {str(path)!r} cannot be read as .npz ({why}); "
                          f"a file written by cpgait train is required") from None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise CpgaitError(f"weights file {str(path)!r} is not a cpgait FFNN file (format {meta.get('format')!r})"
                          if isinstance(meta, dict) else f"weights file {str(path)!r} has no metadata record")
    if meta.get("version") != VERSION:
        raise CpgaitError(f"weights file {str(path)!r} has format version {meta.get('version')!r}; "
                          f"this cpgait reads version {VERSION}")
    try:
        arch = meta["architecture"]
        net = FFNN(**arrays, output=arch["output"], input_kind=arch["input_kind"], input_norm=arch["input_norm"],
                   mode_range=None if meta["mode_range"] is None else tuple(meta["mode_range"]),
                   robot=meta.get("robot"), leg=meta.get("leg"), training=meta.get("training") or {})
    except (KeyError, TypeError) as exc:
        raise CpgaitError(f"weights file {str(path)!r} has an incomplete metadata record (no {exc})") from None
    except CpgaitError as exc:
        raise CpgaitError(f"weights file {str(path)!r}: {exc}") from None
    if net.architecture() != arch:
        raise CpgaitError(f"weights file {str(path)!r} is inconsistent: its arrays give {net.architecture()} "
                          f"but its metadata says {arch}")
    check_compatible(net, what=f"weights file {str(path)!r}", **expected)
    return net
