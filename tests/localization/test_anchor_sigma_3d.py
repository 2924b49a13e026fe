"""Way-point (GPS) error in 3-D and in the slant domain: ``anchor_sigma_m`` with (..., N, 3)
way-points, as in 2-D (errors-in-variables: each range's variance gets ``u^T Sigma u``)."""

from __future__ import annotations

import numpy as np
import pytest

from uwbloc import Status, localize

SIGMA_M = 0.1
CHI2_95_3D = 7.815  # 95 % quantile, 3 degrees of freedom
CHI2_95_2D = 5.991
# 2,000 problems: the share inside a 95 % region has a standard error of 0.5 %; the fit is
# linearised (GDOP, nonlinearity), so the goal is that of issue 14 in 2-D: 93-97 %.
COVERAGE = (0.92, 0.975)


def _inside(offset, covariance, limit):
    m2 = np.einsum("bi,bij,bj->b", offset, np.linalg.inv(covariance), offset)
    return float(np.mean(m2 <= limit))


def _free_3d(rng, n=2000, waypoints=6):
    anchors = rng.uniform([0, 0, 0], [100, 100, 30], (n, waypoints, 3))
    nodes = rng.uniform([20, 20, 5], [80, 80, 25], (n, 3))
    ranges = np.linalg.norm(anchors - nodes[:, None], axis=-1)
    return anchors, ranges + rng.normal(0, SIGMA_M, ranges.shape), nodes


def test_free_3d_truth_inside_the_95_ellipsoid_with_gps_error():
    rng = np.random.default_rng(0)
    anchors, ranges, nodes = _free_3d(rng)
    measured = anchors + rng.normal(0, 0.5, anchors.shape)
    ignored = localize(measured, ranges, sigma_m=SIGMA_M)
    modelled = localize(measured, ranges, sigma_m=SIGMA_M, anchor_sigma_m=0.5)
    assert np.all(modelled.success)
    # Without the way-point error the ellipsoid is far too small (measured 4 %).
    assert _inside(ignored.position_m - nodes, ignored.covariance_m2, CHI2_95_3D) < 0.2
    inside = _inside(modelled.position_m - nodes, modelled.covariance_m2, CHI2_95_3D)
    assert COVERAGE[0] <= inside <= COVERAGE[1]


def test_slant_domain_per_axis_gps_and_barometer_error():
    # GPS 0.42 m per horizontal axis (0.6 m RMSE), barometer 0.1 m, node on the ground.
    rng = np.random.default_rng(1)
    n = 2000
    xy = rng.uniform(-30, 30, (n, 5, 2))
    anchors = np.concatenate([xy, rng.uniform(10, 20, (n, 5, 1))], axis=-1)
    nodes = np.c_[rng.uniform(-10, 10, (n, 2)), np.zeros(n)]
    ranges = np.linalg.norm(anchors - nodes[:, None], axis=-1) + rng.normal(0, SIGMA_M, (n, 5))
    axis_sigma = np.array([0.42, 0.42, 0.1])
    measured = anchors + rng.normal(0, 1, anchors.shape) * axis_sigma
    per_axis = np.broadcast_to(axis_sigma, (n, 5, 3))
    res = localize(measured, ranges, sigma_m=SIGMA_M, node_height_m=0.0, anchor_sigma_m=per_axis)
    assert np.all(res.success)
    offset = (res.position_m - nodes)[:, :2]
    inside = _inside(offset, res.covariance_m2[:, :2, :2], CHI2_95_2D)
    assert COVERAGE[0] <= inside <= COVERAGE[1]


def test_isotropic_anchor_sigma_is_a_wider_range_sigma():
    # For the same sigma on every axis u^T Sigma u = a^2: the fit is that with sqrt(s^2 + a^2).
    rng = np.random.default_rng(2)
    anchors, ranges, _ = _free_3d(rng, n=50)
    eiv = localize(anchors, ranges, sigma_m=SIGMA_M, anchor_sigma_m=0.3)
    wide = localize(anchors, ranges, sigma_m=np.hypot(SIGMA_M, 0.3))
    np.testing.assert_allclose(eiv.position_m, wide.position_m, atol=1e-9)
    np.testing.assert_allclose(eiv.covariance_m2, wide.covariance_m2, rtol=1e-9)


def test_batch_equals_single_and_a_bad_row_is_flagged():
    rng = np.random.default_rng(3)
    anchors, ranges, _ = _free_3d(rng, n=4)
    sigma = np.full((4, 6, 3), 0.3)
    sigma[..., 2] = 0.1
    batch = localize(anchors, ranges, anchor_sigma_m=sigma)
    for k in range(4):
        one = localize(anchors[k], ranges[k], anchor_sigma_m=sigma[k])
        np.testing.assert_allclose(one.position_m, batch.position_m[k], atol=1e-9)
    sigma[2, 1, 0] = np.nan
    flagged = localize(anchors, ranges, anchor_sigma_m=sigma)
    assert flagged.success.tolist() == [True, True, False, True]
    assert int(flagged.status[2]) == int(Status.INVALID_INPUT)
    np.testing.assert_allclose(flagged.position_m[[0, 1, 3]], batch.position_m[[0, 1, 3]])


@pytest.mark.parametrize(
    ("value", "match"),
    [
        (-1.0, "`anchor_sigma_m` must be finite and >= 0"),
        (np.nan, "`anchor_sigma_m` must be finite and >= 0"),
        (np.ones(4), r"`anchor_sigma_m` with shape \(4,\) does not broadcast to \(6,\)"),
        (np.ones((6, 2)), r"or \(6, 3\) \(per axis: east, north, up\)"),
    ],
)
def test_bad_anchor_sigma_is_a_clear_error(value, match):
    rng = np.random.default_rng(4)
    anchors, ranges, _ = _free_3d(rng, n=1)
    with pytest.raises(ValueError, match=match):
        localize(anchors[0], ranges[0], anchor_sigma_m=value)
