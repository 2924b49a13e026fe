"""Replaying flight logs: the synthetic FWF flight, noise-free geometry, the mission round trip."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from uwbloc.experiments._replay_windows import error_by_alpha_sum, policy_windows
from uwbloc.experiments.flight_replay import CHI2_95_2D, replay_flight
from uwbloc.experiments.synthetic_flight import SyntheticFlightConfig, synthetic_fwf_flight
from uwbloc.io.flight_log import read_flight_log
from uwbloc.io.fwf_log import mission_fwf_logs
from uwbloc.io.geodetic import EnuFrame
from uwbloc.simulation.mission import MissionConfig, run_mission

#: Issue 10's round-trip bound: the replay gives the mission's own estimate to within 1 cm.
ROUND_TRIP_ATOL_M = 0.01
#: Noise-free flight: only the log's quantisation is left (1 mm ranges, 1e-7 deg GPS, 1 cm baro).
NOISE_FREE_ATOL_M = 0.05


@pytest.fixture(scope="module")
def flight(tmp_path_factory):
    flight = synthetic_fwf_flight(rng=2022)
    path = flight.write(tmp_path_factory.mktemp("flight") / "flight.csv")
    return flight, read_flight_log(path)


def test_synthetic_flight_is_the_promised_log(flight):
    truth, log = flight
    assert 11_500 < truth.n_rows < 12_800  # ~12,000 rows, ~4 minutes
    assert 230 < log.duration_s < 260
    assert sum(log.dropped_rows.values()) > 0 and log.lost_packets > 0
    assert np.hypot(*truth.node_m) == pytest.approx(1.1)
    # The node is 1.1 m along the heading (clockwise from north): east = sin, north = cos.
    np.testing.assert_allclose(
        truth.node_m, 1.1 * np.array([np.sin(truth.heading_rad), np.cos(truth.heading_rad)])
    )
    # GPS repeats fixes (5 Hz under 50 Hz ranging) and the counter wraps.
    assert log.summary()["gps_fixes"] < log.n_rows / 5


def test_replay_meets_issue_10_on_the_synthetic_flight(flight):
    """Done-when of issue 10, measured on the synthetic log (no real FWF log is available).

    Whole-flight estimate within 1 m of the truth, no window beyond 100 m, the truth inside the
    95 % ellipse for most windows (> 50 %; the default seed gives ~93 %).
    """
    _, log = flight
    replay = replay_flight(log, truth_ahead_m=1.1)
    assert replay.estimate.success and replay.error_m < 1.0
    assert replay.n_windows > 300
    assert np.max(replay.window_error_m) < 100.0
    assert np.mean(replay.window_inside_95) > 0.5
    assert replay.range_bias_m == pytest.approx(-0.5, abs=0.1)  # the bias the log was made with
    payload = replay.as_dict()
    for key in ("position_m", "latitude_deg", "longitude_deg", "covariance_m2", "n_waypoints"):
        assert key in payload
    assert {
        "t_start_s",
        "n_waypoints",
        "alpha_sum_deg",
        "position_m",
        "covariance_m2",
        "status",
        "error_m",
    } <= set(payload["windows"][0])
    table = payload["error_by_alpha_sum"]
    assert sum(r["n_windows"] + r["n_failed"] for r in table) == replay.n_windows


def test_windows_do_not_depend_on_the_truth(flight):
    _, log = flight
    blind = replay_flight(log)
    told = replay_flight(log, truth_ahead_m=1.1)
    np.testing.assert_array_equal(blind.window_index, told.window_index)
    np.testing.assert_array_equal(blind.windows.position_m, told.windows.position_m)
    assert blind.truth_m is None and blind.window_error_m is None


def test_noise_free_flight_recovers_the_node(tmp_path):
    quiet = SyntheticFlightConfig(
        duration_s=120.0,
        gps_rmse_m=1e-9,
        gps_white_m=0.0,
        baro_bias_m=0.0,
        baro_drift_m_sqrt_s=0.0,
        baro_noise_m=0.0,
        range_bias_m=0.0,
        range_sigma_m=0.0,
        nlos_probability=0.0,
    )
    flight = synthetic_fwf_flight(quiet, rng=5)
    log = read_flight_log(flight.write(tmp_path / "quiet.csv"))
    replay = replay_flight(log, truth_ahead_m=1.1, range_bias_m=0.0, gps_sigma_m=0.0)
    assert replay.error_m < NOISE_FREE_ATOL_M
    np.testing.assert_allclose(replay.truth_m, flight.node_m, atol=NOISE_FREE_ATOL_M)
    good = np.asarray(replay.windows.success) & (replay.window_alpha_sum_deg > 20)
    assert np.median(replay.window_error_m[good]) < NOISE_FREE_ATOL_M
    # The bias fit finds no bias where there is none.
    assert abs(replay_flight(log, range_bias_m="estimate").range_bias_m) < 0.01


def test_truth_needs_a_ground_phase(tmp_path):
    report = run_mission(MissionConfig(n_nodes=1, node_positions_m=((20.0, 20.0),)), rng=1)
    (text,) = mission_fwf_logs(report, EnuFrame(47.0, 8.0)).values()
    path = tmp_path / "node.csv"
    path.write_text(text)
    with pytest.raises(ValueError, match="heading on the ground before take-off"):
        replay_flight(read_flight_log(path), select="marked", truth_ahead_m=1.1)


@settings(max_examples=8, deadline=None)
@given(seed=st.integers(0, 2**16), loss=st.sampled_from([0.0, 0.2]))
def test_round_trip_mission_log_replay(tmp_path_factory, seed, loss):
    """Simulated mission -> FWF log per node -> replay of its marked way-points: the mission's
    own estimate to within 1 cm (issue 10)."""
    config = MissionConfig(
        n_nodes=3, faults=dataclasses.replace(MissionConfig().faults, uwb_frame_loss=loss)
    )
    report = run_mission(config, rng=seed)
    frame = EnuFrame(46.5, 6.6)
    logs = mission_fwf_logs(report, frame)
    folder = tmp_path_factory.mktemp("logs")
    for node in report.nodes:
        if not node.found:
            continue
        path = folder / f"node_{node.id}.csv"
        path.write_text(logs[node.id])
        replay = replay_flight(read_flight_log(path), select="marked")
        assert replay.range_bias_m == 0.0
        east, north = frame.to_enu(replay.latitude_deg, replay.longitude_deg)
        gap = np.hypot(east - node.estimated_position_m[0], north - node.estimated_position_m[1])
        assert gap < ROUND_TRIP_ATOL_M
        assert replay.waypoints.n_waypoints == len(report.waypoint_records(node.id))


def test_policy_windows_on_a_straight_line():
    # Way-points every metre; first range 10 m, alpha 30 deg -> Eq. 4 edge 10 m; N = 3 -> 10 m.
    x = np.arange(40.0)
    positions = np.stack([x, np.zeros_like(x)], axis=1)
    windows = policy_windows(
        positions, np.full(40, 10.0), x, n_waypoints=3, alpha_sum_rad=np.radians(30), max_s=60
    )
    assert windows[0].tolist() == [0, 10, 20]
    assert len(windows) == 20  # starts 0..19 complete; later ones run out of log
    five = policy_windows(
        positions, np.full(40, 10.0), x, n_waypoints=5, alpha_sum_rad=np.radians(30), max_s=60
    )
    assert five[0].tolist() == [0, 5, 10, 15, 20]
    short = policy_windows(
        positions, np.full(40, 10.0), x, n_waypoints=3, alpha_sum_rad=np.radians(30), max_s=15
    )
    assert len(short) == 0


def test_error_table_bins():
    alpha = np.array([5.0, 15.0, 25.0, 130.0, 240.0])
    error = np.array([1.0, 3.0, 0.5, 0.2, 0.4])
    rows = error_by_alpha_sum(alpha, error, np.ones(5, bool), np.array([1, 1, 1, 1, 0], bool))
    assert rows[0]["n_windows"] == 2 and rows[0]["mean_error_m"] == 2.0
    assert rows[0]["median_error_m"] == 2.0 and rows[0]["max_error_m"] == 3.0
    assert (
        rows[-2]["n_windows"] == 1 and rows[-1]["n_failed"] == 1
    )  # 240 (the largest possible) lands in the last bin
    assert CHI2_95_2D == pytest.approx(5.991, abs=1e-3)


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"n_waypoints": 2}, "`n_waypoints`"),
        ({"n_waypoints": 51}, "`n_waypoints`"),
        ({"min_alpha_sum_deg": 60.0}, "`min_alpha_sum_deg`"),
        ({"gps_sigma_m": -1.0}, "`gps_sigma_m`"),
        ({"range_bias_m": "guess"}, "`range_bias_m`"),
    ],
)
def test_replay_argument_errors(flight, kwargs, match):
    _, log = flight
    with pytest.raises((ValueError, TypeError), match=match):
        replay_flight(log, **kwargs)


def test_marked_replay_uses_the_drones_weights(tmp_path):
    """A simulated drone that weighted its fix: column 3 carries the weights, the replay uses
    them and gives that weighted estimate (not Eq. 2's)."""
    from uwbloc.io.fwf_log import fwf_log_text
    from uwbloc.localization.multilateration import localize

    frame = EnuFrame(47.0, 8.0)
    anchors = np.array([[0.0, 0.0], [12.0, 0.0], [5.0, 11.0], [-6.0, 7.0]])
    node = np.array([4.0, 3.0])
    ground = np.linalg.norm(anchors - node, axis=1) + np.array([0.3, -0.2, 0.25, -0.4])
    slant = np.hypot(ground, 15.0)
    sigma = np.array([0.1, 0.5, 0.2, 1.0])
    lat, lon = frame.to_geodetic(anchors[:, 0], anchors[:, 1])
    path = tmp_path / "w.csv"
    path.write_text(
        fwf_log_text(
            np.arange(4.0),
            slant,
            np.full(4, 15.0),
            lat,
            lon,
            np.zeros(4),
            waypoint_mark=[1, 2, 3, 4],
            fix_sigma_m=sigma,
            range_mm_decimals=3,
            altitude_decimals=6,
            degree_decimals=10,
        )
    )
    replay = replay_flight(read_flight_log(path), select="marked")
    np.testing.assert_allclose(replay.waypoints.fix_sigma_m, sigma, atol=1e-6)
    weighted = localize(anchors, ground, sigma_m=sigma).position_m
    equal = localize(anchors, ground).position_m
    east, north = frame.to_enu(replay.latitude_deg, replay.longitude_deg)
    assert np.hypot(east - weighted[0], north - weighted[1]) < ROUND_TRIP_ATOL_M
    assert np.hypot(*(weighted - equal)) > 5 * ROUND_TRIP_ATOL_M  # the weights matter here
