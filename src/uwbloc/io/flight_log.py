"""Flight logs: what a drone recorded while it ranged to one node, and when it was airborne.

A :class:`FlightLog` holds one row per UWB ranging exchange, in time order: the time, the slant
range, the barometric altitude, the GPS latitude/longitude and (if logged) the yaw. It is what
the readers of :func:`read_flight_log` return, whatever the file format:

``format="fwf"``
    The raw data published with FWF (Niculescu et al. 2022): a CSV file without header, ten
    columns (see :mod:`uwbloc.io.fwf_log`).
``format="csv"``
    A headed CSV with named columns (see :mod:`uwbloc.io.flight_log_csv`).

Rows the ranging hardware or the GPS flagged as invalid are dropped and counted by reason in
:attr:`FlightLog.dropped_rows` (never silently): a range of 0, -1 or 65 535 mm (drivers' "no
range" values; in a headed CSV 0, -1 and 65.535 m), a GPS fix of exactly 0/0 (no fix yet), an
exact copy of the previous row (``"duplicate_row"``: a packet logged twice would count twice in
the fit), GPS glitches (``"gps_jump"``, below), ranges the flight could not have changed to
(``"range_jump"``, below), a single row whose time breaks the order of its neighbours
(``"time_out_of_order"``: a stale or glitched timestamp; of two neighbours out of order, the one
further from where the rows around them place it; also a first or last row more than an hour,
and ten times any other gap, from its neighbour) and a truncated last line
(``"truncated_last_line"``: a logger stopped mid-write). Anything else that is not a well-formed
row - a wrong column count, a text cell, a NaN, a time going backwards for more than one row, a
latitude outside [-90, 90] - is a ``ValueError`` naming the file, the line and the column.

GPS glitches. A single corrupt fix (a latitude of 0, latitude and longitude swapped, a jump of a
kilometre) would move the estimate with it, by up to thousands of kilometres. Consecutive rows
repeating one fix form a segment; where going from one segment to the next would take more than
``max_speed_m_s`` (30 m/s, above any multirotor's ground speed) plus 10 m of GPS noise, the track
breaks there (the timestamps' resolution, the smallest step between rows, is allowed on top of
every gap). A piece may follow an earlier one (up to 64 pieces back) when one of its first four
fixes could have been reached from one of that piece's last four in the time between them (the
fixes skipped are dropped: one glitch out of reach on one side only does not cut the flight in
two); the chain of pieces with the most rows is the flight, so a glitch
that lasts (a GPS 100 m off for 10 s) is dropped whole rather than rejoined once enough time
has passed to explain its jump. The pieces off the chain are dropped as ``"gps_jump"`` when
together they hold at most 10 % of the rows, and the log is refused with the line of the first
break otherwise (two flights joined, or a GPS that cannot be trusted).

Range jumps. A range to a node on the ground changes no faster than the drone flies: the same
chain test over the ranges, with ``max_speed_m_s`` plus 2 m (noise, FWF's +0.5 m NLOS bias,
multipath), drops a corrupt value - a 32-bit "no range", a run of a 16-bit one, a spike - as
``"range_jump"`` (never a refusal; isolated spikes are taken out first, all at once, so a log
of two million rows with 5 % spikes reads in the time of a clean one; the replay's fit warning
says when more than 10 % of the rows went: two nodes' ranges interleaved?).
``max_speed_m_s=math.inf`` turns both tests off.

Lost packets. The FWF counter is mod 256: a gap of more than 255 exchanges would read as a few.
A step whose time could hide a wrap is read with the ranging period around it (the median of
100 steps either side), and the multiple of 256 that reconciles counter and time is added when
they agree to a few periods; a contiguous counter over a long gap is a pause, not a loss, and
gaps longer than 12,800 exchanges (4 min at 54 Hz) are read as pauses too. A row dropped for
its timestamp still arrived: where its counter fills a hole of the rows around it, that hole is
no loss.

The ground reading is found over every row in time order, also those dropped for want of a
GPS fix or a range (their barometer is good): a first fix during the climb does not make the
climb the ground.

Take-off detection (:func:`detect_takeoff`). The barometer reads the height above the point
where it was zeroed - the ground, FWF Sec. 4.1 - up to a bias. The rows before the first one
whose altitude reaches ``takeoff_altitude_m`` (1 m) are the ground phase, up to where the climb
starts (0.5 m above the first reading); their median altitude is the barometer's bias,
subtracted from every altitude (:attr:`FlightLog.height_m`). A row is airborne where that height
is at least ``takeoff_altitude_m``; the take-off is the first airborne row. A log that starts
in the air (a simulated session) has no ground phase and no bias correction. (FWF's column 7, 0
before take-off and 1 after, is undocumented and not used.)
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

from uwbloc._validation import FloatArray, check_positive_scalar

__all__ = [
    "DEFAULT_TAKEOFF_ALTITUDE_M",
    "FORMATS",
    "MAX_GROUND_BIAS_M",
    "MAX_GROUND_SPEED_M_S",
    "MAX_LOG_ROWS",
    "FlightLog",
    "detect_takeoff",
    "read_flight_log",
]

LogFormat = Literal["fwf", "csv"]
FORMATS = ("fwf", "csv")
#: Height above the ground reading at which the drone counts as airborne (metres).
DEFAULT_TAKEOFF_ALTITUDE_M = 1.0
#: Largest barometer reading taken as a ground bias when the log starts below it and later climbs
#: (a sensor not zeroed at power-on, pressure drift); a log starting higher starts in the air.
MAX_GROUND_BIAS_M = 5.0
# Rise above the first reading that ends the ground phase (barometer noise is ~0.1 m).
_GROUND_MARGIN_M = 0.5
#: Ground speed no GPS track may exceed between fixes (m/s): faster moves are glitches.
MAX_GROUND_SPEED_M_S = 30.0
#: Largest log read by default: 20 million rows, 4.6 days of ranging at 50 Hz (a FWF flight of
#: 4 minutes is 12 000 rows). Pass ``max_rows`` to read a larger one.
MAX_LOG_ROWS = 20_000_000


def detect_takeoff(
    altitude_m: np.ndarray,
    *,
    takeoff_altitude_m: float = DEFAULT_TAKEOFF_ALTITUDE_M,
    ground_altitude_m: float | None = None,
) -> tuple[np.ndarray, float, int | None]:
    """The airborne mask, the ground reading and the take-off row of a barometer trace.

    Parameters
    ----------
    altitude_m : ndarray, shape (M,)
        Barometric altitude per row, in time order.
    takeoff_altitude_m : float
        Height above the ground reading at which the drone counts as airborne.
    ground_altitude_m : float, optional
        The ground reading, when known already (the readers find it over every row, also
        those dropped for want of a GPS fix or a range: their barometer is good).

    Returns
    -------
    airborne : ndarray of bool, shape (M,)
        True where the height (altitude minus the ground reading) is at least
        ``takeoff_altitude_m``. Row by row, with no hysteresis: a noisy reading near the
        threshold during the climb only leaves that row out, and a log holding two flights
        has two airborne stretches.
    ground_altitude_m : float
        Median altitude of the ground phase: the rows before the first one that rises
        ``min(takeoff_altitude_m, 0.5 m)`` above the first reading, all of them before the first
        one reaching ``takeoff_altitude_m`` (0 when the log starts in the air). A first reading of
        ``takeoff_altitude_m`` or more counts as a ground bias when it is below
        :data:`MAX_GROUND_BIAS_M` and the log later climbs ``takeoff_altitude_m`` above it.
    takeoff_index : int or None
        The first airborne row; None when the drone never took off.
    """
    check_positive_scalar(takeoff_altitude_m, "takeoff_altitude_m")
    alt = np.asarray(altitude_m, dtype=float)
    if ground_altitude_m is not None:
        airborne = (alt - ground_altitude_m) >= takeoff_altitude_m
        rows = np.flatnonzero(airborne)
        return airborne, float(ground_altitude_m), (int(rows[0]) if rows.size else None)
    above = np.flatnonzero(alt >= takeoff_altitude_m)
    if above.size and above[0] == 0 and alt[0] < MAX_GROUND_BIAS_M:
        # A barometer reading >= the threshold on the ground (not zeroed): the climb is what
        # counts. Without one the log started in the air (e.g. a low hover).
        climb = np.flatnonzero(alt >= alt[0] + takeoff_altitude_m)
        if climb.size:
            above = climb
    if above.size == 0:
        return np.zeros(alt.shape, dtype=bool), float(np.median(alt)) if alt.size else 0.0, None
    first = int(above[0])
    ground = 0.0
    if first > 0:
        # The climb starts before the threshold: leave its rows out of the ground reading.
        rise = np.flatnonzero(alt[:first] >= alt[0] + min(takeoff_altitude_m, _GROUND_MARGIN_M))
        ground = float(np.median(alt[: int(rise[0]) if rise.size and rise[0] > 0 else first]))
    airborne = (alt - ground) >= takeoff_altitude_m
    rows = np.flatnonzero(airborne)
    return airborne, ground, (int(rows[0]) if rows.size else None)


@dataclass(frozen=True, eq=False)
class FlightLog:
    """One flight's ranging log, one row per exchange, in time order (all arrays shape (M,)).

    Attributes
    ----------
    time_s : ndarray
        Time of the exchange, seconds from the log's clock origin (non-decreasing).
    slant_range_m : ndarray
        UWB slant range drone -> node.
    altitude_m : ndarray
        Barometric altitude as logged (see :attr:`height_m` for the bias-corrected height).
    latitude_deg, longitude_deg : ndarray
        The GPS fix the drone held at that time (WGS-84). GPS updates more slowly than ranging,
        so consecutive rows repeat a fix.
    yaw_rad : ndarray or None
        Heading, clockwise from north (the aviation/NED convention), if the format logs it.
    line_number : ndarray of int
        The file line each row came from (1-based), for messages.
    source : str
        The file read.
    format : str
        ``"fwf"`` or ``"csv"``.
    lost_packets : int or None
        Exchanges missing according to the packet counter (FWF column 0, mod 256); None when the
        format has no counter.
    dropped_rows : dict
        Rows read but dropped, by reason (``"range_0_mm"``, ``"range_-1"``, ``"range_65535_mm"``,
        ``"gps_0_0"``, ``"duplicate_row"``, ``"gps_jump"``, ``"range_jump"``,
        ``"time_out_of_order"``, ``"truncated_last_line"``; see the module docstring).
    waypoint_mark : ndarray of int or None
        uwbloc's simulated logs mark the rows the simulated drone used for its fix: 1-based
        way-point order, 0 for other rows (FWF column 9, unused by FWF itself).
    fix_sigma_m : ndarray or None
        uwbloc's simulated logs: the sigma the drone weighted each marked row with in its fix,
        0 elsewhere or when its fix was unweighted (FWF column 3, unused by FWF).
    takeoff_altitude_m : float
        The take-off threshold the airborne mask was computed with.
    """

    time_s: FloatArray
    slant_range_m: FloatArray
    altitude_m: FloatArray
    latitude_deg: FloatArray
    longitude_deg: FloatArray
    yaw_rad: FloatArray | None
    line_number: np.ndarray
    source: str = ""
    format: str = "fwf"
    lost_packets: int | None = None
    dropped_rows: Mapping[str, int] = field(default_factory=dict)
    waypoint_mark: np.ndarray | None = None
    fix_sigma_m: np.ndarray | None = None
    takeoff_altitude_m: float = DEFAULT_TAKEOFF_ALTITUDE_M
    #: The ground reading when the reader found it over all rows (None: from these rows).
    ground_reference_m: float | None = None
    #: True for the rows logged in flight (see :func:`detect_takeoff`).
    airborne: np.ndarray = field(init=False)
    #: The barometer's reading on the ground before take-off (its bias), or 0.
    ground_altitude_m: float = field(init=False)
    #: The first airborne row, or None if the drone never took off.
    takeoff_index: int | None = field(init=False)

    def __post_init__(self) -> None:
        n = len(self.time_s)
        for name in ("slant_range_m", "altitude_m", "latitude_deg", "longitude_deg"):
            if len(getattr(self, name)) != n:
                raise ValueError(f"`{name}` must have {n} rows like `time_s`")
        if n == 0:
            raise ValueError("a flight log needs at least one row")
        airborne, ground, takeoff = detect_takeoff(
            self.altitude_m,
            takeoff_altitude_m=self.takeoff_altitude_m,
            ground_altitude_m=self.ground_reference_m,
        )
        object.__setattr__(self, "airborne", airborne)
        object.__setattr__(self, "ground_altitude_m", ground)
        object.__setattr__(self, "takeoff_index", takeoff)

    @property
    def n_rows(self) -> int:
        """Rows kept (after the dropped ones)."""
        return len(self.time_s)

    @property
    def height_m(self) -> FloatArray:
        """Height above the take-off ground: altitude minus the ground reading."""
        return self.altitude_m - self.ground_altitude_m

    @property
    def duration_s(self) -> float:
        return float(self.time_s[-1] - self.time_s[0])

    def summary(self) -> dict[str, Any]:
        """Headline numbers of the log (what ``uwbloc replay`` reports under ``log``)."""
        takeoff = self.takeoff_index
        return {
            "file": self.source,
            "format": self.format,
            "rows": self.n_rows,
            "dropped_rows": dict(self.dropped_rows),
            "lost_packets": self.lost_packets,
            "duration_s": self.duration_s,
            "takeoff_time_s": None if takeoff is None else float(self.time_s[takeoff]),
            "airborne_rows": int(np.count_nonzero(self.airborne)),
            "ground_altitude_m": self.ground_altitude_m,
            "gps_fixes": int(np.count_nonzero(_new_fix(self))),
        }

    def to_dataframe(self) -> Any:
        """The rows as a :class:`pandas.DataFrame` (pandas is optional: ``pip install pandas``).

        Columns: ``time_s, slant_range_m, altitude_m, height_m, latitude_deg, longitude_deg,
        yaw_rad`` (if logged), ``airborne, line``.
        """
        try:
            import pandas as pd
        except ImportError:
            raise ImportError(
                "FlightLog.to_dataframe needs pandas: pip install pandas (or use the arrays)"
            ) from None
        columns: dict[str, Any] = {
            "time_s": self.time_s,
            "slant_range_m": self.slant_range_m,
            "altitude_m": self.altitude_m,
            "height_m": self.height_m,
            "latitude_deg": self.latitude_deg,
            "longitude_deg": self.longitude_deg,
        }
        if self.yaw_rad is not None:
            columns["yaw_rad"] = self.yaw_rad
        columns["airborne"] = self.airborne
        columns["line"] = self.line_number
        return pd.DataFrame(columns)


def _new_fix(log: FlightLog) -> np.ndarray:
    """True for the first row of each GPS fix (a fix differs from the previous row's)."""
    lat, lon = log.latitude_deg, log.longitude_deg
    new = np.ones(lat.shape, dtype=bool)
    new[1:] = (lat[1:] != lat[:-1]) | (lon[1:] != lon[:-1])
    return new


def read_flight_log(
    path: str | Path,
    format: LogFormat = "fwf",
    *,
    takeoff_altitude_m: float = DEFAULT_TAKEOFF_ALTITUDE_M,
    max_rows: int = MAX_LOG_ROWS,
    max_speed_m_s: float = MAX_GROUND_SPEED_M_S,
) -> FlightLog:
    """Read a flight log.

    Parameters
    ----------
    path : path-like
        The log file.
    format : {"fwf", "csv"}
        ``"fwf"``: FWF's headerless ten-column CSV (:mod:`uwbloc.io.fwf_log`); ``"csv"``: a headed
        CSV with columns ``time_s, range_m, altitude_m, latitude_deg, longitude_deg[, yaw_rad]``
        (:mod:`uwbloc.io.flight_log_csv`).
    takeoff_altitude_m : float
        Threshold of the take-off detection (see the module docstring).
    max_rows : int
        Refuse a larger log (default :data:`MAX_LOG_ROWS`) with a clear error.
    max_speed_m_s : float
        GPS fixes implying a faster move are glitches (see the module docstring).

    Returns
    -------
    FlightLog
        One row per valid ranging exchange: ``time_s``, ``slant_range_m``, ``altitude_m``,
        ``latitude_deg``, ``longitude_deg``, ``yaw_rad`` (shape (n,) each), the ``airborne``
        mask, ``dropped_rows`` and ``lost_packets``; :func:`~uwbloc.replay_flight` replays it.

    Raises
    ------
    ValueError
        A malformed file: the message names the file, the line and the column.
    """
    if format == "fwf":
        from uwbloc.io.fwf_log import read_fwf_log

        return read_fwf_log(
            path,
            takeoff_altitude_m=takeoff_altitude_m,
            max_rows=max_rows,
            max_speed_m_s=max_speed_m_s,
        )
    if format == "csv":
        from uwbloc.io.flight_log_csv import read_flight_log_csv

        return read_flight_log_csv(
            path,
            takeoff_altitude_m=takeoff_altitude_m,
            max_rows=max_rows,
            max_speed_m_s=max_speed_m_s,
        )
    raise ValueError(f"`format` must be one of {', '.join(map(repr, FORMATS))}; got {format!r}")
