"""``localize``: the one public entry point to the multilateration solvers.

Methods
-------
``"newton"`` (default)
    Two-circle initialiser (Sec. 3.2) on the three circle pairs of the widest way-point triangle
    (so no way-point's order matters), the damped Newton optimiser from the best candidate,
    then from further starts where another minimum may lie (a promising candidate; the mirror
    image across the way-points' line when they are nearly collinear); saddles are left along
    their negative curvature. The lowest minimum wins; a second one that fits almost as well is
    reported (``AMBIGUOUS``, ``alternative_position_m``). The paper's single-candidate start
    lands in the wrong basin in a few problems per thousand; this search reaches the
    maximum-likelihood optimum in every one of our checks (``benchmarks/bench_accuracy.py``,
    :mod:`uwbloc.localization._kernels.multistart`). Also takes ``loss``, ``outliers`` and
    ``estimate_bias`` (robust estimation, range bias).
``"paper"``
    The paper's pipeline, Algorithm 1 as it reproduces the paper: the candidate with the lower
    Eq. 2 cost, then the plain Newton step for a fixed 20 iterations (``tol_m = 0`` by default:
    the paper's constant run time).
``"rbmml"``
    RB-MML closed form (Eq. 1, ref. [30]).
``"two-circle"``
    The initialiser alone: the lower-cost intersection candidate, no optimisation.
``"lm"``
    :func:`scipy.optimize.least_squares` (``method="lm"``, analytic Jacobian) per problem, started
    at the order-independent linear least-squares point or ``x0_m``; a reference, looped in
    Python, not for hot paths.
``"srls"``
    Squared-range least squares (Beck, Stoica & Li 2008): the *global* minimiser of
    ``sum w (|p - a|^2 - r^2)^2`` by a 1-D search on one Lagrange multiplier, with weights
    ``1 / (4 r^2 sigma^2 + 2 sigma^4)`` approximating ML (:mod:`uwbloc.localization._kernels3d.
    srls`). Not the ML estimate, but it has no wrong basin to fall into.

3-D way-points ``(..., N, 3)`` (free 3-D position, or the slant domain with ``node_height_m``)
take "newton", "srls" and "lm": see :mod:`uwbloc.localization.multilateration3d`.

Every method works in a scaled frame (each problem centred on its way-points and divided by its
size), so results are invariant to translation and to the unit of length.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from numpy.typing import ArrayLike

from uwbloc._validation import (
    FloatArray,
    as_float_array,
    check_choice,
    check_finite,
    check_int,
    check_positive_scalar,
)
from uwbloc.localization._kernels import pipeline as _pipeline
from uwbloc.localization._kernels import scalar_solve as _scalar
from uwbloc.localization._kernels.losses import DEFAULT_F_SCALE_SIGMAS, LOSSES
from uwbloc.localization._kernels.newton import DEFAULT_TOL_RTOL
from uwbloc.localization._kernels.outliers import OUTLIER_ALPHA
from uwbloc.localization._problem import Batch, InvalidPolicy, Options, prepare
from uwbloc.localization.multilateration3d import localize_3d
from uwbloc.localization.result import LocalizationResult
from uwbloc.localization.uncertainty import DEFAULT_RANGE_SIGMA_M

__all__ = [
    "DEFAULT_F_SCALE_SIGMAS",
    "DEFAULT_MAX_ITERATIONS",
    "DEFAULT_TOL_RTOL",
    "LOSSES",
    "MAX_ITERATIONS_LIMIT",
    "METHODS",
    "OUTLIER_ALPHA",
    "ROBUST_MAX_ITERATIONS",
    "ROBUST_UWB",
    "localize",
]

METHODS = ("newton", "paper", "rbmml", "two-circle", "lm", "srls")
#: Iteration bound of Algorithm 1.
DEFAULT_MAX_ITERATIONS = 20
#: Default iteration bound with a robust loss (see ``localize``).
ROBUST_MAX_ITERATIONS = 50
#: Largest accepted ``max_iterations`` (Newton needs < 20; this only bounds run time).
MAX_ITERATIONS_LIMIT = 100_000
#: The recommended robust setting for UWB ranges with non-line-of-sight errors:
#: ``localize(anchors, ranges, **uwbloc.ROBUST_UWB)`` (see ``docs/paper-readings.md``).
ROBUST_UWB: dict[str, str] = {"outliers": "reject"}
#: With numba installed, "newton" and "paper" batches run the compiled single-problem kernel
#: (same algorithm, same numbers); set False to force the numpy kernels.
USE_COMPILED_BATCH = True


def localize(
    anchors_m: ArrayLike,
    ranges_m: ArrayLike,
    *,
    method: str = "newton",
    sigma_m: ArrayLike | None = None,
    anchor_sigma_m: ArrayLike | None = None,
    loss: str = "linear",
    f_scale_m: float | None = None,
    outliers: str = "keep",
    estimate_bias: bool = False,
    x0_m: ArrayLike | None = None,
    max_iterations: int | None = None,
    tol_m: float | None = None,
    invalid: InvalidPolicy = "auto",
    side: str | None = None,
    node_height_m: ArrayLike | None = None,
) -> LocalizationResult:
    """Estimate node positions from way-points, vectorised over leading axes.

    Parameters
    ----------
    anchors_m : array_like, shape (..., N, 2) or (..., N, 3)
        Drone positions (way-points), N >= 3: ground positions (x, y), or 3-D positions
        (x, y, z) with slant ranges (see :mod:`uwbloc.localization.multilateration3d`).
    ranges_m : array_like, shape (..., N)
        Ground ranges way-point -> node (see :func:`uwbloc.ground_range_from_slant`), or slant
        ranges for 3-D way-points.
    method : {"newton", "paper", "rbmml", "two-circle", "lm", "srls"}
        See the module docstring; 3-D way-points take "newton", "srls" or "lm".
    sigma_m : array_like, broadcastable to (..., N), optional
        Range standard deviations. When given, the cost weights each range by ``1/sigma**2``
        (the ML cost for unequal noise) and the covariance uses them. When omitted, the ranges
        are weighted equally (Eq. 2) and the covariance assumes
        ``DEFAULT_RANGE_SIGMA_M = 0.1`` m, the DWM1000 precision used by the paper.
    anchor_sigma_m : array_like, optional
        Standard deviation of the way-point positions themselves (GPS error), per axis: a
        scalar or ``(..., N)`` (the same on every axis), or ``(..., N, 2)`` (east, north);
        with 3-D way-points ``(..., N, 3)`` (east, north, up: GPS and barometer).
        Errors-in-variables: to first order a way-point error ``delta_i`` moves range i by
        ``u_i . delta_i`` (``u_i`` the unit vector way-point -> node), so each range gets the
        effective variance ``sigma_i**2 + u_i^T Sigma_i u_i``; the fit's weights and
        ``covariance_m2``/``crlb_m`` use it. Per-axis values make it depend on the estimate:
        the fit uses the isotropic mean first and re-weights once at the estimate. The cost is
        then reported as ``sum (residual / sigma_eff)**2``. A GPS horizontal RMSE of ``rho``
        is ``rho / sqrt(2)`` per axis.
    loss : {"linear", "huber", "soft_l1", "cauchy"}
        Robust loss, with scipy's names and definitions (:func:`scipy.optimize.least_squares`):
        ``sum w c**2 rho((residual / c)**2)``. ``"linear"`` is Eq. 2; the others bound the
        pull of a range whose residual exceeds the soft threshold ``c``. Needs
        ``method="newton"``.
    f_scale_m : float, optional
        The soft threshold ``c`` in metres, for every range. Default: ``DEFAULT_F_SCALE_SIGMAS
        = 2`` times each range's sigma (its effective sigma with ``anchor_sigma_m``).
    outliers : {"keep", "reject"}
        ``"reject"`` (N >= 4): test the fit's normalised residuals (chi-square, false-alarm rate
        ``OUTLIER_ALPHA = 1e-3`` per test), drop the range with the largest standardised
        residual, solve again, repeat while the test fails and at least 3 ranges (4 with
        ``estimate_bias``) remain. Dropped ranges are False in ``inliers`` and flagged
        ``OUTLIERS_REJECTED``. ``**uwbloc.ROBUST_UWB`` is the recommended setting for UWB
        non-line-of-sight ranges.
    estimate_bias : bool
        Add one common additive range offset ``b`` (``r_i = |p - a_i| + b``, e.g. an
        antenna-delay error) as an unknown (N >= 4), reported in ``bias_m`` and
        ``bias_std_m``; the covariance then accounts for it. To calibrate it once from known
        distances instead, see :func:`uwbloc.calibrate_range_bias`.
    x0_m : array_like, shape (..., 2), optional
        Starting point(s) for "newton" and "lm", replacing the initialiser.
    max_iterations : int, optional
        Iteration bound of the Newton optimiser: default 20 (``DEFAULT_MAX_ITERATIONS``, as in
        Algorithm 1), or ``ROBUST_MAX_ITERATIONS = 50`` with a robust ``loss`` (whose curvature
        changes as residuals cross the threshold; 20 left 0.2 % of NLOS5 problems unconverged
        with ``"huber"``, 50 none). At most ``MAX_ITERATIONS_LIMIT``.
    tol_m : float, optional
        Stop once a step is at most this long (metres; floored at 1e-13 of the problem's size,
        below which rounding hides any step). Default: ``DEFAULT_TOL_RTOL = 1e-8`` of the
        problem's size (the RMS of the way-points' distances from their centroid and of the
        ranges; 1e-6 m for a 100 m problem), or 0 for "paper". ``0`` runs every iteration
        (flagged ``FIXED_ITERATIONS``).
    invalid : {"auto", "raise", "flag"}
        Problems holding NaN/inf, negative ranges or non-positive sigma: ``"raise"`` a
        ``ValueError``, or ``"flag"`` them ``INVALID_INPUT`` (NaN estimate, ``success=False``)
        and solve the rest. ``"auto"`` raises for a single problem and flags inside a batch. A
        ``sigma_m``/``anchor_sigma_m`` without batch axes (a scalar, ``(N,)`` or ``(2,)``) is one
        value shared by every problem: a bad one always raises.
    side : {"below", "above"}, optional
        3-D way-points only: which of two mirror-image minima to return (the lower or the
        higher one). Required with N = 3 way-points in 3-D. Default: the lower-cost one, or
        the lower one where the two are ``AMBIGUOUS``.
    node_height_m : array_like, broadcastable to (...), optional
        3-D way-points only: the node's known height; then ``ranges_m`` are slant ranges fitted
        directly for the horizontal position (the slant domain, ML for slant-range noise; no
        ground projection). ``position_m[..., 2]`` is this height.

    Returns
    -------
    LocalizationResult
        Batch-shaped; see :class:`uwbloc.LocalizationResult` and :class:`uwbloc.Status`.

    Examples
    --------
    >>> import uwbloc
    >>> res = uwbloc.localize([[0, 0], [10, 0], [5, 8.7]], [20.6, 20.6, 28.7])
    >>> bool(res.success)
    True
    """
    # Fast path: one problem, plain arguments (checked here by type, cheaply); anything else,
    # and anything the float path declines, goes through the full checks below.
    if (
        (method == "newton" or method == "paper")
        and sigma_m is None
        and anchor_sigma_m is None
        and loss == "linear"
        and outliers == "keep"
        and estimate_bias is False
        and f_scale_m is None
        and x0_m is None
        and side is None
        and node_height_m is None
        and (invalid == "auto" or invalid == "raise")
        and (
            max_iterations is None
            or (type(max_iterations) is int and 1 <= max_iterations <= MAX_ITERATIONS_LIMIT)
        )
        and (tol_m is None or (type(tol_m) is float and 0.0 <= tol_m < math.inf))
        and np.ndim(ranges_m) == 1
    ):
        tol = (0.0 if method == "paper" else -1.0) if tol_m is None else tol_m
        single = _scalar.solve_single(
            anchors_m,
            ranges_m,
            method,
            DEFAULT_MAX_ITERATIONS if max_iterations is None else max_iterations,
            tol,
            DEFAULT_RANGE_SIGMA_M,
        )
        if single is not None:
            return _pipeline.single_result(single, method, DEFAULT_RANGE_SIGMA_M)

    if max_iterations is None:
        robust = loss != "linear" and isinstance(loss, str)
        max_iterations = ROBUST_MAX_ITERATIONS if robust else DEFAULT_MAX_ITERATIONS
    options = _options(method, max_iterations, tol_m, invalid)
    options = _robust_options(options, loss, f_scale_m, outliers, estimate_bias)
    anchors = as_float_array(anchors_m, "anchors_m")
    if node_height_m is not None or (anchors.ndim >= 2 and anchors.shape[-1] == 3):
        for given, name in (
            (loss != "linear", "loss"),
            (outliers != "keep", "outliers"),
            (estimate_bias is not False, "estimate_bias"),
            (f_scale_m is not None, "f_scale_m"),
        ):
            if given:
                raise ValueError(
                    f"`{name}` is not supported with 3-D way-points or `node_height_m` yet"
                )
        return localize_3d(
            anchors,
            ranges_m,
            method=method,
            sigma_m=sigma_m,
            x0_m=x0_m,
            max_iterations=options.max_iterations,
            tol_m=options.tol_m,
            invalid=invalid,
            side=side,
            node_height_m=node_height_m,
            anchor_sigma_m=anchor_sigma_m,
        )
    if side is not None:
        raise ValueError("`side` applies to 3-D way-points (..., N, 3) only")
    batch = prepare(
        anchors,
        ranges_m,
        sigma_m,
        invalid=invalid,
        default_sigma_m=DEFAULT_RANGE_SIGMA_M,
        anchor_sigma_m=anchor_sigma_m,
    )
    _check_enough_waypoints(options, batch.n_waypoints)
    x0 = _prepare_x0(x0_m, batch) if x0_m is not None else None
    return _pipeline.solve(batch, options, x0, use_compiled=USE_COMPILED_BATCH)


def _robust_options(
    options: Options, loss: str, f_scale_m: float | None, outliers: str, estimate_bias: bool
) -> Options:
    """Check the robust-estimation arguments of :func:`localize` and add them."""
    if not isinstance(loss, str):
        raise TypeError(f"`loss` must be a str, got {type(loss).__name__}")
    check_choice(loss, "loss", LOSSES)
    if not isinstance(outliers, str):
        raise TypeError(f"`outliers` must be a str, got {type(outliers).__name__}")
    check_choice(outliers, "outliers", ("keep", "reject"))
    if not isinstance(estimate_bias, bool | np.bool_):
        raise TypeError(f"`estimate_bias` must be a bool, got {type(estimate_bias).__name__}")
    scale = None if f_scale_m is None else check_positive_scalar(f_scale_m, "f_scale_m")
    robust = loss != "linear" or outliers != "keep" or bool(estimate_bias)
    if robust and options.method != "newton":
        raise ValueError(
            f"`loss`, `outliers` and `estimate_bias` need method='newton', got {options.method!r}"
        )
    if scale is not None and loss == "linear":
        raise ValueError("`f_scale_m` applies to a robust `loss`; the linear loss has none")
    return replace(
        options, loss=loss, f_scale_m=scale, outliers=outliers, estimate_bias=bool(estimate_bias)
    )


def _check_enough_waypoints(options: Options, n: int) -> None:
    need = 3 + int(options.estimate_bias) + int(options.outliers == "reject")
    if n < need:
        what = " and ".join(
            name
            for name, on in (
                ("estimate_bias=True", options.estimate_bias),
                ("outliers='reject'", options.outliers == "reject"),
            )
            if on
        )
        raise ValueError(f"{what} needs at least {need} way-points per problem, got N = {n}")


def _options(method: str, max_iterations: int, tol_m: float | None, invalid: str) -> Options:
    """Check the scalar arguments of :func:`localize` and bundle them."""
    if not isinstance(method, str):
        raise TypeError(f"`method` must be a str, got {type(method).__name__}")
    check_choice(method, "method", METHODS)
    check_choice(invalid, "invalid", ("auto", "raise", "flag"))
    check_int(max_iterations, "max_iterations", minimum=1, maximum=MAX_ITERATIONS_LIMIT)
    if tol_m is None:
        tol = 0.0 if method == "paper" else None
    else:
        if isinstance(tol_m, bool) or not isinstance(tol_m, int | float | np.integer | np.floating):
            raise TypeError(f"`tol_m` must be a number, got {type(tol_m).__name__}")
        if not math.isfinite(tol_m) or tol_m < 0:
            raise ValueError(f"`tol_m` must be finite and >= 0, got {tol_m}")
        tol = float(tol_m)
    return Options(method=method, max_iterations=int(max_iterations), tol_m=tol)


def _prepare_x0(x0_m: ArrayLike, batch: Batch) -> FloatArray:
    x0 = as_float_array(x0_m, "x0_m")
    expected = (*batch.batch_shape, 2)
    try:
        x0 = np.broadcast_to(x0, expected)
    except ValueError:
        raise ValueError(f"`x0_m` must have shape {expected}, got {x0.shape}") from None
    check_finite(x0, "x0_m")
    return x0.reshape(-1, 2)
