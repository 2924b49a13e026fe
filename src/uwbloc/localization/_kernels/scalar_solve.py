"""The single-problem pipeline of "newton" and "paper" on the scalar kernels of :mod:`.scalar`.

:func:`_solve` repeats, for one problem with equal weights, what the batch path does in
:mod:`uwbloc.localization._problem` (centring, scaling, geometry flags), :mod:`.multistart` (the
default method's search, ambiguity and saddle escape) and :mod:`.pipeline` (the outputs), and
returns ``ok`` False on anything unusual (invalid values, coincident way-points, degenerate
geometry), for the batch path to solve and report.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from uwbloc._validation import as_float_array
from uwbloc.localization._kernels.multistart import (
    DISTINCT_FLOOR,
    FAR_CHI2,
    HOME_CHI2,
    MIRROR_FLATNESS,
    QUAD_RATIO,
    SCREEN_CHI2,
    VALLEY_CHI2,
    VALLEY_RATIO,
)
from uwbloc.localization._kernels.newton import (
    _PD_RTOL,
    DEFAULT_TOL_RTOL,
    SAME_BASIN_RTOL,
    TIE_RTOL,
    TOL_FLOOR_RTOL,
)
from uwbloc.localization._kernels.scalar import (
    COMPILED,
    _axis,
    _buffer,
    _cost,
    _flatness,
    _kernel,
    _pair,
    _refine,
    _triple,
    smallest_eigenvalue,
)
from uwbloc.localization._problem import COLLINEAR_RTOL, DEGENERATE_RTOL, SEARCH_SIGMA_RTOL
from uwbloc.localization.result import AMBIGUITY_CHI2, Status

_COLLINEAR = int(Status.COLLINEAR)
_DISJOINT = int(Status.CIRCLES_DISJOINT)
_FIXED = int(Status.FIXED_ITERATIONS)
_MAX_IT = int(Status.MAX_ITERATIONS)
_AMBIGUOUS = int(Status.AMBIGUOUS)
_FAIL = (False, 0.0, 0.0, 0.0, 0, 0, 0.0, 0.0, 0.0, math.nan, math.nan, math.nan)


@_kernel
def _merge(best: Any, alt: Any, other: Any, basin: float) -> None:
    """``multistart._merge`` for one problem, in place.

    ``best = [x, y, cost, nit, converged, hxx, hxy, hyy]``, ``alt = [x, y, cost]``,
    ``other`` a :func:`.scalar._refine` result.
    """
    ox, oy, oc, onit, oconv, oab = other[0], other[1], other[2], other[3], other[4], other[5]
    if oab:
        return
    bx, by, bc = best[0], best[1], best[2]
    tie = math.isfinite(bc) and abs(oc - bc) <= TIE_RTOL * (abs(bc) + abs(oc)) + 1e-300
    better = (oconv and not best[4] > 0.0) if tie else oc < bc
    dx, dy = ox - bx, oy - by
    distinct = math.sqrt(dx * dx + dy * dy) >= basin
    if better:
        lx, ly, lc = bx, by, bc
        sx, sy = alt[0] - ox, alt[1] - oy
        if math.sqrt(sx * sx + sy * sy) < basin:
            alt[2] = math.inf
    else:
        lx, ly, lc = ox, oy, oc
    if distinct and lc < alt[2]:
        alt[0], alt[1], alt[2] = lx, ly, lc
    if better:
        best[0], best[1], best[2], best[3] = ox, oy, oc, float(onit)
        best[4] = 1.0 if oconv else 0.0
        best[5], best[6], best[7] = other[6], other[7], other[8]


@_kernel
def _promising(quadratic: float, rise: float, misfit: float) -> bool:
    """``multistart.solve``'s test of a further start."""
    far = quadratic > FAR_CHI2 and rise < QUAD_RATIO * quadratic
    valley = quadratic > VALLEY_CHI2 and rise < VALLEY_RATIO * quadratic
    return rise < SCREEN_CHI2 + misfit and (far or valley)


@_kernel
def _search(
    ax: Any, ay: Any, rr: Any, n: int, max_iterations: int, tol: float, chi2: float
) -> tuple[bool, int, Any, Any]:
    """The default method (``multistart.solve``): ``(ok, status flags, best, alt)``."""
    status = 0
    i0, i1, i2 = _triple(ax, ay, n)
    cand_x = _buffer(6, 0.0)
    cand_y = _buffer(6, 0.0)
    cand_cost = _buffer(6, math.inf)
    cand_disjoint = _buffer(6, 0.0)
    for p in range(3):
        i = i0 if p < 2 else i1
        j = i1 if p == 0 else i2
        ok, x1, y1, x2, y2, disjoint = _pair(ax, ay, rr, i, j)
        if ok:
            cand_x[2 * p], cand_y[2 * p] = x1, y1
            cand_x[2 * p + 1], cand_y[2 * p + 1] = x2, y2
            cand_cost[2 * p] = _cost(ax, ay, rr, n, x1, y1)
            cand_cost[2 * p + 1] = _cost(ax, ay, rr, n, x2, y2)
            if not math.isfinite(cand_cost[2 * p]):
                cand_cost[2 * p] = math.inf
            if not math.isfinite(cand_cost[2 * p + 1]):
                cand_cost[2 * p + 1] = math.inf
            cand_disjoint[2 * p] = cand_disjoint[2 * p + 1] = 1.0 if disjoint else 0.0
    first = 0
    for k in range(1, 6):
        if cand_cost[k] < cand_cost[first]:
            first = k
    if not math.isfinite(cand_cost[first]):
        return False, 0, _buffer(8, 0.0), _buffer(3, 0.0)
    if cand_disjoint[first] > 0.0:
        status |= _DISJOINT
    none = _buffer(0, 0.0)
    one = _refine(ax, ay, rr, n, cand_x[first], cand_y[first], max_iterations, tol, True, none)
    x1, y1, c1 = one[0], one[1], one[2]
    best = _buffer(8, 0.0)
    best[0], best[1], best[2], best[3] = x1, y1, c1, float(one[3])
    best[4] = 1.0 if one[4] else 0.0
    best[5], best[6], best[7] = one[6], one[7], one[8]
    alt = _buffer(3, math.nan)
    alt[2] = math.inf
    rmin = math.inf
    for k in range(n):
        rmin = min(rmin, rr[k])
    basin = max(SAME_BASIN_RTOL * rmin, DISTINCT_FLOOR)
    jxx, jxy, jyy = one[9] * chi2, one[10] * chi2, one[11] * chi2
    home = _buffer(5, 0.0)
    home[0], home[1] = x1, y1
    home[2], home[3], home[4] = jxx / HOME_CHI2, jxy / HOME_CHI2, jyy / HOME_CHI2

    # (a) the best promising candidate, (b) the mirror image of p1 (flat way-points only).
    misfit = c1 * chi2
    second = -1
    for k in range(6):
        dx, dy = cand_x[k] - x1, cand_y[k] - y1
        quadratic = jxx * dx * dx + 2.0 * jxy * dx * dy + jyy * dy * dy
        rise = (cand_cost[k] - c1) * chi2
        if _promising(quadratic, rise, misfit):
            if second < 0 or cand_cost[k] < cand_cost[second]:
                second = k
    if second >= 0:
        two = _refine(
            ax, ay, rr, n, cand_x[second], cand_y[second], max_iterations, tol, True, home
        )
        _merge(best, alt, two, basin)
    if _flatness(ax, ay, n) < MIRROR_FLATNESS:
        vx, vy = _axis(ax, ay, n)
        along = x1 * vx + y1 * vy
        mx, my = 2.0 * along * vx - x1, 2.0 * along * vy - y1
        dx, dy = mx - x1, my - y1
        quadratic = jxx * dx * dx + 2.0 * jxy * dx * dy + jyy * dy * dy
        rise = (_cost(ax, ay, rr, n, mx, my) - c1) * chi2
        if _promising(quadratic, rise, misfit):
            mirror = _refine(ax, ay, rr, n, mx, my, max_iterations, tol, True, home)
            _merge(best, alt, mirror, basin)

    # A saddle (negative curvature) is left both ways along its eigenvector (_escape_saddles).
    a, b, c = best[5], best[6], best[7]
    lam = smallest_eigenvalue(a, b, c)
    if lam < -_PD_RTOL * float(n):
        if abs(lam - a) + abs(b) >= abs(lam - c) + abs(b):
            ex, ey = b, lam - a
        else:
            ex, ey = lam - c, b
        norm = math.sqrt(ex * ex + ey * ey)
        norm = norm if norm > 0 else 1.0
        ex, ey = ex / norm, ey / norm
        x, y = best[0], best[1]
        s2 = 0.0
        for k in range(n):
            dx, dy = x - ax[k], y - ay[k]
            d2 = dx * dx + dy * dy
            s2 += 1.0 / max(d2, 1e-24)
        t = math.sqrt(-2.0 * lam / s2)
        best[2] = math.inf
        for sign in (1.0, -1.0):
            esc = _refine(
                ax,
                ay,
                rr,
                n,
                x + sign * t * ex,
                y + sign * t * ey,
                max_iterations,
                tol,
                True,
                none,
            )
            _merge(best, alt, esc, basin)
    return True, status, best, alt


@_kernel
def _solve(
    xs: Any,
    ys: Any,
    rr: Any,
    residuals: Any,
    n: int,
    paper: bool,
    max_iterations: int,
    tol_m: float,
    sigma: float,
) -> tuple[bool, float, float, float, int, int, float, float, float, float, float, float]:
    """The whole single-problem pipeline; returns ``ok`` False to defer to the batch path.

    Writes the residuals (metres) into ``residuals`` and returns ``(ok, x, y, cost, nit,
    status, jxx, jxy, jyy, alt_x, alt_y, chi2_gap)``; ``(jxx, jxy, jyy)`` is the Fisher
    information for unit sigma, ``chi2_gap`` NaN where no alternative minimum was found.
    """
    total = 0.0
    rmin = math.inf
    for k in range(n):
        total += xs[k] + ys[k] + rr[k]
        rmin = min(rmin, rr[k])
    # NaN/inf anywhere survives the sum; the batch path then reports exactly what is wrong.
    if not math.isfinite(total) or rmin < 0:
        return _FAIL
    cx = 0.0
    cy = 0.0
    for k in range(n):
        cx += xs[k]
        cy += ys[k]
    cx /= n
    cy /= n
    # Centre and scale in place (the caller's buffers are copies), as _problem.Batch.chunk does.
    ax = xs
    ay = ys
    peak = 0.0
    for k in range(n):
        ax[k] = xs[k] - cx
        ay[k] = ys[k] - cy
        peak = max(peak, max(abs(ax[k]), max(abs(ay[k]), rr[k])))
    if not peak > 0:
        peak = 1.0
    spread_a = spread_r = 0.0
    for k in range(n):
        bx, by, br = ax[k] / peak, ay[k] / peak, rr[k] / peak
        spread_a += bx * bx + by * by
        spread_r += br * br
    scale = peak * math.sqrt(spread_a / n + spread_r / n)
    if not scale > 0:
        scale = 1.0
    sxx = sxy = syy = 0.0
    for k in range(n):
        ax[k] = ax[k] / scale
        ay[k] = ay[k] / scale
        rr[k] = rr[k] / scale
        sxx += ax[k] * ax[k]
        sxy += ax[k] * ay[k]
        syy += ay[k] * ay[k]
    sxx /= n
    sxy /= n
    syy /= n
    mean = 0.5 * (sxx + syy)
    spread = math.sqrt(0.25 * (sxx - syy) ** 2 + sxy * sxy)
    largest = mean + spread
    if largest <= DEGENERATE_RTOL:
        return _FAIL
    status = _COLLINEAR if max(mean - spread, 0.0) <= COLLINEAR_RTOL * largest else 0
    # Step tolerance in the scaled frame (Chunk.tolerance): < 0 means the relative default.
    if tol_m < 0:
        tol = DEFAULT_TOL_RTOL
    elif tol_m == 0.0:
        tol = 0.0
    else:
        tol = max(tol_m / scale, TOL_FLOOR_RTOL)
    ratio = scale / sigma
    chi2 = ratio * ratio
    none = _buffer(0, 0.0)
    alt_x = alt_y = alt_cost = math.nan
    if paper:
        ok, x1, y1, x2, y2, disjoint = _pair(ax, ay, rr, 0, 1)
        if not ok:
            return _FAIL
        if disjoint:
            status |= _DISJOINT
        if _cost(ax, ay, rr, n, x1, y1) <= _cost(ax, ay, rr, n, x2, y2):
            one = _refine(ax, ay, rr, n, x1, y1, max_iterations, tol, False, none)
        else:
            one = _refine(ax, ay, rr, n, x2, y2, max_iterations, tol, False, none)
        x, y, nit, converged = one[0], one[1], one[3], one[4]
    else:
        search = 1.0 / (SEARCH_SIGMA_RTOL * SEARCH_SIGMA_RTOL)  # Chunk.search_factor
        ok, flags, best, alt = _search(ax, ay, rr, n, max_iterations, tol, search)
        if not ok:
            return _FAIL
        status |= flags
        x, y, nit, converged = best[0], best[1], int(best[3]), best[4] > 0.0
        alt_x, alt_y, alt_cost = alt[0], alt[1], alt[2]
    if tol == 0.0:
        status |= _FIXED
    elif not converged:
        status |= _MAX_IT
    jxx = jxy = jyy = 0.0  # Fisher information for unit sigma (pipeline._outputs)
    cost = 0.0
    for k in range(n):
        ox = x - ax[k]
        oy = y - ay[k]
        dist = math.sqrt(ox * ox + oy * oy)
        res = dist - rr[k]
        cost += res * res
        residuals[k] = res * scale
        if dist > 0.0:
            inv = 1.0 / dist
            ux = ox * inv
            uy = oy * inv
            jxx += ux * ux
            jxy += ux * uy
            jyy += uy * uy
    gap = math.nan
    if math.isfinite(alt_cost):
        gap = max(alt_cost - cost, 0.0)
        gap = gap * chi2 if gap > 0 else 0.0
        if gap < AMBIGUITY_CHI2:
            status |= _AMBIGUOUS
            alt_x, alt_y = alt_x * scale + cx, alt_y * scale + cy
        else:
            alt_x = alt_y = math.nan
    else:
        alt_x = alt_y = math.nan
    px = x * scale + cx
    py = y * scale + cy
    if not (math.isfinite(px) and math.isfinite(py)):
        return _FAIL  # the batch path reports it (never a NaN success)
    return (
        True, px, py, cost * scale * scale, nit, status,
        jxx, jxy, jyy, alt_x, alt_y, gap,
    )  # fmt: skip


def solve_single(
    anchors: Any, ranges: Any, method: str, max_iterations: int, tol_m: float, sigma: float
) -> tuple[Any, ...] | None:
    """Solve one problem, or return None to defer to the batch path.

    Returns ``(position, cost, residuals, nit, status, fisher, alternative, chi2_gap)`` with the
    position in the caller's frame and ``fisher = (jxx, jxy, jyy)`` for unit sigma.
    """
    try:
        if isinstance(anchors, np.ndarray) and anchors.dtype == np.float64:
            if anchors.ndim != 2 or anchors.shape[1] != 2:
                return None
            xs_a, ys_a = anchors[:, 0], anchors[:, 1]
        else:
            # Lists etc.: the full boundary check (it rejects bools, strings, complex).
            pts = as_float_array(anchors, "anchors_m")
            if pts.ndim != 2 or pts.shape[1] != 2:
                return None
            xs_a, ys_a = pts[:, 0], pts[:, 1]
        rr_a = as_float_array(ranges, "ranges_m")
    except (TypeError, ValueError):
        return None
    n = rr_a.shape[0]
    if n < 3 or xs_a.shape[0] != n or rr_a.ndim != 1:
        return None
    if COMPILED:
        xs, ys, rr = xs_a.copy(), ys_a.copy(), rr_a.copy()
        residuals: Any = np.empty(n)
    else:
        xs, ys, rr = xs_a.tolist(), ys_a.tolist(), rr_a.tolist()
        residuals = [0.0] * n
    ok, x, y, cost, nit, status, jxx, jxy, jyy, alt_x, alt_y, gap = _solve(
        xs, ys, rr, residuals, n, method == "paper", max_iterations, tol_m, sigma
    )
    if not ok:
        return None
    return (x, y), cost, residuals, nit, status, (jxx, jxy, jyy), (alt_x, alt_y), gap
