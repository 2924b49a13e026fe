"""3-D way-points through :func:`uwbloc.localize`: free 3-D positions, the mirror ambiguity and
``side``, slant-domain fits with a known node height, bad input."""

from __future__ import annotations

import re

import numpy as np
import pytest
from hypothesis import given
from scipy.optimize import least_squares

from tests.strategies import well_posed_geometry_3d
from uwbloc import AMBIGUITY_CHI2, Status, localize
from uwbloc.localization._kernels3d import newton as newton3d

ATOL_M = 1e-6  # noise-free recovery (Newton stops at a 1e-8 relative step)
SIGMA_M = 0.1
AMBIGUOUS = int(Status.AMBIGUOUS)


def box_problems(n: int, seed: int, n_waypoints: int = 5):
    """The issue-9 3-D set: way-points uniform in a 100 x 100 x 30 m box, node inside, true
    ranges 10-60 m (redrawn until they are), sigma 0.1 m."""
    rng = np.random.default_rng(seed)
    box = np.array([100.0, 100.0, 30.0])
    nodes = rng.uniform(0, 1, (n, 3)) * box
    anchors = np.empty((n, n_waypoints, 3))
    todo = np.ones((n, n_waypoints), dtype=bool)
    while todo.any():
        trial = rng.uniform(0, 1, (n, n_waypoints, 3)) * box
        d = np.linalg.norm(trial - nodes[:, None], axis=-1)
        ok = todo & (d >= 10) & (d <= 60)
        anchors[ok] = trial[ok]
        todo &= ~ok
    true = np.linalg.norm(anchors - nodes[:, None], axis=-1)
    return anchors, true + SIGMA_M * rng.standard_normal(true.shape), nodes


def _flat_problem(seed: int, n: int = 6, altitude: float = 15.0, node_z: float = 0.0):
    rng = np.random.default_rng(seed)
    anchors = np.c_[rng.uniform(-30, 30, (n, 2)), np.full(n, altitude)]
    node = np.array([5.0, -4.0, node_z])
    ranges = np.linalg.norm(anchors - node, axis=1) + SIGMA_M * rng.standard_normal(n)
    return anchors, ranges, node


@pytest.mark.parametrize("method", ["newton", "srls", "lm"])
@given(geometry=well_posed_geometry_3d())
def test_noise_free_recovery_is_exact(method, geometry):
    anchors, node = geometry
    result = localize(anchors, np.linalg.norm(anchors - node, axis=1), method=method)
    assert result.success
    assert result.position_m.shape == (3,)
    np.testing.assert_allclose(result.position_m, node, atol=ATOL_M)


def test_batch_shapes_and_batch_equals_loop():
    anchors, ranges, _ = box_problems(24, seed=1)
    result = localize(anchors.reshape(4, 6, 5, 3), ranges.reshape(4, 6, 5))
    assert result.position_m.shape == (4, 6, 3)
    assert result.covariance_m2.shape == (4, 6, 3, 3)
    assert result.alternative_position_m.shape == (4, 6, 3)
    assert result.residuals_m.shape == (4, 6, 5)
    assert result.crlb_m.shape == result.ambiguity_chi2.shape == (4, 6)
    flat = localize(anchors, ranges)
    np.testing.assert_allclose(result.position_m.reshape(24, 3), flat.position_m)
    for k in range(0, 24, 5):
        one = localize(anchors[k], ranges[k])
        np.testing.assert_allclose(one.position_m, flat.position_m[k], atol=1e-12)
        assert int(one.status) == int(flat.status[k])


def test_default_reaches_the_ml_optimum_of_a_multistart_reference():
    # 400 problems of the 3-D set; the reference is the best of damped Newton from the truth,
    # the estimate and 12 random starts in the box (benchmarks/bench_3d.py runs 10^4).
    anchors, ranges, nodes = box_problems(400, seed=2)
    result = localize(anchors, ranges)
    rng = np.random.default_rng(0)
    best = result.cost.copy()
    starts = [nodes] + [rng.uniform(0, 1, (400, 3)) * [100, 100, 30] for _ in range(12)]
    for x0 in starts:
        refined = localize(anchors, ranges, x0_m=x0, tol_m=1e-10, max_iterations=200)
        best = np.minimum(best, refined.cost)
    np.testing.assert_array_less(result.cost, best * (1 + 1e-6) + 1e-12)


def test_residuals_cost_and_weights_follow_the_ml_cost_with_sigma():
    anchors, ranges, _ = box_problems(30, seed=3)
    sigma = np.random.default_rng(1).uniform(0.05, 0.3, size=ranges.shape)
    result = localize(anchors, ranges, sigma_m=sigma)
    distance = np.linalg.norm(result.position_m[:, None] - anchors, axis=-1)
    np.testing.assert_allclose(result.residuals_m, distance - ranges, atol=1e-12)
    np.testing.assert_allclose(result.cost, np.sum((result.residuals_m / sigma) ** 2, -1))
    for k in range(0, 30, 6):

        def residual(p, k=k):
            return (np.linalg.norm(p - anchors[k], axis=1) - ranges[k]) / sigma[k]

        fit = least_squares(residual, result.position_m[k], method="lm", xtol=1e-14)
        np.testing.assert_allclose(result.position_m[k], fit.x, atol=1e-6)


def test_covariance_matches_monte_carlo_on_a_spread_geometry():
    # CRLB: the ML estimate's covariance tends to J^-1; with ranges of 20-40 m and sigma
    # 0.1 m the bias is negligible and 4000 replicas pin each variance to ~5 %.
    rng = np.random.default_rng(5)
    node = np.array([10.0, 20.0, 3.0])
    anchors = node + np.array(
        [[25, 0, 10], [-20, 15, 12], [-5, -30, 8], [10, 20, 25], [-15, -10, 20.0]]
    )
    true = np.linalg.norm(anchors - node, axis=1)
    ranges = true + SIGMA_M * rng.standard_normal((4000, 5))
    result = localize(np.broadcast_to(anchors, (4000, 5, 3)), ranges)
    empirical = np.cov((result.position_m - node).T)
    reported = np.median(result.covariance_m2, axis=0)
    np.testing.assert_allclose(np.diag(empirical), np.diag(reported), rtol=0.1)
    assert np.sqrt(np.mean(np.sum((result.position_m - node) ** 2, -1))) == pytest.approx(
        float(np.median(result.crlb_m)), rel=0.06
    )


def test_coplanar_waypoints_are_ambiguous_and_default_to_the_node_below():
    anchors, ranges, node = _flat_problem(seed=4)
    result = localize(anchors, ranges)
    assert result.success
    assert int(result.status) & AMBIGUOUS
    assert result.ambiguity_chi2 < AMBIGUITY_CHI2
    np.testing.assert_allclose(result.position_m, node, atol=0.5)
    mirror = result.position_m * [1, 1, -1] + [0, 0, 30.0]
    np.testing.assert_allclose(result.alternative_position_m, mirror, atol=1e-6)
    above = localize(anchors, ranges, side="above")
    np.testing.assert_allclose(above.position_m, result.alternative_position_m, atol=1e-9)
    np.testing.assert_allclose(above.alternative_position_m, result.position_m, atol=1e-9)
    below = localize(anchors, ranges, side="below")
    np.testing.assert_allclose(below.position_m, result.position_m, atol=1e-9)


def test_a_node_above_the_flat_waypoints_is_found_with_side_above():
    anchors, ranges, node = _flat_problem(seed=5, node_z=28.0)
    np.testing.assert_allclose(localize(anchors, ranges, side="above").position_m, node, atol=0.5)
    assert localize(anchors, ranges).position_m[2] < 15.0  # the default assumes a node below


def test_three_waypoints_with_side_are_solved():
    anchors, _, node = _flat_problem(seed=6, n=3)
    exact = np.linalg.norm(anchors - node, axis=1)
    result = localize(anchors, exact, side="below")
    assert result.success and int(result.status) & AMBIGUOUS
    np.testing.assert_allclose(result.position_m, node, atol=ATOL_M)
    np.testing.assert_allclose(result.alternative_position_m, node * [1, 1, -1] + [0, 0, 30.0])
    srls = localize(anchors, exact, side="above", method="srls")
    np.testing.assert_allclose(srls.position_m, node * [1, 1, -1] + [0, 0, 30.0], atol=ATOL_M)


def test_an_informative_geometry_is_not_ambiguous():
    anchors, ranges, _ = box_problems(2000, seed=7)
    result = localize(anchors, ranges)
    ambiguous = (result.status & AMBIGUOUS) != 0
    assert ambiguous.mean() < 0.05
    # Where flagged, the alternative is a distinct minimum that fits almost as well.
    chi2 = result.ambiguity_chi2[ambiguous]
    assert np.all((chi2 >= 0) & (chi2 < AMBIGUITY_CHI2))
    alternative = result.alternative_position_m[ambiguous]
    gap = np.linalg.norm(alternative - result.position_m[ambiguous], axis=1)
    assert np.all(gap > 0.1)


def test_collinear_waypoints_do_not_determine_a_3d_position():
    anchors = np.c_[np.linspace(0, 40, 5), np.zeros(5), np.zeros(5)]
    ranges = np.linalg.norm(anchors - [10.0, 5.0, 3.0], axis=1)
    result = localize(anchors, ranges)
    assert not result.success
    assert int(result.status) & int(Status.DEGENERATE)
    assert np.isinf(result.crlb_m)


def test_invalid_problems_in_a_batch_are_flagged_and_the_rest_solved():
    anchors, ranges, nodes = box_problems(10, seed=8)
    ranges = ranges.copy()
    ranges[3, 1] = np.nan
    heights = nodes[:, 2].copy()
    result = localize(anchors, ranges)
    assert not result.success[3] and int(result.status[3]) & int(Status.INVALID_INPUT)
    assert np.all(np.isnan(result.position_m[3]))
    assert np.sum(result.success) == 9
    heights[5] = np.inf
    slant = localize(anchors, ranges, node_height_m=heights)
    assert np.flatnonzero(~slant.success).tolist() == [3, 5]


def test_fixed_iterations_and_iteration_limit_are_reported():
    anchors, ranges, _ = box_problems(20, seed=9)
    fixed = localize(anchors, ranges, tol_m=0.0, max_iterations=3)
    assert np.all((fixed.status & int(Status.FIXED_ITERATIONS)) != 0)
    start = np.broadcast_to([500.0, 500.0, 500.0], (20, 3))
    limited = localize(anchors, ranges, x0_m=start, max_iterations=1)
    assert np.any((limited.status & int(Status.MAX_ITERATIONS)) != 0)


# --- slant domain (known node height) -------------------------------------------------------


def _drone(seed: int, n: int = 4, spread_m: float = 30.0):
    rng = np.random.default_rng(seed)
    anchors = np.c_[rng.uniform(-spread_m, spread_m, (n, 2)), rng.uniform(10, 20, n)]
    node = np.array([2.0, -1.0, 0.0])
    true = np.linalg.norm(anchors - node, axis=1)
    return anchors, true, node


@pytest.mark.parametrize("method", ["newton", "srls", "lm"])
def test_slant_domain_recovers_the_node_exactly_from_noise_free_slant_ranges(method):
    anchors, true, node = _drone(seed=10)
    up = np.array([0, 0, 100.0])
    result = localize(anchors + up, true, node_height_m=100.0, method=method)
    assert result.success
    np.testing.assert_allclose(result.position_m, node + up, atol=ATOL_M)
    assert np.all(result.covariance_m2[2] == 0) and np.all(result.covariance_m2[:, 2] == 0)
    np.testing.assert_allclose(result.crlb_m, np.sqrt(np.trace(result.covariance_m2[:2, :2])))


def test_slant_domain_is_the_ml_fit_of_the_slant_ranges():
    anchors, true, _ = _drone(seed=11, n=6)
    rng = np.random.default_rng(3)
    ranges = true + SIGMA_M * rng.standard_normal(true.shape)
    result = localize(anchors, ranges, node_height_m=0.0)

    def residual(p):
        return np.sqrt(np.sum((p - anchors[:, :2]) ** 2, axis=1) + anchors[:, 2] ** 2) - ranges

    fit = least_squares(residual, result.position_m[:2], method="lm", xtol=1e-14)
    np.testing.assert_allclose(result.position_m[:2], fit.x, atol=1e-6)
    np.testing.assert_allclose(result.cost, np.sum(fit.fun**2), rtol=1e-8)


def test_slant_domain_needs_no_clipping_when_a_slant_range_is_shorter_than_the_altitude():
    # The drone right above the node: noise makes z < a, which the ground projection cannot
    # take (it raises or clips); the slant fit uses the range as it is.
    anchors = np.array([[0.2, 0.1, 15.0], [20.0, 0, 12.0], [0, 25.0, 18.0], [-18.0, -12.0, 14.0]])
    ranges = np.linalg.norm(anchors, axis=1) + np.array([-0.15, 0.05, -0.02, 0.08])
    assert ranges[0] < anchors[0, 2]
    result = localize(anchors, ranges, node_height_m=0.0)
    assert result.success
    np.testing.assert_allclose(result.position_m[:2], 0.0, atol=0.6)


def test_slant_domain_reports_the_mirror_across_collinear_ground_tracks():
    anchors = np.c_[np.linspace(-20, 20, 5), np.zeros(5), np.full(5, 15.0)]
    node = np.array([3.0, 8.0, 0.0])
    result = localize(anchors, np.linalg.norm(anchors - node, axis=1), node_height_m=0.0)
    assert int(result.status) & int(Status.COLLINEAR) and int(result.status) & AMBIGUOUS
    found = {round(float(p[1]), 6) for p in (result.position_m, result.alternative_position_m)}
    assert found == {8.0, -8.0}


# --- bad input -------------------------------------------------------------------------------

A3 = [[0, 0, 10], [30, 0, 12], [0, 30, 14], [20, 20, 11.0]]
R4 = [20.0, 25.0, 24.0, 22.0]
BAD_INPUT = [
    (dict(anchors_m=A3, ranges_m=R4[:3]), "`ranges_m` must have shape"),
    (dict(anchors_m=np.zeros((4, 4)), ranges_m=R4), "`anchors_m` must have shape (..., N, 2) or"),
    (dict(anchors_m=[A3, A3], ranges_m=[R4] * 3), "`ranges_m` must have shape (2, 4)"),
    (dict(anchors_m=A3[:3], ranges_m=R4[:3]), "`side` is required"),
    (dict(anchors_m=[[0, 0], [1, 0], [0, 1]], ranges_m=[1, 1, 1], node_height_m=0), "3-D way"),
    (dict(anchors_m=[[0, 0], [1, 0], [0, 1]], ranges_m=[1, 1, 1], side="below"), "`side`"),
    (dict(anchors_m=A3, ranges_m=R4, side="under"), "`side` must be one of"),
    (dict(anchors_m=A3, ranges_m=R4, side="below", node_height_m=0), "`side` does not apply"),
    (dict(anchors_m=A3, ranges_m=R4, method="paper"), "`method` 'paper' is 2-D only"),
    (dict(anchors_m=A3, ranges_m=R4, method="lm", side="below"), "`side` needs method"),
    (dict(anchors_m=A3, ranges_m=R4, x0_m=[1.0, 2.0]), "`x0_m` must have shape"),
    (dict(anchors_m=A3, ranges_m=R4, node_height_m=[0, 1]), "`node_height_m` with shape"),
    (dict(anchors_m=A3, ranges_m=R4, node_height_m=np.nan), "`node_height_m` must be finite"),
    (dict(anchors_m=A3, ranges_m=[20, -1, 24, 22]), "`ranges_m` must be >= 0"),
    (dict(anchors_m=A3, ranges_m=R4, anchor_sigma_m=-0.5), "`anchor_sigma_m`"),
    (dict(anchors_m=A3, ranges_m=R4, sigma_m=[1, 2]), "`sigma_m` with shape"),
]


@pytest.mark.parametrize(("kwargs", "message"), BAD_INPUT)
def test_bad_input_raises_value_error_naming_the_argument(kwargs, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        localize(**kwargs)


def test_inverse_of_the_3x3_fisher_matrix():
    rng = np.random.default_rng(12)
    m = rng.standard_normal((50, 3, 4))
    s = m @ m.transpose(0, 2, 1)
    upper = [s[:, i, j] for i in range(3) for j in range(i, 3)]
    np.testing.assert_allclose(newton3d.inverse_sym(upper, 3, 1e-12), np.linalg.inv(s), rtol=1e-9)
    singular = [np.array([1.0]), np.array([0.0]), np.array([0.0])]
    assert np.all(np.isinf(newton3d.inverse_sym(singular, 2, 1e-12)))


# Issue 12 for the 3-D path and SR-LS: every problem is solved in a scaled frame, so lengths
# from 1e-100 m to 1e100 m give the scaled answer, with no overflow and never a NaN success.
_A3 = np.array([[0, 0, 15], [20, 0, 14], [10, 18, 16], [5, 30, 15.5], [25, 25, 14.5]], float)
_NODE3 = np.array([12.0, 11.0, 0.0])
_S3 = np.linalg.norm(_A3 - _NODE3, axis=1) + np.array([0.03, -0.05, 0.02, 0.04, -0.01])
SCALE_RTOL = 1e-6  # of the problem's size: the iterative stops are relative to it


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize("exponent", [-100, -50, -10, -3, 3, 10, 50, 100])
@pytest.mark.parametrize(
    "options",
    [
        {"method": "newton"},
        {"method": "srls"},
        {"method": "lm"},
        {"method": "newton", "node_height_m": 0.0},
        {"method": "srls", "node_height_m": 0.0},
    ],
    ids=lambda o: "-".join(str(v) for v in o.values()),
)
def test_3d_answers_scale_with_the_problem(exponent, options):
    s = 10.0**exponent
    base = localize(_A3, _S3, **options)
    scaled = localize(_A3 * s, _S3 * s, **options)
    assert bool(scaled.success) and bool(base.success)
    size = float(np.max(_S3))
    np.testing.assert_allclose(scaled.position_m / s, base.position_m, atol=SCALE_RTOL * size)


@pytest.mark.filterwarnings("error")
@pytest.mark.parametrize("exponent", [-100, -50, 50, 100])
def test_2d_srls_answer_scales_with_the_problem(exponent):
    anchors, ranges = _A3[:, :2], np.hypot(*(_A3[:, :2] - _NODE3[:2]).T) + 0.02
    s = 10.0**exponent
    base = localize(anchors, ranges, method="srls")
    scaled = localize(anchors * s, ranges * s, method="srls")
    assert bool(scaled.success)
    np.testing.assert_allclose(scaled.position_m / s, base.position_m, atol=1e-9 * ranges.max())


def test_3d_lm_batch_survives_a_tiny_problem():
    """One 1e-100 m problem beside a normal one: both solved (lm used to raise for the batch)."""
    result = localize(np.stack([_A3, _A3 * 1e-100]), np.stack([_S3, _S3 * 1e-100]), method="lm")
    assert np.all(result.success)
    np.testing.assert_allclose(result.position_m[1] * 1e100, result.position_m[0], atol=1e-6)
