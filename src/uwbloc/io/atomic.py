"""Safe output files: check the folder before the work, write to a temporary name, rename.

A reader never sees a half-written file, and a failed write leaves any earlier file intact. The
commands check their output folder *before* running (so an unwritable ``--out`` fails in a
second, not after minutes of work) and print their results before writing.
"""

from __future__ import annotations

import csv
import io
import os
import stat
import tempfile
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

__all__ = [
    "OutputError",
    "atomic_write_bytes",
    "atomic_write_text",
    "prepare_output_dir",
    "release_output_dirs",
    "rows_to_csv_text",
    "save_figure",
    "write_csv_rows",
]


class OutputError(OSError):
    """An output file or folder cannot be written; the message names it and says why."""


def prepare_output_dir(path: str | os.PathLike[str], *, name: str = "--out") -> Path:
    """Create ``path`` (and parents) if needed and check that files can be written in it.

    Parameters
    ----------
    path : path-like
        The output folder.
    name : str
        How the caller's user wrote the argument (a flag or a parameter), for the message.

    Raises
    ------
    OutputError
        When ``path`` is a file, cannot be created, or is not writable.
    """
    folder = Path(path)
    if folder.exists() and not folder.is_dir():
        raise OutputError(f"{name} {str(folder)!r} is a file, not a folder")
    missing = [p for p in (folder, *folder.parents) if not p.exists()]
    try:
        folder.mkdir(parents=True, exist_ok=True)
        _CREATED.extend(missing)
    except OSError as exc:
        raise OutputError(f"{name} {str(folder)!r} cannot be created: {exc.strerror}") from None
    try:
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".uwbloc-probe-"):
            pass
    except OSError as exc:
        raise OutputError(f"{name} {str(folder)!r} is not writable: {exc.strerror}") from None
    return folder


# Folders prepare_output_dir created, deepest first within each call: a command that fails
# after creating them removes the ones it left empty (release_output_dirs).
_CREATED: list[Path] = []


def release_output_dirs(*, remove_empty: bool) -> None:
    """Forget the folders :func:`prepare_output_dir` created; first remove the empty ones if
    ``remove_empty`` (a command that failed after preparing its output folder leaves no empty
    folder behind; a folder holding anything is kept)."""
    while _CREATED:
        folder = _CREATED.pop(0)
        if remove_empty:
            try:
                folder.rmdir()  # only an empty folder goes
            except OSError:
                pass


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write ``data`` to ``path`` through a temporary file in the same folder and a rename."""
    target = Path(path)
    try:
        handle = tempfile.NamedTemporaryFile(
            dir=target.parent, prefix=f".{target.name}.", suffix=".tmp", delete=False
        )
    except OSError as exc:
        raise OutputError(f"cannot write {str(target)!r}: {exc.strerror}") from None
    tmp = Path(handle.name)
    try:
        with handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
            # mkstemp creates the file private (0600); give it the mode a plain open() would
            # (the user's umask), or keep the mode of the file it replaces.
            os.chmod(handle.fileno(), _target_mode(target))
        os.replace(tmp, target)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise OutputError(f"cannot write {str(target)!r}: {exc.strerror}") from None
    return target


def _target_mode(target: Path) -> int:
    """Permission bits for ``target``: its current ones, else 0666 less the process umask."""
    try:
        return stat.S_IMODE(target.stat().st_mode)
    except OSError:
        return 0o666 & ~_current_umask()


def _current_umask() -> int:
    # os.umask can only be read by setting it; set it straight back (a moment, in this process).
    umask = os.umask(0o077)
    os.umask(umask)
    return umask


def atomic_write_text(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def rows_to_csv_text(rows: Iterable[Mapping[str, Any]], columns: Sequence[str]) -> str:
    """CSV text with a header of ``columns`` and one line per row (missing keys left empty)."""
    buffer = io.StringIO(newline="")
    writer = csv.DictWriter(buffer, fieldnames=list(columns), extrasaction="ignore")
    writer.writeheader()
    for row in rows:
        writer.writerow(dict(row))
    return buffer.getvalue()


def write_csv_rows(
    path: str | os.PathLike[str], rows: Iterable[Mapping[str, Any]], columns: Sequence[str]
) -> Path:
    """Write ``rows`` as a CSV file atomically (see :func:`rows_to_csv_text`)."""
    return atomic_write_text(path, rows_to_csv_text(rows, columns))


def save_figure(figure: Any, path: str | os.PathLike[str], *, dpi: int = 120) -> Path:
    """Save a matplotlib ``Figure`` as PNG atomically (rendered in memory, then written)."""
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=dpi, bbox_inches="tight")
    return atomic_write_bytes(path, buffer.getvalue())
