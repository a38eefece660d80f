"""What the bench scripts share: a table printed, and written where ``--markdown`` asks."""

from __future__ import annotations

from pathlib import Path


def emit(text: str, markdown: str | None) -> int:
    """Prints ``text`` and writes it to ``markdown`` if given; returns the exit status 0."""
    print(text, end="")
    if markdown:
        Path(markdown).write_text(text)
    return 0


def command_table(script: str, argv: list[str], lines: list[str], markdown: str | None) -> int:
    """The table's lines under the command that made them (``python benches/SCRIPT ARGV``),
    printed and written to ``markdown`` if given."""
    return emit(f"`python benches/{script} {' '.join(argv)}`\n\n" + "\n".join(lines) + "\n", markdown)


def write_runs(rows: list[dict], path: str | None) -> None:
    """Every run as one CSV row, the first row's keys as the header (nothing if no path)."""
    if not path:
        return
    import csv

    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
