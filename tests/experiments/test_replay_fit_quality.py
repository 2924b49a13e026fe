"""The replay says when its whole-flight fit is suspect (messy-log pass, issue 10): a second
node's ranges mixed in ended 5 m off with 'converged' and no word; ``robust=True`` rejects
inconsistent ranges, and says so when it had to reject too many."""

from __future__ import annotations

import math

import numpy as np
import pytest

import uwbloc
from uwbloc.experiments.flight_replay import MAX_REJECTED_SHARE, MAX_RESIDUAL_SCALE
from uwbloc.io import EnuFrame, read_flight_log

SECOND_NODE_EAST_M = 8.0


@pytest.fixture(scope="module")
def flight():
    return uwbloc.synthetic_fwf_flight(rng=3)


def _replay(tmp_path, lines, name, **kwargs):
    path = tmp_path / name
    path.write_text("\n".join(lines) + "\n")
    return uwbloc.replay_flight(read_flight_log(path), truth_ahead_m=1.1, **kwargs)


def _two_nodes(flight, rng):
    """Every other range measured to a second node 8 m east of the first (noise 0.1 m)."""
    frame = EnuFrame(flight.node_latitude_deg, flight.node_longitude_deg)
    lines = flight.text.splitlines()
    ground = float(np.median([float(line.split(",")[4]) for line in lines[:100]]))
    for k in range(1, len(lines), 2):
        cells = lines[k].split(",")
        if cells[2] in ("0", "65535") or float(cells[5]) == 0.0:
            continue
        east, north = frame.to_enu(float(cells[5]), float(cells[6]))
        height = max(float(cells[4]) - ground, 0.0)
        slant = math.sqrt((east - SECOND_NODE_EAST_M) ** 2 + north**2 + height**2)
        cells[2] = str(int(1000 * (slant + rng.normal(0.0, 0.1))))
        lines[k] = ",".join(cells)
    return lines


def test_a_clean_flight_fits(tmp_path, flight):
    replay = _replay(tmp_path, flight.text.splitlines(), "clean.csv")
    # Correlated GPS drift makes the residuals a little wider than their sigma, not 2.5x.
    assert 0.5 < replay.residual_scale < MAX_RESIDUAL_SCALE
    assert replay.fit_warning == ""
    assert replay.as_dict()["fit_warning"] is None


def test_a_second_node_mixed_in_is_a_poor_fit(tmp_path, flight):
    replay = _replay(tmp_path, _two_nodes(flight, np.random.default_rng(0)), "two.csv")
    assert replay.estimate.success  # the solver converged: only the residuals tell
    assert replay.residual_scale > MAX_RESIDUAL_SCALE
    # Interleaved, the two nodes' ranges jump by metres from row to row: the reader drops the
    # jumps (41 % of the rows), and the fit warning says so first, with or without robust.
    assert replay.fit_warning.startswith("POOR: 41 % of the rows were dropped as range jumps")
    robust = _replay(tmp_path, _two_nodes(flight, np.random.default_rng(0)), "two.csv", robust=True)
    assert "dropped as range jumps" in robust.fit_warning
    # Without the jump test, robust=True rejects one node's ranges, a third or more, and says so.
    path = tmp_path / "two.csv"
    log = read_flight_log(path, max_speed_m_s=math.inf)
    robust = uwbloc.replay_flight(log, truth_ahead_m=1.1, robust=True)
    rejected = 1.0 - np.mean(robust.estimate.inliers)
    assert rejected > MAX_REJECTED_SHARE
    assert "of the ranges were rejected as outliers" in robust.fit_warning


def test_robust_rejects_nlos_ranges(tmp_path, flight):
    # +2..5 m on one range in ten (NLOS): rejected, the estimate near the clean one, no warning.
    rng = np.random.default_rng(1)
    lines = flight.text.splitlines()
    for k in range(len(lines)):
        cells = lines[k].split(",")
        if cells[2] not in ("0", "65535") and rng.random() < 0.1:
            cells[2] = str(int(cells[2]) + int(rng.uniform(2000, 5000)))
            lines[k] = ",".join(cells)
    robust = _replay(tmp_path, lines, "nlos.csv", robust=True)
    rejected = 1.0 - np.mean(robust.estimate.inliers)
    assert 0.05 < rejected < MAX_REJECTED_SHARE
    assert robust.fit_warning == "" and robust.error_m < 1.0
    assert robust.options["robust"] is True


def test_robust_needs_newton_and_a_bool(flight, tmp_path):
    path = tmp_path / "f.csv"
    path.write_text(flight.text)
    log = read_flight_log(path)
    with pytest.raises(ValueError, match="`robust=True` needs method='newton'"):
        uwbloc.replay_flight(log, robust=True, method="lm")
    with pytest.raises(TypeError, match="`robust` must be a bool"):
        uwbloc.replay_flight(log, robust="yes")


def test_the_slant_domain_replay(tmp_path, flight):
    """``domain="slant"``: the slant ranges fitted from (east, north, height), the node at
    height 0, GPS and barometer error per axis; same way-points and windows as the ground fit."""
    ground = _replay(tmp_path, flight.text.splitlines(), "g.csv")
    slant = _replay(tmp_path, flight.text.splitlines(), "s.csv", domain="slant")
    assert slant.options["domain"] == "slant" and slant.estimate.position_m.shape == (2,)
    assert slant.n_windows == ground.n_windows
    np.testing.assert_array_equal(slant.window_index, ground.window_index)
    assert slant.error_m < 1.0 and slant.fit_warning == ""
    # Two fits of the same ranges: metres apart would mean a frame or unit mistake.
    assert np.hypot(*(slant.estimate.position_m - ground.estimate.position_m)) < 0.5
    with pytest.raises(ValueError, match="`domain='slant'` applies to select='new-fix'"):
        _replay(tmp_path, flight.text.splitlines(), "r.csv", domain="slant", robust=True)
    with pytest.raises(ValueError, match="`domain` must be one of"):
        _replay(tmp_path, flight.text.splitlines(), "d.csv", domain="3d")
