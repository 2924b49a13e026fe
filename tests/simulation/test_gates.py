"""The sanity gates of a fix and the way-point planner (issue 15): tested on known geometries."""

import numpy as np

from uwbloc.planning.flight_policy import bearing_span
from uwbloc.simulation._gates import (
    consistency_cloud,
    evaluate_fix,
    ground_range_sigma_m,
    mirror_starts,
    relative_gps_sigma_m,
)
from uwbloc.simulation._waypoint_planner import plan_waypoints

NODE = np.array([12.0, 9.0])
SIGMA = 0.1
ALPHA = np.radians(30.0)


def _fix(anchors, ranges, **kw):
    anchors = np.asarray(anchors, dtype=float)
    ranges = np.asarray(ranges, dtype=float)
    options = dict(alpha_sum_rad=ALPHA, reach_m=31.6, method="newton", rng=np.random.default_rng(0))
    options.update(kw)
    return evaluate_fix(
        anchors,
        ranges,
        np.full(len(ranges), SIGMA),
        0.0,
        starts=mirror_starts(anchors, ranges),
        **options,
    )


def _ranges(anchors, node=NODE, noise=0.0, seed=1):
    rng = np.random.default_rng(seed)
    return np.linalg.norm(np.asarray(anchors) - node, axis=1) + noise * rng.standard_normal(
        len(anchors)
    )


def test_a_good_triangle_is_accepted():
    anchors = [[0.0, 0.0], [15.0, 0.0], [7.5, 13.0]]
    fix = _fix(anchors, _ranges(anchors, noise=SIGMA))
    assert fix.accepted and fix.reason == ""
    assert np.linalg.norm(fix.position_m - NODE) < 0.5
    assert fix.min_span_rad >= ALPHA


def test_collinear_way_points_are_ambiguous():
    anchors = [[0.0, 0.0], [10.0, 0.0], [20.0, 0.0]]
    assert _fix(anchors, _ranges(anchors)).reason == "ambiguous"


def test_an_outlier_is_dropped_when_four_ranges_remain():
    anchors = [[0.0, 0.0], [15.0, 0.0], [7.5, 13.0], [0.0, 15.0], [20.0, 18.0]]
    ranges = _ranges(anchors, noise=0.05)
    ranges[2] += 3.0  # an NLOS range
    fix = _fix(anchors, ranges)
    assert fix.accepted and 2 not in fix.used and len(fix.used) == 4


def test_inconsistent_ranges_fail_the_residual_gate():
    anchors = [[0.0, 0.0], [15.0, 0.0], [7.5, 13.0], [0.0, 15.0]]
    ranges = _ranges(anchors)
    ranges[[0, 2]] += [4.0, -4.0]
    assert _fix(anchors, ranges).reason == "residuals"


def test_a_fix_out_of_wake_up_reach_is_rejected():
    far = np.array([70.0, 40.0])
    anchors = [[0.0, 0.0], [15.0, 0.0], [7.5, 13.0]]
    assert _fix(anchors, _ranges(anchors, node=far)).reason == "unreachable"


def test_a_narrow_triangle_fails_the_alpha_gate():
    anchors = [[0.0, 0.0], [1.0, 0.0], [0.5, 0.87]]  # 1 m edge, node ~15 m away: ~4 deg
    assert _fix(anchors, _ranges(anchors)).reason == "alpha_sum"


def test_near_overhead_ranges_count_for_little():
    z = np.array([15.05, 20.0])
    ground = np.sqrt(np.maximum(z**2 - 15.0**2, 0.0))
    s = ground_range_sigma_m(
        z, ground, np.full(2, 15.0), range_sigma_m=0.1, altitude_sigma_m=0.1, gps_sigma_m=0.0
    )
    assert s[0] > 5 * s[1]
    assert relative_gps_sigma_m(0.42, 0.0, 10.0) == 0.42  # white GPS
    assert relative_gps_sigma_m(0.42, 60.0, 0.0) == 0.0  # one instant: a common offset


def test_planner_places_one_way_point_that_meets_the_sum_and_tells_mirrors_apart():
    anchors = np.array([[0.0, 0.0], [0.0, 16.0]])  # along a scan line (x = 0)
    ranges = _ranges(anchors)
    sig = np.full(2, 0.15)
    cloud, branches = consistency_cloud(
        anchors, ranges, sig, 0.0, mirror_starts(anchors, ranges), np.random.default_rng(2)
    )
    assert len(np.unique(branches)) == 2
    plan = plan_waypoints(
        anchors,
        cloud,
        branches,
        anchors[-1],
        alpha_sum_rad=ALPHA,
        reach_m=29.6,
        range_sigma=lambda g: np.full_like(np.asarray(g, dtype=float), 0.2),
    )
    assert plan is not None and plan.targets_m.shape == (1, 2)
    ways = np.concatenate([anchors, plan.targets_m])
    spans = bearing_span(np.broadcast_to(ways, (len(cloud), 3, 2)), cloud)
    assert spans.min() >= ALPHA
    mirror = NODE * [-1, 1]
    b = plan.targets_m[0]
    assert abs(np.linalg.norm(b - NODE) - np.linalg.norm(b - mirror)) >= 1.0
    # Out of reach of every point: no plan.
    assert (
        plan_waypoints(
            anchors,
            cloud,
            branches,
            anchors[-1],
            alpha_sum_rad=ALPHA,
            reach_m=3.0,
            range_sigma=lambda g: np.full_like(np.asarray(g, dtype=float), 0.2),
        )
        is None
    )


def test_bunched_way_points_fail_the_precision_gate():
    """A 1 m triangle ~15 m from the node: whatever alpha sum was asked for, a fix whose own 95 %
    radius exceeds ``max_radius_m`` is not accepted (a 1 deg request let such fixes through)."""
    anchors = [[0.0, 0.0], [1.0, 0.0], [0.5, 0.87]]
    fix = _fix(
        anchors, _ranges(anchors, noise=SIGMA), alpha_sum_rad=np.radians(1.0), max_radius_m=3.0
    )
    assert fix.reason == "precision"
    good = [[0.0, 0.0], [15.0, 0.0], [7.5, 13.0]]
    assert _fix(good, _ranges(good, noise=SIGMA), max_radius_m=3.0).accepted


def test_a_closed_form_method_that_agrees_with_the_gated_fix_is_accepted():
    anchors = [[0.0, 0.0], [15.0, 0.0], [7.5, 13.0], [0.0, 15.0]]
    ranges = _ranges(anchors, noise=SIGMA)
    for method in ("rbmml", "two-circle", "srls"):
        fix = _fix(anchors, ranges, method=method, max_radius_m=3.0)
        assert fix.accepted, (method, fix.reason)
