"""FWF's flight-log format: read it, and write simulated flights in it.

The raw data published with FWF (Niculescu et al. 2022, Sec. 5.2 and its data description) is a
CSV file without header, one row per UWB ranging exchange, ten columns:

====  ==========================  =========================================================
col   content                     uwbloc's reading
====  ==========================  =========================================================
0     packet counter, mod 256     integer 0-255; a jump of k > 1 counts k - 1 lost exchanges
1     timestamp, units of 10 us   seconds = value / 100 000 (the description: / 100 -> ms)
2     UWB slant range, mm         metres = value / 1000; 0 and 65 535 mean "no range"
3     unused                      written 0; uwbloc's simulated logs: the range sigma (mm)
                                  the simulated drone weighted each marked way-point with
4     barometric altitude, m      height above the power-on (ground) level, up to a bias
5     latitude, degrees           WGS-84; 0/0 means "no GPS fix"
6     longitude, degrees          WGS-84
7     unused (0 on the ground,    not used: take-off is detected from the barometer
      1 after take-off)
8     yaw, rad                    undocumented convention; read as the aviation heading,
                                  clockwise from north (the NED yaw a Bebop 2 reports)
9     unused                      uwbloc's simulated logs: 1-based index of the way-points
                                  the simulated drone localised with, 0 elsewhere
====  ==========================  =========================================================

GPS updates more slowly than ranging, so consecutive rows repeat a fix. :func:`read_fwf_log`
returns a :class:`~uwbloc.io.flight_log.FlightLog`; :func:`fwf_log_text` / :func:`write_fwf_log`
write one; :func:`mission_fwf_logs` turns a simulated mission's ranging records into one log per
node (ENU -> latitude/longitude through an :class:`~uwbloc.io.geodetic.EnuFrame`).
"""

from __future__ import annotations

import io
import math
import os
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from uwbloc._validation import as_float_array, as_path, check_finite, check_int
from uwbloc.io._log_rows import build_log
from uwbloc.io._text_lines import RowChunks
from uwbloc.io.atomic import atomic_write_text
from uwbloc.io.flight_log import (
    DEFAULT_TAKEOFF_ALTITUDE_M,
    MAX_GROUND_SPEED_M_S,
    MAX_LOG_ROWS,
    FlightLog,
)
from uwbloc.io.geodetic import EnuFrame
from uwbloc.simulation.report import MissionReport

__all__ = [
    "FWF_COLUMNS",
    "fwf_log_text",
    "mission_fwf_logs",
    "read_fwf_log",
    "write_fwf_log",
]

#: Names of the ten columns, as error messages print them.
FWF_COLUMNS = (
    "packet counter",
    "timestamp",
    "range mm",
    "unused 3",
    "altitude m",
    "latitude",
    "longitude",
    "flight flag",
    "yaw rad",
    "unused 9",
)
TIMESTAMP_PER_S = 100_000.0
NO_RANGE_MM = 65535.0
# A row of ten numbers is far shorter than this; a larger file cannot hold max_rows rows of sense.
_MAX_BYTES_PER_ROW = 256
# Rows parsed into Python floats before they become one float array.


def read_fwf_log(
    path: str | os.PathLike[str],
    *,
    takeoff_altitude_m: float = DEFAULT_TAKEOFF_ALTITUDE_M,
    max_rows: int = MAX_LOG_ROWS,
    max_speed_m_s: float = MAX_GROUND_SPEED_M_S,
) -> FlightLog:
    """Read a log in FWF's ten-column format (see the module docstring; the keywords are those
    of :func:`~uwbloc.io.read_flight_log`).

    A last line that is cut short (fewer than ten columns and no line end: the logger stopped
    mid-write) is dropped and counted as ``"truncated_last_line"``; anywhere else, or ended by a
    newline, a short row is an error.

    Raises
    ------
    ValueError
        One line naming the file, the line and the column: a row without ten columns, a cell
        that is not a finite number, a packet counter outside 0-255, a time going backwards, a
        latitude/longitude out of range; or a file without rows, or larger than ``max_rows``.
    """
    file = as_path(path)
    check_int(max_rows, "max_rows", minimum=1)
    where = f"`path` {str(file)!r}"
    if not file.is_file():
        raise ValueError(f"{where} is not a file")
    size = file.stat().st_size
    if size > max_rows * _MAX_BYTES_PER_ROW:
        raise ValueError(
            f"{where} is {size:,} bytes: more than {max_rows:,} rows (the limit) can fill; "
            "pass max_rows= to read it"
        )
    rows = RowChunks(where, max_rows)
    short: str | None = None  # a bad row's error, raised unless it is the cut-off last line
    truncated = 0
    with file.open("rb") as handle:
        for number, raw in enumerate(handle, start=1):
            try:
                text = raw.decode("utf-8-sig" if number == 1 else "utf-8")
            except UnicodeDecodeError:
                raise ValueError(
                    f"{where} line {number}: not UTF-8 text (a binary file?)"
                ) from None
            if not text.strip():
                continue
            if short is not None:
                raise ValueError(short)
            if text.lstrip().startswith("#"):
                raise ValueError(
                    f"{where} line {number}: a '#' comment; an FWF log holds only rows of "
                    f"{len(FWF_COLUMNS)} numbers (remove the comment lines)"
                )
            # A last line without its line end may be cut anywhere (the logger stopped).
            cut = not raw.endswith(b"\n") and number > 1
            cells = text.split(",")
            if len(cells) != len(FWF_COLUMNS):
                message = (
                    f"{where} line {number}: {len(cells)} column(s); an FWF log has "
                    f"{len(FWF_COLUMNS)} ({', '.join(FWF_COLUMNS)})" + _layout_hint(text, number)
                )
                if len(cells) > len(FWF_COLUMNS) or not cut:
                    raise ValueError(message)
                short, truncated = message, 1
                continue
            try:
                row = [_cell(c, where, number, k) for k, c in enumerate(cells)]
            except ValueError as exc:
                if not cut:
                    raise
                short, truncated = str(exc), 1
                continue
            rows.add(row, number)
    data, line_number = rows.arrays(f"{where} holds no rows")
    del rows
    counter = data[:, 0]
    bad = np.flatnonzero((counter != np.round(counter)) | (counter < 0) | (counter > 255))
    if bad.size:
        k = int(bad[0])
        raise ValueError(
            f"{where} line {line_number[k]}, column 1 (packet counter): {counter[k]:g} is not an "
            "integer in 0-255"
        )
    stamp = data[:, 1]
    bad = np.flatnonzero(stamp < 0)
    if bad.size:
        raise ValueError(
            f"{where} line {line_number[int(bad[0])]}, column 2 (timestamp): negative time"
        )
    marks = data[:, 9]
    return build_log(
        source=str(file),
        format="fwf",
        time_s=stamp / TIMESTAMP_PER_S,
        slant_range_m=data[:, 2] / 1000.0,
        altitude_m=data[:, 4],
        latitude_deg=data[:, 5],
        longitude_deg=data[:, 6],
        yaw_rad=data[:, 8],
        line_number=line_number,
        counter=counter,
        waypoint_mark=np.where((marks == np.round(marks)) & (marks > 0), marks, 0).astype(np.int64),
        fix_sigma_m=np.where(data[:, 3] > 0, data[:, 3] / 1000.0, 0.0),
        zero_range_m=0.0,
        no_range_m=NO_RANGE_MM / 1000.0,
        minus_one_range_m=-0.001,  # -1 mm
        takeoff_altitude_m=takeoff_altitude_m,
        max_speed_m_s=max_speed_m_s,
        dropped_before={"truncated_last_line": truncated} if truncated else None,
        column_labels={
            "time": "column 2 (timestamp)",
            "range": "column 3 (range mm)",
            "latitude": "column 6 (latitude)",
            "longitude": "column 7 (longitude)",
        },
    )


def _layout_hint(text: str, number: int) -> str:
    """Why a row may have the wrong number of columns, as the end of its error message."""
    for separator, name in ((";", "semicolons"), ("\t", "tabs")):
        if separator in text:
            return f" - its cells are separated by {name}; an FWF log separates them by commas"
    cells = text.rstrip("\r\n").split(",")
    if len(cells) == len(FWF_COLUMNS) + 1 and not cells[-1].strip():
        return " - a trailing comma?"
    if len(cells) > len(FWF_COLUMNS):
        return " - a decimal comma? an FWF log writes numbers with a decimal point"
    return " - a headed CSV? use format 'csv'" if number == 1 else ""


def _cell(text: str, where: str, line: int, column: int) -> float:
    try:
        value = float(text)
    except ValueError:
        raise ValueError(
            f"{where} line {line}, column {column + 1} ({FWF_COLUMNS[column]}): "
            f"{text.strip()!r} is not a number"
        ) from None
    if not math.isfinite(value):
        raise ValueError(
            f"{where} line {line}, column {column + 1} ({FWF_COLUMNS[column]}): "
            f"{text.strip()!r} is not finite"
        )
    return value


def fwf_log_text(
    time_s: ArrayLike,
    slant_range_m: ArrayLike,
    altitude_m: ArrayLike,
    latitude_deg: ArrayLike,
    longitude_deg: ArrayLike,
    yaw_rad: ArrayLike,
    *,
    counter: ArrayLike | None = None,
    airborne: ArrayLike | None = None,
    waypoint_mark: ArrayLike | None = None,
    fix_sigma_m: ArrayLike | None = None,
    range_mm_decimals: int = 0,
    altitude_decimals: int = 3,
    degree_decimals: int = 9,
) -> str:
    """One FWF-format log as text, one line per row (arrays of shape (M,)).

    Times are written in whole 10 us units, yaw with 6 decimals (1 urad); ranges in millimetres
    with ``range_mm_decimals`` decimals (0: whole millimetres, as a DW1000 logs them), altitude
    and latitude/longitude with ``altitude_decimals`` and ``degree_decimals`` decimals.
    ``counter`` defaults to the row number mod 256 (no loss), ``airborne`` (column 7) to 1,
    ``waypoint_mark`` (column 9) to 0; ``fix_sigma_m`` (column 3, written in mm, 0 = none) to 0.

    Raises
    ------
    ValueError
        A range that column 2 cannot hold (below 0.5 mm or at least 65.535 m, which would read
        back as "no range"), a time going backwards, or non-finite values.
    """
    t = as_float_array(time_s, "time_s")
    n = t.shape[0] if t.ndim == 1 else -1
    if t.ndim != 1 or n == 0:
        raise ValueError(f"`time_s` must have shape (M >= 1,), got {t.shape}")
    columns = {}
    for name, values in (
        ("time_s", t),
        ("slant_range_m", slant_range_m),
        ("altitude_m", altitude_m),
        ("latitude_deg", latitude_deg),
        ("longitude_deg", longitude_deg),
        ("yaw_rad", yaw_rad),
    ):
        array = as_float_array(values, name)
        if array.shape != (n,):
            raise ValueError(f"`{name}` must have shape ({n},) like `time_s`, got {array.shape}")
        check_finite(array, name)
        columns[name] = array
    if np.any(np.diff(t) < 0):
        raise ValueError("`time_s` must not go backwards")
    if np.any(t < 0):
        raise ValueError("`time_s` must be >= 0")
    for name, value in (
        ("range_mm_decimals", range_mm_decimals),
        ("altitude_decimals", altitude_decimals),
        ("degree_decimals", degree_decimals),
    ):
        if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= 12:
            raise ValueError(f"`{name}` must be an integer in 0-12, got {value!r}")
    range_mm = np.round(columns["slant_range_m"] * 1000.0, range_mm_decimals)
    if np.any(range_mm <= 0) or np.any(range_mm >= NO_RANGE_MM):
        raise ValueError(
            "`slant_range_m` must lie in [0.5 mm, 65.535 m): FWF's range column holds whole "
            "millimetres and reads 0 and 65535 as 'no range'"
        )
    ints = {}
    defaults: dict[str, np.ndarray] = {
        "counter": np.arange(n) % 256,
        "airborne": np.ones(n),
        "waypoint_mark": np.zeros(n),
    }
    for name, given in (
        ("counter", counter),
        ("airborne", airborne),
        ("waypoint_mark", waypoint_mark),
    ):
        flags = defaults[name] if given is None else as_float_array(given, name)
        if flags.shape != (n,):
            raise ValueError(f"`{name}` must have shape ({n},), got {flags.shape}")
        ints[name] = np.asarray(flags).astype(np.int64)
    stamp = np.round(t * TIMESTAMP_PER_S).astype(np.int64)
    sigma_mm = np.zeros(n)
    if fix_sigma_m is not None:
        sigma_mm = as_float_array(fix_sigma_m, "fix_sigma_m") * 1000.0
        if sigma_mm.shape != (n,) or not np.all(np.isfinite(sigma_mm)) or np.any(sigma_mm < 0):
            raise ValueError(f"`fix_sigma_m` must be {n} finite values >= 0")
    rd, ad, dd = range_mm_decimals, altitude_decimals, degree_decimals
    buffer = io.StringIO()
    for k in range(n):
        buffer.write(
            f"{ints['counter'][k] % 256},{stamp[k]},{range_mm[k]:.{rd}f},"
            f"{_sigma_text(sigma_mm[k])},"
            f"{columns['altitude_m'][k]:.{ad}f},{columns['latitude_deg'][k]:.{dd}f},"
            f"{columns['longitude_deg'][k]:.{dd}f},{ints['airborne'][k]},"
            f"{columns['yaw_rad'][k]:.6f},{ints['waypoint_mark'][k]}\n"
        )
    return buffer.getvalue()


def _fix_sigmas(kwargs: dict[str, object], marks: list[int]) -> np.ndarray:
    """Per-row sigma of the drone's weighted fix, 0 where unmarked or when it was unweighted.

    ``localize`` weights range i by ``1 / (sigma_i**2 + a_i**2)`` for an isotropic way-point
    sigma ``a_i`` (``anchor_sigma_m``, scalar or per way-point): one effective sigma per
    way-point carries both, so the replay gives the same fix.
    """
    out = np.zeros(len(marks))
    sigma, anchor = kwargs.get("sigma_m"), kwargs.get("anchor_sigma_m")
    if sigma is None and anchor is None:
        return out
    n = max(marks) if marks else 0
    per_range = np.broadcast_to(np.asarray(0.1 if sigma is None else sigma, dtype=float), (n,))
    per_anchor = np.zeros(n) if anchor is None else np.asarray(anchor, dtype=float)
    if per_anchor.ndim > 1 or per_anchor.size not in (1, n):
        raise ValueError("a per-axis `anchor_sigma_m` cannot be written to an FWF log")
    effective = np.hypot(per_range, np.broadcast_to(per_anchor, (n,)))
    for k, mark in enumerate(marks):
        if mark:
            out[k] = effective[mark - 1]
    return out


def _sigma_text(sigma_mm: float) -> str:
    return "0" if sigma_mm == 0 else f"{sigma_mm:.6f}"


def write_fwf_log(path: str | os.PathLike[str], text: str) -> Path:
    """Write log text from :func:`fwf_log_text` atomically."""
    return atomic_write_text(path, text)


def mission_fwf_logs(report: MissionReport, frame: EnuFrame) -> dict[int, str]:
    """One FWF-format log per node that returned at least one range, keyed by node id.

    Each row is one :class:`~uwbloc.simulation.RangingRecord` of the node, in arrival order:
    the drone's believed (GPS) position turned into latitude/longitude through ``frame`` (the
    mission's (0, 0) corner at ``frame``'s origin), its barometric altitude, the slant range,
    the yaw converted to a compass heading (``pi/2 - yaw``, wrapped to (-pi, pi]), the mission
    time, in column 9 the 1-based way-point index of the records the drone's fix used and in
    column 3 the effective sigma it weighted each of them with (range and isotropic way-point
    sigma combined, when its fix was weighted). The
    packet counter counts the node's records (mod 256): the simulator records only the ranges
    that arrived, so a simulated log shows no lost packets (the node's report counts its failed
    exchanges). The simulated drone is always airborne: no ground phase, so a replay takes the
    first fix as its ENU origin.
    """
    logs: dict[int, str] = {}
    for node in report.nodes:
        records = report.records_for(node.id)
        if not records:
            continue
        east = np.array([r.gps_enu_m[0] for r in records])
        north = np.array([r.gps_enu_m[1] for r in records])
        lat, lon = frame.to_geodetic(east, north)
        yaw_enu = np.array([r.yaw_rad for r in records])
        heading = np.pi / 2.0 - yaw_enu
        heading = np.where(heading > np.pi, heading - 2.0 * np.pi, heading)
        marks = [0 if r.waypoint_index is None else r.waypoint_index + 1 for r in records]
        fix_sigma = _fix_sigmas(node.localize_kwargs or {}, marks)
        logs[node.id] = fwf_log_text(
            [r.time_s for r in records],
            [r.slant_range_m for r in records],
            [r.baro_altitude_m for r in records],
            np.atleast_1d(lat),
            np.atleast_1d(lon),
            heading,
            counter=np.arange(len(records)) % 256,
            waypoint_mark=marks,
            fix_sigma_m=fix_sigma,
            # Finer than a DW1000's whole millimetres: near overhead the projection
            # r = sqrt(z^2 - a^2) amplifies rounding ~10x, and the replay must give the
            # simulated drone's own fix to well under 1 cm.
            range_mm_decimals=3,
            altitude_decimals=6,
            degree_decimals=10,
        )
    return logs
