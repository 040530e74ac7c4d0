"""The generated tables of the docs: each sits between a begin and an end marker line of its page."""

from __future__ import annotations

import re
from pathlib import Path


def replaced(text: str, begin: str, end: str, table: str) -> str:
    """`text` with what lies between the marker lines `begin` and `end` replaced by `table`."""
    pattern = re.compile(re.escape(begin) + r"\n.*?\n" + re.escape(end), re.S)
    if not pattern.search(text):
        raise SystemExit(f"the markers {begin!r} ... {end!r} are missing")
    return pattern.sub(lambda _: f"{begin}\n{table}\n{end}", text)


def rewrite(doc: Path, begin: str, end: str, table: str) -> None:
    doc.write_text(replaced(doc.read_text(), begin, end, table))
