"""numba's on-disk cache, made to follow the package's sources.

numba keys each cached function on its own source file's time stamp and size, not on the
functions it calls: after an edit of ``kernel.py`` (a ``git pull`` into an editable install) the
cached step loop in another file keeps running the old kernel linked into it. At import,
:func:`refresh` compares one stamp of every ``.py`` file of the package (path, size, modification
time) with the one it recorded in ``cpgait/__pycache__``; when they differ it deletes the package's
``*.nbi`` / ``*.nbc`` files, so everything compiles afresh once. It reads file stamps only (about a
millisecond) and imports nothing heavy; where the package folder is read-only (an installed wheel)
it does nothing (numba caches elsewhere, and a reinstall changes every file's stamp).
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent
MARKER = PACKAGE / "__pycache__" / "numba-sources.sha256"


def sources_stamp(root: Path = PACKAGE) -> str:
    """SHA-256 of (relative path, size, modification time) of every ``.py`` file under ``root``."""
    h = hashlib.sha256()
    for path in sorted(root.rglob("*.py")):
        st = path.stat()
        h.update(f"{path.relative_to(root)}\0{st.st_size}\0{st.st_mtime_ns}\n".encode())
    return h.hexdigest()


def refresh(root: Path = PACKAGE) -> bool:
    """Delete the package's numba cache files if its sources changed since the last check; returns
    True when it deleted them. Never raises (a cache it cannot manage is numba's own business)."""
    marker = root / "__pycache__" / MARKER.name
    try:
        stamp = sources_stamp(root)
        if marker.exists() and marker.read_text().strip() == stamp:
            return False
        if not os.access(root, os.W_OK):
            return False
        for cached in [*root.rglob("*.nbi"), *root.rglob("*.nbc")]:
            cached.unlink(missing_ok=True)
        marker.parent.mkdir(exist_ok=True)
        tmp = marker.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(stamp + "\n")
        os.replace(tmp, marker)
        return True
    except OSError:
        return False
