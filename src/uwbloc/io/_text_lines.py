"""Text files read by the CSV readers: their data lines (UTF-8, a byte-order mark dropped,
comments skipped) and what reads as a number."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path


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
