"""Reproductions of the chapter's figures and tables (``cpgait reproduce NAME``).

Each reproduction is a module exposing ``run(out_dir: Path, quick: bool, **kw) -> dict``; it writes
a CSV, a PNG and ``summary.md`` (our result beside the chapter's statement, read from
``cpgait/data/chapter_claims.toml``) into ``out_dir`` and returns the summary record (also written
as ``summary.json``). The registry lives in :mod:`cpgait.cli.reproduce`.
"""
