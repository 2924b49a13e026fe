"""A found node's uncertainty: the drone's own 95 % error radius, shared GPS offset included."""

import numpy as np
import pytest

from uwbloc import localize
from uwbloc.simulation._gates import shared_range_covariance_m2
from uwbloc.simulation.mission import FaultConfig, MissionConfig, run_mission
from uwbloc.simulation.records import common_gps_sigma_m, gps_sigma_m, shared_range_error_m
from uwbloc.simulation.report import CHI2_2DOF_95

ATOL_M = 1e-12
#: Calibration seeds: 40 default missions, ~200 found nodes.
CALIBRATION_SEEDS = range(1, 41)
#: The truth must lie inside the 95 % ellipse for at least this share of the found nodes. With
#: ~200 nodes the binomial standard error at 95 % is 1.5 %; 0.90 leaves three of them (200
#: missions measured 94.8 %, benchmarks/bench_mission_gps.py).
MIN_INSIDE_SHARE = 0.90
#: ... and for at most this share: an ellipse that holds every truth is uninformative.
MAX_INSIDE_SHARE = 0.995


def _inside_share(config: MissionConfig) -> tuple[float, int]:
    inside = []
    for seed in CALIBRATION_SEEDS:
        report = run_mission(config, rng=seed)
        for node in report.nodes:
            if node.found:
                offset = np.subtract(node.estimated_position_m, node.true_position_m)
                m2 = offset @ np.linalg.solve(np.asarray(node.covariance_m2), offset)
                inside.append(m2 <= CHI2_2DOF_95)
    return float(np.mean(inside)), len(inside)


@pytest.mark.parametrize("config", [MissionConfig(), MissionConfig(gps_tau_s=0.0)])
def test_the_95_percent_ellipse_holds_about_95_percent_of_the_truths(config):
    share, count = _inside_share(config)
    assert count >= 150
    assert MIN_INSIDE_SHARE <= share <= MAX_INSIDE_SHARE, share


def test_uncertainty_is_the_semi_major_axis_and_absent_when_not_found():
    report = run_mission(MissionConfig(faults=FaultConfig(out_of_range_nodes=1), n_nodes=2), rng=3)
    found = [n for n in report.nodes if n.found]
    missing = [n for n in report.nodes if not n.found]
    assert found and missing
    for node in found:
        largest = np.linalg.eigvalsh(np.asarray(node.covariance_m2))[-1]
        assert node.uncertainty_95_m == pytest.approx(np.sqrt(CHI2_2DOF_95 * largest))
        assert node.as_dict()["uncertainty_95_m"] == node.uncertainty_95_m
    for node in missing:
        assert node.covariance_m2 is None and node.uncertainty_95_m is None


def test_covariance_is_the_fix_plus_the_shared_gps_offset_and_barometer_bias():
    """Recomputed from the records alone: the replayed fix's covariance plus the parts the
    way-points share (the GPS offset, the barometer's bias through each ground range)."""
    config = MissionConfig()
    report = run_mission(config, rng=11)
    for node in report.nodes:
        records = report.waypoint_records(node.id)
        anchors = np.array([r.gps_enu_m[:2] for r in records])
        ranges = np.array([r.ground_range_m for r in records])
        fit = localize(anchors, ranges, **node.localize_kwargs)
        gps = common_gps_sigma_m(records, config) ** 2 * np.eye(2)
        baro = shared_range_covariance_m2(
            anchors,
            node.estimated_position_m,
            np.asarray(node.localize_kwargs["sigma_m"]),
            shared_range_error_m(records, config),
        )
        assert np.trace(baro) > 0
        np.testing.assert_allclose(node.covariance_m2, fit.covariance_m2 + gps + baro, atol=ATOL_M)


def test_better_gps_gives_a_smaller_radius():
    radius = {}
    for rmse in (0.6, 0.02):
        report = run_mission(MissionConfig(gps_rmse_m=rmse), rng=5)
        radius[rmse] = np.mean([n.uncertainty_95_m for n in report.nodes if n.found])
    # The shared offset (0.42 m per axis) alone adds ~1 m to the radius in quadrature.
    assert radius[0.02] < radius[0.6] - 0.3


def test_common_gps_sigma_splits_the_stationary_sigma():
    config = MissionConfig()
    report = run_mission(config, rng=2)
    records = report.waypoint_records(report.nodes[0].id)
    sigma = config.gps_rmse_m / np.sqrt(2.0)
    shared, differing = common_gps_sigma_m(records, config), gps_sigma_m(records, config)
    assert 0 < differing < shared < sigma
    assert shared**2 + differing**2 == pytest.approx(sigma**2)
    white = MissionConfig(gps_tau_s=0.0)
    assert common_gps_sigma_m(records, white) == 0.0
    assert common_gps_sigma_m(records[:1], config) == pytest.approx(sigma)
