"""The 3-D and slant-domain pipelines over one chunk of problems (internal ``(N, m)`` layout).

``k`` free coordinates: 3 for a free 3-D position, 2 for the horizontal position of a node at a
known height (``fixed2`` holds the squared vertical offsets; see :mod:`.newton`).

``"newton"`` (default)
    SR-LS (:mod:`.srls`, weights approximating ML) is the first start, refined by damped
    Newton. The unconstrained linear-LS point (``lam = 0``, RB-MML's idea in 3-D) is the
    second, refined where it lies outside the first optimum's basin (``SAME_BASIN_RTOL``, as in
    2-D) and the first fit is poor (``POOR_FIT_P``); the lower final cost wins. Then the
    *mirror* start: the winner reflected across the way-points' weighted best-fit plane (3-D)
    or line (slant domain), screened by its Gauss-Newton model (:func:`_mirror_refine`) and
    refined. Way-points on (or near) a plane give two minima, mirror images; the better one is
    the estimate and the other the alternative, when both are distinct minima on opposite
    sides.
``"srls"``
    SR-LS alone; its alternative is the GTRS hard case's second minimiser (way-points exactly on
    a plane, or a line in the slant domain).
``"lm"``
    :func:`scipy.optimize.least_squares` (``method="lm"``) per problem from the linear-LS point
    (SR-LS where that is undefined); the reference, looped in Python.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares
from scipy.special import chdtri

from uwbloc._validation import FloatArray
from uwbloc.localization._kernels.newton import SAME_BASIN_RTOL, TIE_RTOL
from uwbloc.localization._kernels3d import newton as newton3d
from uwbloc.localization._kernels3d.srls import SrlsSolution, squared_range_ls, srls_weights

# Screen of the mirror start (see _mirror_refine), 4x AMBIGUITY_CHI2: on 2e4 problems of the
# 3-D benchmark set the Gauss-Newton prediction was within 5.2 % of the refined cost for every
# mirror minimum with a chi-square gap below 50, and none of them was screened out.
SCREEN_CHI2 = 100.0
SCREEN_RATIO = 3.0
# The second (linear-LS) start is refined only where the first fit is this improbable.
POOR_FIT_P = 1e-3


@dataclass
class Solved:
    """One chunk's raw solution: ``position``/``alternative`` (k, m), the rest (m,)."""

    position: FloatArray
    alternative: FloatArray
    cost: FloatArray
    alternative_cost: FloatArray
    nit: np.ndarray
    converged: np.ndarray
    alternative_converged: np.ndarray
    srls: SrlsSolution


def _refine(
    coords: list[FloatArray],
    r: FloatArray,
    w: FloatArray | None,
    fixed2: FloatArray | None,
    start: FloatArray,
    max_iterations: int,
    tol: FloatArray,
) -> tuple[FloatArray, FloatArray, np.ndarray, np.ndarray]:
    return newton3d.refine(coords, r, w, fixed2, start, max_iterations=max_iterations, tol=tol)


def _prefer(
    cost1: FloatArray, cost2: FloatArray, conv1: np.ndarray, conv2: np.ndarray
) -> np.ndarray:
    """Second wins if strictly cheaper; a tie (same minimum) goes to the converged run."""
    tie = np.abs(cost2 - cost1) <= TIE_RTOL * (cost1 + cost2) + 1e-300
    return np.where(tie, conv2 & ~conv1, cost2 < cost1)


def solve(
    coords: list[FloatArray],
    r: FloatArray,
    w: FloatArray | None,
    fixed2: FloatArray | None,
    sigma: FloatArray | float,
    chi2_scale: FloatArray | float,
    method: str,
    x0: FloatArray | None,
    max_iterations: int,
    tol: FloatArray,
) -> Solved:
    """Solve one chunk with ``method``; see the module docstring."""
    squared = r * r if fixed2 is None else r * r - fixed2
    sr = squared_range_ls(coords, squared, srls_weights(r, sigma))
    size = r.shape[1]
    rmin = np.min(r, axis=0)
    if method == "srls":
        alt_cost = np.where(
            sr.hard, newton3d.cost_at(coords, r, w, fixed2, np.nan_to_num(sr.alternative)), np.nan
        )
        cost = newton3d.cost_at(coords, r, w, fixed2, sr.position)
        return Solved(
            sr.position,
            sr.alternative,
            cost,
            alt_cost,
            np.zeros(size, dtype=np.int64),
            np.ones(size, dtype=bool),
            np.ones(size, dtype=bool),
            sr,
        )
    if method == "lm":
        start = sr.position if x0 is None else x0
        if x0 is None:
            usable = np.all(np.isfinite(sr.linear), axis=0)
            start = np.where(usable, sr.linear, sr.position)
        p, nit = _least_squares(coords, r, w, fixed2, start, max_iterations)
        cost = newton3d.cost_at(coords, r, w, fixed2, p)
        nan = np.full(size, np.nan)
        ones = np.ones(size, dtype=bool)
        return Solved(p, np.full_like(p, np.nan), cost, nan, nit, ones, ones, sr)

    start = sr.position if x0 is None else x0
    p, cost, nit, conv = _refine(coords, r, w, fixed2, start, max_iterations, tol)
    if x0 is None:
        # The linear-LS point, where it lies in another basin and the first fit is poor.
        far = np.sqrt(np.sum((sr.linear - p) ** 2, axis=0)) >= SAME_BASIN_RTOL * rmin
        poor = cost * chi2_scale > poor_fit_chi2(r.shape[0] - len(coords))
        cols = np.flatnonzero(far & poor & np.all(np.isfinite(sr.linear), axis=0))
        if cols.size:
            sub = _columns(coords, r, w, fixed2, cols)
            p2, cost2, nit2, conv2 = _refine(*sub, sr.linear[:, cols], max_iterations, tol[cols])
            nit[cols] += nit2
            take = _prefer(cost[cols], cost2, conv[cols], conv2)
            idx = cols[take]
            p[:, idx], cost[idx], conv[idx] = p2[:, take], cost2[take], conv2[take]
    # The mirror start: the winner reflected across the weighted best-fit plane (line).
    height = np.sum((p - sr.centre) * sr.normal, axis=0)
    far = 2.0 * np.abs(height) >= SAME_BASIN_RTOL * rmin
    cols, pm, cost_m, nit_m, conv_m = _mirror_refine(
        coords,
        r,
        w,
        fixed2,
        sr,
        p - 2.0 * height * sr.normal,
        far,
        cost,
        chi2_scale,
        max_iterations,
        tol,
    )
    nit[cols] += nit_m
    height_m = np.sum((pm - sr.centre[:, cols]) * sr.normal[:, cols], axis=0)
    pc = p[:, cols]
    distinct = (np.sqrt(np.sum((pm - pc) ** 2, axis=0)) >= SAME_BASIN_RTOL * rmin[cols]) & (
        np.sign(height_m) != np.sign(height[cols])
    )
    # A mirror start that rolled back into the winner's basin (or to a third minimum on the
    # same side) is no mirror pair; where it found a better minimum, that one wins.
    better = _prefer(cost[cols], cost_m, conv[cols], conv_m)
    alternative = np.full_like(p, np.nan)
    alt_cost = np.full(size, np.nan)
    pair = cols[distinct]
    alt_conv = np.zeros(size, dtype=bool)
    flip = better[distinct]
    alternative[:, pair] = np.where(flip, pc[:, distinct], pm[:, distinct])
    alt_cost[pair] = np.where(flip, cost[pair], cost_m[distinct])
    alt_conv[pair] = np.where(flip, conv[pair], conv_m[distinct])
    idx = cols[better]
    p[:, idx], cost[idx], conv[idx] = pm[:, better], cost_m[better], conv_m[better]
    return Solved(p, alternative, cost, alt_cost, nit, conv, alt_conv, sr)


def poor_fit_chi2(dof: int) -> float:
    """Chi-square of a fit so poor (p-value ``POOR_FIT_P``) that another basin may fit better."""
    return float(chdtri(max(dof, 1), POOR_FIT_P))  # chi2.isf


def _mirror_refine(
    coords: list[FloatArray],
    r: FloatArray,
    w: FloatArray | None,
    fixed2: FloatArray | None,
    sr: SrlsSolution,
    start: FloatArray,
    candidate: np.ndarray,
    reference_cost: FloatArray,
    chi2_scale: FloatArray | float,
    max_iterations: int,
    tol: FloatArray,
) -> tuple[np.ndarray, FloatArray, FloatArray, np.ndarray, np.ndarray]:
    """Refine the mirror start in the ``candidate`` columns where it may be competitive.

    Screened first (a refinement from a far start costs several iterations): the Gauss-Newton
    model at the start predicts its basin's minimum; only starts whose model step stays on the
    mirror side and whose predicted cost is less than ``SCREEN_CHI2`` (sigma^2 units) above
    ``reference_cost``, or less than ``SCREEN_RATIO`` times it, are refined. Returns the
    refined columns and their results.
    """
    cols = np.flatnonzero(candidate)
    if cols.size:
        # Gathering columns costs about as much as evaluating them: gather only a minority.
        if cols.size > candidate.size // 2:
            predicted, step = newton3d.gauss_newton_prediction(coords, r, w, fixed2, start)
            predicted, step = predicted[cols], step[:, cols]
        else:
            sub = _columns(coords, r, w, fixed2, cols)
            predicted, step = newton3d.gauss_newton_prediction(*sub, start[:, cols])
        reference = reference_cost[cols]
        scale = chi2_scale if np.ndim(chi2_scale) == 0 else np.asarray(chi2_scale)[cols]
        centre, normal = sr.centre[:, cols], sr.normal[:, cols]
        side = np.sum((start[:, cols] - centre) * normal, axis=0)
        stays = side * np.sum((start[:, cols] + step - centre) * normal, axis=0) > 0.0
        competitive = ((predicted - reference) * scale < SCREEN_CHI2) | (
            predicted < SCREEN_RATIO * reference
        )
        keep = stays & competitive
        cols, step = cols[keep], step[:, keep]
    k = start.shape[0]
    if not cols.size:
        empty = np.zeros(0)
        return cols, np.zeros((k, 0)), empty, np.zeros(0, np.int64), np.zeros(0, bool)
    sub = _columns(coords, r, w, fixed2, cols)
    # Start at the model's minimum: the mirror basin's minimum to first order.
    p2, cost2, nit2, conv2 = _refine(*sub, start[:, cols] + step, max_iterations, tol[cols])
    return cols, p2, cost2, nit2, conv2


def _columns(
    coords: list[FloatArray],
    r: FloatArray,
    w: FloatArray | None,
    fixed2: FloatArray | None,
    cols: np.ndarray,
) -> tuple[list[FloatArray], FloatArray, FloatArray | None, FloatArray | None]:
    return (
        [c[:, cols] for c in coords],
        r[:, cols],
        None if w is None else w[:, cols],
        None if fixed2 is None else fixed2[:, cols],
    )


def _least_squares(
    coords: list[FloatArray],
    r: FloatArray,
    w: FloatArray | None,
    fixed2: FloatArray | None,
    start: FloatArray,
    max_iterations: int,
) -> tuple[FloatArray, np.ndarray]:
    """scipy.optimize.least_squares (``lm``, analytic Jacobian) per problem."""
    k, size = start.shape
    out = np.empty((k, size))
    nit = np.zeros(size, dtype=np.int64)
    a_all = np.stack(coords, axis=-1)  # (N, m, k)
    for col in range(size):
        a = a_all[:, col, :]
        e2 = np.zeros(r.shape[0]) if fixed2 is None else fixed2[:, col]
        sw = np.ones(r.shape[0]) if w is None else np.sqrt(w[:, col])
        fit = least_squares(
            _residual,
            start[:, col],
            jac=_jacobian,
            args=(a, r[:, col], e2, sw),
            method="lm",
            max_nfev=100 * max_iterations,
        )
        out[:, col] = fit.x
        nit[col] = fit.nfev
    return out, nit


def _residual(
    p: FloatArray, a: FloatArray, r: FloatArray, e2: FloatArray, sw: FloatArray
) -> FloatArray:
    return sw * (np.sqrt(np.sum((p - a) ** 2, axis=1) + e2) - r)


def _jacobian(
    p: FloatArray, a: FloatArray, r: FloatArray, e2: FloatArray, sw: FloatArray
) -> FloatArray:
    offset = p - a
    d = np.maximum(np.sqrt(np.sum(offset**2, axis=1) + e2), 1e-12)
    return sw[:, None] * offset / d[:, None]
