"""The ``cpgait`` command line: thin on purpose.

Each sub-command lives in its own module under :mod:`cpgait.cli` and exposes
``NAME`` (the sub-command), ``HELP`` (one line), ``add_arguments(parser)`` and ``run(args) -> int``,
and optionally ``LABELS`` (internal input name -> the flag that sets it, for names that are not a
flag's ``dest``). This file builds the parser from that list and gives every error one line,
``cpgait COMMAND: error: MESSAGE``, with exit status 2 (1 for a :class:`~cpgait.errors.WriteError`:
a fault while writing; never a traceback, never the usage block); an interrupt exits 130
(:mod:`cpgait.cli.interrupts`):

* a :class:`~cpgait.errors.CpgaitError` from the command, raised while the command's flags are
  registered as labels (:func:`cpgait.errors.labelled`: each flag's ``dest`` and the module's
  ``LABELS``), so that the library names an input by the flag the user typed;
* argparse's own errors (unknown flag, missing value, not a number), shortened to that line.
"""

from __future__ import annotations

import argparse
import importlib
import re
import signal
import sys
import warnings

from ..errors import CpgaitError, labelled, one_line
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
    "export",
    "examples",
    "synthesize_ctrnn",
    "reproduce",
    "sweep",
    "optimize",
    "results",
    "view",
]


#: argparse's messages -> (the flag and value first, as every other error): pattern, replacement.
_ARGPARSE_MESSAGES = (
    (re.compile(r"^argument (\S+?)(?:/\S+)?: invalid (int|float) value: (.*)$"),
     lambda m: f"{m[1]} {m[3]}: not {'an integer' if m[2] == 'int' else 'a number'}"),
    (re.compile(r"^argument (\S+?)(?:/\S+)?: invalid choice: (\S+) \(choose from (.*)\)$"),
     lambda m: f"{m[1]} {m[2]}: unknown value; one of {m[3]}"),
    (re.compile(r"^argument (\S+?)(?:/\S+)?: (.*)$"), lambda m: f"{m[1]}: {m[2]}"),
)


class OneLineParser(argparse.ArgumentParser):
    """An argparse parser whose errors are one line (``cpgait walk: error: --seed 'x': not an
    integer; see cpgait walk --help``), exit status 2; the usage stays on ``--help``."""

    def error(self, message):
        for pattern, replace in _ARGPARSE_MESSAGES:
            m = pattern.match(message)
            if m:
                message = replace(m)
                break
        self.exit(2, f"{self.prog}: error: {one_line(message)}; see {self.prog} --help\n")


def command_labels(parser: argparse.ArgumentParser, module) -> dict[str, str]:
    """Internal input name -> the flag that sets it, for the messages of one command: every long
    option's ``dest`` and the command module's ``LABELS``."""
    labels = {}
    for action in parser._actions:
        longs = [o for o in action.option_strings if o.startswith("--")]
        if longs and action.dest not in ("help", argparse.SUPPRESS):
            labels[action.dest] = longs[0]
    labels.update(getattr(module, "LABELS", {}))
    return labels


def build_parser() -> argparse.ArgumentParser:
    """The top-level parser with every sub-command registered."""
    parser = OneLineParser(
        prog="cpgait",
        description="Central Pattern Generator gaits for legged robots.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name in COMMAND_MODULES:
        module = importlib.import_module(f"cpgait.cli.{name}")
        p = sub.add_parser(module.NAME, help=module.HELP, description=module.HELP)
        module.add_arguments(p)
        p.set_defaults(_run=module.run, _labels=command_labels(p, module), _parser=p)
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
    formatwarning = warnings.formatwarning
    try:
        warnings.formatwarning = _one_line_warning
        parser = build_parser()
        args, unknown = parser.parse_known_args(join_negative_values(sys.argv[1:] if argv is None else list(argv)))
        command = f"cpgait {args.command}"
        interrupts.set_command(command)
        if unknown:   # the sub-command's parser says it, naming the command
            args._parser.error(f"unrecognized argument{'s' if len(unknown) > 1 else ''}: {' '.join(unknown)}")
        with labelled(args._labels):
            return int(args._run(args) or 0)
    except CpgaitError as exc:
        print(_with_notes(exc, f"{command}: error: {one_line(exc)}"), file=sys.stderr)
        return getattr(exc, "exit_status", 2)
    except KeyboardInterrupt as exc:
        term = signal.SIGTERM in interrupts.received()
        print(_with_notes(exc, f"{command}: interrupted{' (SIGTERM)' if term else ''}"), file=sys.stderr)
        return 130
    finally:
        warnings.formatwarning = formatwarning
        if installed:
            interrupts.uninstall()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
