"""The ``cpgait`` command line: thin on purpose.

Each sub-command lives in its own module under :mod:`cpgait.cli` and exposes
``NAME`` (the sub-command), ``HELP`` (one line), ``add_arguments(parser)`` and ``run(args) -> int``.
This file only builds the parser from that list and turns a :class:`~cpgait.errors.CpgaitError`
into a one-line message and exit status 2 (1 for a :class:`~cpgait.errors.WriteError`: a fault
while writing), never a traceback; an interrupt exits 130 (:mod:`cpgait.cli.interrupts`).
"""

from __future__ import annotations

import argparse
import importlib
import re
import signal
import sys
import warnings

from ..errors import CpgaitError
from . import interrupts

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
        module = importlib.import_module(f"cpgait.cli.{name}")
        p = sub.add_parser(module.NAME, help=module.HELP, description=module.HELP)
        module.add_arguments(p)
        p.set_defaults(_run=module.run)
    return parser


def _one_line_warning(message, category, filename, lineno, file=None, line=None):
    return f"cpgait: warning: {message}\n"


#: A value that starts with a minus sign: a number, a pair or a payload (``-10,5``, ``-0.2@0,0``).
_NEGATIVE_VALUE = re.compile(r"^-\.?\d[\d.,eE+\-@]*$")


def join_negative_values(argv: list[str]) -> list[str]:
    """``--df-mm -10,5`` -> ``--df-mm=-10,5``.

    argparse takes a token after an option as its value only when it looks like a plain negative
    number (``-10``); ``-10,5`` it reads as an unknown option and says "expected one argument".
    """
    out: list[str] = []
    for tok in argv:
        if out and out[-1].startswith("--") and "=" not in out[-1] and _NEGATIVE_VALUE.match(tok):
            out[-1] = f"{out[-1]}={tok}"
        else:
            out.append(tok)
    return out


def _with_notes(exc: BaseException, text: str) -> str:
    """``text`` and the notes added to ``exc`` on its way out (e.g. what was kept and where), one line."""
    return "; ".join([text, *getattr(exc, "__notes__", [])])


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``cpgait`` console script; returns the exit status.

    SIGINT and SIGTERM end a command alike (:mod:`cpgait.cli.interrupts`): what ran is written, exit 130.
    """
    installed = interrupts.install()   # first: a SIGTERM during the imports below is an interrupt too
    command = "cpgait"
    try:
        warnings.formatwarning = _one_line_warning
        parser = build_parser()
        args = parser.parse_args(join_negative_values(sys.argv[1:] if argv is None else list(argv)))
        command = f"cpgait {args.command}"
        interrupts.set_command(command)
        return int(args._run(args) or 0)
    except CpgaitError as exc:
        print(_with_notes(exc, f"{command}: error: {exc}"), file=sys.stderr)
        return getattr(exc, "exit_status", 2)
    except KeyboardInterrupt as exc:
        term = signal.SIGTERM in interrupts.received()
        print(_with_notes(exc, f"{command}: interrupted{' (SIGTERM)' if term else ''}"), file=sys.stderr)
        return 130
    finally:
        if installed:
            interrupts.uninstall()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
