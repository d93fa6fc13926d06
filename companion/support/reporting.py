"""Small helpers for printing results on the pages: rounded, stable text.

Pages print rounded numbers (never raw float reprs), so that the stored outputs nbval compares
are the figures a reader sees, and a markdown table renders as a real table in the HTML book
and in Jupyter alike.
"""

from __future__ import annotations

import numbers
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

__all__ = ["markdown_table", "text_table", "r_matrix", "about"]


def _cell(value: object, digits: int) -> str:
    if isinstance(value, (bool, np.bool_)):
        return str(bool(value))
    if isinstance(value, numbers.Integral):
        return str(int(value))
    if isinstance(value, numbers.Real):
        return f"{float(value):.{digits}f}"
    return str(value)


def _rows(headers: Sequence[Any], rows: Iterable[Iterable[object]],
          digits: int) -> tuple[list[str], list[list[str]]]:
    headers = [str(h) for h in headers]
    if not headers:
        raise ValueError("headers must not be empty")
    body = []
    for i, row in enumerate(rows):
        row = list(row)
        if len(row) != len(headers):
            raise ValueError(f"rows[{i}] has {len(row)} cells, expected {len(headers)}")
        body.append([_cell(v, digits) for v in row])
    return headers, body


def markdown_table(headers: Sequence[object], rows: Iterable[Iterable[object]], *, digits: int = 3) -> str:
    """A GitHub/MyST markdown table; numbers rounded to ``digits`` decimals.

    Examples
    --------
    >>> print(markdown_table(["Policy", "Success"], [["Expert", 1.0]]))
    | Policy | Success |
    |:--|--:|
    | Expert | 1.000 |
    """
    headers, body = _rows(headers, rows, digits)
    align = ["--:" if body and all(_is_number(r[j]) for r in body) else ":--" for j in range(len(headers))]
    lines = ["| " + " | ".join(headers) + " |", "|" + "|".join(align) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in body]
    return "\n".join(lines)


def text_table(headers: Sequence[object], rows: Iterable[Iterable[object]], *, digits: int = 3) -> str:
    """A plain-text table with aligned columns (for ``print``)."""
    headers, body = _rows(headers, rows, digits)
    widths = [max(len(h), *(len(r[j]) for r in body)) if body else len(h) for j, h in enumerate(headers)]
    def fmt(cells: list[str]) -> str:
        return "  ".join(c.rjust(w) if _is_number(c) else c.ljust(w) for c, w in zip(cells, widths)).rstrip()
    return "\n".join([fmt(headers)] + [fmt(r) for r in body])


def r_matrix(matrix: npt.ArrayLike) -> str:
    """Format an integer matrix the way R's ``print(matrix)`` does.

    Examples
    --------
    >>> print(r_matrix([[2, 2], [4, 2]]))
         [,1] [,2]
    [1,]    2    2
    [2,]    4    2
    """
    m = np.asarray(matrix)
    if m.ndim != 2:
        raise ValueError(f"matrix must be 2-dimensional, got shape {m.shape}")
    cells = [[str(v) for v in row] for row in m.tolist()]
    col_heads = [f"[,{j + 1}]" for j in range(m.shape[1])]
    row_heads = [f"[{i + 1},]" for i in range(m.shape[0])]
    widths = [max(len(col_heads[j]), *(len(r[j]) for r in cells)) for j in range(m.shape[1])]
    pad = max(len(h) for h in row_heads)
    lines = [" " * pad + "".join(" " + h.rjust(w) for h, w in zip(col_heads, widths))]
    for head, row in zip(row_heads, cells):
        lines.append(head.ljust(pad) + "".join(" " + c.rjust(w) for c, w in zip(row, widths)))
    return "\n".join(lines)


def about(value: float, *, margin: float = 0.05) -> int | float:
    """A round figure for a count that the last bits of the arithmetic can move a little.

    An optimiser's iteration count stops where a gradient first falls below a tolerance, and a
    change in the last bits of the data can move that by a few iterations; printed as it is,
    such a count is what rounding decides. ``about`` gives the nearest number of the form
    1, 2, 3 or 5 times a power of ten (nearest on a log scale), and refuses (ValueError) a value
    within ``margin`` (relative) of the boundary between two such numbers, where the figure
    itself would hinge on rounding.

    Examples
    --------
    >>> about(108.2), about(34.4), about(98.4)
    (100, 30, 100)
    >>> about(40.0)
    Traceback (most recent call last):
    ...
    ValueError: 40 is within 5 % of the boundary between 30 and 50 (38.7); give the value another way
    """
    value = float(value)
    if not np.isfinite(value) or value <= 0:
        raise ValueError(f"value must be a positive finite number, got {value!r}")
    margin = float(margin)
    if not 0.0 <= margin < 1.0:
        raise ValueError(f"margin must be in [0, 1), got {margin!r}")
    decade = 10.0 ** np.floor(np.log10(value))
    ladder = [m * decade * f for f in (0.1, 1.0, 10.0) for m in (1, 2, 3, 5)]
    best = min(ladder, key=lambda r: abs(np.log(value / r)))
    for other in ladder:
        if other == best:
            continue
        edge = float(np.sqrt(best * other))       # where the nearest figure changes
        if abs(value - edge) < margin * edge:
            raise ValueError(f"{value:g} is within {100 * margin:g} % of the boundary between "
                             f"{min(best, other):g} and {max(best, other):g} ({edge:.3g}); "
                             "give the value another way")
    return int(round(best)) if best >= 1 else best


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True
