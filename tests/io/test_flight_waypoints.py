"""Way-points from a flight log: new GPS fixes while airborne, origin, heading, short slants."""

from __future__ import annotations

import numpy as np
import pytest

from uwbloc.io.flight_log import read_flight_log
from uwbloc.io.flight_waypoints import log_track_m, log_waypoints
from uwbloc.io.fwf_log import fwf_log_text
from uwbloc.io.geodetic import EnuFrame

ATOL_M = 1e-3  # fwf_log_text's 1e-9 deg and 1 mm quantisation
FRAME = EnuFrame(47.0, 8.0)


def _write(tmp_path, east, north, alt, slant, yaw, marks=None):
    lat, lon = FRAME.to_geodetic(np.asarray(east, float), np.asarray(north, float))
    # One row a second: the ranges below change by metres from row to row, which at FWF's
    # 50 Hz would be range jumps (a flight changes a range no faster than it flies).
    t = 1.0 * np.arange(len(slant))
    path = tmp_path / "log.csv"
    path.write_text(fwf_log_text(t, slant, alt, lat, lon, yaw, waypoint_mark=marks))
    return read_flight_log(path)


def test_one_waypoint_per_new_fix_while_airborne(tmp_path):
    # Rows: 3 on the ground (one fix), then airborne with fixes repeating over 2-3 rows.
    east = [0, 0, 0, 0, 0, 5, 5, 5, 10, 10, 20]
    north = [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]
    alt = [0.2, 0.2, 0.2, 15, 15, 15, 15, 15, 15, 15, 15]
    slant = [1.1, 1.1, 1.1, 16, 16.5, 17, 17.1, 17.2, 18, 18.1, 25]
    log = _write(tmp_path, east, north, alt, slant, np.full(11, 0.3))
    wp = log_waypoints(log)
    # The ground fix continues into the air (row 3 is not a new fix); new fixes at rows 5, 8, 10.
    assert wp.row.tolist() == [5, 8, 10]
    assert wp.origin == "takeoff" and wp.heading_rad == pytest.approx(0.3)
    np.testing.assert_allclose(wp.waypoints.positions_m[:, 0], [5, 10, 20], atol=ATOL_M)
    # Height = 15 - 0.2 (the ground reading); r = sqrt(z^2 - a^2).
    expected = np.sqrt(np.array([17, 18, 25.0]) ** 2 - 14.8**2)
    np.testing.assert_allclose(wp.waypoints.ranges_m, expected, atol=ATOL_M)
    track = log_track_m(log, wp.frame)
    assert len(track) == 4  # the ground fix and three in the air


def test_heading_is_a_circular_mean(tmp_path):
    n = 8
    yaw = np.where(np.arange(n) % 2 == 0, np.pi - 0.01, -np.pi + 0.01)
    alt = np.r_[np.zeros(4), np.full(4, 15.0)]
    log = _write(tmp_path, np.r_[np.zeros(4), 3, 6, 9, 12], np.zeros(n), alt, np.full(n, 20.0), yaw)
    assert abs(abs(log_waypoints(log).heading_rad) - np.pi) < 1e-6


def test_short_slants_are_dropped_or_clipped(tmp_path):
    east = [0, 1, 2, 3, 4]
    log = _write(tmp_path, east, np.zeros(5), np.full(5, 15.0), [14, 20, 21, 22, 14.9], np.zeros(5))
    dropped = log_waypoints(log)
    assert dropped.short_slant == 2 and dropped.n_waypoints == 3 and dropped.origin == "first-fix"
    clipped = log_waypoints(log, short_slant="clip")
    assert clipped.n_waypoints == 5 and clipped.waypoints.clipped.sum() == 2
    with pytest.raises(ValueError, match=r"has 2 new GPS fixes while airborne \(3 more"):
        log_waypoints(log, range_bias_m=5.5)


def test_range_bias_is_removed_before_the_projection(tmp_path):
    log = _write(tmp_path, [0, 5, 10], np.zeros(3), np.full(3, 15.0), [20, 21, 22], np.zeros(3))
    wp = log_waypoints(log, range_bias_m=-0.5)
    np.testing.assert_allclose(wp.slant_range_m, [20.5, 21.5, 22.5], atol=ATOL_M)


def test_marked_waypoints_in_mark_order_clipped(tmp_path):
    slant = [20, 14, 21, 22, 23]
    log = _write(
        tmp_path,
        [0, 1, 2, 3, 4],
        np.zeros(5),
        np.full(5, 15.0),
        slant,
        np.zeros(5),
        marks=[0, 2, 3, 1, 0],
    )
    wp = log_waypoints(log, select="marked")
    assert wp.row.tolist() == [3, 1, 2] and wp.waypoints.clipped.tolist() == [False, True, False]
    unmarked = _write(tmp_path, [0, 1, 2], np.zeros(3), np.full(3, 15.0), [20] * 3, np.zeros(3))
    with pytest.raises(ValueError, match="marks no way-points"):
        log_waypoints(unmarked, select="marked")


def test_too_few_waypoints_and_bad_options(tmp_path):
    log = _write(tmp_path, [0, 0, 0], np.zeros(3), np.zeros(3), [1.1] * 3, np.zeros(3))
    with pytest.raises(ValueError, match="has 0 new GPS fixes while airborne"):
        log_waypoints(log)
    with pytest.raises(ValueError, match="`select`"):
        log_waypoints(log, select="all")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="`slant_sigma_m`"):
        log_waypoints(log, slant_sigma_m=0.0)
