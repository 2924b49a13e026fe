"""Plain-float fast path for one 2-D problem with the "newton" and "paper" methods.

A single problem is the common call on a drone (one node, a few way-points); in numpy it would
pay microseconds of per-call overhead for arrays of three elements. This module repeats the
batch algorithm of :mod:`uwbloc._two_circle` and :mod:`uwbloc._newton` with Python floats,
constant for constant, and returns ``None`` for anything unusual (invalid values, coincident
first way-points, degenerate geometry) so the caller takes the batch path, which handles and
reports those. ``tests/test_localize.py`` checks that both paths agree.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from uwbloc._newton import (
    _ACCEPT_RTOL,
    _MIN_DISTANCE_M,
    _PD_RTOL,
    _RIDGE_RTOL,
    SAME_BASIN_RTOL,
    TIE_RTOL,
)
from uwbloc._problem import COLLINEAR_RTOL, DEGENERATE_RTOL
from uwbloc._two_circle import COINCIDENT_RTOL, START_PAIRS
from uwbloc.result import Status

Point = tuple[float, float]


def _evaluate(
    ax: list[float], ay: list[float], r: list[float], x: float, y: float
) -> tuple[float, ...]:
    cost = gx = gy = gxx = gxy = gyy = sq = qxy = qyy = 0.0
    for axi, ayi, ri in zip(ax, ay, r, strict=True):
        dx = x - axi
        dy = y - ayi
        d = math.sqrt(dx * dx + dy * dy)
        inv = 1.0 / (d if d > _MIN_DISTANCE_M else _MIN_DISTANCE_M)
        ux = dx * inv
        uy = dy * inv
        res = d - ri
        q = res * inv
        cost += res * res
        gx += res * ux
        gy += res * uy
        uxx = ux * ux
        uxy = ux * uy
        uyy = uy * uy
        gxx += uxx
        gxy += uxy
        gyy += uyy
        sq += q
        qxy += q * uxy
        qyy += q * uyy
    # As _newton._evaluate: H = Gauss-Newton + sum q [[uy^2, -ux uy], [-ux uy, ux^2]].
    return cost, gx, gy, gxx + qyy, gxy - qxy, gyy + sq - qyy, gxx, gxy, gyy


def _cost(
    ax: list[float], ay: list[float], r: list[float], x: float, y: float, skip: tuple[int, ...] = ()
) -> float:
    total = 0.0
    for k, (axi, ayi, ri) in enumerate(zip(ax, ay, r, strict=True)):
        if k in skip:
            continue
        res = math.sqrt((x - axi) ** 2 + (y - ayi) ** 2) - ri
        total += res * res
    return total


def _refine(
    ax: list[float],
    ay: list[float],
    r: list[float],
    x: float,
    y: float,
    max_iterations: int,
    tol_m: float,
    damped: bool,
) -> tuple[float, float, float, int, bool]:
    """Same loop as ``_newton.refine``: step, stop if short, else evaluate and accept."""
    n = float(len(r))
    ridge = _RIDGE_RTOL * n
    cost, gx, gy, hxx, hxy, hyy, gxx, gxy, gyy = _evaluate(ax, ay, r, x, y)
    scale = 1.0
    nit = 0
    tol2 = tol_m * tol_m
    for iteration in range(max_iterations + 1):
        mean = 0.5 * (hxx + hyy)
        smallest = mean - math.sqrt(0.25 * (hxx - hyy) ** 2 + hxy * hxy)
        if smallest > _PD_RTOL * n:
            a, b, c = hxx + ridge, hxy, hyy + ridge
        else:
            a, b, c = gxx + ridge, gxy, gyy + ridge
        det = a * c - b * b
        if det > 0:
            sx = -(c * gx - b * gy) / det
            sy = -(a * gy - b * gx) / det
        else:
            sx = sy = 0.0
        if sx * sx + sy * sy <= tol2:
            return x + sx, y + sy, cost, nit, True
        if iteration == max_iterations:
            break
        if damped:
            sx, sy = scale * sx, scale * sy
        trial = _evaluate(ax, ay, r, x + sx, y + sy)
        nit += 1
        if damped:
            accept = trial[0] <= cost * _ACCEPT_RTOL
            scale = min(2.0 * scale, 1.0) if accept else 0.25 * scale
            if not accept and sx * sx + sy * sy <= tol2:
                return x, y, cost, nit, True
        else:
            accept = math.isfinite(trial[0])
        if accept:
            x, y = x + sx, y + sy
            cost, gx, gy, hxx, hxy, hyy, gxx, gxy, gyy = trial
    return x, y, cost, nit, False


def _pair_candidates(
    ax: list[float], ay: list[float], r: list[float], i: int, j: int
) -> tuple[Point, Point, bool] | None:
    """Intersections of circles i and j (see ``_two_circle.candidates``); None if coincident."""
    r1, r2 = r[i], r[j]
    dx, dy = ax[j] - ax[i], ay[j] - ay[i]
    d = math.sqrt(dx * dx + dy * dy)
    if d <= COINCIDENT_RTOL * (r1 + r2 + 1.0):
        return None
    ex, ey = dx / d, dy / d
    along = (r1 * r1 - r2 * r2 + d * d) / (2.0 * d)
    h2 = r1 * r1 - along * along
    disjoint = h2 < 0.0
    if disjoint:
        if r1 + r2 < d:
            t = 0.5 * (r1 + d - r2)
        elif r1 >= r2:
            t = 0.5 * (r1 + r2 + d)
        else:
            t = -0.5 * (r1 + r2 - d)
        h = 0.0
    else:
        t, h = along, math.sqrt(h2)
    mx, my = ax[i] + t * ex, ay[i] + t * ey
    return (mx - h * ey, my + h * ex), (mx + h * ey, my - h * ex), disjoint


def solve_single(
    anchors: Any, ranges: Any, method: str, max_iterations: int, tol_m: float
) -> tuple[Point, float, list[float], int, int, tuple[float, float, float]] | None:
    """Solve one problem, or return None to defer to the batch path.

    Returns ``(position, cost, residuals, nit, status, fisher)`` with the position in the
    caller's frame and ``fisher = (jxx, jxy, jyy)`` the Fisher information for unit sigma.
    """
    try:
        if isinstance(anchors, np.ndarray) and anchors.dtype == np.float64:
            if anchors.ndim != 2 or anchors.shape[1] != 2:
                return None
            flat = anchors.ravel().tolist()
            xs, ys = flat[0::2], flat[1::2]
        else:
            pts = [tuple(p) for p in anchors]
            if any(len(p) != 2 for p in pts):
                return None
            xs = [float(p[0]) for p in pts]
            ys = [float(p[1]) for p in pts]
        rr = [float(v) for v in (ranges.tolist() if hasattr(ranges, "tolist") else ranges)]
    except (TypeError, ValueError, IndexError):
        return None
    n = len(rr)
    if n < 3 or len(xs) != n:
        return None
    # NaN/inf anywhere survives the sum; the batch path then reports exactly what is wrong.
    if not math.isfinite(sum(xs) + sum(ys) + sum(rr)) or min(rr) < 0:
        return None
    cx = sum(xs) / n
    cy = sum(ys) / n
    ax = [v - cx for v in xs]
    ay = [v - cy for v in ys]
    sxx = sxy = syy = 0.0
    for u, v in zip(ax, ay, strict=True):
        sxx += u * u
        sxy += u * v
        syy += v * v
    sxx, sxy, syy = sxx / n, sxy / n, syy / n
    mean = 0.5 * (sxx + syy)
    spread = math.sqrt(0.25 * (sxx - syy) ** 2 + sxy * sxy)
    largest = mean + spread
    if largest <= DEGENERATE_RTOL * (max(rr) ** 2 + 1.0):
        return None
    status = int(Status.COLLINEAR) if max(mean - spread, 0.0) <= COLLINEAR_RTOL * largest else 0

    if method == "paper":
        pair = _pair_candidates(ax, ay, rr, 0, 1)
        if pair is None:
            return None
        c1, c2, disjoint = pair
        if disjoint:
            status |= int(Status.CIRCLES_DISJOINT)
        start = c1 if _evaluate(ax, ay, rr, *c1)[0] <= _evaluate(ax, ay, rr, *c2)[0] else c2
        best = _refine(ax, ay, rr, *start, max_iterations, tol_m, damped=False)
    else:
        # As _two_circle.start_points and localize._solve_newton.
        found: list[tuple[float, int, Point, bool]] = []
        for k, (i, j) in enumerate(START_PAIRS):
            pair = _pair_candidates(ax, ay, rr, i, j)
            if pair is not None:
                # An intersection point fits circles i and j exactly: only the others cost.
                skip = () if pair[2] else (i, j)
                for m, point in enumerate(pair[:2]):
                    found.append((_cost(ax, ay, rr, *point, skip), 2 * k + m, point, pair[2]))
        if not found:
            return None
        found.sort(key=lambda item: (item[0], item[1]))
        if found[0][3]:
            status |= int(Status.CIRCLES_DISJOINT)
        best = _refine(ax, ay, rr, *found[0][2], max_iterations, tol_m, damped=True)
        if len(found) > 1:
            sx, sy = found[1][2]
            if math.hypot(sx - best[0], sy - best[1]) >= SAME_BASIN_RTOL * min(rr):
                second = _refine(ax, ay, rr, sx, sy, max_iterations, tol_m, damped=True)
                tie = abs(second[2] - best[2]) <= TIE_RTOL * (best[2] + second[2]) + 1e-300
                if (second[4] and not best[4]) if tie else second[2] < best[2]:
                    best = second
    x, y, cost, nit, converged = best
    if tol_m == 0.0:
        status |= int(Status.FIXED_ITERATIONS)
    elif not converged:
        status |= int(Status.MAX_ITERATIONS)
    residuals = []
    jxx = jxy = jyy = 0.0  # Fisher information for unit sigma (uncertainty.py)
    for a, b, ri in zip(ax, ay, rr, strict=True):
        ox, oy = x - a, y - b
        dist = math.sqrt(ox * ox + oy * oy)
        residuals.append(dist - ri)
        if dist > 0.0:
            ux, uy = ox / dist, oy / dist
            jxx += ux * ux
            jxy += ux * uy
            jyy += uy * uy
    return (x + cx, y + cy), cost, residuals, nit, status, (jxx, jxy, jyy)
