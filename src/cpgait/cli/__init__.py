"""The ``cpgait`` command line: thin on purpose.

Each sub-command lives in its own module under :mod:`cpgait.cli` and exposes
``NAME`` (the sub-command), ``HELP`` (one line), ``add_arguments(parser)`` and ``run(args) -> int``.
This file only builds the parser from that list and turns a :class:`~cpgait.errors.CpgaitError`
into a one-line message and exit status 2 (never a traceback).
"""

from __future__ import annotations

import argparse
import importlib
import re
import signal
import sys
import threading
import warnings

from ..errors import CpgaitError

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


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``cpgait`` console script; returns the exit status."""
    warnings.formatwarning = _one_line_warning
    parser = build_parser()
    args = parser.parse_args(join_negative_values(sys.argv[1:] if argv is None else list(argv)))
    terminated = []

    def terminate_as_interrupt(signum, frame):
        # SIGTERM (kill, timeout, a cluster's scheduler) ends a run as Ctrl-C does: what ran is kept.
        # A second one is ignored, so it cannot cut the writing of what ran (SIGKILL still ends it).
        terminated.append(signum)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        raise KeyboardInterrupt

    in_main_thread = threading.current_thread() is threading.main_thread()   # signals live there only
    previous = signal.signal(signal.SIGTERM, terminate_as_interrupt) if in_main_thread else None
    try:
        return int(args._run(args) or 0)
    except CpgaitError as exc:
        print(f"cpgait {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"cpgait {args.command}: interrupted{' (SIGTERM)' if terminated else ''}", file=sys.stderr)
        return 143 if terminated else 130
    finally:
        if in_main_thread:
            signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
