"""Spreadsheet-safe CSV cells: the one rule every CSV file of the project is written through.

A spreadsheet runs a cell that begins with ``=``, ``+``, ``-``, ``@``, a tab or a carriage
return as a formula (CSV or formula injection). Following OWASP, such a cell is written with
one apostrophe in front, which a spreadsheet shows as text and does not display.

The rule applies to text only, decided by type: a Python ``str`` (a text column of a
DataFrame: object or string dtype). Numbers (int, float, bool, numeric columns) are written
as they are, so ``-0.5`` in a numeric column stays a number. Text that already begins with
apostrophes before one of those characters gets one more, so that the engine's readers,
which remove one apostrophe from exactly such cells, give back the original text: ``=x``,
``-3`` and ``'=x`` are written ``'=x``, ``'-3`` and ``''=x`` and read back unchanged.
"""

from __future__ import annotations

import csv
import io
import re
from collections.abc import Callable, Iterable
from typing import Any, TextIO

import numpy as np
import pandas as pd

__all__ = [
    "FORMULA_STARTS",
    "LINE_END",
    "frame_csv",
    "neutralise",
    "neutralise_frame",
    "read_dicts",
    "restore",
    "restore_frame",
    "write_rows",
]

FORMULA_STARTS = "=+-@\t\r"
# Every CSV file of the project ends its lines the same way, whatever the platform.
LINE_END = "\n"
_RUNNABLE = re.compile(r"'*[=+\-@\t\r]")
_NEUTRALISED = re.compile(r"'+[=+\-@\t\r]")
_RUNNABLE_FIRST = frozenset(FORMULA_STARTS + "'")
_NEUTRALISED_FIRST = frozenset("'")


def _runnable(text: str) -> bool:
    return text[:1] in _RUNNABLE_FIRST and _RUNNABLE.match(text) is not None


def _neutralised(text: str) -> bool:
    return text[:1] == "'" and _NEUTRALISED.match(text) is not None


def neutralise(value: Any) -> Any:
    """Return value with an apostrophe in front if it is text a spreadsheet would run."""
    if isinstance(value, str) and _runnable(value):
        return "'" + value
    return value


def restore(value: Any) -> Any:
    """Return a cell read from a CSV as it was before neutralise (non-text as it is)."""
    if isinstance(value, str) and _neutralised(value):
        return value[1:]
    return value


def _is_text_column(series: pd.Series) -> bool:
    dtype = series.dtype
    return not (
        pd.api.types.is_numeric_dtype(dtype)
        or pd.api.types.is_bool_dtype(dtype)
        or pd.api.types.is_datetime64_any_dtype(dtype)
        or pd.api.types.is_timedelta64_dtype(dtype)
    )


def _positions(series: pd.Series, first: frozenset[str], test: Callable[[str], bool]) -> list[int]:
    """Return the positions of the text cells of series that begin with one of first and pass test.

    The first characters are compared in one numpy pass; only those cells are looked at.
    """
    values = series.to_numpy(dtype=object)
    try:
        initials = values.astype("U1")
    except (TypeError, ValueError):
        initials = np.array([str(value)[:1] for value in values], dtype="U1")
    return [
        int(i)
        for i in np.flatnonzero(np.isin(initials, list(first)))
        if isinstance(values[i], str) and test(values[i])
    ]


def neutralise_frame(frame: pd.DataFrame) -> pd.DataFrame:
    """Return frame with neutralise applied to every text cell (the frame itself if none needs it)."""
    out = frame
    for position in range(frame.shape[1]):
        series = frame.iloc[:, position]
        if not _is_text_column(series):
            continue
        found = _positions(series, _RUNNABLE_FIRST, _runnable)
        if not found:
            continue
        if out is frame:
            out = frame.copy()
        values = series.to_numpy(dtype=object).copy()
        values[found] = ["'" + values[i] for i in found]
        out.isetitem(position, pd.Series(values, index=frame.index, dtype=object))
    return out


def restore_frame(frame: pd.DataFrame, columns: Iterable[str] | None = None) -> pd.DataFrame:
    """Undo neutralise in place on the text columns of frame (or the named ones); return it."""
    for column in frame.columns if columns is None else columns:
        series = frame[column]
        if not _is_text_column(series):
            continue
        found = _positions(series, _NEUTRALISED_FIRST, _neutralised)
        if found:
            values = series.to_numpy(dtype=object).copy()
            values[found] = [values[i][1:] for i in found]
            frame[column] = pd.Series(values, index=frame.index, dtype=series.dtype)
    return frame


def frame_csv(frame: pd.DataFrame, out: TextIO | None = None, **to_csv: Any) -> str | None:
    """Return frame as CSV text through neutralise, or write it to the stream out.

    Takes pandas' to_csv arguments; the index is left out and lines end with LINE_END unless
    asked otherwise.

    A text cell holding a carriage return must be quoted, or a spreadsheet would start a row
    there; the csv module quotes only the characters of its line terminator, so such a frame is
    written with every text cell quoted (QUOTE_NONNUMERIC), which CSV readers read the same.
    """
    to_csv.setdefault("index", False)
    to_csv.setdefault("lineterminator", LINE_END)
    safe = neutralise_frame(frame)
    text = safe.to_csv(None, **to_csv)
    if "\r" in text and "\r" not in to_csv["lineterminator"]:
        text = safe.to_csv(None, **{**to_csv, "quoting": csv.QUOTE_NONNUMERIC})
    if out is None:
        return text
    out.write(text)
    return None


def write_rows(
    stream: TextIO, header: Iterable[str], rows: Iterable[Iterable[Any]], **writer: Any
) -> int:
    """Write header and rows as CSV through neutralise (csv.writer arguments); return rows written.

    Each row is formatted with a CRLF terminator, so that the csv module quotes every cell with a
    carriage return or line feed in it, and then ends with the terminator asked for (LINE_END).
    """
    terminator = writer.pop("lineterminator", LINE_END)
    buffer = io.StringIO()
    out = csv.writer(buffer, lineterminator="\r\n", **writer)

    def line(cells: Iterable[Any]) -> None:
        out.writerow([neutralise(cell) for cell in cells])
        stream.write(buffer.getvalue()[:-2] + terminator)
        buffer.seek(0)
        buffer.truncate()

    line(header)
    n = 0
    for row in rows:
        line(row)
        n += 1
    return n


def read_dicts(stream: TextIO) -> list[dict[str, Any]]:
    """Read a CSV written through this module as csv.DictReader rows with restore applied."""
    return [{key: restore(value) for key, value in row.items()} for row in csv.DictReader(stream)]
