"""Text files read by the CSV readers: their data lines (UTF-8, a byte-order mark dropped,
comments skipped) and what reads as a number."""

from __future__ import annotations

from pathlib import Path


def data_lines(file: Path, where: str) -> list[tuple[int, str]]:
    """``(line number, text)`` of every line that is neither blank nor a ``#`` comment.

    ``where`` names the file in error messages (e.g. ``"`path` 'log.csv'"``). Raises
    ``ValueError`` for text that is not UTF-8.
    """
    # utf-8-sig: a byte-order mark before the header is dropped, not read into the first name.
    try:
        with file.open(newline="", encoding="utf-8-sig") as handle:
            return [
                (number, text)
                for number, text in enumerate(handle, start=1)
                if text.strip() and not text.lstrip().startswith("#")
            ]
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
