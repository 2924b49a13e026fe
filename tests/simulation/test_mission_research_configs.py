"""Configurations a researcher sets to study one error source (a third adversarial review of the
mission): each gave a silent wrong fix, an overrun, a crash deep inside, or a starved node."""

from __future__ import annotations

import numpy as np
import pytest

from uwbloc.localization.multilateration import localize
from uwbloc.simulation._gates import (
    evaluate_fix,
    ground_range_sigma_m,
    shared_range_covariance_m2,
)
from uwbloc.simulation.config import MAX_ERROR_SIGMAS_M
from uwbloc.simulation.mission import FaultConfig, MissionConfig, run_mission

#: Issue 15's bound for a wrong fix.
MAX_ERROR_M = 3.0
#: Finite-difference step (m) and the agreement expected of a linear sensitivity at that step.
STEP_M = 1e-4
SENSITIVITY_RTOL = 1e-3


def test_a_large_barometer_bias_gives_no_silent_wrong_fix():
    """``baro_bias_sigma_m=3``, seed 17 (bias -6.24 m): all five nodes 'delivered', 5.2-12.2 m
    off, with 95 % radii of 2.5-3.1 m. The bias is shared by every way-point; it now counts in
    the precision gate and the reported covariance, and such fixes are not reported found."""
    for seed in (4, 17):
        report = run_mission(MissionConfig(baro_bias_sigma_m=3.0), rng=seed)
        assert all(n.error_m <= MAX_ERROR_M for n in report.nodes if n.found)
    # A moderate bias still finds nodes, and reports the bias in their radius.
    report = run_mission(MissionConfig(baro_bias_sigma_m=1.0), rng=5)
    found = [n for n in report.nodes if n.found]
    assert found and all(n.error_m <= n.uncertainty_95_m for n in found)


def test_the_shared_covariance_is_the_fit_following_the_shared_error():
    rng = np.random.default_rng(5)
    anchors = rng.uniform(-15, 15, (5, 2))
    node = np.array([2.0, -1.0])
    ranges = np.linalg.norm(anchors - node, axis=1)
    sigmas = rng.uniform(0.1, 0.4, 5)
    shared = rng.uniform(0.05, 0.3, 5)
    cov = shared_range_covariance_m2(anchors, node, sigmas, shared)
    moved = localize(anchors, ranges + STEP_M * shared, sigma_m=sigmas, x0_m=node).position_m
    slope = (np.asarray(moved) - node) / STEP_M
    np.testing.assert_allclose(cov, np.outer(slope, slope), rtol=SENSITIVITY_RTOL, atol=1e-12)


def test_near_overhead_the_altitude_sigma_follows_the_bend():
    """z = 18 m, a = 15 m: one sigma (2 m) more altitude shortens r from 9.95 to 5.92 m; the
    linear a / r sigma said 3.0 m (white 2 m barometer noise: nodes 4.8-7.2 m off, radius 3)."""
    z, a, sigma_a = 18.0, 15.0, 2.0
    r = np.sqrt(z * z - a * a)
    got = ground_range_sigma_m(
        np.array([z]),
        np.array([r]),
        np.array([a]),
        range_sigma_m=0.0,
        altitude_sigma_m=sigma_a,
        gps_sigma_m=0.0,
    )[0]
    assert got == pytest.approx(r - np.sqrt(z * z - (a + sigma_a) ** 2))
    assert got > a / r * sigma_a
    # Far from overhead the linear term is the larger and stays.
    far = ground_range_sigma_m(
        np.array([30.0]), np.array([np.sqrt(900 - 225)]), np.array([15.0]),
        range_sigma_m=0.0, altitude_sigma_m=0.1, gps_sigma_m=0.0,
    )[0]  # fmt: skip
    assert far == pytest.approx(15.0 / np.sqrt(675.0) * 0.1, rel=0.02)


def test_large_white_barometer_noise_gives_no_silent_wrong_fix():
    for seed in (1, 11, 16):
        report = run_mission(MissionConfig(baro_sigma_m=2.0), rng=seed)
        assert all(n.error_m <= MAX_ERROR_M for n in report.nodes if n.found)


def test_a_slow_drone_never_outflies_its_endurance():
    """0.3 m/s: two flights back along the scan were not checked, 1547 s of 1500 flown."""
    config = MissionConfig(speed_m_s=0.3, approach_step_m=20.0)
    assert run_mission(config, rng=1).duration_s <= config.endurance_s


def test_the_poll_window_is_bounded_and_its_waits_count():
    """``poll_window_s=1e6`` flew 1,000,064 s of a 1500 s endurance."""
    with pytest.raises(ValueError, match=r"`poll_window_s` must lie in \[0, 1\]"):
        MissionConfig(poll_window_s=1e6)
    config = MissionConfig(
        poll_window_s=1.0, endurance_s=120.0, faults=FaultConfig(out_of_range_nodes=2)
    )
    assert run_mission(config, rng=1).duration_s <= config.endurance_s


@pytest.mark.parametrize("name", sorted(MAX_ERROR_SIGMAS_M))
def test_absurd_error_sigmas_are_refused_by_name(name):
    """1e300 overflowed (OverflowError) or surfaced as '`x0_m` must be finite'."""
    with pytest.raises(ValueError, match=rf"`{name}` must lie in \[0, "):
        MissionConfig(**{name: 1e300})
    MissionConfig(**{name: MAX_ERROR_SIGMAS_M[name]})  # the limit itself is accepted


def test_revisits_share_the_attempts():
    """Nearest-first revisits gave one node 34 attempts and two others 1 each."""
    report = run_mission(MissionConfig(max_fix_radius_m=0.1, max_attempts=50), rng=2022)
    attempts = [n.attempts for n in report.nodes]
    assert max(attempts) - min(attempts) <= 1


def test_a_rival_branch_close_behind_makes_the_fix_ambiguous():
    """30 % NLOS, seed 134: three ranges, two from the scan line; one NLOS range pushed the
    right branch (chi-square 11.3) just over the 1-dof threshold (10.8), and the wrong one
    (5.3) was reported found 11.9 m off. A rival within 25 of the best now makes it ambiguous
    (more way-points are flown)."""
    anchors = np.array([[9.48, -0.02], [9.42, 9.23], [7.66, 26.42]])
    ranges = np.array([23.85, 16.2, 6.39])
    sigmas = np.array([0.273, 0.298, 0.497])
    fix = evaluate_fix(
        anchors,
        ranges,
        sigmas,
        0.0,
        starts=np.array([[1.9, 23.0]]),
        alpha_sum_rad=np.radians(30.0),
        reach_m=30.0,
        method="newton",
        rng=np.random.default_rng(0),
    )
    assert fix.reason == "ambiguous"
    report = run_mission(MissionConfig(faults=FaultConfig(nlos_probability=0.3)), rng=134)
    assert all(n.error_m <= MAX_ERROR_M for n in report.nodes if n.found)
