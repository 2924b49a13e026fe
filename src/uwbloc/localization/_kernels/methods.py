"""Each method of :func:`uwbloc.localize` on one chunk (scaled frame), returning a ``Found``."""

from __future__ import annotations

import numpy as np

from uwbloc._validation import FloatArray
from uwbloc.localization._kernels import multistart as _multistart
from uwbloc.localization._kernels import newton as _newton
from uwbloc.localization._kernels import outliers as _outliers
from uwbloc.localization._kernels import rbmml as _rbmml
from uwbloc.localization._kernels import scipy_lm as _scipy_lm
from uwbloc.localization._kernels import two_circle as _two_circle
from uwbloc.localization._kernels.losses import DEFAULT_F_SCALE_SIGMAS, Model
from uwbloc.localization._kernels.multistart import Found
from uwbloc.localization._kernels.newton import DEFAULT_TOL_RTOL, TOL_FLOOR_RTOL
from uwbloc.localization._kernels3d import srls as _srls
from uwbloc.localization._problem import SEARCH_SIGMA_RTOL, Chunk, Options
from uwbloc.localization.result import Status

# Per-axis way-point errors: weights re-evaluated at the estimate this many times (the fixed
# point of "weights at the estimate" moves by ~(sigma_a / r)**2 per pass, quickly negligible).
REWEIGHT_PASSES = 3


def make_model(chunk: Chunk, options: Options) -> Model | None:
    """The cost model of the options (None: plain Eq. 2, the fast path)."""
    if options.loss == "linear" and not options.estimate_bias:
        return None
    c2 = None
    if options.loss != "linear":
        if options.f_scale_m is None:
            # f_scale = k sigma_i, i.e. k sigma_ref / sqrt(w_i) in metres (sigma_eff with GPS).
            weight = 1.0 if chunk.w is None else np.where(chunk.w > 0, chunk.w, 1.0)
            c2 = DEFAULT_F_SCALE_SIGMAS**2 / (chunk.chi2_factor * weight)
        else:
            c2 = (options.f_scale_m / chunk.scale) ** 2
        c2 = np.broadcast_to(c2, chunk.r.shape).copy()
    return Model(options.loss, c2, options.estimate_bias)


def _found(x: FloatArray, y: FloatArray, nit: np.ndarray, status: np.ndarray) -> Found:
    nan = np.full(x.shape, np.nan)
    conv = (status & int(Status.MAX_ITERATIONS)) == 0
    return Found(x, y, nan.copy(), nit, conv, status, nan, nan.copy(), np.full(x.shape, np.inf))


def solve_chunk(
    chunk: Chunk, options: Options, x0: FloatArray | None, model: Model | None
) -> Found:
    """Solve one chunk with ``options.method`` (``x0`` in the scaled frame, or None)."""
    ax, ay, r = chunk.ax, chunk.ay, chunk.r
    status = chunk.status.copy()
    nit = np.zeros(chunk.size, dtype=np.int64)
    method, max_iterations = options.method, options.max_iterations
    tol = chunk.tolerance(options.tol_m, DEFAULT_TOL_RTOL, TOL_FLOOR_RTOL)
    if options.outliers == "reject" and chunk.w is None:
        chunk.w = np.ones(r.shape)  # rejection zeroes weights

    if method == "rbmml":
        x, y = _rbmml.rbmml(ax, ay, r)
        return _found(x, y, nit, status)
    if method == "srls":
        # Without sigma, SR-LS's weights assume the search noise relative to the problem's size
        # (_problem.SEARCH_SIGMA_RTOL), so its answer does not depend on the unit of length.
        sigma = chunk.sigma_ref / chunk.scale if chunk.weighted else SEARCH_SIGMA_RTOL
        x, y, alt_x, alt_y = _srls.solve_ground(ax, ay, r, chunk.w, sigma)
        found = _found(x, y, nit, status)
        hard = np.isfinite(alt_x)  # the GTRS hard case (collinear): both mirror minimisers
        if np.any(hard):
            alt_cost = _newton.cost_at(
                ax, ay, r, chunk.w, np.nan_to_num(alt_x), np.nan_to_num(alt_y)
            )
            found.alt_x, found.alt_y = alt_x, alt_y
            found.alt_cost = np.where(hard, alt_cost, np.inf)
        return found
    if method == "lm":
        x, y, nit, lm_status = _scipy_lm.least_squares(ax, ay, r, chunk.w, x0, max_iterations, tol)
        return _found(x, y, nit, status | lm_status)
    if method == "newton" and x0 is not None:
        one = _newton.refine(
            ax,
            ay,
            r,
            chunk.w,
            x0[:, 0],
            x0[:, 1],
            max_iterations=max_iterations,
            tol=tol,
            model=model,
        )
        found = _found(one.x, one.y, one.nit, status | iteration_flags(one.converged, tol))
    elif method == "newton":
        found = _multistart.solve(
            ax, ay, r, chunk.w, model, status, max_iterations, tol, chunk.search_factor
        )
        found.status |= iteration_flags(found.converged, tol)
    else:
        found = _paper(chunk, status, method, max_iterations, tol)
    if chunk.anchor_var is not None:
        _reweight_at_estimate(chunk, options, found, model, tol)
    if options.outliers == "reject":
        _outliers.reject(chunk, model, found, options.estimate_bias, max_iterations, tol)
    return found


def _paper(
    chunk: Chunk, status: np.ndarray, method: str, max_iterations: int, tol: FloatArray
) -> Found:
    """ "paper" and "two-circle": C1 and C2, the candidate with the lower Eq. 2 cost."""
    ax, ay, r, w = chunk.ax, chunk.ay, chunk.r, chunk.w
    x1, y1, x2, y2, disjoint, coincident = _two_circle.candidates(ax, ay, r)
    status |= np.where(disjoint, int(Status.CIRCLES_DISJOINT), 0)
    if np.any(coincident):
        status |= np.where(coincident, int(Status.COINCIDENT_CENTRES), 0)
        xr, yr = _rbmml.rbmml(ax, ay, r)
        x1, y1 = np.where(coincident, xr, x1), np.where(coincident, yr, y1)
        x2, y2 = np.where(coincident, xr, x2), np.where(coincident, yr, y2)
    first = _newton.cost_at(ax, ay, r, w, x1, y1) <= _newton.cost_at(ax, ay, r, w, x2, y2)
    xs, ys = np.where(first, x1, x2), np.where(first, y1, y2)
    if method == "two-circle":
        return _found(xs, ys, np.zeros(chunk.size, dtype=np.int64), status)
    one = _newton.refine(ax, ay, r, w, xs, ys, max_iterations=max_iterations, tol=tol, rule="plain")
    return _found(one.x, one.y, one.nit, status | iteration_flags(one.converged, tol))


def iteration_flags(converged: np.ndarray, tol: FloatArray) -> np.ndarray:
    """MAX_ITERATIONS where not converged; FIXED_ITERATIONS instead where ``tol == 0``."""
    flags = np.where(converged, 0, int(Status.MAX_ITERATIONS))
    return np.where(tol == 0.0, int(Status.FIXED_ITERATIONS), flags).astype(np.int64)


def _reweight_at_estimate(
    chunk: Chunk, options: Options, found: Found, model: Model | None, tol: FloatArray
) -> None:
    """Per-axis way-point errors: effective variances at the estimate, then refine again.

    ``sigma_eff_i**2 = sigma_i**2 + ux**2 sigma_x**2 + uy**2 sigma_y**2`` (``_problem``); the
    first fit used the isotropic mean.
    """
    set_direction_weights(chunk, found.x, found.y)
    if options.method != "newton":
        return
    for _ in range(REWEIGHT_PASSES):
        one = _newton.refine(
            chunk.ax,
            chunk.ay,
            chunk.r,
            chunk.w,
            found.x,
            found.y,
            max_iterations=options.max_iterations,
            tol=tol,
            model=model,
        )
        found.x, found.y, found.converged = one.x, one.y, one.converged
        found.nit += one.nit
        # The covariance and cost use the weights at the final estimate.
        set_direction_weights(chunk, found.x, found.y)
    found.status &= ~int(Status.MAX_ITERATIONS)
    found.status |= iteration_flags(found.converged, tol) & int(Status.MAX_ITERATIONS)


def set_direction_weights(chunk: Chunk, x: FloatArray, y: FloatArray) -> None:
    """Weights from the per-axis effective variances at (x, y), re-normalised to max 1."""
    assert chunk.range_var is not None and chunk.anchor_var is not None
    assert chunk.var_ref is not None
    dx, dy = x - chunk.ax, y - chunk.ay
    d2 = dx * dx + dy * dy
    safe = np.where(d2 > 0, d2, 1.0)
    ux2 = np.where(d2 > 0, dx * dx / safe, 0.5)
    var = chunk.range_var + ux2 * chunk.anchor_var[0] + (1.0 - ux2) * chunk.anchor_var[1]
    keep = np.ones(var.shape, dtype=bool) if chunk.w is None else chunk.w > 0  # rejected stay out
    w = np.where(keep, 1.0 / var, 0.0)
    peak = np.max(w, axis=0)
    peak = np.where(peak > 0, peak, 1.0)
    chunk.w = w / peak
    chunk.sigma_ref = chunk.var_ref / np.sqrt(peak)
