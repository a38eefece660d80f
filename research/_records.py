"""What the research scripts share: a table printed and written where ``--markdown`` asks,
under the command that made it (the benches' printing), and every run as one CSV row."""

from __future__ import annotations

import csv
import sys
from pathlib import Path

# The tables' printing is the benches' (benches/_report.py): one place for it.
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benches"))
import _report  # noqa: E402
from _report import emit  # noqa: E402, F401  (the research scripts' emit)


def command_table(script: str, argv: list[str], lines: list[str], markdown: str | None) -> int:
    """The table's lines under the command that made them (``python research/SCRIPT ARGV``),
    printed and written to ``markdown`` if given."""
    return _report.command_table(script, argv, lines, markdown, folder="research")


def write_runs(rows: list[dict], path: str | None) -> None:
    """Every run as one CSV row, the first row's keys as the header (nothing if no path)."""
    if not path:
        return
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
