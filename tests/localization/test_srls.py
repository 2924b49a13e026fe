"""SR-LS (Beck, Stoica & Li 2008): the kernel reaches the global minimum of its own cost, its
hard case, its eigen-solver, and ``method="srls"`` through :func:`uwbloc.localize`."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from scipy.optimize import minimize

from tests.strategies import well_posed_geometry, well_posed_geometry_3d
from uwbloc import Status, localize
from uwbloc.localization._kernels3d import srls
from uwbloc.localization.synthetic import error_set

ATOL_M = 1e-7  # noise-free recovery: the multiplier is found to 1e-10 relative
COST_RTOL = 1e-8  # SR-LS cost of the kernel vs the best of a multi-start BFGS


def _layout(anchors: np.ndarray) -> list[np.ndarray]:
    """(N, d) anchors of one problem as the kernel's list of (N, 1) columns."""
    return [anchors[:, j][:, None].copy() for j in range(anchors.shape[1])]


def _srls_cost(p, anchors, squared, w):
    """SR-LS cost and its gradient (for BFGS)."""
    offset = p - anchors
    e = np.sum(offset**2, axis=1) - squared
    return np.sum(w * e * e), 4.0 * np.sum((w * e)[:, None] * offset, axis=0)


def _sorted_eig(mu, q):
    order = np.argsort(mu, axis=0)
    cols = np.arange(mu.shape[1])
    return mu[order, cols], q[order, :, cols].transpose(0, 2, 1)


def test_jacobi_eigenpairs_match_numpy_eigh_including_flat_and_singular_matrices():
    rng = np.random.default_rng(0)
    m = rng.uniform(-50, 50, size=(600, 3, 5))
    m[200:400, 2] *= 1e-5  # nearly flat point clouds (near-coplanar way-points)
    m[400:, 2] = 0.0  # exactly flat: a zero eigenvalue
    s = m @ m.transpose(0, 2, 1)
    mu, q = _sorted_eig(*srls.eig_sym3({(i, j): s[:, i, j] for i in range(3) for j in range(i, 3)}))
    reference = np.linalg.eigvalsh(s)
    scale = reference[:, -1:]
    np.testing.assert_allclose(mu.T / scale, reference / scale, atol=1e-14)
    rebuilt = np.einsum("kb,kib,kjb->bij", mu, q, q)
    np.testing.assert_allclose(rebuilt / scale[:, :, None], s / scale[:, :, None], atol=1e-14)
    gram = np.einsum("kib,lib->bkl", q, q)
    np.testing.assert_allclose(gram, np.broadcast_to(np.eye(3), gram.shape), atol=1e-13)


@pytest.mark.parametrize("dim", [2, 3])
def test_srls_is_the_global_minimum_of_its_own_cost(dim):
    # Random problems, some nearly degenerate (anchors close to a line/plane), equal and
    # unequal weights; the reference is the best of 12 BFGS runs on the SR-LS cost.
    rng = np.random.default_rng(dim)
    for trial in range(40):
        n = int(rng.integers(dim + 1, 8))
        anchors = rng.uniform(-50, 50, size=(n, dim))
        if trial % 4 == 0:
            anchors[:, -1] = rng.normal(0, 0.01, n)
        node = rng.uniform(-30, 30, dim)
        r = np.linalg.norm(anchors - node, axis=1) + rng.normal(0, 0.3, n)
        w = rng.uniform(0.2, 2.0, n) if trial % 2 else np.ones(n)
        sol = srls.squared_range_ls(_layout(anchors), (r**2)[:, None], w[:, None])
        x = sol.position[:, 0]
        starts = [node, x, *rng.uniform(-80, 80, size=(8, dim))]
        best = min(
            (
                minimize(
                    _srls_cost, s0, args=(anchors, r**2, w), jac=True, method="BFGS", tol=1e-12
                )
                for s0 in starts
            ),
            key=lambda fit: fit.fun,
        )
        kernel = _srls_cost(x, anchors, r**2, w)[0]
        assert kernel <= best.fun * (1 + COST_RTOL) + 1e-9, (trial, kernel, best.fun)


def test_multiplier_satisfies_the_constraint():
    # y = (p, alpha) with alpha = |p - centre|^2 at the root: phi(lambda) = 0 (Beck et al.).
    rng = np.random.default_rng(4)
    anchors = rng.uniform(-40, 40, size=(6, 3))
    r = np.linalg.norm(anchors - [3.0, -2.0, 5.0], axis=1) + rng.normal(0, 0.2, 6)
    sol = srls.squared_range_ls(_layout(anchors), (r**2)[:, None], None)
    offset = sol.position[:, 0] - sol.centre[:, 0]
    local = anchors - sol.centre[:, 0]
    b = r**2 - np.sum(local**2, axis=1)
    alpha = (np.sum(b) + sol.multiplier[0] / 2) / len(r)
    np.testing.assert_allclose(offset @ offset, alpha, rtol=1e-9)


@pytest.mark.parametrize("strategy", [well_posed_geometry(), well_posed_geometry_3d()])
def test_noise_free_ranges_are_recovered_exactly(strategy):
    @given(geometry=strategy)
    def check(geometry):
        anchors, node = geometry
        r = np.linalg.norm(anchors - node, axis=1)
        sol = srls.squared_range_ls(_layout(anchors), (r**2)[:, None], 1.0 / (1.0 + r[:, None]))
        np.testing.assert_allclose(sol.position[:, 0], node, atol=ATOL_M)

    check()


def test_coplanar_anchors_give_the_hard_case_with_both_mirror_images():
    rng = np.random.default_rng(7)
    anchors = np.c_[rng.uniform(-30, 30, (5, 2)), np.full(5, 12.0)]
    node = np.array([4.0, -3.0, 0.0])
    r = np.linalg.norm(anchors - node, axis=1)
    sol = srls.squared_range_ls(_layout(anchors), (r**2)[:, None], None)
    assert bool(sol.hard[0])
    found = {round(float(sol.position[2, 0]), 6), round(float(sol.alternative[2, 0]), 6)}
    assert found == {0.0, 24.0}
    np.testing.assert_allclose(sol.position[:2, 0], node[:2], atol=ATOL_M)
    np.testing.assert_allclose(np.abs(sol.normal[:, 0]), [0, 0, 1], atol=1e-12)


def test_weights_act_as_repeated_anchors():
    # Weight 3 on an anchor is the same cost as that anchor listed three times.
    rng = np.random.default_rng(11)
    anchors = rng.uniform(-40, 40, size=(4, 3))
    r = np.linalg.norm(anchors - [1.0, 2.0, 3.0], axis=1) + rng.normal(0, 0.5, 4)
    weighted = srls.squared_range_ls(_layout(anchors), (r**2)[:, None], np.c_[[3.0, 1, 1, 1]])
    repeated = np.concatenate([anchors[:1], anchors[:1], anchors])
    rr = np.concatenate([r[:1], r[:1], r])
    plain = srls.squared_range_ls(_layout(repeated), (rr**2)[:, None], None)
    np.testing.assert_allclose(weighted.position, plain.position, atol=1e-9)


def test_method_srls_matches_the_kernel_and_its_cost_minimum_in_2d():
    problems = error_set("COL5", 200, rng=3)
    res = localize(problems.anchors_m, problems.ranges_m, method="srls")
    assert res.position_m.shape == (200, 2)
    assert np.all(res.success)
    sigma = 0.1
    w = srls.srls_weights(problems.ranges_m.T, sigma).T  # the kernel's layout is (N, B)
    for k in range(0, 200, 20):
        a, r = problems.anchors_m[k], problems.ranges_m[k]
        starts = [res.position_m[k], problems.nodes_m[k], a.mean(axis=0)]
        best = min(
            (
                minimize(_srls_cost, s, args=(a, r**2, w[k]), jac=True, method="BFGS", tol=1e-14)
                for s in starts
            ),
            key=lambda fit: fit.fun,
        )
        cost = _srls_cost(res.position_m[k], a, r**2, w[k])[0]
        assert cost <= best.fun * (1 + COST_RTOL) + 1e-12


def test_method_srls_reports_both_minimisers_of_collinear_waypoints_in_2d():
    # The hard case in 2-D: the node and its mirror image across the line, both exact.
    anchors = np.c_[np.linspace(0, 40, 5), np.zeros(5)]
    ranges = np.linalg.norm(anchors - [10.0, 6.0], axis=1)
    result = localize(anchors, ranges, method="srls")
    assert result.success and int(result.status) & int(Status.AMBIGUOUS)
    found = {round(float(p[1]), 9) for p in (result.position_m, result.alternative_position_m)}
    assert found == {6.0, -6.0}
    assert result.ambiguity_chi2 == pytest.approx(0.0, abs=1e-9)
