"""Way-points from a flight log: which rows, where the drone was, how far the node was.

Selection (``select``):

``"new-fix"`` (default)
    One way-point per new GPS fix while airborne: the first row logged with each fix (GPS
    updates more slowly than ranging, so later rows repeat the fix with a staler position). No
    interpolation between fixes: a way-point's position is a fix the drone actually had.
``"marked"``
    The rows a simulated drone used for its own fix (uwbloc's logs mark them in FWF column 9),
    in the drone's order, projected exactly as it did (a slant shorter than the altitude is
    clipped to r = 0), with the sigmas it weighted them with (column 3) when it weighted them:
    a replay then reproduces the mission's estimate.

Geometry. Positions are east/north metres from an ENU origin (pymap3d, WGS-84): by default the
take-off point, the median GPS fix of the ground phase before take-off (the paper's origin, FWF
Sec. 5.2); a log that starts in the air uses its first fix. Slant ranges ``z`` become ground
ranges ``r = sqrt(z**2 - a**2)`` with ``a`` the barometric height above the take-off ground
(FWF Sec. 5; the ground reading is the barometer's bias). Where noise or a range bias makes ``z <
a`` (the drone nearly above the node) the way-point is dropped and counted (``short_slant="drop"``,
default) or clipped to ``r = 0`` (``"clip"``). The ground-range sigma is the slant sigma carried
through the projection, ``sigma z / r`` (:meth:`~uwbloc.localization.Waypoints.from_slant_ranges`).

The heading at take-off - the circular mean of the yaw over the ground phase, clockwise from
north - is what ``--truth-ahead-m`` needs: FWF placed the node 1.1 m in front of the drone
before take-off, along its heading.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from uwbloc._validation import FloatArray, check_choice
from uwbloc.io.flight_log import FlightLog
from uwbloc.io.geodetic import EnuFrame
from uwbloc.localization.uncertainty import DEFAULT_RANGE_SIGMA_M
from uwbloc.localization.waypoints import Waypoints

__all__ = ["SELECTIONS", "LogWaypoints", "log_track_m", "log_waypoints"]

Selection = Literal["new-fix", "marked"]
SELECTIONS = ("new-fix", "marked")


@dataclass(frozen=True, eq=False)
class LogWaypoints:
    """The way-points of a log, with where they came from (arrays shape (K,)).

    Attributes
    ----------
    waypoints : Waypoints
        Positions (K, 2) east/north of :attr:`frame`, ground ranges (K,), ground sigma (K,).
    row : ndarray of int
        Index of each way-point's row in the log.
    time_s, slant_range_m, height_m : ndarray
        The row's time, slant range (less any ``range_bias_m``) and barometric height above
        the take-off ground.
    frame : EnuFrame
        The ENU origin.
    origin : {"takeoff", "first-fix", "given"}
        How the origin was chosen.
    heading_rad : float or None
        Heading on the ground before take-off (clockwise from north), if the log has a ground
        phase and a yaw column.
    short_slant : int
        Way-points whose slant was shorter than the height (dropped or clipped).
    selection : str
        ``"new-fix"`` or ``"marked"``.
    fix_sigma_m : ndarray or None
        ``"marked"``: the sigma the simulated drone weighted each way-point with, or None when
        its fix weighted them equally.
    """

    waypoints: Waypoints
    row: np.ndarray
    time_s: FloatArray
    slant_range_m: FloatArray
    height_m: FloatArray
    frame: EnuFrame
    origin: str
    heading_rad: float | None
    short_slant: int
    selection: str
    fix_sigma_m: FloatArray | None = None

    @property
    def n_waypoints(self) -> int:
        return self.waypoints.n_waypoints

    def summary(self) -> dict[str, Any]:
        return {
            "selection": self.selection,
            "n_waypoints": self.n_waypoints,
            "short_slant": self.short_slant,
            "origin": self.origin,
            "origin_latitude_deg": self.frame.latitude_deg,
            "origin_longitude_deg": self.frame.longitude_deg,
            "heading_at_takeoff_deg": None
            if self.heading_rad is None
            else float(np.degrees(self.heading_rad)),
        }


def _takeoff_frame(log: FlightLog) -> tuple[EnuFrame, str, float | None]:
    takeoff = log.takeoff_index
    if takeoff is not None and takeoff > 0:
        ground = slice(0, takeoff)
        frame = EnuFrame(
            float(np.median(log.latitude_deg[ground])), float(np.median(log.longitude_deg[ground]))
        )
        heading = None
        if log.yaw_rad is not None:
            yaw = log.yaw_rad[ground]
            heading = float(np.arctan2(np.mean(np.sin(yaw)), np.mean(np.cos(yaw))))
        return frame, "takeoff", heading
    return EnuFrame(float(log.latitude_deg[0]), float(log.longitude_deg[0])), "first-fix", None


def log_waypoints(
    log: FlightLog,
    *,
    select: Selection = "new-fix",
    slant_sigma_m: float = DEFAULT_RANGE_SIGMA_M,
    short_slant: Literal["drop", "clip"] = "drop",
    frame: EnuFrame | None = None,
    range_bias_m: float = 0.0,
) -> LogWaypoints:
    """Way-points from ``log`` (see the module docstring).

    Parameters
    ----------
    log : FlightLog
    select : {"new-fix", "marked"}
    slant_sigma_m : float
        Standard deviation of a slant range (default 0.1 m, the DWM1000's).
    short_slant : {"drop", "clip"}
        What to do with a slant shorter than the height (``"marked"`` always clips, as the
        simulated drone did).
    frame : EnuFrame, optional
        ENU origin; default the take-off point (or the first fix).
    range_bias_m : float
        A known offset of the slant ranges (measured minus true), subtracted before the
        projection (default 0).

    Raises
    ------
    ValueError
        Fewer than 3 way-points, or ``select="marked"`` on a log without marks.
    """
    check_choice(select, "select", SELECTIONS)
    check_choice(short_slant, "short_slant", ("drop", "clip"))
    if not np.isfinite(slant_sigma_m) or slant_sigma_m <= 0:
        raise ValueError(f"`slant_sigma_m` must be finite and > 0, got {slant_sigma_m}")
    if not np.isfinite(range_bias_m):
        raise ValueError(f"`range_bias_m` must be finite, got {range_bias_m}")
    takeoff_frame, origin, heading = _takeoff_frame(log)
    if frame is None:
        frame = takeoff_frame
    else:
        origin = "given"
    height = np.maximum(log.height_m, 0.0)
    if select == "new-fix":
        new = np.ones(log.n_rows, dtype=bool)
        new[1:] = (np.diff(log.latitude_deg) != 0) | (np.diff(log.longitude_deg) != 0)
        rows = np.flatnonzero(new & log.airborne)
        where = "new GPS fixes while airborne"
    else:
        marks = log.waypoint_mark
        if marks is None or not np.any(marks > 0):
            raise ValueError(
                f"`log` {log.source!r} marks no way-points (FWF column 9): only uwbloc's simulated "
                "logs carry them; select 'new-fix' instead"
            )
        rows = np.flatnonzero(marks > 0)
        rows = rows[np.argsort(marks[rows], kind="stable")]
        short_slant = "clip"
        where = "marked way-points"
    z, a = np.maximum(log.slant_range_m[rows] - range_bias_m, 0.0), height[rows]
    short = z < a
    n_short = int(np.count_nonzero(short))
    if short_slant == "drop":
        rows, z, a = rows[~short], z[~short], a[~short]
    if rows.size < 3:
        detail = f" ({n_short} more with a slant shorter than the height)" if n_short else ""
        hint = ""
        if select == "new-fix" and not np.any(log.airborne):
            hint = f" (no row reaches `takeoff_altitude_m` = {log.takeoff_altitude_m:g} m)"
        elif n_short and range_bias_m:
            hint = f" (is `range_bias_m` = {range_bias_m:g} m right?)"
        dropped = sum(log.dropped_rows.values())
        if dropped:
            counts = ", ".join(f"{v} {k}" for k, v in log.dropped_rows.items() if v)
            hint += f"; {log.n_rows} rows kept of {log.n_rows + dropped} ({counts} dropped)"
        raise ValueError(
            f"`log` {log.source!r} has {rows.size} {where}{detail}; at least 3 are needed{hint}"
        )
    fix_sigma = None
    if select == "marked" and log.fix_sigma_m is not None and np.all(log.fix_sigma_m[rows] > 0):
        fix_sigma = log.fix_sigma_m[rows]
    east, north = frame.to_enu(log.latitude_deg[rows], log.longitude_deg[rows])
    waypoints = Waypoints.from_slant_ranges(
        np.stack([east, north], axis=1),
        z,
        a,
        sigma_m=np.full(z.shape, float(slant_sigma_m)),
        short_slant="clip",
    )
    return LogWaypoints(
        waypoints=waypoints,
        row=rows,
        time_s=log.time_s[rows],
        slant_range_m=z,
        height_m=a,
        frame=frame,
        origin=origin,
        heading_rad=heading,
        short_slant=n_short,
        selection=select,
        fix_sigma_m=fix_sigma,
    )


def log_track_m(log: FlightLog, frame: EnuFrame) -> FloatArray:
    """The distinct GPS fixes of the log in time order, east/north of ``frame``, shape (F, 2)."""
    new = np.ones(log.n_rows, dtype=bool)
    new[1:] = (np.diff(log.latitude_deg) != 0) | (np.diff(log.longitude_deg) != 0)
    east, north = frame.to_enu(log.latitude_deg[new], log.longitude_deg[new])
    return np.stack([np.atleast_1d(east), np.atleast_1d(north)], axis=1)
