"""What every reproduction shares: the chapter's claims (a data file) and the summary writers.

The chapter's statements that a reproduction is compared against are data, not code: they live in
``cpgait/data/chapter_claims.toml``, one table per reproduction with ``title``, ``source`` (where in
the chapter) and ``claim`` (the statement, quoted or paraphrased).
"""

from __future__ import annotations

import tomllib
from importlib import resources
from pathlib import Path

from ..errors import CpgaitError
from ..io import write_json

CLAIMS_FILE = "chapter_claims.toml"


def chapter_claims() -> dict:
    """All claims: ``{name: {"title", "source", "claim", ...}}``."""
    text = resources.files("cpgait").joinpath("data", CLAIMS_FILE).read_text()
    return tomllib.loads(text)


def claim(name: str) -> dict:
    """The claim record of one reproduction (raises :class:`CpgaitError` if missing)."""
    claims = chapter_claims()
    if name not in claims:
        raise CpgaitError(f"no chapter claim for {name!r} in {CLAIMS_FILE}; known: {', '.join(claims)}")
    return claims[name]


def md_table(header: list[str], rows: list[list]) -> str:
    """A markdown table; floats with 4 significant digits."""
    def fmt(v):
        return f"{v:.4g}" if isinstance(v, float) else str(v)
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(fmt(v) for v in r) + " |" for r in rows]
    return "\n".join(lines)


def write_summary(out_dir: Path, name: str, *, ours: str, verdict: str, table: str = "", record: dict,
                  files: list[str], quick: bool) -> dict:
    """Write ``summary.md`` and ``summary.json``; return the record with the claim added.

    ours: one paragraph stating our measured result; verdict: ``agrees`` | ``partly`` | ``disagrees``
    followed by a short reason; table: optional markdown table of the figures.
    """
    c = claim(name)
    size = "reduced size (--quick)" if quick else "full size"
    md = [f"# {c['title']}", "", f"*cpgait reproduce {name}, {size}.*", "",
          f"**The chapter** ({c['source']}): {c['claim']}", "", f"**Ours:** {ours}", ""]
    if table:
        md += [table, ""]
    md += [f"**Verdict:** {verdict}", "", "Files: " + ", ".join(f"`{f}`" for f in files), ""]
    if c.get("notes"):
        md += [f"*Notes:* {c['notes']}", ""]
    (out_dir / "summary.md").write_text("\n".join(md))
    rec = {"name": name, "quick": quick, "claim": c["claim"], "verdict": verdict, **record,
           "files": files + ["summary.md", "summary.json"]}
    write_json(out_dir / "summary.json", rec)
    return rec
