"""Text files read by the CSV readers: their data lines (UTF-8, a byte-order mark dropped,
comments skipped), what reads as a number, a cell's finite number, and the parsed rows
gathered as float arrays."""

from __future__ import annotations

import math
from array import array
from collections.abc import Iterator
from pathlib import Path

import numpy as np

#: Rows parsed into one float array at a time (:class:`RowChunks`).
_CHUNK_ROWS = 65_536


def data_lines(file: Path, where: str) -> list[tuple[int, str]]:
    """``(line number, text)`` of every line that is neither blank nor a ``#`` comment.

    ``where`` names the file in error messages (e.g. ``"`path` 'log.csv'"``). Raises
    ``ValueError`` for text that is not UTF-8.
    """
    return list(iter_data_lines(file, where))


def iter_data_lines(file: Path, where: str) -> Iterator[tuple[int, str]]:
    """:func:`data_lines` one line at a time (a large log is never held as Python strings)."""
    # utf-8-sig: a byte-order mark before the header is dropped, not read into the first name.
    try:
        with file.open(newline="", encoding="utf-8-sig") as handle:
            for number, text in enumerate(handle, start=1):
                if text.strip() and not text.lstrip().startswith("#"):
                    yield number, text
    except UnicodeDecodeError as exc:
        raise ValueError(
            f"{where} is not UTF-8 text (byte {exc.start}: a binary file, or another encoding? "
            "save it as CSV UTF-8)"
        ) from None


def is_number(text: str) -> bool:
    """Whether ``text`` reads as a number (a header cell that does is no column name)."""
    try:
        float(text)
    except ValueError:
        return False
    return True


def finite_number(cell: str, where: str, line: int, column: str) -> float:
    """One finite number from a CSV cell, or a ``ValueError`` naming the file, the line and the
    column (``column`` is its name)."""
    try:
        value = float(cell)
    except ValueError:
        raise ValueError(
            f"{where} line {line}, column {column!r}: {cell.strip()!r} is not a number"
        ) from None
    if not math.isfinite(value):
        raise ValueError(f"{where} line {line}, column {column!r}: {value} is not finite")
    return value


class RowChunks:
    """Parsed rows of a log gathered as float arrays (~80 B a row, not ~860 as lists of Python
    floats) with their line numbers (8 B a row): the readers' accumulator.

    ``add`` raises ``ValueError`` past ``max_rows``; ``arrays`` returns the rows (M, C) and the
    line numbers (M,), or raises ``ValueError(empty_message)`` when there are none.
    """

    def __init__(self, where: str, max_rows: int) -> None:
        self._where, self._max_rows = where, max_rows
        self._rows: list[list[float]] = []
        self._chunks: list[np.ndarray] = []
        self._lines = array("q")

    def add(self, row: list[float], line: int) -> None:
        self._rows.append(row)
        self._lines.append(line)
        if len(self._lines) > self._max_rows:
            raise ValueError(
                f"{self._where} holds more than {self._max_rows:,} rows; pass max_rows= to read it"
            )
        if len(self._rows) == _CHUNK_ROWS:
            self._chunks.append(np.array(self._rows))
            self._rows = []

    def arrays(self, empty_message: str) -> tuple[np.ndarray, np.ndarray]:
        if self._rows:
            self._chunks.append(np.array(self._rows))
            self._rows = []
        if not self._chunks:
            raise ValueError(empty_message)
        data = np.concatenate(self._chunks)
        self._chunks = []
        return data, np.frombuffer(self._lines, dtype=np.int64).copy()
