"""Reading way-points from CSV files.

Four column layouts are recognised from the header (order free, extra columns ignored):

* ``x,y,r`` - ground positions and ground ranges;
* ``x,y,altitude,slant`` - ground positions, drone altitude and UWB slant range;
* ``lat,lon,altitude,slant`` - GPS latitude/longitude (degrees, WGS-84), altitude and slant range;
  the ENU origin is the first row's latitude/longitude (the paper's take-off point);
* ``x,y,z,slant`` - the drone's 3-D positions and slant ranges: a 3-D problem (the node's
  height unknown, or known: see :meth:`uwbloc.Waypoints.localize` and ``node_height_m``).

The altitude layouts are projected to the ground (``domain="ground"``, FWF Sec. 5) or kept as
slant ranges with the altitude as the third coordinate and the node at height 0
(``domain="slant"``, the slant-domain fit).

An optional ``sigma`` column gives per-range standard deviations: of the ground range for
``x,y,r``, of the slant range otherwise (default 0.1 m, carried to the ground range). Units:
metres and degrees.

Header names are case-insensitive and may carry surrounding spaces and a UTF-8 byte-order mark
(as spreadsheet programs write them). Lines that are blank or start with ``#`` are skipped. Errors
name the file, the line (counted in the file, comments included) and the column: a header naming
a column twice (which one to use would be a guess), a row with fewer cells than the header or
with more non-empty ones (decimal commas, ``1,5``, would otherwise shift the columns), a
non-numeric or non-finite cell, a latitude outside [-90, 90] or a longitude outside [-180, 180]
degrees; a file that is not UTF-8 text.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from uwbloc._validation import as_path, check_choice
from uwbloc.io._text_lines import data_lines, finite_number, is_number
from uwbloc.localization.uncertainty import DEFAULT_RANGE_SIGMA_M
from uwbloc.localization.waypoints import Domain, ShortSlantPolicy, Waypoints

__all__ = ["LAYOUTS", "read_waypoints_csv"]

LAYOUTS = (
    ("x", "y", "r"),
    ("x", "y", "altitude", "slant"),
    ("lat", "lon", "altitude", "slant"),
    ("x", "y", "z", "slant"),
)
# Columns holding degrees, with the magnitude they must not exceed.
_DEGREE_LIMITS = {"lat": 90.0, "lon": 180.0}


def read_waypoints_csv(
    path: str | Path, *, short_slant: ShortSlantPolicy = "reject", domain: Domain = "ground"
) -> tuple[Waypoints, tuple[float, float, float] | None]:
    """Read one problem's way-points from ``path``.

    ``domain`` applies to the altitude layouts (see the module docstring); ``short_slant`` to
    their ground projection.

    Returns
    -------
    waypoints : Waypoints
        Shape (N, 2) positions and (N,) ranges; (N, 3) positions and slant ranges for the
        ``x,y,z,slant`` layout and for ``domain="slant"``.
    origin : (lat_deg, lon_deg, height_m) or None
        The ENU origin for the ``lat,lon`` layout, else None.
    """
    check_choice(domain, "domain", ("ground", "slant"))
    file = as_path(path)
    if not file.is_file():
        raise ValueError(f"`path` {str(file)!r} is not a file")
    where = f"`path` {str(file)!r}"
    lines = data_lines(file, where)
    if not lines:
        raise ValueError(f"{where} has no header row")
    parsed = csv.reader(text for _, text in lines)
    header = [name.strip().lower() for name in next(parsed)]
    if all(is_number(name) for name in header):
        wanted = " or ".join(",".join(cols) for cols in LAYOUTS)
        raise ValueError(
            f"{where} line {lines[0][0]} holds numbers, not a header: the first line must name "
            f"the columns, {wanted}"
        )
    for k, name in enumerate(header):
        if name in header[:k]:
            raise ValueError(
                f"{where} line {lines[0][0]}: column {name!r} appears twice in the header; "
                "keep one of them"
            )
    layout = next((cols for cols in reversed(LAYOUTS) if set(cols) <= set(header)), None)
    if layout is None:
        wanted = " or ".join(",".join(cols) for cols in LAYOUTS)
        raise ValueError(f"{where} has columns {sorted(header)}; expected {wanted}")
    wanted_cols = [*layout, "sigma"] if "sigma" in header else list(layout)
    index = [header.index(c) for c in wanted_cols]
    rows: list[list[float]] = []
    for (line_no, _), cells in zip(lines[1:], parsed, strict=True):
        # More cells than names: "1,5,2,5,3,5" under "x,y,r" (decimal commas) would read as
        # x=1, y=5, r=2 without a word. Empty trailing cells (a trailing comma) are harmless.
        if len(cells) < len(header) or any(c.strip() for c in cells[len(header) :]):
            raise ValueError(
                f"{where} line {line_no}: {len(cells)} cell(s), the header has {len(header)}"
                + (" (decimal commas? write 1.5, not 1,5)" if len(cells) > len(header) else "")
            )
        row = []
        for column, k in zip(wanted_cols, index, strict=True):
            row.append(_number(cells[k], where, line_no, column))
        rows.append(row)
    if len(rows) < 3:
        raise ValueError(f"{where} holds {len(rows)} way-point(s); at least 3 needed")
    data = np.array(rows)
    numbers = [line_no for line_no, _ in lines[1:]]
    sigma = data[:, -1] if "sigma" in wanted_cols else None
    if sigma is not None and np.any(sigma <= 0):
        k = int(np.flatnonzero(sigma <= 0)[0])
        raise ValueError(f"{where} line {numbers[k]}, column 'sigma': {sigma[k]:g} must be > 0")
    projected = layout[-1] == "slant" and layout[2] == "altitude" and domain == "ground"
    if projected and short_slant == "reject":
        short = np.flatnonzero(data[:, 3] < data[:, 2])
        if short.size:
            k = int(short[0])
            raise ValueError(
                f"{where} line {numbers[k]}: slant {data[k, 3]:g} m is shorter than altitude "
                f"{data[k, 2]:g} m ({short.size} such row(s)): is the altitude the drone's "
                "height above the node (README, 'Altitude')? Or pass short_slant='clip' to "
                "project such ranges to r = 0"
            )
    if layout == ("x", "y", "r"):
        return Waypoints(data[:, :2], data[:, 2], sigma), None
    # Slant layouts: the sigma column (default: the DWM1000's 0.1 m) is the slant sigma,
    # carried to the ground range by Waypoints.from_slant_ranges.
    slant_sigma = DEFAULT_RANGE_SIGMA_M if sigma is None else sigma
    if layout == ("x", "y", "z", "slant"):
        return Waypoints(data[:, :3], data[:, 3], np.broadcast_to(slant_sigma, len(data))), None
    if layout[0] == "x":
        wp = Waypoints.from_slant_ranges(
            data[:, :2],
            data[:, 3],
            data[:, 2],
            sigma_m=slant_sigma,
            short_slant=short_slant,
            domain=domain,
        )
        return wp, None
    origin = (float(data[0, 0]), float(data[0, 1]), 0.0)
    wp = Waypoints.from_geodetic(
        data[:, 0],
        data[:, 1],
        data[:, 2],
        data[:, 3],
        origin=origin,
        sigma_m=slant_sigma,
        short_slant=short_slant,
        domain=domain,
    )
    return wp, origin


def _number(cell: str, where: str, line_no: int, column: str) -> float:
    """One finite number from a cell, within the column's range of degrees if it has one."""
    value = finite_number(cell, where, line_no, column)
    limit = _DEGREE_LIMITS.get(column)
    if limit is not None and abs(value) > limit:
        raise ValueError(
            f"{where} line {line_no}, column {column!r}: {value:g} deg lies outside "
            f"[-{limit:g}, {limit:g}]"
        )
    return value
