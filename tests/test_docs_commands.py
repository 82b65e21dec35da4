"""Every ``cpgait`` command the docs show exists as shown: each line of the docs' code blocks that
starts with ``cpgait`` is parsed by the CLI's own parser (a concrete command) or has each of its
flags checked against its sub-command (a synopsis with ``[...]`` and ``|``), so a documented command
or flag that does not exist fails the suite. The Gymnasium ids the docs use are registered.
"""

from __future__ import annotations

import argparse
import re
import shlex
from pathlib import Path

import pytest

from cpgait.cli import build_parser

DOCS = Path(__file__).resolve().parent.parent / "docs"
README = DOCS.parent / "README.md"
#: The docs whose commands are checked (the issue names the first four; the rest are as easy to keep true).
FILES = ["cli.md", "optimize.md", "envs.md", "view.md", "ros2.md", "robots.md", "import.md", "physics.md",
         "hardware.md", "output.md", "results.md", "gaits.md", "testing.md"]


def _blocks(text: str) -> list[str]:
    return re.findall(r"```[a-z]*\n(.*?)```", text, flags=re.S)


def _commands(path: Path) -> list[tuple[str, str]]:
    """(where, command) of every ``cpgait ...`` command in the code blocks of ``path``: continued
    lines joined; a trailing comment, a listing's description (after two spaces), a shell
    redirection or pipe dropped; a command's error output (``cpgait walk: error: ...``) skipped."""
    out = []
    for block in _blocks(path.read_text()):
        for line in re.sub(r"\s*\\\n\s*", " ", block).splitlines():
            for part in re.split(r"\s*(?:&&|;)\s*", line.strip()):
                part = re.sub(r"\s+#.*$", "", part)
                part = re.split(r"\s{2,}", part)[0]
                if "[" not in part:
                    part = re.split(r"\s+(?:\||\d?>)\s*", part)[0]
                words = part.split()
                if len(words) >= 2 and words[0] == "cpgait" and not words[1].endswith(":"):
                    out.append((path.name, part))
    return out


CASES = [c for f in FILES if (DOCS / f).exists() for c in _commands(DOCS / f)] + _commands(README)


def _subparsers(parser: argparse.ArgumentParser) -> dict:
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return action.choices


def test_the_docs_show_commands():
    names = {f for f, _ in CASES}
    assert {"cli.md", "optimize.md", "view.md", "ros2.md"} <= names, names
    assert len(CASES) > 40


@pytest.mark.parametrize("where,command", CASES, ids=[f"{w}:{c[:60]}" for w, c in CASES])
def test_a_documented_command_exists_as_shown(where, command, capsys):
    parser = build_parser()
    words = shlex.split(command)[1:]
    subs = _subparsers(parser)
    assert words and words[0] in subs, f"{where}: `{command}`: no command {words[0]!r}; known: {sorted(subs)}"
    sub = subs[words[0]]
    flags = {s for a in sub._actions for s in a.option_strings}
    synopsis = any(ch in command for ch in "[|") or "..." in command
    for w in words[1:]:
        flag = re.sub(r"[\[\]|]", "", w).split("=", 1)[0]
        if flag.startswith("--"):
            assert flag in flags, f"{where}: `{command}`: cpgait {words[0]} has no flag {flag}"
    if synopsis:
        return
    try:
        parser.parse_args(words)
    except SystemExit as exc:
        err = capsys.readouterr().err.strip()
        pytest.fail(f"{where}: `{command}` does not parse (exit {exc.code}): {err}")


def test_the_gymnasium_ids_the_docs_use_are_registered():
    gymnasium = pytest.importorskip("gymnasium")
    import cpgait.envs  # noqa: F401  (registers the ids)
    text = (DOCS / "envs.md").read_text() + README.read_text()
    ids = set(re.findall(r"cpgait/[A-Za-z]+-v\d+", text))
    assert ids, "envs.md names no environment id"
    missing = sorted(i for i in ids if i not in gymnasium.envs.registry)
    assert not missing, f"documented ids that are not registered: {missing}"
