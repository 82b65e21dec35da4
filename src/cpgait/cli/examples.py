"""``cpgait examples``: the example sweep and search files and scripts that ship with cpgait.

    cpgait examples --list                 # each file and what it is for
    cpgait examples --copy my_examples     # copy them into a folder to run and edit
    cpgait sweep my_examples/sweep_small.toml --out results/sweep_small

They live in the package (``cpgait/data/examples``; the repository's ``examples/`` is the same
folder), so an installed cpgait has them as a clone does.
"""

from __future__ import annotations

from pathlib import Path

from ..errors import CpgaitError

NAME = "examples"
HELP = "list the example sweep / search files and scripts, or copy them into a folder"

#: Where the examples are in the package.
FOLDER = Path(__file__).resolve().parent.parent / "data" / "examples"


def add_arguments(p) -> None:
    what = p.add_mutually_exclusive_group(required=True)
    what.add_argument("--list", action="store_true", help="each example file and its first line")
    what.add_argument("--copy", metavar="DIR", help="copy every example into DIR (made if absent)")
    p.add_argument("--force", action="store_true", help="with --copy: overwrite files that exist in DIR")


def example_files() -> list[Path]:
    """Every example file, relative to :data:`FOLDER`, sorted."""
    return sorted(p.relative_to(FOLDER) for p in FOLDER.rglob("*")
                  if p.is_file() and "__pycache__" not in p.parts)


def _summary(path: Path) -> str:
    for line in path.read_text(encoding="utf-8").splitlines():
        text = line.strip().lstrip("#").strip().strip('"').strip()
        if text:
            return text
    return ""


def run(args) -> int:
    files = example_files()
    if args.list:
        width = max(len(str(f)) for f in files)
        for f in files:
            print(f"{str(f):<{width}}  {_summary(FOLDER / f)}")
        print(f"({len(files)} files in {FOLDER}; cpgait examples --copy DIR copies them)")
        return 0
    dest = Path(args.copy)
    if dest.exists() and not dest.is_dir():
        raise CpgaitError(f"--copy {args.copy!r}: exists and is not a folder")
    clash = [f for f in files if (dest / f).exists()]
    if clash and not args.force:
        raise CpgaitError(f"--copy {args.copy!r}: {clash[0]} exists there ({len(clash)} of the {len(files)} files); "
                          f"--force overwrites them")
    try:
        for f in files:
            (dest / f).parent.mkdir(parents=True, exist_ok=True)
            (dest / f).write_bytes((FOLDER / f).read_bytes())
    except OSError as exc:
        raise CpgaitError(f"--copy {args.copy!r}: cannot write there ({exc.strerror})") from None
    print(f"{len(files)} example files -> {dest}")
    return 0
