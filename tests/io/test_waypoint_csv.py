"""The way-point CSV reader: layouts, and the hardening cases of issue 12."""

from __future__ import annotations

import numpy as np
import pytest

from uwbloc.io.waypoint_csv import read_waypoints_csv

ATOL_M = 1e-9
GOOD = ["0,0,5", "10,0,5", "5,8.66,5.0"]


def _write(tmp_path, text: str, name: str = "w.csv", encoding: str = "utf-8"):
    path = tmp_path / name
    path.write_text(text, encoding=encoding)
    return path


def test_duplicate_column_is_an_error_not_the_last_one(tmp_path):
    # Issue 12: "x,y,r,r" silently used the last r.
    path = _write(tmp_path, "x,y,r,r\n0,0,5,50\n10,0,5,50\n5,8.66,5,50\n")
    with pytest.raises(ValueError, match=r"line 1: column 'r' appears twice"):
        read_waypoints_csv(path)


def test_duplicate_column_differing_only_in_case(tmp_path):
    path = _write(tmp_path, "x,y,R, r\n0,0,5,5\n10,0,5,5\n5,8.66,5,5\n")
    with pytest.raises(ValueError, match="appears twice"):
        read_waypoints_csv(path)


@pytest.mark.parametrize(
    "column,value,line",
    [("lon", "400", 3), ("lon", "-180.5", 2), ("lat", "91", 4), ("lat", "-90.01", 2)],
)
def test_degrees_out_of_range_name_line_and_column(tmp_path, column, value, line):
    # Issue 12: longitude 400 was accepted and gave an answer 845 km away.
    rows = [["47.0", "8.0", "15", "25"], ["47.0", "8.0002", "15", "25"]]
    rows.append(["47.0001", "8.0001", "15", "25"])
    rows[line - 2][0 if column == "lat" else 1] = value
    text = "lat,lon,altitude,slant\n" + "\n".join(",".join(r) for r in rows) + "\n"
    with pytest.raises(ValueError, match=rf"line {line}, column '{column}'.*outside"):
        read_waypoints_csv(_write(tmp_path, text))


def test_utf8_bom_header_is_read(tmp_path):
    # Issue 12: a BOM (Excel's "CSV UTF-8") made the first column "\ufeffx" and the file was
    # rejected.
    plain = read_waypoints_csv(_write(tmp_path, "x,y,r\n" + "\n".join(GOOD) + "\n", "a.csv"))[0]
    bom = read_waypoints_csv(
        _write(tmp_path, "x,y,r\n" + "\n".join(GOOD) + "\n", "b.csv", encoding="utf-8-sig")
    )[0]
    assert (tmp_path / "b.csv").read_bytes().startswith(b"\xef\xbb\xbf")
    np.testing.assert_allclose(bom.positions_m, plain.positions_m, atol=ATOL_M)
    np.testing.assert_allclose(bom.ranges_m, plain.ranges_m, atol=ATOL_M)


def test_line_numbers_count_comments_and_blank_lines(tmp_path):
    path = _write(tmp_path, "# a comment\nx,y,r\n\n0,0,5\n# skip\n10,0,five\n5,8.66,5\n")
    with pytest.raises(ValueError, match=r"line 6, column 'r': 'five' is not a number"):
        read_waypoints_csv(path)


@pytest.mark.parametrize("cell", ["nan", "inf", "-inf"])
def test_non_finite_cell_is_an_error(tmp_path, cell):
    path = _write(tmp_path, f"x,y,r\n0,0,5\n10,0,{cell}\n5,8.66,5\n")
    with pytest.raises(ValueError, match=r"line 3, column 'r'.*not finite"):
        read_waypoints_csv(path)


def test_short_row_is_an_error(tmp_path):
    path = _write(tmp_path, "x,y,r\n0,0,5\n10,0\n5,8.66,5\n")
    with pytest.raises(ValueError, match=r"line 3: 2 cell\(s\), the header has 3"):
        read_waypoints_csv(path)


def test_layouts_still_read(tmp_path):
    wp, origin = read_waypoints_csv(
        _write(tmp_path, "X , y,r ,extra\n0,0,5,a\n10,0,5,b\n5,8,5,c\n")
    )
    assert origin is None and wp.n_waypoints == 3
    text = "lat,lon,altitude,slant\n47.0,8.0,15,25\n47.0,8.0002,15,25\n47.0001,8.0001,15,25\n"
    wp, origin = read_waypoints_csv(_write(tmp_path, text, "ll.csv"))
    assert origin == (47.0, 8.0, 0.0)
    np.testing.assert_allclose(wp.positions_m[0], [0.0, 0.0], atol=ATOL_M)
    np.testing.assert_allclose(wp.ranges_m, 20.0, atol=ATOL_M)


def test_a_file_without_header_says_so(tmp_path):
    # It read "column '0' appears twice in the header": the numbers were taken for names.
    path = _write(tmp_path, "\n".join(GOOD) + "\n")
    with pytest.raises(ValueError, match=r"line 1 holds numbers, not a header: .* x,y,r or"):
        read_waypoints_csv(path)
