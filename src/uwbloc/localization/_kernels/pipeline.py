"""The batch pipeline behind :func:`uwbloc.localize`: chunking, methods, result assembly.

Every chunk is solved in the scaled frame of :mod:`uwbloc.localization._problem` and brought
back to metres here, so the kernels never see a unit.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from uwbloc._validation import FloatArray
from uwbloc.localization._kernels import compiled_batch as _compiled_batch
from uwbloc.localization._kernels import methods as _methods
from uwbloc.localization._kernels import newton as _newton
from uwbloc.localization._kernels import scalar as _scalar
from uwbloc.localization._kernels.losses import Model
from uwbloc.localization._kernels.multistart import Found
from uwbloc.localization._problem import Batch, Chunk, Options
from uwbloc.localization.result import AMBIGUITY_CHI2, LocalizationResult, Status
from uwbloc.localization.uncertainty import _SINGULAR_RTOL, _inverse_2x2

# Problems per chunk: keeps the working set in cache and peak memory bounded.
CHUNK_SIZE = 8192
# Per-axis way-point errors: weights re-evaluated at the estimate this many times (the fixed
# point of "weights at the estimate" moves by ~(sigma_a / r)**2 per pass, quickly negligible).
REWEIGHT_PASSES = 3


def solve(
    batch: Batch, options: Options, x0: FloatArray | None, *, use_compiled: bool = True
) -> LocalizationResult:
    """Solve a validated batch; the compiled kernel takes what it can (numba builds)."""
    if (
        _scalar.COMPILED
        and use_compiled
        and options.method in ("newton", "paper")
        and options.plain
        and batch.sigma is None
        and batch.anchor_sigma is None
        and x0 is None
    ):
        return _solve_compiled(batch, options)
    return solve_in_chunks(batch, options, x0)


def _solve_compiled(batch: Batch, options: Options) -> LocalizationResult:
    """The compiled single-problem kernel over the batch; the numpy path takes the rest."""
    tol = -1.0 if options.tol_m is None else options.tol_m
    ok, xy, cost, nit, status, cov, crlb, res, alt, gap = _compiled_batch.solve_batch(
        batch.anchors,
        batch.ranges,
        options.method,
        options.max_iterations,
        tol,
        batch.default_sigma_m,
    )
    rest = np.flatnonzero(~ok)
    if rest.size:
        other = solve_in_chunks(batch.subset(rest), options, None)
        xy[rest], cost[rest], res[rest] = other.position_m, other.cost, other.residuals_m
        nit[rest], status[rest] = other.nit, other.status
        cov[rest], crlb[rest] = other.covariance_m2, other.crlb_m
        alt[rest], gap[rest] = other.alternative_position_m, other.ambiguity_chi2
    return shaped(
        batch,
        options.method,
        xy,
        cost,
        res,
        nit,
        status,
        cov,
        crlb,
        alternative_position_m=alt,
        ambiguity_chi2=gap,
    )


def shaped(
    batch: Batch,
    method: str,
    position: FloatArray,
    cost: FloatArray,
    residuals: FloatArray,
    nit: np.ndarray,
    status: np.ndarray,
    cov: FloatArray,
    crlb: FloatArray,
    **extra: Any,
) -> LocalizationResult:
    """Give flat (B, ...) outputs the batch's leading shape."""
    shape, n = batch.batch_shape, batch.n_waypoints
    # A safety net: an estimate that is not finite is never a success (a valid problem cannot
    # produce one in the scaled frame, but a silent NaN must not pass as converged).
    lost = ~np.all(np.isfinite(position), axis=-1) & ((status & int(Status.INVALID_INPUT)) == 0)
    if np.any(lost):
        status = status | np.where(lost, int(Status.MAX_ITERATIONS), 0)
    return LocalizationResult(
        position_m=position.reshape(*shape, 2),
        cost=cost.reshape(shape),
        residuals_m=residuals.reshape(*shape, n),
        nit=nit.reshape(shape),
        status=status.reshape(shape),
        covariance_m2=cov.reshape(*shape, 2, 2),
        crlb_m=crlb.reshape(shape),
        method=method,
        **{name: value.reshape(shape + value.shape[1:]) for name, value in extra.items()},
    )


def solve_in_chunks(batch: Batch, options: Options, x0: FloatArray | None) -> LocalizationResult:
    """Solve chunk by chunk (cache-sized working sets, bounded memory) and assemble."""
    size, n = batch.size, batch.n_waypoints
    out = {
        "position": np.empty((size, 2)),
        "residuals": np.empty((size, n)),
        "cost": np.empty(size),
        "cov": np.empty((size, 2, 2)),
        "alternative_position_m": np.full((size, 2), np.nan),
        "ambiguity_chi2": np.full(size, np.nan),
        "inliers": np.ones((size, n), dtype=bool),
        "bias_m": np.full(size, np.nan),
        "bias_std_m": np.full(size, np.nan),
    }
    nit = np.zeros(size, dtype=np.int64)
    status = np.zeros(size, dtype=np.int64)
    for start in range(0, size, CHUNK_SIZE):
        sl = slice(start, min(start + CHUNK_SIZE, size))
        # Extreme but valid problems (1e200 m, sigma 1e-200 m) overflow some intermediate
        # products (a cost in m^2, sigma^-2 factors) to inf; the kernels treat inf as such, so
        # numpy's warnings would only be noise on the user's stderr.
        with np.errstate(over="ignore", invalid="ignore", under="ignore", divide="ignore"):
            chunk = batch.chunk(sl)
            start_xy = None if x0 is None else (x0[sl] - chunk.centre) / chunk.scale[:, None]
            model = _methods.make_model(chunk, options)
            found = _methods.solve_chunk(chunk, options, start_xy, model)
            nit[sl] = found.nit
            status[sl] = _outputs(chunk, model, found, {k: v[sl] for k, v in out.items()})
    invalid = (status & int(Status.INVALID_INPUT)) != 0
    if np.any(invalid):
        for name in ("position", "residuals", "cost", "cov"):
            out[name][invalid] = np.nan
    cov = out.pop("cov")
    crlb = np.sqrt(cov[:, 0, 0] + cov[:, 1, 1])
    position, cost, residuals = out.pop("position"), out.pop("cost"), out.pop("residuals")
    return shaped(batch, options.method, position, cost, residuals, nit, status, cov, crlb, **out)


def _outputs(chunk: Chunk, model: Model | None, found: Found, out: dict[str, Any]) -> np.ndarray:
    """Fill this chunk's slice of the outputs (metres) from its solution; returns the status."""
    # An invalid problem was solved on placeholders: only its INVALID_INPUT flag means anything.
    invalid = (found.status & int(Status.INVALID_INPUT)) != 0
    status = np.where(invalid, int(Status.INVALID_INPUT), found.status)
    x, y = found.x, found.y
    degenerate = (status & int(Status.DEGENERATE)) != 0
    if np.any(degenerate):
        # Degenerate geometry: the centroid of the way-points (0 in the centred frame).
        x = np.where(degenerate, 0.0, x)
        y = np.where(degenerate, 0.0, y)
    ax, ay, r, w = chunk.ax, chunk.ay, chunk.r, chunk.w
    dx, dy = x - ax, y - ay
    d = np.sqrt(dx * dx + dy * dy)
    inv = np.where(d > 0, 1.0 / np.where(d > 0, d, 1.0), 0.0)
    ux, uy = dx * inv, dy * inv
    bias = np.zeros(chunk.size) if model is None or not model.bias else model.bias_at(d, r, w)
    e = d + bias - r
    if model is None:
        cost = _newton.rowsum(e * e if w is None else w * e * e)
        fisher_w = np.ones_like(e) if w is None else w
    else:
        cost = model.cost(ax, ay, r, w, x, y)
        fisher_w = model.information_weights(w, e)
    # A cost of (1e200 m)^2 is inf, honestly; a zero cost stays zero whatever the factor.
    out["cost"][:] = np.where(cost > 0, cost * chunk.cost_factor, 0.0)
    out["residuals"][:] = (e * chunk.scale).T
    out["position"][:, 0] = x * chunk.scale + chunk.centre[:, 0]
    out["position"][:, 1] = y * chunk.scale + chunk.centre[:, 1]
    wux, wuy = fisher_w * ux, fisher_w * uy
    jxx, jxy, jyy = _newton.rowsum(wux * ux), _newton.rowsum(wux * uy), _newton.rowsum(wuy * uy)
    var = np.square(chunk.sigma_ref)
    if model is not None and model.bias:
        # Joint information of (x, y, b): the position's is its Schur complement, and the
        # bias variance is 1 / (J_bb - j^T J_pp^-1 j).
        jbb, jxb, jyb = _newton.rowsum(fisher_w), _newton.rowsum(wux), _newton.rowsum(wuy)
        safe = np.where(jbb > 0, jbb, 1.0)
        pxx, pxy, pyy = jxx - jxb * jxb / safe, jxy - jxb * jyb / safe, jyy - jyb * jyb / safe
        out["cov"][:] = _scaled_covariance(pxx, pxy, pyy, var)
        cpp = _inverse_2x2(jxx, jxy, jyy)
        quad = jxb * (cpp[:, 0, 0] * jxb + cpp[:, 0, 1] * jyb)
        quad += jyb * (cpp[:, 1, 0] * jxb + cpp[:, 1, 1] * jyb)
        schur = np.where(np.isfinite(quad), jbb - quad, 0.0)
        out["bias_m"][:] = bias * chunk.scale
        root = np.sqrt(np.where(schur > 0, schur, 1.0))
        out["bias_std_m"][:] = np.where(schur > 0, chunk.sigma_ref / root, np.inf)
    else:
        out["cov"][:] = _scaled_covariance(jxx, jxy, jyy, var)
    if w is not None:
        out["inliers"][:] = (w > 0).T
    # The alternative minimum: its cost gap in sigma^2 units, AMBIGUOUS below the threshold.
    has_alt = np.isfinite(found.alt_cost)
    gap = np.maximum(np.where(has_alt, found.alt_cost - cost, 0.0), 0.0)
    gap = np.where(gap > 0, gap * chunk.chi2_factor, 0.0)
    out["ambiguity_chi2"][:] = np.where(has_alt, gap, np.nan)
    ambiguous = has_alt & (gap < AMBIGUITY_CHI2)
    status = status | np.where(ambiguous, int(Status.AMBIGUOUS), 0)
    alt = np.stack(
        [
            found.alt_x * chunk.scale + chunk.centre[:, 0],
            found.alt_y * chunk.scale + chunk.centre[:, 1],
        ],
        axis=-1,
    )
    out["alternative_position_m"][:] = np.where(ambiguous[:, None], alt, np.nan)
    return status


def _scaled_covariance(
    jxx: FloatArray, jxy: FloatArray, jyy: FloatArray, var: FloatArray
) -> FloatArray:
    """``var * J^-1``; inf stays inf even where ``var`` underflowed to 0 (sigma ~ 1e-200 m)."""
    inverse = _inverse_2x2(jxx, jxy, jyy)
    return np.where(np.isinf(inverse), np.inf, inverse * var[:, None, None])


_ALL_INLIERS: dict[int, np.ndarray] = {}


def _all_inliers(n: int) -> np.ndarray:
    """A shared read-only all-True (n,) array (allocating one costs ~2 us per call)."""
    inliers = _ALL_INLIERS.get(n)
    if inliers is None:
        inliers = np.ones(n, dtype=bool)
        inliers.setflags(write=False)
        _ALL_INLIERS[n] = inliers
    return inliers


def single_result(single: tuple[Any, ...], method: str, sigma_m: float) -> LocalizationResult:
    """A :class:`LocalizationResult` from the scalar kernel's plain-float output."""
    (px, py), cost, residuals, nit, status, (jxx, jxy, jyy), (ax_, ay_), gap = single
    # Inverse of the Fisher information (uncertainty._inverse_2x2, in plain floats).
    var = sigma_m * sigma_m
    det = jxx * jyy - jxy * jxy
    if det <= _SINGULAR_RTOL * (jxx + jyy) ** 2:
        cxx = cxy = cyy = math.inf
    else:
        scale = var / det
        cxx, cxy, cyy = jyy * scale, -jxy * scale, jxx * scale
    # One allocation for every float field; the fields are views of it.
    n = len(residuals)
    nan = math.nan
    flat = np.array(
        [
            px,
            py,
            cost,
            cxx,
            cxy,
            cxy,
            cyy,
            math.sqrt(cxx + cyy),
            ax_,
            ay_,
            gap,
            nan,
            nan,
            *residuals,
        ]
    )
    ints = np.array([nit, status], dtype=np.int64)
    return LocalizationResult._trusted(
        {
            "position_m": flat[0:2],
            "cost": flat[2, ...],
            "residuals_m": flat[13 : 13 + n],
            "nit": ints[0, ...],
            "status": ints[1, ...],
            "covariance_m2": flat[3:7].reshape(2, 2),
            "crlb_m": flat[7, ...],
            "method": method,
            "alternative_position_m": flat[8:10],
            "ambiguity_chi2": flat[10, ...],
            "inliers": _all_inliers(n),
            "bias_m": flat[11, ...],
            "bias_std_m": flat[12, ...],
        }
    )
