"""``outliers="reject"``: drop ranges while the fit fails a chi-square test (batched).

After each fit the normalised residuals ``e_i / sigma_i`` of the ranges still in use are tested:
``T = sum (e_i / sigma_i)**2`` against the ``1 - OUTLIER_ALPHA`` quantile of chi-square with
``n - 2`` degrees of freedom (``n - 3`` with the bias unknown). Where ``T`` is too large and a
range can go (at least 3 stay, 4 with the bias), the range with the largest *standardised*
residual ``e_i sqrt(w_i) / sqrt(1 - h_i)`` goes (``h_i`` its leverage: a well-placed outlier pulls
the fit towards itself and hides in its own small residual; the leverage undoes that), and the
problem is solved again with the default method's full search. Rejected ranges get weight 0.
"""

from __future__ import annotations

import numpy as np
from scipy.special import chdtri

from uwbloc._validation import FloatArray
from uwbloc.localization._kernels import multistart as _multistart
from uwbloc.localization._kernels.losses import Model
from uwbloc.localization._kernels.multistart import Found
from uwbloc.localization._kernels.newton import row_argmax, rowsum
from uwbloc.localization._problem import Chunk
from uwbloc.localization.result import Status

#: False-alarm rate of the outlier test on one fit of clean Gaussian data.
OUTLIER_ALPHA = 1e-3
# Leverage is capped below 1 so that a range the fit cannot check at all is not divided by 0.
_MAX_LEVERAGE = 1.0 - 1e-9


def thresholds(n_max: int) -> FloatArray:
    """``chi2.isf(OUTLIER_ALPHA, dof)`` for dof = 0..n_max (inf for 0: nothing to test).

    ``scipy.special.chdtri`` is that quantile; importing ``scipy.stats`` would cost 0.7 s.
    """
    dof = np.arange(n_max + 1)
    return np.where(dof > 0, chdtri(np.maximum(dof, 1), OUTLIER_ALPHA), np.inf)


def _residuals(
    ax: FloatArray,
    ay: FloatArray,
    r: FloatArray,
    w: FloatArray,
    model: Model | None,
    x: FloatArray,
    y: FloatArray,
) -> FloatArray:
    if model is None:
        return np.sqrt((x - ax) ** 2 + (y - ay) ** 2) - r
    return model.residuals(ax, ay, r, w, x, y)[0]


def standardised(
    ax: FloatArray,
    ay: FloatArray,
    w: FloatArray,
    e: FloatArray,
    x: FloatArray,
    y: FloatArray,
    bias: bool,
) -> FloatArray:
    """``e_i sqrt(w_i) / sqrt(1 - h_i)`` with the leverages of the (weighted) linearised fit.

    ``h_i = w_i u_i^T J^-1 u_i`` with ``J = sum w u u^T``; with the bias unknown (a column of
    ones in the design, like a regression's intercept) ``h_i = w_i / S + w_i v_i^T K^-1 v_i``
    with ``S = sum w``, ``v_i = u_i - sum(w u) / S`` and ``K = sum w v v^T``.
    """
    dx, dy = x - ax, y - ay
    d = np.hypot(dx, dy)
    inv = np.where(d > 0, 1.0 / np.where(d > 0, d, 1.0), 0.0)
    ux, uy = dx * inv, dy * inv
    base: FloatArray | float = 0.0
    if bias:
        total = rowsum(w)
        total = np.where(total > 0, total, 1.0)
        ux = ux - rowsum(w * ux) / total
        uy = uy - rowsum(w * uy) / total
        base = w / total
    wux, wuy = w * ux, w * uy
    jxx, jxy, jyy = rowsum(wux * ux), rowsum(wux * uy), rowsum(wuy * uy)
    det = jxx * jyy - jxy * jxy
    ok = det > 1e-12 * np.square(jxx + jyy)
    safe = np.where(ok, det, 1.0)
    quad = (jyy * ux * ux - 2.0 * jxy * ux * uy + jxx * uy * uy) / safe
    leverage = base + np.where(ok, w * quad, 1.0)
    return e * np.sqrt(w) / np.sqrt(1.0 - np.minimum(leverage, _MAX_LEVERAGE))


def reject(
    chunk: Chunk,
    model: Model | None,
    found: Found,
    bias: bool,
    max_iterations: int,
    tol: FloatArray,
) -> None:
    """Test, drop the worst range, solve again, until the test passes (``found``, ``chunk.w``)."""
    assert chunk.w is not None
    n = chunk.r.shape[0]
    limit = thresholds(n)
    keep_at_least = 3 + int(bias)
    active = np.arange(chunk.size)
    for _ in range(n - keep_at_least):
        x, y = found.x[active], found.y[active]
        ax, ay, r, w = (
            chunk.ax[:, active],
            chunk.ay[:, active],
            chunk.r[:, active],
            chunk.w[:, active],
        )
        e = _residuals(ax, ay, r, w, None if model is None else model.take(active), x, y)
        inlier = w > 0
        count = np.sum(inlier, axis=0)
        statistic = np.sum(w * e * e, axis=0) * chunk.chi2_factor[active]
        fail = (statistic > limit[count - 2 - int(bias)]) & (count > keep_at_least)
        if not np.any(fail):
            return
        active = active[fail]
        ax, ay, w, e, inlier = ax[:, fail], ay[:, fail], w[:, fail], e[:, fail], inlier[:, fail]
        score = np.abs(standardised(ax, ay, w, e, x[fail], y[fail], bias))
        score = np.where(inlier, score, -1.0)
        worst = row_argmax(score)
        chunk.w[worst, active] = 0.0
        found.status[active] |= int(Status.OUTLIERS_REJECTED)
        again = _multistart.solve(
            chunk.ax[:, active],
            chunk.ay[:, active],
            chunk.r[:, active],
            chunk.w[:, active],
            None if model is None else model.take(active),
            found.status[active],
            max_iterations,
            tol[active],
            chunk.search_factor[active],
        )
        for name in ("x", "y", "cost", "converged", "status", "alt_x", "alt_y", "alt_cost"):
            getattr(found, name)[active] = getattr(again, name)
        found.nit[active] += again.nit
