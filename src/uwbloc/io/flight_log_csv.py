"""Flight logs as a headed CSV: one row per ranging exchange, named columns.

Required columns ``time_s, range_m, altitude_m, latitude_deg, longitude_deg`` and the optional
``yaw_rad`` (heading clockwise from north), in any order; other columns are ignored. Header
names are case-insensitive, may carry spaces and a UTF-8 byte-order mark; a name given twice is
an error. Units: seconds, metres, degrees (WGS-84), radians. Blank lines and lines starting with
``#`` are skipped. The rows are checked like FWF's (see :mod:`uwbloc.io.flight_log`): a range of
exactly 0, -1 or 65.535 m (drivers' "no range" values), a GPS fix of 0/0, a range or
GPS jump and a cut-off last line (no line end) are dropped and counted; a text cell, a NaN, a
time going backwards or a coordinate out of range is an error naming the file, the line and the
column. The file is read line by line into float arrays (a 100 MB log peaks near 0.5 GB with
its replay). This format has no packet counter (``lost_packets`` is None).
"""

from __future__ import annotations

import csv
import os

from uwbloc._validation import as_path, check_int
from uwbloc.io._log_rows import build_log
from uwbloc.io._text_lines import RowChunks, finite_number, is_number, iter_data_lines
from uwbloc.io.flight_log import (
    DEFAULT_TAKEOFF_ALTITUDE_M,
    MAX_GROUND_SPEED_M_S,
    MAX_LOG_ROWS,
    FlightLog,
)
from uwbloc.io.fwf_log import NO_RANGE_MM

__all__ = ["CSV_COLUMNS", "OPTIONAL_CSV_COLUMNS", "read_flight_log_csv"]

CSV_COLUMNS = ("time_s", "range_m", "altitude_m", "latitude_deg", "longitude_deg")
OPTIONAL_CSV_COLUMNS = ("yaw_rad",)
_MAX_BYTES_PER_ROW = 512


def read_flight_log_csv(
    path: str | os.PathLike[str],
    *,
    takeoff_altitude_m: float = DEFAULT_TAKEOFF_ALTITUDE_M,
    max_rows: int = MAX_LOG_ROWS,
    max_speed_m_s: float = MAX_GROUND_SPEED_M_S,
) -> FlightLog:
    """Read a headed flight-log CSV (see the module docstring; the keywords are those of
    :func:`~uwbloc.io.read_flight_log`)."""
    file = as_path(path)
    check_int(max_rows, "max_rows", minimum=1)
    where = f"`path` {str(file)!r}"
    if not file.is_file():
        raise ValueError(f"{where} is not a file")
    if file.stat().st_size > max_rows * _MAX_BYTES_PER_ROW:
        raise ValueError(
            f"{where} is larger than {max_rows:,} rows can be; pass max_rows= to read it"
        )
    lines = iter_data_lines(file, where)
    first = next(lines, None)
    if first is None:
        raise ValueError(f"{where} holds no rows (not even a header)")
    header_line, header_text = first
    header = [name.strip().lower() for name in next(csv.reader([header_text]))]
    if all(is_number(name) for name in header if name):
        raise ValueError(
            f"{where} line {header_line}: the first row holds numbers, not column names: an "
            "FWF log (no header)? use format 'fwf'"
        )
    for k, name in enumerate(header):
        if name in header[:k]:
            raise ValueError(
                f"{where} line {header_line}: column {name!r} appears twice in the header"
            )
    missing = [c for c in CSV_COLUMNS if c not in header]
    if missing:
        separated = [n for sep, n in ((";", "semicolons"), ("\t", "tabs")) if sep in header_text]
        hint = (
            f"its cells are separated by {separated[0]}; a flight-log CSV uses commas"
            if separated
            else "an FWF log? use format 'fwf'"
        )
        raise ValueError(
            f"{where} line {header_line}: the header lacks {', '.join(missing)}; a flight-log "
            f"CSV has {', '.join(CSV_COLUMNS)}[, yaw_rad] ({hint})"
        )
    wanted = [*CSV_COLUMNS, *(c for c in OPTIONAL_CSV_COLUMNS if c in header)]
    index = [header.index(c) for c in wanted]
    rows = RowChunks(where, max_rows)
    pending: str | None = None  # a bad row's error, raised unless it is the cut-off last line
    truncated = 0
    for number, text in lines:
        if pending is not None:
            raise ValueError(pending)
        try:
            row = _row(next(csv.reader([text])), header, wanted, index, where, number)
        except ValueError as exc:
            if text.endswith("\n"):
                raise
            # A last line without its line end may be cut anywhere (the logger stopped).
            pending, truncated = str(exc), 1
            continue
        rows.add(row, number)
    data, numbers = rows.arrays(f"{where} holds a header but no rows")
    return build_log(
        source=str(file),
        format="csv",
        time_s=data[:, 0],
        slant_range_m=data[:, 1],
        altitude_m=data[:, 2],
        latitude_deg=data[:, 3],
        longitude_deg=data[:, 4],
        yaw_rad=data[:, 5] if len(wanted) > 5 else None,
        line_number=numbers,
        dropped_before={"truncated_last_line": truncated} if truncated else None,
        # The DW1000 driver's "no range", 65 535 mm, written in metres.
        no_range_m=NO_RANGE_MM / 1000.0,
        minus_one_range_m=-1.0,
        takeoff_altitude_m=takeoff_altitude_m,
        max_speed_m_s=max_speed_m_s,
        column_labels={
            "time": "column 'time_s'",
            "range": "column 'range_m'",
            "latitude": "column 'latitude_deg'",
            "longitude": "column 'longitude_deg'",
        },
    )


def _row(
    cells: list[str],
    header: list[str],
    wanted: list[str],
    index: list[int],
    where: str,
    number: int,
) -> list[float]:
    """One data row's wanted cells as finite floats, or a ``ValueError`` naming the cell."""
    if len(cells) != len(header):
        raise ValueError(
            f"{where} line {number}: {len(cells)} cell(s); the header has {len(header)}"
        )
    return [
        finite_number(cells[k], where, number, name) for name, k in zip(wanted, index, strict=True)
    ]
