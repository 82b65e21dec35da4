"""The ``cpgait`` command line: thin on purpose.

Each sub-command lives in its own module under :mod:`cpgait.commands` and exposes
``NAME`` (the sub-command), ``HELP`` (one line), ``add_arguments(parser)`` and ``run(args) -> int``.
This file only builds the parser from that list and turns a :class:`~cpgait.errors.CpgaitError`
into a one-line message and exit status 2 (never a traceback).
"""

from __future__ import annotations

import argparse
import importlib
import sys
import warnings

from .errors import CpgaitError

#: Sub-command modules, in the order ``cpgait --help`` lists them.
COMMAND_MODULES = [
    "cpg",
    "gaits",
    "walk",
    "robots",
    "train",
    "calibrate",
    "model",
    "synthesize_ctrnn",
    "reproduce",
    "sweep",
    "results",
]


def build_parser() -> argparse.ArgumentParser:
    """The top-level parser with every sub-command registered."""
    parser = argparse.ArgumentParser(
        prog="cpgait",
        description="Central Pattern Generator gaits for legged robots.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name in COMMAND_MODULES:
        module = importlib.import_module(f"cpgait.commands.{name}")
        p = sub.add_parser(module.NAME, help=module.HELP, description=module.HELP)
        module.add_arguments(p)
        p.set_defaults(_run=module.run)
    return parser


def _one_line_warning(message, category, filename, lineno, file=None, line=None):
    return f"cpgait: warning: {message}\n"


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``cpgait`` console script; returns the exit status."""
    warnings.formatwarning = _one_line_warning
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args._run(args) or 0)
    except CpgaitError as exc:
        print(f"cpgait {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"cpgait {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
