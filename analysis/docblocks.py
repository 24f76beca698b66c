"""The one helper the analysis scripts share: put a generated block between a page's markers."""

from __future__ import annotations

from pathlib import Path


def replace_block(path: Path, begin: str, end: str, body: list[str]) -> None:
    """Replace the text between ``begin`` and ``end`` in ``path`` with ``body`` (appended without the markers)."""
    text = path.read_text() if path.exists() else ""
    block = "\n".join([begin, "", *body, "", end])
    if begin in text:
        head, rest = text.split(begin, 1)
        text = head + block + rest.split(end, 1)[1]
    else:
        text = text.rstrip() + "\n\n" + block + "\n"
    path.write_text(text)
