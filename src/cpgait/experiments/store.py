"""The results store of a sweep: one SQLite file, one row per finished trial.

Why SQLite (and not Parquet): a sweep must survive being killed at any instant. SQLite in WAL mode
commits each row atomically (a row is either wholly in the file or absent, even after SIGKILL or a
power cut with ``synchronous=FULL``), appends cost one small write each, readers can watch a running
sweep, and it ships with Python (no extra dependency). Parquet files are immutable: appending a row
means rewriting a file or keeping many small ones, and a kill mid-write leaves a torn file.

Layout of ``DIR/results.sqlite``:

``meta(key, value)``
    ``format`` (``cpgait-sweep-1``), ``sweep_id`` (hash of the sorted trial ids, see
    :func:`cpgait.experiments.sweep.sweep_id`), ``n_trials``, ``definition`` (JSON: the grid or
    trial list that made the sweep), ``created_utc``, ``cpgait_version``.
``trials`` (one row per finished trial)
    ``id`` (primary key: the trial's stable id), ``idx`` (position in the grid), ``status``
    (``ok`` | ``fell`` | ``error``), ``error`` (text or NULL), ``config`` (JSON: the full resolved
    WalkConfig dict), ``metrics`` (JSON: the walk's metrics without ``config``; ``{}`` for an error),
    ``wall_s`` (the trial's wall time [s]), ``finished_utc``.

Only the process that runs the sweep writes the store (the workers return their results to it).
"""

from __future__ import annotations

import datetime as _dt
import json
import math
import os
import sqlite3
from pathlib import Path

from ..errors import CpgaitError, WriteError

STORE_FILE = "results.sqlite"
LOCK_SUFFIX = ".lock"
FORMAT = "cpgait-sweep-1"
STATUSES = ("ok", "fell", "error")

_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS trials (
    id TEXT PRIMARY KEY,
    idx INTEGER NOT NULL,
    status TEXT NOT NULL CHECK (status IN ('ok', 'fell', 'error')),
    error TEXT,
    config TEXT NOT NULL,
    metrics TEXT NOT NULL,
    wall_s REAL,
    finished_utc TEXT NOT NULL
);
"""


def _json(obj) -> str:
    def plain(o):
        if hasattr(o, "item"):
            return o.item()
        if isinstance(o, (tuple, set)):
            return list(o)
        return str(o)
    return json.dumps(obj, sort_keys=True, allow_nan=True, default=plain)


def store_path(out_dir: str | Path) -> Path:
    """The SQLite file of the store in ``out_dir`` (or ``out_dir`` itself if it is that file)."""
    p = Path(out_dir)
    return p if p.suffix == ".sqlite" else p / STORE_FILE


def _connect(path: Path) -> sqlite3.Connection:
    con = sqlite3.connect(str(path), isolation_level=None, timeout=30.0)   # autocommit: one row, one commit
    con.execute("PRAGMA journal_mode=WAL")
    con.execute("PRAGMA synchronous=FULL")
    return con


def describe_difference(stored: dict, new: dict) -> str:
    """A short human reason why two sweep definitions differ (first differences, up to three)."""
    diffs = []
    for table in sorted(set(stored) | set(new)):
        a, b = stored.get(table), new.get(table)
        if a == b:
            continue
        if isinstance(a, dict) and isinstance(b, dict):
            for k in sorted(set(a) | set(b)):
                if a.get(k) != b.get(k):
                    if k not in a:
                        diffs.append(f"[{table}] {k} is new ({b[k]!r})")
                    elif k not in b:
                        diffs.append(f"[{table}] {k} is gone (was {a[k]!r})")
                    else:
                        diffs.append(f"[{table}] {k}: stored {a[k]!r}, now {b[k]!r}")
        else:
            diffs.append(f"{table} differs")
    if not diffs:
        return "the trials differ"
    more = f" (and {len(diffs) - 3} more)" if len(diffs) > 3 else ""
    return "; ".join(diffs[:3]) + more


#: The most ids :meth:`Store.rows` asks SQLite for in one query (its default variable limit is 999).
MAX_SQL_IDS = 900


class Store:
    """A sweep's results store (see the module docstring). Open it with :meth:`open_for_sweep`
    (to run) or :meth:`read` (to report)."""

    def __init__(self, path: Path, con: sqlite3.Connection):
        self.path = path
        self._con = con
        self._lock_fd = None   # held by the one process running the sweep (open_for_sweep)

    # --- opening -----------------------------------------------------------------------------
    @classmethod
    def open_for_sweep(cls, out_dir, sweep_id: str, n_trials: int, definition: dict) -> "Store":
        """Create the store in ``out_dir``, or reopen it to resume the same sweep.

        Refuses a store written by a different set of trials (saying what differs), and a folder that
        holds other files but no store.
        """
        out = Path(out_dir)
        path = store_path(out)
        if path.exists():
            lock = _lock(path)
            if creation_interrupted(path):   # killed while creating it: start it again
                return cls._init(path, _connect(path), sweep_id, n_trials, definition, lock)
            store = cls.read(path)
            store._lock_fd = lock
            try:
                store.check_same_sweep(sweep_id, n_trials, definition, out)
            except CpgaitError:
                store.close()
                raise
            return store
        if out.exists() and not out.is_dir():
            raise CpgaitError(f"{str(out)!r} exists and is not a folder")
        if out.exists() and any(p.name != path.name + LOCK_SUFFIX for p in out.iterdir()):
            raise CpgaitError(f"{str(out)!r} holds other files but no results store ({STORE_FILE}); "
                              f"use a new output folder")
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise CpgaitError(f"{str(out)!r} cannot be created: {exc.strerror}") from None
        lock = _lock(path)
        return cls._init(path, _connect(path), sweep_id, n_trials, definition, lock)

    @classmethod
    def _init(cls, path, con, sweep_id, n_trials, definition, lock=None) -> "Store":
        meta = {"format": FORMAT, "sweep_id": sweep_id, "n_trials": str(n_trials), "definition": _json(definition),
                "created_utc": _now(), "cpgait_version": _cpgait_version()}
        try:
            con.executescript(_SCHEMA)
            with con:   # one transaction: the meta table is complete or absent
                con.execute("BEGIN")
                con.executemany("INSERT OR REPLACE INTO meta VALUES (?, ?)", meta.items())
        except sqlite3.OperationalError as exc:
            con.close()
            raise WriteError(f"the results store {str(path)!r} cannot be created ({exc})") from None
        store = cls(path, con)
        store._lock_fd = lock
        return store

    @classmethod
    def read(cls, out_dir) -> "Store":
        """Open an existing store (a folder holding ``results.sqlite``, or the file itself)."""
        path = store_path(out_dir)
        if not path.exists():
            raise CpgaitError(f"{str(out_dir)!r} holds no results store ({STORE_FILE}); "
                              f"run 'cpgait sweep GRID.toml --out {out_dir}' first")
        try:
            con = _connect(path)
            fmt = con.execute("SELECT value FROM meta WHERE key = 'format'").fetchone()
            damage = con.execute("PRAGMA quick_check(1)").fetchone()[0]   # every page, before any row is read
        except sqlite3.DatabaseError as exc:
            raise CpgaitError(f"{str(path)!r} is not a cpgait results store ({exc})") from None
        if damage != "ok":
            con.close()
            raise CpgaitError(f"{str(path)!r} is damaged ({damage}); its finished trials cannot be trusted: "
                              f"run the sweep again with --force, or into a new --out folder")
        if fmt is None or fmt[0] != FORMAT:
            con.close()
            raise CpgaitError(f"{str(path)!r} is not a cpgait results store (format {fmt and fmt[0]!r}, "
                              f"expected {FORMAT!r})")
        return cls(path, con)

    def release(self) -> None:
        """Let go of the writer lock (the sweep is done writing; reading goes on)."""
        if self._lock_fd is not None:
            os.close(self._lock_fd)
            self._lock_fd = None

    def close(self) -> None:
        self._con.close()
        self.release()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def check_same_sweep(self, sweep_id: str, n_trials: int, definition: dict, label=None) -> None:
        """Raise (saying what differs) unless this store belongs to the sweep ``sweep_id``."""
        meta = self.meta()
        if meta.get("sweep_id") != sweep_id:
            stored = json.loads(meta.get("definition", "{}"))
            why = describe_difference(stored, json.loads(_json(definition)))
            what = "optimisation" if "optimize" in stored else "sweep"
            raise CpgaitError(
                f"{str(label or self.path)!r} holds the results of a different {what} ({meta.get('n_trials')} trials, "
                f"this one {n_trials}: {why}); refusing to mix them: use a new output folder, or --force to replace "
                f"them")

    # --- writing -------------------------------------------------------------------------------
    def write(self, trial_id: str, index: int, config: dict, result: dict) -> None:
        """Commit one finished trial (``result`` from :func:`cpgait.experiments.executors.run_trial`).

        The row is durable when this returns. Writing an id twice raises (a trial runs once)."""
        status = result["status"]
        if status not in STATUSES:
            raise CpgaitError(f"trial status {status!r} is not one of {', '.join(STATUSES)}")
        metrics = {k: v for k, v in (result.get("metrics") or {}).items() if k != "config"}
        try:
            self._con.execute("INSERT INTO trials VALUES (?, ?, ?, ?, ?, ?, ?, ?)",
                              (trial_id, int(index), status, result.get("error"), _json(config), _json(metrics),
                               result.get("wall_s"), _now()))
        except sqlite3.IntegrityError:
            raise CpgaitError(f"trial {trial_id} is already in the store {str(self.path)!r}") from None
        except sqlite3.OperationalError as exc:   # a full disk, a read-only folder: the row is not in, the rest is
            raise WriteError(f"the results store {str(self.path)!r} cannot be written ({exc})") from None

    # --- reading -------------------------------------------------------------------------------
    def meta(self) -> dict:
        """The meta table as ``{key: text}``."""
        return dict(self._con.execute("SELECT key, value FROM meta").fetchall())

    def definition(self) -> dict:
        """The grid definition the sweep was made from."""
        return json.loads(self.meta().get("definition", "{}"))

    def n_trials(self) -> int:
        """How many trials the sweep has in all (finished or not)."""
        return int(self.meta().get("n_trials", 0))

    def done_ids(self) -> set[str]:
        """Ids of the finished trials."""
        return {r[0] for r in self._con.execute("SELECT id FROM trials")}

    def status_counts(self) -> dict[str, int]:
        """``{status: count}`` of the finished trials."""
        return dict(self._con.execute("SELECT status, COUNT(*) FROM trials GROUP BY status").fetchall())

    def rows(self, ids=None) -> list[dict]:
        """Every finished trial in grid order (of ``ids`` only, when given): ``{"id", "index",
        "status", "error", "config" (dict), "metrics" (dict), "wall_s", "finished_utc"}``."""
        sql = "SELECT id, idx, status, error, config, metrics, wall_s, finished_utc FROM trials"
        wanted = None if ids is None else list(ids)
        args: list = []
        if wanted is not None and len(wanted) <= MAX_SQL_IDS:   # else filtered below (SQLite's variable limit)
            sql += f" WHERE id IN ({','.join('?' * len(wanted))})"
            args = wanted
        cur = self._con.execute(sql + " ORDER BY idx", args)
        if wanted is not None and len(wanted) > MAX_SQL_IDS:
            keep = set(wanted)
            cur = [r for r in cur if r[0] in keep]
        return [{"id": r[0], "index": r[1], "status": r[2], "error": r[3], "config": json.loads(r[4]),
                 "metrics": json.loads(r[5]), "wall_s": r[6], "finished_utc": r[7]} for r in cur]

    def __len__(self) -> int:
        return self._con.execute("SELECT COUNT(*) FROM trials").fetchone()[0]


def _lock(path: Path) -> int | None:
    """Take the store's writer lock (``results.sqlite.lock``): one sweep at a time writes a store.

    An advisory ``flock``: the kernel drops it when the process ends, however it ends (SIGKILL too),
    so a killed sweep never leaves a stale lock. Returns the file descriptor (None without fcntl)."""
    try:
        import fcntl
    except ImportError:   # not POSIX: no lock
        return None
    fd = os.open(str(path) + LOCK_SUFFIX, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        holder = os.pread(fd, 32, 0).decode(errors="replace").strip()
        os.close(fd)
        raise CpgaitError(f"another sweep{' (pid ' + holder + ')' if holder else ''} is writing "
                          f"{str(path)!r}; wait for it to finish or stop it") from None
    os.ftruncate(fd, 0)
    os.pwrite(fd, str(os.getpid()).encode(), 0)
    return fd


def creation_interrupted(path: Path) -> bool:
    """True for a store file whose creation was interrupted: no meta row and no trial row."""
    try:
        con = sqlite3.connect(str(path), timeout=30.0)
        try:
            tables = {r[0] for r in con.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
            if "meta" in tables and con.execute("SELECT COUNT(*) FROM meta").fetchone()[0]:
                return False
            return "trials" not in tables or not con.execute("SELECT COUNT(*) FROM trials").fetchone()[0]
        finally:
            con.close()
    except sqlite3.DatabaseError:
        return False


def _now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="milliseconds")


def _cpgait_version() -> str:
    try:
        from importlib.metadata import version
        return version("cpgait")
    except Exception:   # not installed (running from a source tree)
        return "unknown"


def finite_or_none(v):
    """A float that is NaN/inf becomes None (for reports)."""
    return None if isinstance(v, float) and not math.isfinite(v) else v
