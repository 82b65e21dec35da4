"""``cpgait reproduce NAME --out DIR``: rerun one of the chapter's figures or tables.

    cpgait reproduce table1 --out results/table1
    cpgait reproduce fig5 --out results/fig5 --quick

Each reproduction writes a CSV, a PNG and ``summary.md`` (our result beside the chapter's
statement) plus ``summary.json`` into DIR. ``--quick`` runs it at reduced size (fewer epochs,
iterations, seconds), for tests and a first look. New reproductions register in :data:`REGISTRY`:
a name and the module path of a module exposing ``run(out_dir: Path, quick: bool, **kw) -> dict``.
"""

from __future__ import annotations

import importlib
import time

from ..errors import CpgaitError, check_choice

NAME = "reproduce"
HELP = "reproduce one of the chapter's figures or tables (CSV, PNG and a markdown summary in DIR)"

#: name -> module path; each module exposes ``run(out_dir: Path, quick: bool, **kw) -> dict``.
REGISTRY: dict[str, str] = {
    "fig5": "cpgait.experiments.fig5",
    "fig6": "cpgait.experiments.fig6",
    "table1": "cpgait.experiments.table1",
    "fig8": "cpgait.experiments.table1",
    "fig9": "cpgait.experiments.fig9",
    "fig10": "cpgait.experiments.fig10",
}


def experiment(name: str):
    """The reproduction module registered as ``name`` (raises :class:`CpgaitError` for an unknown name)."""
    check_choice("reproduction", name, REGISTRY)
    return importlib.import_module(REGISTRY[name])


def add_arguments(parser) -> None:
    parser.add_argument("name", metavar="NAME", help="what to reproduce: " + ", ".join(REGISTRY)
                        + " (fig8 is written by table1)")
    parser.add_argument("--out", required=True, metavar="DIR", help="output folder")
    parser.add_argument("--force", action="store_true", help="overwrite a non-empty --out folder")
    parser.add_argument("--quick", action="store_true", help="reduced size (fewer epochs / iterations / seconds)")


def run(args) -> int:
    from .common import create_out_dir, prepare_out_dir

    module = experiment(args.name)
    out = prepare_out_dir(args.out, args.force)
    if hasattr(module, "check_available"):
        module.check_available()          # e.g. a backend that is not installed: fail before writing
    create_out_dir(out, args.force)
    start = time.perf_counter()
    rec = module.run(out, args.quick)
    if not isinstance(rec, dict):
        raise CpgaitError(f"reproduction {args.name!r} returned {type(rec).__name__}, not a summary dict")
    print(f"reproduce {args.name}{' (quick)' if args.quick else ''}: {rec.get('verdict', '')} "
          f"[{time.perf_counter() - start:.1f} s] -> {out / 'summary.md'}")
    return 0
