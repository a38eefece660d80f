"""What the bench scripts share: a table printed, and written where ``--markdown`` asks."""

from __future__ import annotations

from pathlib import Path


def emit(text: str, markdown: str | None) -> int:
    """Prints ``text`` and writes it to ``markdown`` if given; returns the exit status 0."""
    print(text, end="")
    if markdown:
        Path(markdown).write_text(text)
    return 0
