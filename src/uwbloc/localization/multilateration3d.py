"""3-D localisation and slant-domain fits: the ``(..., N, 3)`` path of :func:`uwbloc.localize`.

Two problems share this path, both from 3-D way-points ``(x, y, z)`` (the drone's position, ``z``
its height) and the UWB *slant* ranges measured there:

Free 3-D (``node_height_m=None``)
    The node's height is unknown (uneven ground, a wall, a tree): estimate ``(x, y, z)``. Needs
    N >= 4 way-points in general position; with N = 3 (always coplanar) ``side`` is required.
Slant domain (``node_height_m`` given)
    The node's height is known (e.g. 0 for a node on the ground the altitudes are measured
    from): estimate ``(x, y)`` by fitting the slant ranges directly, ``d_i = sqrt(|p - a_i|^2 +
    (z_i - h)^2)``. This is the ML estimate for Gaussian slant-range noise, unlike projecting
    the ranges to the ground first (``r = sqrt(z^2 - a^2)``, FWF Sec. 5), which amplifies noise
    by ``z / r`` near overhead and fails where ``z < a``; here such ranges need no special
    case. The returned ``z`` is ``node_height_m`` and its variance 0.

The mirror ambiguity
    Way-points on one plane (a drone at constant altitude) cannot tell a node from its
    reflection across that plane; near such a plane the two minima of the cost differ little.
    The default method finds both (:mod:`uwbloc.localization._kernels3d.pipeline`): the second
    is ``alternative_position_m``, and ``ambiguity_chi2 = (L_alt - L) / sigma^2`` is the cost
    gap in units of the range variance (``sigma_m``, or ``DEFAULT_RANGE_SIGMA_M``). Below
    ``AMBIGUITY_CHI2`` (of :mod:`uwbloc.localization.result`) the data cannot tell the two
    apart: ``AMBIGUOUS`` is set.

    ``side="below"`` returns the lower of the two candidates (smaller ``z``), ``"above"`` the
    higher, even where the data prefer the other (``ambiguity_chi2`` is then negative).
    ``side=None`` (default) keeps the lower-cost candidate (the ML estimate), except where the
    way-points are *coplanar*: their RMS distance from their best-fit plane is at most the range
    sigma (``sigma_m``, or ``DEFAULT_RANGE_SIGMA_M``), as for a drone at one altitude. The cost
    gap is then noise, not information about the side, and the candidate below is returned (a
    drone flies above its nodes). Where no mirror minimum exists, ``side`` has nothing to choose
    and the one minimum is returned.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from uwbloc._validation import FloatArray, as_float_array, check_choice
from uwbloc.localization._kernels.newton import DEFAULT_TOL_RTOL, TOL_FLOOR_RTOL
from uwbloc.localization._kernels3d import newton as _newton3d
from uwbloc.localization._kernels3d import pipeline as _pipeline3d
from uwbloc.localization._kernels3d.srls import SrlsSolution
from uwbloc.localization._problem import (
    COLLINEAR_RTOL,
    DEGENERATE_RTOL,
    SEARCH_SIGMA_RTOL,
    WEIGHT_FLOOR,
    InvalidPolicy,
    _raise_bad_shared_sigma,
    _raise_first_problem,
    broadcast_named,
    column_mean,
    not_finite,
    problem_scale,
)
from uwbloc.localization.result import AMBIGUITY_CHI2, LocalizationResult, Status
from uwbloc.localization.uncertainty import _SINGULAR_RTOL, DEFAULT_RANGE_SIGMA_M

__all__ = ["METHODS_3D", "SIDES", "Side", "localize_3d"]

#: Methods for 3-D way-points (see :mod:`uwbloc.localization._kernels3d.pipeline`).
METHODS_3D = ("newton", "srls", "lm")
Side = Literal["below", "above"]
SIDES = ("below", "above")
# Problems per chunk: keeps the working set in cache and peak memory bounded.
CHUNK_SIZE = 16384


def localize_3d(
    anchors: FloatArray,
    ranges_m: ArrayLike,
    *,
    method: str,
    sigma_m: ArrayLike | None,
    x0_m: ArrayLike | None,
    max_iterations: int,
    tol_m: float | None,
    invalid: InvalidPolicy,
    side: str | None,
    node_height_m: ArrayLike | None,
    anchor_sigma_m: ArrayLike | None = None,
) -> LocalizationResult:
    """Validate and solve 3-D way-point problems; see :func:`uwbloc.localize`.

    ``anchors`` is already a float array; the scalar options are already checked.
    ``anchor_sigma_m`` (scalar, ``(..., N)`` or per axis ``(..., N, 3)``: east, north, up) is
    the way-points' own error, as in 2-D: range i gets the effective variance ``sigma_i**2 +
    u_i^T Sigma_i u_i`` (``u_i`` the unit vector way-point -> node), the isotropic mean first
    and, for per-axis values, once more at the estimate (started there).
    """
    if anchors.ndim < 2 or anchors.shape[-1] != 3:
        raise ValueError(
            "`node_height_m` needs 3-D way-points (..., N, 3) carrying the drone's height, got "
            f"`anchors_m` with shape {anchors.shape}"
        )
    if method not in METHODS_3D:
        raise ValueError(
            f"`method` {method!r} is 2-D only; 3-D way-points take one of "
            + ", ".join(repr(m) for m in METHODS_3D)
        )
    if side is not None:
        check_choice(side, "side", SIDES)
        if node_height_m is not None:
            raise ValueError("`side` does not apply with `node_height_m`: the height is known")
        if method == "lm":
            raise ValueError("`side` needs method 'newton' or 'srls' (they find both mirrors)")
    ranges = as_float_array(ranges_m, "ranges_m")
    n = anchors.shape[-2]
    if ranges.shape != anchors.shape[:-1]:
        raise ValueError(
            f"`ranges_m` must have shape {anchors.shape[:-1]} to match `anchors_m` "
            f"{anchors.shape}, got {ranges.shape}"
        )
    if n < 3:
        raise ValueError(f"`anchors_m` needs at least 3 way-points per problem, got N = {n}")
    if n == 3 and node_height_m is None and side is None:
        raise ValueError(
            "`side` is required for 3 way-points in 3-D: three spheres meet in two mirror "
            "points; pass `side` ('below' or 'above'), or give `node_height_m`"
        )
    batch_shape = ranges.shape[:-1]
    a = anchors.reshape(-1, n, 3)
    r = ranges.reshape(-1, n)
    sigma = None if sigma_m is None else broadcast_named(sigma_m, "sigma_m", ranges.shape)
    height = None
    if node_height_m is not None:
        height = broadcast_named(node_height_m, "node_height_m", batch_shape).reshape(-1)
    k = 3 if height is None else 2
    x0 = None if x0_m is None else _prepare_x0(x0_m, batch_shape, k)
    if invalid == "raise" or (invalid == "auto" and not batch_shape):
        _raise_first_problem(a, r, None if sigma is None else sigma.reshape(-1, n), None)
        if height is not None and not np.all(np.isfinite(height)):
            raise ValueError("`node_height_m` must be finite; it holds NaN or inf")
    else:
        # Values shared by every problem (no batch axes): a bad one is a bad argument.
        _raise_bad_shared_sigma(sigma_m, None)
        if node_height_m is not None and np.ndim(node_height_m) == 0 and height is not None:
            if not np.all(np.isfinite(height)):
                raise ValueError("`node_height_m` must be finite; it holds NaN or inf")
    flat_sigma = None if sigma is None else sigma.reshape(-1, n)

    def solve(flat_sigma: FloatArray | None, x0: FloatArray | None) -> list[np.ndarray]:
        parts = [
            _solve_chunk(
                a[sl],
                r[sl],
                None if flat_sigma is None else flat_sigma[sl],
                None if height is None else height[sl],
                None if x0 is None else x0[sl],
                method,
                side,
                max_iterations,
                tol_m,
            )
            # An empty batch still runs one (empty) chunk: the result has its shape.
            for sl in (slice(lo, lo + CHUNK_SIZE) for lo in range(0, max(len(r), 1), CHUNK_SIZE))
        ]
        return [np.concatenate(field) for field in zip(*parts, strict=True)]

    if anchor_sigma_m is None:
        outputs = solve(flat_sigma, x0)
    else:
        variance = _anchor_variance(
            anchor_sigma_m,
            ranges.shape,
            single=invalid == "raise" or (invalid == "auto" and not batch_shape),
        ).reshape(-1, n, 3)
        base = DEFAULT_RANGE_SIGMA_M if flat_sigma is None else flat_sigma
        outputs = solve(np.sqrt(np.square(base) + variance.mean(axis=-1)), x0)
        if np.any(np.ptp(variance, axis=-1) > 0):  # per-axis: re-weight once at the estimate
            first = outputs[0]
            offset = first[:, None, :] - a
            u2 = np.square(offset) / np.maximum(
                np.sum(np.square(offset), -1, keepdims=True), 1e-300
            )
            effective = np.sqrt(np.square(base) + np.sum(u2 * variance, axis=-1))
            start = np.where(np.isfinite(first), first, a.mean(axis=1))[:, :k]
            outputs = solve(np.where(np.isfinite(effective), effective, np.nan), start)
    position, cost, residuals, nit, status, cov, alternative, chi2 = outputs
    crlb = np.sqrt(np.trace(cov, axis1=-2, axis2=-1))
    return LocalizationResult(
        position_m=position.reshape(*batch_shape, 3),
        cost=cost.reshape(batch_shape),
        residuals_m=residuals.reshape(*batch_shape, n),
        nit=nit.reshape(batch_shape),
        status=status.reshape(batch_shape),
        covariance_m2=cov.reshape(*batch_shape, 3, 3),
        crlb_m=crlb.reshape(batch_shape),
        method=method,
        alternative_position_m=alternative.reshape(*batch_shape, 3),
        ambiguity_chi2=chi2.reshape(batch_shape),
    )


def _anchor_variance(value: ArrayLike, shape: tuple[int, ...], *, single: bool) -> FloatArray:
    """``anchor_sigma_m`` squared per axis, (..., N, 3); NaN where a problem's value is bad.

    Per axis needs the way-point axis too, ``(..., N, 3)`` (a ``(3,)`` value is one sigma per
    way-point for N = 3, like any ``(N,)``).
    """
    sigma = as_float_array(value, "anchor_sigma_m")
    per_axis = sigma.ndim >= 2 and sigma.shape[-1] == 3 and sigma.shape[-2] == shape[-1]
    try:
        full = np.broadcast_to(sigma if per_axis else sigma[..., None], (*shape, 3))
    except ValueError:
        raise ValueError(
            f"`anchor_sigma_m` with shape {sigma.shape} does not broadcast to {shape} (one per "
            f"way-point) or {(*shape, 3)} (per axis: east, north, up)"
        ) from None
    bad = ~np.isfinite(full) | (full < 0)
    if np.any(bad):
        # A value without batch axes is shared by every problem: a bad one is a bad argument.
        if single or sigma.ndim <= 1 + per_axis:
            raise ValueError("`anchor_sigma_m` must be finite and >= 0")
        full = np.where(np.any(bad, axis=(-2, -1), keepdims=True), np.nan, full)
    return np.square(full)


def _prepare_x0(x0_m: ArrayLike, batch_shape: tuple[int, ...], k: int) -> FloatArray:
    """``x0_m`` (..., 3), or (..., 2) with ``node_height_m``; flat (B, k)."""
    x0 = as_float_array(x0_m, "x0_m")
    width = x0.shape[-1] if x0.ndim and x0.shape[-1] in (k, 3) else 3
    try:
        x0 = np.broadcast_to(x0, (*batch_shape, width))
    except ValueError:
        raise ValueError(f"`x0_m` must have shape {(*batch_shape, 3)}, got {x0.shape}") from None
    if not np.all(np.isfinite(x0)):
        raise ValueError("`x0_m` must be finite; it holds NaN or inf")
    return x0.reshape(-1, width)[:, :k]


def _solve_chunk(
    a: FloatArray,
    r_m: FloatArray,
    sigma: FloatArray | None,
    height: FloatArray | None,
    x0: FloatArray | None,
    method: str,
    side: str | None,
    max_iterations: int,
    tol_m: float | None,
) -> tuple[np.ndarray, ...]:
    """One chunk: internal layout, scaled frame, the pipeline, the mirror rule, outputs."""
    axes = [np.ascontiguousarray(a[:, :, j].T) for j in range(3)]
    r = np.ascontiguousarray(r_m.T)
    s = None if sigma is None else np.ascontiguousarray(sigma.T)
    h = height
    bad = not_finite(*axes, r) | (np.min(r, axis=0) < 0)
    if s is not None:
        bad |= not_finite(s) | (np.min(s, axis=0) <= 0)
    if h is not None:
        bad |= ~np.isfinite(h)
    if np.any(bad):
        # Placeholders (a well-posed problem) for invalid ones; their outputs become NaN.
        axes = [np.where(bad, np.arange(r.shape[0])[:, None] == j, c) for j, c in enumerate(axes)]
        r = np.where(bad, 1.0, r)
        s = None if s is None else np.where(bad, 1.0, s)
        h = None if h is None else np.where(bad, -1.0, h)
    k = 3 if h is None else 2
    size = r.shape[1]
    # The scaled frame of _problem: centred on the way-points, divided by the problem's size.
    centre = np.stack([column_mean(c, c.shape[0]) for c in axes[:k]])
    coords = [axes[j] - centre[j] for j in range(k)]
    # The height offsets of a known-height fit count towards the size, as the ranges do.
    extra = [] if h is None else [axes[2] - h]
    scale = problem_scale([*coords, *extra], r)
    coords = [c / scale for c in coords]
    r = r / scale
    fixed2 = None if h is None else np.square((axes[2] - h) / scale)
    sigma_ref = np.full(size, DEFAULT_RANGE_SIGMA_M) if s is None else np.min(s, axis=0)
    w = None if s is None else np.maximum(np.square(sigma_ref / s), WEIGHT_FLOOR)
    with np.errstate(over="ignore"):  # a 1e200 m problem with 0.1 m noise: chi-square is inf
        chi2_scale = np.square(scale / sigma_ref)  # scaled-frame sum w res^2 -> chi-square
    if s is None:
        # Unit-free search, as the 2-D path's (_problem.SEARCH_SIGMA_RTOL): the SR-LS weights
        # and the pipeline's poor-fit screen assume a noise relative to the problem's size.
        sigma_scaled: FloatArray | float = SEARCH_SIGMA_RTOL
        search_scale: FloatArray | float = 1.0 / (SEARCH_SIGMA_RTOL * SEARCH_SIGMA_RTOL)
    else:
        sigma_scaled = s / scale
        search_scale = chi2_scale
    if tol_m is None:
        tol = np.full(size, DEFAULT_TOL_RTOL)
    elif tol_m == 0.0:
        tol = np.zeros(size)
    else:
        tol = np.maximum(tol_m / scale, TOL_FLOOR_RTOL)
    start = None if x0 is None else (x0.T - centre) / scale
    solved = _pipeline3d.solve(
        coords, r, w, fixed2, sigma_scaled, search_scale, method, start, max_iterations, tol
    )
    p, alt, conv = solved.position, solved.alternative, solved.converged
    cost, alt_cost = solved.cost, solved.alternative_cost
    status = np.where(bad, int(Status.INVALID_INPUT), 0).astype(np.int64)
    status |= np.where(bad, 0, _geometry_flags(solved.srls, r, k))

    # The mirror pair: ambiguity, and the side rule (module docstring).
    has_alt = np.isfinite(alt_cost)
    gap = np.maximum(alt_cost - cost, 0.0)
    with np.errstate(invalid="ignore", over="ignore"):
        gap_chi2 = np.where(gap > 0, gap * chi2_scale, 0.0)
    ambiguous = has_alt & (gap_chi2 < AMBIGUITY_CHI2)
    if k == 3:
        if side is None:
            # Way-points coplanar to within the range sigma: the data cannot tell the mirror
            # images apart, so the one below (a drone flies above its nodes). Else the data.
            sr = solved.srls
            off_plane = np.sqrt(sr.eigenvalues[0] / sr.weight_sum) * scale
            swap = has_alt & (off_plane <= sigma_ref) & (alt[2] < p[2])
        elif side == "below":
            swap = has_alt & (alt[2] < p[2])
        else:
            swap = has_alt & (alt[2] > p[2])
        if np.any(swap):
            p, alt = np.where(swap, alt, p), np.where(swap, p, alt)
            cost, alt_cost = np.where(swap, alt_cost, cost), np.where(swap, cost, alt_cost)
            conv = np.where(swap, solved.alternative_converged, conv)
    gap = np.maximum(alt_cost - cost, 0.0)
    with np.errstate(invalid="ignore", over="ignore"):
        chi2 = np.where(np.isfinite(alt_cost), np.where(gap > 0, gap * chi2_scale, 0.0), np.nan)
    # An invalid problem was solved on a placeholder: no flag of that solve is about it.
    status |= np.where(ambiguous & ~bad, int(Status.AMBIGUOUS), 0)
    if method == "newton":
        flags = np.where(conv | bad, 0, int(Status.MAX_ITERATIONS))
        status |= np.where(tol == 0.0, int(Status.FIXED_ITERATIONS), flags)
    degenerate = (status & int(Status.DEGENERATE)) != 0
    if np.any(degenerate):
        p = np.where(degenerate, 0.0, p)  # the way-points' centroid (0 in the centred frame)
        alt = np.where(degenerate, np.nan, alt)
        chi2 = np.where(degenerate, np.nan, chi2)
        status &= ~np.where(degenerate, int(Status.AMBIGUOUS), 0)
    info = _newton3d.information(coords, w, fixed2, p)
    cov_k = _newton3d.inverse_sym(info, k, _SINGULAR_RTOL) * np.square(sigma_ref)[:, None, None]
    d2 = sum((p[j] - coords[j]) ** 2 for j in range(k))
    res = np.sqrt(d2 if fixed2 is None else d2 + fixed2) - r
    with np.errstate(over="ignore", invalid="ignore"):
        reported = _cost(res, w) * (np.square(scale) if s is None else chi2_scale)
    # A safety net: an estimate that is not finite is never a success (it cannot happen for
    # a valid problem after the scaled frame, but a silent NaN must not pass as converged).
    lost = ~bad & ~np.all(np.isfinite(p), axis=0)
    status |= np.where(lost, int(Status.MAX_ITERATIONS), 0)

    position = np.empty((size, 3))
    position[:, :k] = (p * scale + centre).T
    alternative = np.full((size, 3), np.nan)
    alternative[:, :k] = (alt * scale + centre).T
    cov = np.zeros((size, 3, 3))
    cov[:, :k, :k] = cov_k
    if h is not None:
        position[:, 2] = h
        alternative[:, 2] = np.where(np.isfinite(alternative[:, 0]), h, np.nan)
    residuals = (res * scale).T
    if np.any(bad):
        for value in (position, alternative, cov, residuals):
            value[bad] = np.nan
        reported = np.where(bad, np.nan, reported)
        chi2 = np.where(bad, np.nan, chi2)
    return position, reported, residuals, solved.nit, status, cov, alternative, chi2


def _cost(res: FloatArray, w: FloatArray | None) -> FloatArray:
    """``sum w res^2`` over the way-point axis of (N, m) residuals."""
    return np.sum(res * res if w is None else w * res * res, axis=0)


def _geometry_flags(sr: SrlsSolution, r: FloatArray, k: int) -> np.ndarray:
    """DEGENERATE where the way-points do not determine a position (all coincide; in 3-D also
    all on one line), COLLINEAR in the slant domain where their ground positions lie on one
    line (the mirror image across it fits equally well). From the eigenvalues of the scatter
    SR-LS weighted (positive weights: the same rank as the plain scatter); scaled frame."""
    mu = sr.eigenvalues
    rmax = np.max(r, axis=0)
    spread2 = mu[-1] / sr.weight_sum  # weighted mean squared distance to the centroid
    degenerate = spread2 <= DEGENERATE_RTOL * (rmax * rmax + 1.0)
    thin = mu[-2] if k == 3 else mu[0]
    line = ~degenerate & (thin <= COLLINEAR_RTOL * mu[-1])
    if k == 3:
        return np.where(degenerate | line, int(Status.DEGENERATE), 0).astype(np.int64)
    return np.where(degenerate, int(Status.DEGENERATE), 0) | np.where(
        line, int(Status.COLLINEAR), 0
    )
