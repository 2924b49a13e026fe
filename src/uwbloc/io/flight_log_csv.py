"""Flight logs as a headed CSV: one row per ranging exchange, named columns.

Required columns ``time_s, range_m, altitude_m, latitude_deg, longitude_deg`` and the optional
``yaw_rad`` (heading clockwise from north), in any order; other columns are ignored. Header
names are case-insensitive, may carry spaces and a UTF-8 byte-order mark; a name given twice is
an error. Units: seconds, metres, degrees (WGS-84), radians. Blank lines and lines starting with
``#`` are skipped. The rows are checked like FWF's (see :mod:`uwbloc.io.flight_log`): a range of
exactly 0 m or a GPS fix of 0/0 is dropped and counted; a text cell, a NaN, a time going
backwards or a coordinate out of range is an error naming the file, the line and the column.
This format has no packet counter (``lost_packets`` is None).
"""

from __future__ import annotations

import csv
import math
import os

import numpy as np

from uwbloc._validation import as_path, check_int
from uwbloc.io._log_rows import build_log
from uwbloc.io._text_lines import data_lines, is_number
from uwbloc.io.flight_log import (
    DEFAULT_TAKEOFF_ALTITUDE_M,
    MAX_GROUND_SPEED_M_S,
    MAX_LOG_ROWS,
    FlightLog,
)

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
    lines = data_lines(file, where)
    if not lines:
        raise ValueError(f"{where} holds no rows (not even a header)")
    if len(lines) - 1 > max_rows:
        raise ValueError(f"{where} holds more than {max_rows:,} rows; pass max_rows= to read it")
    parsed = csv.reader(text for _, text in lines)
    header = [name.strip().lower() for name in next(parsed)]
    if all(is_number(name) for name in header if name):
        raise ValueError(
            f"{where} line {lines[0][0]}: the first row holds numbers, not column names: an "
            "FWF log (no header)? use format 'fwf'"
        )
    for k, name in enumerate(header):
        if name in header[:k]:
            raise ValueError(
                f"{where} line {lines[0][0]}: column {name!r} appears twice in the header"
            )
    missing = [c for c in CSV_COLUMNS if c not in header]
    if missing:
        raise ValueError(
            f"{where} line {lines[0][0]}: the header lacks {', '.join(missing)}; a flight-log "
            f"CSV has {', '.join(CSV_COLUMNS)}[, yaw_rad] (an FWF log? use format 'fwf')"
        )
    wanted = [*CSV_COLUMNS, *(c for c in OPTIONAL_CSV_COLUMNS if c in header)]
    index = [header.index(c) for c in wanted]
    rows: list[list[float]] = []
    numbers: list[int] = []
    for (number, _), cells in zip(lines[1:], parsed, strict=True):
        if len(cells) != len(header):
            raise ValueError(
                f"{where} line {number}: {len(cells)} cell(s); the header has {len(header)}"
            )
        row = []
        for name, k in zip(wanted, index, strict=True):
            try:
                value = float(cells[k])
            except ValueError:
                raise ValueError(
                    f"{where} line {number}, column {name!r}: {cells[k].strip()!r} is not a number"
                ) from None
            if not math.isfinite(value):
                raise ValueError(f"{where} line {number}, column {name!r}: {value} is not finite")
            row.append(value)
        rows.append(row)
        numbers.append(number)
    if not rows:
        raise ValueError(f"{where} holds a header but no rows")
    data = np.array(rows)
    return build_log(
        source=str(file),
        format="csv",
        time_s=data[:, 0],
        slant_range_m=data[:, 1],
        altitude_m=data[:, 2],
        latitude_deg=data[:, 3],
        longitude_deg=data[:, 4],
        yaw_rad=data[:, 5] if len(wanted) > 5 else None,
        line_number=np.array(numbers, dtype=np.int64),
        takeoff_altitude_m=takeoff_altitude_m,
        max_speed_m_s=max_speed_m_s,
        column_labels={
            "time": "column 'time_s'",
            "range": "column 'range_m'",
            "latitude": "column 'latitude_deg'",
            "longitude": "column 'longitude_deg'",
        },
    )
