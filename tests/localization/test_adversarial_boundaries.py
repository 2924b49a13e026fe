"""Failures of the second adversarial pass (issue 12), at the localisation boundary.

Each case was accepted or crashed before; now it gives a clear error or the right result.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import uwbloc
from uwbloc import Status, Waypoints, localize
from uwbloc.localization.synthetic import random_problems

ATOL_M = 1e-6


@pytest.fixture(scope="module")
def batch():
    return random_problems(6, n_waypoints=5, rng=21)


# A sigma without batch axes of its own is one value for every problem: a bad one used to flag
# the whole batch INVALID_INPUT (success 0/B) instead of naming the argument.
SHARED_SIGMA = [
    ("sigma_m", 0.0, "`sigma_m` must be > 0"),
    ("sigma_m", -0.1, "`sigma_m` must be > 0"),
    ("sigma_m", np.nan, "`sigma_m` must be finite"),
    ("sigma_m", np.inf, "`sigma_m` must be finite"),
    ("sigma_m", [0.1, 0.1, 0.0, 0.1, 0.1], "`sigma_m` must be > 0"),
    ("anchor_sigma_m", -0.3, "`anchor_sigma_m` must be >= 0"),
    ("anchor_sigma_m", np.nan, "`anchor_sigma_m` must be finite"),
    ("anchor_sigma_m", [0.3, -0.1], "`anchor_sigma_m` must be >= 0"),
]


@pytest.mark.parametrize("method", ["newton", "paper", "lm", "srls"])
@pytest.mark.parametrize(("name", "value", "message"), SHARED_SIGMA)
def test_a_bad_shared_sigma_is_an_argument_error(batch, method, name, value, message):
    with pytest.raises(ValueError, match=message):
        localize(batch.anchors_m, batch.ranges_m, method=method, **{name: value})


@pytest.mark.parametrize("shape", [(6, 5), (6, 1)])
def test_a_bad_per_problem_sigma_still_flags_only_its_problem(batch, shape):
    sigma = np.full(shape, 0.1)
    sigma[2, 0] = -0.1
    res = localize(batch.anchors_m, batch.ranges_m, sigma_m=sigma)
    assert res.status[2] == Status.INVALID_INPUT
    assert np.all(np.delete(res.success, 2))


def _problems_3d(n=4, rng=5):
    gen = np.random.default_rng(rng)
    anchors = np.concatenate([gen.uniform(-20, 20, (n, 6, 2)), gen.uniform(10, 30, (n, 6, 1))], -1)
    nodes = np.c_[gen.uniform(-10, 10, (n, 2)), np.zeros(n)]
    return anchors, np.linalg.norm(anchors - nodes[:, None], axis=-1), nodes


@pytest.mark.parametrize("method", ["newton", "srls", "lm"])
@pytest.mark.parametrize("node_height_m", [None, 0.0])
@pytest.mark.parametrize("batch_shape", [(0,), (2, 0)])
def test_an_empty_3d_batch_gives_an_empty_result(method, node_height_m, batch_shape):
    """Was ``ValueError: not enough values to unpack (expected 8, got 0)``."""
    res = localize(
        np.zeros((*batch_shape, 4, 3)),
        np.zeros((*batch_shape, 4)),
        method=method,
        node_height_m=node_height_m,
    )
    assert res.position_m.shape == (*batch_shape, 3)
    assert res.covariance_m2.shape == (*batch_shape, 3, 3)
    assert res.success.shape == batch_shape


def test_bad_shared_values_of_a_3d_batch_are_argument_errors():
    anchors, ranges, _ = _problems_3d()
    with pytest.raises(ValueError, match="`sigma_m` must be > 0"):
        localize(anchors, ranges, sigma_m=-1.0)
    with pytest.raises(ValueError, match="`node_height_m` must be finite"):
        localize(anchors, ranges, node_height_m=np.nan)
    # Per problem, a NaN height flags its problem only.
    res = localize(anchors, ranges, node_height_m=[np.nan, 0.0, 0.0, 0.0])
    assert res.status[0] & Status.INVALID_INPUT and np.all(res.success[1:])


@pytest.mark.parametrize(
    ("anchors", "message"),
    [
        (np.zeros((5, 2), dtype="datetime64[s]"), "dates or durations"),
        (np.zeros((5, 2), dtype="timedelta64[ms]"), "dates or durations"),
        (np.zeros(5, dtype=[("x", float), ("y", float)]), "a structured array"),
    ],
)
def test_dates_and_records_are_not_coerced_to_numbers(anchors, message):
    """datetime64/timedelta64 were cast to raw tick counts and solved without a word."""
    with pytest.raises(TypeError, match=f"`anchors_m` must be numeric.*{message}"):
        localize(anchors, np.full(5, 5.0))


def test_no_method_or_option_modifies_its_inputs(batch):
    a, r = batch.anchors_m.copy(), batch.ranges_m.copy()
    for method in uwbloc.METHODS:
        localize(a, r, method=method)
        localize(a[0], r[0], method=method)
        localize(a, r, method=method, sigma_m=0.1)
    localize(a, r, outliers="reject")
    localize(a, r, estimate_bias=True)
    localize(a, r, loss="huber", anchor_sigma_m=np.full((6, 5, 2), 0.3))
    np.testing.assert_array_equal(a, batch.anchors_m)
    np.testing.assert_array_equal(r, batch.ranges_m)


# --- Waypoints -----------------------------------------------------------------------------
POS = np.array([[0.0, 0.0], [30.0, 0.0], [0.0, 30.0], [30.0, 30.0]])
NODE = np.array([12.0, 17.0])
GROUND = np.linalg.norm(POS - NODE, axis=1)
SLANT = np.hypot(GROUND, 15.0)
LAT = np.array([47.0, 47.0, 47.00027, 47.00027])
LON = np.array([8.0, 8.0004, 8.0, 8.0004])


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (dict(longitude_deg=np.r_[400.0, LON[1:]]), r"`longitude_deg` must lie in \[-180, 180\]"),
        (dict(longitude_deg=np.r_[-200.0, LON[1:]]), r"`longitude_deg` must lie in \[-180, 180\]"),
        (dict(origin=(100.0, 8.0, 0.0)), r"`origin` latitude must lie in \[-90, 90\]"),
        (dict(origin=(47.0, 500.0, 0.0)), r"`origin` longitude must lie in \[-180, 180\]"),
        (dict(origin=(np.nan, 8.0, 0.0)), "`origin` must be finite"),
        (dict(origin=(47.0, 8.0, np.inf)), "`origin` must be finite"),
        (dict(origin=(47.0, 8.0)), r"`origin` must be \(lat_deg, lon_deg, height_m\)"),
        (dict(origin=5), r"`origin` must be \(lat_deg, lon_deg, height_m\)"),
        (dict(origin=("a", "b", "c")), "`origin` must be numeric"),
    ],
)
def test_geodetic_waypoints_reject_impossible_degrees(kwargs, message):
    """Longitude 400 and an origin at latitude 100 gave positions thousands of km off."""
    args = dict(latitude_deg=LAT, longitude_deg=LON, altitude_m=15.0, slant_ranges_m=SLANT)
    with pytest.raises((ValueError, TypeError), match=message):
        Waypoints.from_geodetic(**(args | kwargs))


def test_ground_projection_refuses_3d_positions():
    """(N, 3) positions were kept with ground ranges: localize() then read them as slant."""
    with pytest.raises(ValueError, match=r"`positions_m` must have shape \(\.\.\., N, 2\)"):
        Waypoints.from_slant_ranges(np.c_[POS, np.full(4, 15.0)], SLANT, 15.0)
    wp = Waypoints.from_slant_ranges(POS, SLANT, 15.0)
    np.testing.assert_allclose(wp.localize().position_m, NODE, atol=ATOL_M)


@pytest.mark.parametrize("name", ["sigma_m", "clipped"])
def test_waypoint_fields_of_the_wrong_shape_are_named(name):
    with pytest.raises(ValueError, match=f"`{name}` with shape \\(3,\\) does not broadcast"):
        Waypoints(POS, GROUND, **{name: np.ones(3, dtype=bool if name == "clipped" else float)})


# --- calibrate_range_bias ------------------------------------------------------------------
@pytest.mark.parametrize("scale", [1e-200, 1.0, 1e200])
@pytest.mark.parametrize("model", ["offset", "affine"])
@pytest.mark.parametrize("weighted", [False, True])
def test_calibration_is_scale_invariant_and_quiet(scale, model, weighted):
    """At 1e200 m the residual variance overflowed (RuntimeWarning, inf std)."""
    true = np.array([10.0, 20.0, 30.0, 40.0])
    measured = true + 0.3 + np.array([0.01, -0.02, 0.0, 0.01])
    sigma = np.array([0.05, 0.05, 0.1, 0.05]) if weighted else None
    plain = uwbloc.calibrate_range_bias(measured, true, sigma_m=sigma, model=model)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        scaled = uwbloc.calibrate_range_bias(
            measured * scale,
            true * scale,
            sigma_m=None if sigma is None else sigma * scale,
            model=model,
        )
    for name in ("bias_m", "bias_std_m", "residual_std_m"):
        assert getattr(scaled, name) / scale == pytest.approx(getattr(plain, name), rel=1e-9)
    assert scaled.scale_error == pytest.approx(plain.scale_error, rel=1e-6, abs=1e-12)
    assert scaled.scale_error_std == pytest.approx(plain.scale_error_std, rel=1e-9)


def test_calibration_weighted_std_is_the_textbook_one():
    """Offset model, known sigma: std = 1 / sqrt(sum 1/sigma^2)."""
    sigma = np.array([0.05, 0.05, 0.1, 0.05])
    cal = uwbloc.calibrate_range_bias([10.3, 20.3, 30.3, 40.3], [10, 20, 30, 40], sigma_m=sigma)
    assert cal.bias_std_m == pytest.approx(1.0 / np.sqrt(np.sum(sigma**-2.0)), rel=1e-12)


def test_calibration_sigma_of_the_wrong_shape_is_named():
    with pytest.raises(ValueError, match=r"`sigma_m` with shape \(3,\) does not broadcast"):
        uwbloc.calibrate_range_bias([1.0, 1.1], [1.0, 1.0], sigma_m=[1.0, 1.0, 1.0])


# --- extreme scales of SR-LS and 3-D (fixed in the kernels, bd19dae; kept as regressions) ----
@pytest.mark.parametrize("scale", [1e-100, 1e100])
def test_srls_without_sigma_at_extreme_scales(batch, scale):
    """Was NaN with success=True: the SR-LS weights used the absolute default 0.1 m sigma."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = localize(batch.anchors_m * scale, batch.ranges_m * scale, method="srls")
    plain = localize(batch.anchors_m, batch.ranges_m, method="srls")
    assert np.all(res.success)
    np.testing.assert_allclose(res.position_m / scale, plain.position_m, atol=1e-6)


@pytest.mark.parametrize("method", ["newton", "srls", "lm"])
@pytest.mark.parametrize("scale", [1e-100, 1e100])
def test_3d_at_extreme_scales_gives_the_scaled_answer(method, scale):
    """Was NaN with success=True (newton, srls) and scipy's "Initial guess is outside of
    provided bounds" (lm)."""
    anchors, ranges, nodes = _problems_3d()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = localize(anchors * scale, ranges * scale, method=method)
    assert np.all(res.success)
    np.testing.assert_allclose(res.position_m / scale, nodes, atol=1e-6)


@pytest.mark.parametrize("sigma", [1e100, 1e200])
def test_srls_with_a_huge_common_sigma_has_equal_weights(batch, sigma):
    """Was an overflow in the SR-LS weights (var = u^2 (4 r^2 + 2 (ref u)^2) past 1e308)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = localize(batch.anchors_m, batch.ranges_m, method="srls", sigma_m=sigma)
    # sigma >> r: var(r^2) = 4 r^2 sigma^2 + 2 sigma^4 ~ 2 sigma^4, the same for every range
    plain = localize(batch.anchors_m, batch.ranges_m, method="srls", sigma_m=1e10)
    assert np.all(np.isfinite(res.position_m[res.success]))
    np.testing.assert_allclose(res.position_m, plain.position_m, atol=1e-6)


@pytest.mark.parametrize("sigma", [1e-100, 1e-300])
def test_srls_with_a_tiny_common_sigma_has_the_usual_weights(batch, sigma):
    """Was 6-16 m off with success=True (weights ~1e150 overflowed SR-LS's squared sums;
    found by benchmarks/adversarial_pass.py). A common sigma cancels from the weights' ratios."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = localize(batch.anchors_m, batch.ranges_m, method="srls", sigma_m=sigma)
    plain = localize(batch.anchors_m, batch.ranges_m, method="srls", sigma_m=0.1)
    assert np.all(res.success)
    np.testing.assert_allclose(res.position_m, plain.position_m, atol=1e-6)


@pytest.mark.parametrize("method", ["newton", "srls", "lm"])
@pytest.mark.parametrize("batched", [False, True])
def test_coordinates_near_the_float_maximum_give_the_scaled_answer(method, batched):
    """Was NaN with success=True (the centroid's sum overflowed) and, at 1.5e306, a batch
    flagged INVALID_INPUT for finite input (the NaN check's sum overflowed)."""
    anchors = np.array([[65.28, -36.07], [58.97, -42.75], [45.74, -89.75], [63.78, -68.26]])
    ranges = np.array([38.95, 31.72, 47.28, 42.56])
    plain = localize(anchors, ranges, method=method).position_m
    if batched:
        anchors, ranges = np.stack([anchors] * 3), np.stack([ranges] * 3)
    for scale in (1e306, 1.5e306):
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            res = localize(anchors * scale, ranges * scale, method=method)
        assert np.all(res.success)
        np.testing.assert_allclose(
            res.position_m / scale, np.broadcast_to(plain, res.position_m.shape), atol=1e-9
        )


def test_3d_coordinates_near_the_float_maximum_give_the_scaled_answer():
    anchors, ranges, nodes = _problems_3d()
    peak = max(np.abs(anchors).max(), ranges.max())
    scale = 1.5e308 / peak / 4.0
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = localize(anchors * scale, ranges * scale)
    assert np.all(res.success)
    np.testing.assert_allclose(res.position_m / scale, nodes, atol=1e-6)
