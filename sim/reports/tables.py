"""Plain-text tables for the command line (fixed-width columns, numbers right-aligned)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

__all__ = ["Column", "format_table"]


class Column:
    """A table column: header, key into each row, and a format spec for numbers.

    Parameters
    ----------
    header : str
    key : str
    fmt : str
        Format spec for floats (e.g. ``".4g"``); other values are printed with ``str``.
    """

    def __init__(self, header: str, key: str, fmt: str = ".4g") -> None:
        self.header, self.key, self.fmt = header, key, fmt

    def cell(self, row: Mapping[str, object]) -> str:
        value = row.get(self.key)
        if value is None:
            return "-"
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return str(value)
        return format(value, self.fmt)


def format_table(rows: Sequence[Mapping[str, object]], columns: Sequence[Column]) -> str:
    """Rows as an aligned text table with a header line."""
    cells = [[c.header for c in columns]] + [[c.cell(r) for c in columns] for r in rows]
    widths = [max(len(line[i]) for line in cells) for i in range(len(columns))]
    numeric = [all(_is_number(r.get(c.key)) for r in rows) and rows for c in columns]
    lines = []
    for n, line in enumerate(cells):
        parts = [text.rjust(w) if numeric[i] and n else text.ljust(w) for i, (text, w) in enumerate(zip(line, widths))]
        lines.append("  ".join(parts).rstrip())
        if n == 0:
            lines.append("  ".join("-" * w for w in widths))
    return "\n".join(lines)


def _is_number(value: object) -> bool:
    return value is None or (isinstance(value, (int, float)) and not isinstance(value, bool))
