"""Helpers shared by the sub-commands: outputs written whole or not at all (:class:`Output`), number parsing."""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

from ..errors import CpgaitError, WriteError, check_finite


def _probe_writable(out: Path, flag: str) -> None:
    """Really create and remove a folder where ``out`` will be made (os.access misleads for root,
    read-only mounts and /proc)."""
    probe = out.resolve().parent
    while not probe.exists():
        probe = probe.parent
    try:
        os.rmdir(tempfile.mkdtemp(prefix=".cpgait-probe-", dir=probe))
    except OSError:
        raise CpgaitError(f"{flag} {str(out)!r} is not writable (cannot create anything in {str(probe)!r})") from None


def _has_content(path: Path) -> bool:
    return path.is_file() or (path.is_dir() and any(path.iterdir()))


def _exchange(a: Path, b: Path) -> bool:
    """Swap two paths in one step (Linux ``renameat2(RENAME_EXCHANGE)``); False where unsupported."""
    import ctypes
    import errno
    try:
        fn = ctypes.CDLL(None, use_errno=True).renameat2
    except (OSError, AttributeError):
        return False
    at_fdcwd, rename_exchange = -100, 2
    if fn(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.EINVAL, errno.ENOSYS, errno.EOPNOTSUPP):   # the filesystem cannot: rename twice instead
        return False
    raise OSError(err, os.strerror(err), str(b))


class Output:
    """An output of a command (a folder, or a file), checked at once and written under a temporary
    sibling name that replaces ``path`` only when the command succeeds.

    Construct it while validating the arguments: it checks ``path`` (an existing folder must be empty
    unless ``force``; a file must not exist unless ``force``; the place must be writable) and creates
    nothing. ``with out as work:`` creates ``work``, the sibling ``.NAME.partial-XXXXXXXX`` (for a file
    only its name, same suffix), and the command writes there. When the block ends:

    - normally: ``work`` replaces ``path`` in one rename (an old folder is swapped out with
      ``renameat2(RENAME_EXCHANGE)`` where the system has it, then deleted); old results are removed
      only now;
    - with an exception: what was written is dropped, unless ``worth_keeping(work)`` says it holds
      something a user wants (a walk's metrics, a sweep's finished trials); that moves into place
      when ``path`` holds nothing (or ``replace_partial``), else stays in ``work`` beside an
      untouched old ``path``. The exception gets a note saying what was kept and where; an
      :class:`OSError` (a full disk, a read-only folder) becomes a one-line :class:`WriteError`.

    ``in_place`` (resumable sweeps: the store in the folder is the resume state): ``work`` is
    ``path`` itself, an existing folder is accepted, and only a folder this block created is
    removed on an exception with nothing worth keeping. Missing parent folders are created, and
    removed again when nothing is kept. ``kept`` is where the output is after the block (None: nothing).
    """

    def __init__(self, path, force: bool, *, flag: str = "--out", folder: bool = True, suffix: str | None = None,
                 in_place: bool = False, worth_keeping=None, replace_partial: bool = False):
        out = Path(path)
        self.path, self.flag, self.folder, self.in_place = out, flag, folder, in_place
        self.worth_keeping, self.replace_partial = worth_keeping, replace_partial
        if folder:
            if out.exists() and not out.is_dir():
                raise CpgaitError(f"{flag} {str(out)!r} exists and is not a folder")
            if not in_place and not force and _has_content(out):
                raise CpgaitError(f"{flag} {str(out)!r} already exists and is not empty; pass --force to overwrite it")
        else:
            if suffix is not None and out.suffix.lower() != suffix:
                raise CpgaitError(f"{flag} {str(out)!r} must end in {suffix}")
            if out.is_dir():
                raise CpgaitError(f"{flag} {str(out)!r} is a folder")
            if out.exists() and not force:
                raise CpgaitError(f"{flag} {str(out)!r} already exists; pass --force to overwrite it")
        _probe_writable(out, flag)
        tag = os.urandom(4).hex()
        self.work = out if in_place else out.with_name(f".{out.name}.partial-{tag}{'' if folder else out.suffix}")
        self.kept: Path | None = None
        self._made: list[Path] = []
        self._before = None

    def __enter__(self) -> Path:
        from .interrupts import deferred
        try:
            with deferred():   # a signal that arrives while the folders are made is raised at the end
                missing = [p for p in reversed(self.path.absolute().parents) if not p.exists()]
                try:
                    for p in missing:
                        p.mkdir()
                        self._made.append(p)
                    if self.folder and not (self.in_place and self.work.exists()):
                        self.work.mkdir()
                        self._made.append(self.work)
                    self._before = _snapshot(self.work)   # an in-place folder: what it held, to tell a change
                except OSError as exc:
                    self._remove_made()
                    raise CpgaitError(f"{self.flag} {str(self.path)!r} cannot be created: {exc.strerror}") from None
        except KeyboardInterrupt as exc:   # raised here, __exit__ never runs: undo what was made, say so
            old = not self.in_place and _has_content(self.path)
            self._discard()
            self._raise_with(exc, "nothing was kept" + (f"; the old {str(self.path)!r} is untouched" if old else ""))
            raise
        return self.work

    def __exit__(self, et, exc, tb):
        from .interrupts import deferred
        with deferred():   # a Ctrl-C now would leave the swap half done
            return self._finish(exc)

    def _finish(self, exc) -> bool:
        old = not self.in_place and _has_content(self.path)
        keep = self.work.exists() and (exc is None or (self.worth_keeping is not None and self.worth_keeping(self.work)))
        if not keep:
            self._discard()
            note = "nothing was kept" + (f"; the old {str(self.path)!r} is untouched" if old else "")
            return self._raise_with(exc, note, tell=old or isinstance(exc, WriteError) or not isinstance(exc, CpgaitError))
        if self.in_place or not (exc is None or self.replace_partial or not old):
            self.kept = self.work
        else:
            try:
                self._move_into_place()
                self.kept = self.path
            except OSError as move_exc:
                self.kept = self.work
                where = f"{'they are' if exc is None else 'what was written is'} in {str(self.work)!r}"
                if exc is None:
                    raise WriteError(f"{self.flag} {str(self.path)!r}: the results cannot be moved there "
                                     f"({move_exc.strerror}); {where}") from None
                return self._raise_with(exc, f"it cannot be moved to {str(self.path)!r} ({move_exc.strerror}); {where}")
        if exc is None:
            return False
        if self.in_place and _snapshot(self.work) == self._before:
            return self._raise_with(exc, f"nothing was written; {str(self.kept)!r} is as it was")
        where = f"what was written is in {str(self.kept)!r}"
        return self._raise_with(exc, where + (f" (the old {str(self.path)!r} is untouched)" if self.kept != self.path
                                              and old else ""))

    def _raise_with(self, exc, note: str, tell: bool = True) -> bool:
        """Re-raise ``exc`` with ``note`` (an OSError as a one-line WriteError); False (nothing) without one."""
        if exc is None:
            return False
        if isinstance(exc, OSError):
            what = f"{Path(exc.filename).name}: " if exc.filename else ""
            raise WriteError(f"cannot write {what}{exc.strerror or exc}; {note}") from None
        if tell and note not in getattr(exc, "__notes__", ()):   # an output inside another says it once
            exc.add_note(note)
        return False

    def _move_into_place(self) -> None:
        if not self.folder or not self.path.exists() or not any(self.path.iterdir()):
            os.replace(self.work, self.path)   # a file, a new folder, or over an empty one: one rename
            return
        if _exchange(self.work, self.path):
            shutil.rmtree(self.work, ignore_errors=True)   # now the old results
            return
        aside = self.path.with_name(f".{self.path.name}.old-{os.urandom(4).hex()}")
        os.rename(self.path, aside)
        try:
            os.rename(self.work, self.path)
        except OSError:
            os.rename(aside, self.path)
            raise
        shutil.rmtree(aside, ignore_errors=True)

    def _discard(self) -> None:
        if not self.in_place or self.work in self._made:
            if self.work.is_dir():
                shutil.rmtree(self.work, ignore_errors=True)
            elif self.work.exists() or self.work.is_symlink():
                self.work.unlink(missing_ok=True)
        self._remove_made()

    def _remove_made(self) -> None:
        for p in reversed(self._made):
            try:
                p.rmdir()   # only if still empty
            except OSError:
                pass
        self._made = []


def output_folder(path, force: bool, **kw) -> Output:
    """The checked output folder ``--out DIR`` of a command (:class:`Output`)."""
    return Output(path, force, **kw)


def _snapshot(folder: Path):
    """What a folder holds: (relative path, size, modification time) of every file, or None."""
    if not folder.is_dir():
        return None
    return sorted((str(f.relative_to(folder)), f.stat().st_size, f.stat().st_mtime_ns)
                  for f in folder.rglob("*") if f.is_file())


def output_file(path, force: bool, suffix: str | None, flag: str = "--out", **kw) -> Output:
    """The checked output file ``FLAG FILE`` (ending in ``suffix``) of a command (:class:`Output`)."""
    return Output(path, force, flag=flag, folder=False, suffix=suffix, **kw)


def holds_finished_trials(folder: Path) -> bool:
    """True when ``folder`` holds a sweep results store with at least one finished trial (worth keeping)."""
    import sqlite3

    from ..experiments.store import STORE_FILE, Store
    if not (Path(folder) / STORE_FILE).exists():
        return False
    try:
        with Store.read(folder) as s:
            return len(s) > 0
    except (CpgaitError, sqlite3.Error):   # unreadable (interrupted while it was created): nothing to resume
        return False


def write_files(folder: Path, writers: dict) -> None:
    """Write ``{file name: writer(path)}`` into ``folder`` in order, each through a temporary name
    renamed when complete, so that no file is ever half written. An OSError (a full disk) stops
    there with a :class:`WriteError` naming what was written and what was not."""
    names = list(writers)
    for i, name in enumerate(names):
        tmp = folder / f".partial-{name}"
        try:
            writers[name](tmp)
            os.replace(tmp, folder / name)
        except OSError as exc:
            try:
                tmp.unlink(missing_ok=True)
            except OSError:
                pass
            done = ", ".join(names[:i]) or "nothing"
            raise WriteError(f"cannot write {name} ({exc.strerror or exc}); written: {done}; "
                             f"not written: {', '.join(names[i:])}") from None

def parse_float_pair(name: str, text: str) -> tuple[float, float]:
    """Parse ``"X,Y"`` into two finite floats, or raise naming the flag."""
    from ..pipeline.config import parse_pair

    pair = parse_pair(text, name)
    check_finite(name, pair)
    return pair


def add_executor_arguments(p, what: str) -> None:
    """The flags of the commands that run walks in parallel (sweep, optimize): ``--workers``,
    ``--backend``, ``--address``; ``what`` names the parallel unit (e.g. "trials")."""
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help=f"parallel {what}, default the number of CPUs (on Ray: the cluster's)")
    p.add_argument("--backend", default="local", choices=("local", "ray"),
                   help="local process pool (default) or Ray tasks (pip install 'cpgait[ray]')")
    p.add_argument("--address", default=None, metavar="ADDR",
                   help="Ray cluster address (e.g. auto or ray://host:10001); default: start a local Ray instance")


def add_set_argument(p, what: str) -> None:
    """``--set KEY=VALUE`` (repeatable): a walk field over the base of ``what`` (a sweep, a search)."""
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", dest="set_values",
                   help=f"a walk parameter over the [base] of the {what} (its field name, in the field's unit, as "
                        f"in --config files: e.g. --set duration_s=10 --set robot=hexapod); repeatable")


def parse_sets(items: list[str]) -> dict:
    """The fields of ``--set KEY=VALUE`` items, each parsed and checked as its field (units, range)."""
    from ..pipeline.config import FIELD_BY_NAME

    out: dict = {}
    for item in items:
        key, sep, text = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise CpgaitError(f"--set {item!r}: KEY=VALUE is required, e.g. --set duration_s=10")
        spec = FIELD_BY_NAME.get(key)
        if spec is None:
            import difflib
            near = difflib.get_close_matches(key, list(FIELD_BY_NAME), n=3)
            raise CpgaitError(f"--set {key}: not a walk parameter" + (f"; did you mean {', '.join(near)}?" if near else
                                                                       "; cpgait walk --help lists them"))
        if spec.kind == "bool":
            low = text.strip().lower()
            if low not in ("true", "false"):
                raise CpgaitError(f"--set {key}={text}: true or false is required")
            value = low == "true"
        else:
            value = spec.parse_text(text.strip(), f"--set {key}")
        out[key] = spec.coerce(value, f"--set {key}")
    return out
