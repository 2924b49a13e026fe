"""Readers at their boundary (second adversarial pass, issue 12): odd encodings, extra cells,
argument types. Each case was a silent wrong answer or a cryptic message before."""

from __future__ import annotations

import numpy as np
import pytest

from uwbloc import read_flight_log, read_waypoints_csv

ROWS = ["0,0,5", "10,0,5", "5,8.66,5.0"]


def _write(tmp_path, data: str | bytes, name: str = "w.csv"):
    path = tmp_path / name
    if isinstance(data, bytes):
        path.write_bytes(data)
    else:
        path.write_text(data, encoding="utf-8")
    return path


@pytest.mark.parametrize(
    "data",
    [
        ("x,y,r\n" + "\n".join(ROWS) + "\n").encode("utf-16"),  # Excel's "Unicode text"
        ("# caf\xe9\nx,y,r\n" + "\n".join(ROWS) + "\n").encode("latin-1"),
        bytes(range(256)) * 4,
    ],
    ids=["utf-16", "latin-1", "binary"],
)
def test_a_waypoint_file_that_is_not_utf8_names_the_file(tmp_path, data):
    """Was numpy/codec's "'utf-8' codec can't decode byte 0xff in position 0"."""
    path = _write(tmp_path, data)
    with pytest.raises(ValueError, match=r"`path` '.*w\.csv' is not UTF-8 text"):
        read_waypoints_csv(path)


def test_decimal_commas_are_not_read_as_more_columns(tmp_path):
    """ "1,5,2,5,3,5" under "x,y,r" read as x=1, y=5, r=2 without a word."""
    text = "x,y,r\n0,0,5,5\n10,0,5,5\n5,8,5,5\n"
    with pytest.raises(ValueError, match=r"line 2: 4 cell\(s\), the header has 3 \(decimal commas"):
        read_waypoints_csv(_write(tmp_path, text))


def test_a_trailing_empty_cell_is_harmless(tmp_path):
    waypoints, _ = read_waypoints_csv(_write(tmp_path, "x,y,r\n" + ",\n".join(ROWS) + ",\n"))
    np.testing.assert_array_equal(waypoints.ranges_m, [5.0, 5.0, 5.0])


@pytest.mark.parametrize("reader", ["waypoints", "fwf", "csv"])
@pytest.mark.parametrize("path", [None, 3, ["a.csv"]])
def test_a_path_of_the_wrong_type_is_named(reader, path):
    with pytest.raises(TypeError, match=r"`path` must be a str or os\.PathLike"):
        if reader == "waypoints":
            read_waypoints_csv(path)
        else:
            read_flight_log(path, reader)


@pytest.mark.parametrize("fmt", ["fwf", "csv"])
@pytest.mark.parametrize(
    ("max_rows", "error"), [(0, ValueError), (-1, ValueError), ("10", TypeError), (1.5, TypeError)]
)
def test_flight_log_max_rows_is_checked(tmp_path, fmt, max_rows, error):
    path = _write(tmp_path, "1,100,5000,0,1,47,8,1,0,0\n")
    with pytest.raises(error, match="`max_rows`"):
        read_flight_log(path, fmt, max_rows=max_rows)


@pytest.mark.parametrize(("value", "error"), [("1", TypeError), (np.nan, ValueError)])
def test_takeoff_altitude_of_the_wrong_kind_is_named(tmp_path, value, error):
    """A string gave numpy's "ufunc 'isfinite' not supported for the input types"."""
    path = _write(tmp_path, "".join(f"{i},{100 * i},5000,0,{i},47,8,1,0,0\n" for i in range(9)))
    with pytest.raises(error, match="`takeoff_altitude_m`"):
        read_flight_log(path, takeoff_altitude_m=value)
