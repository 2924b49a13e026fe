"""Newton refinement of the Eq. 2 cost (Niculescu et al. 2022, Algorithm 1), batched.

Arrays use the internal ``(N, B)`` layout. Three update rules:

``"damped"`` (the library default)
    Newton step ``p <- p - H^-1 grad L``. Where the Hessian is not positive definite the step
    uses the Gauss-Newton matrix ``sum w u u^T`` instead (always positive semi-definite, so the
    direction descends), and a step that would raise the cost is retried shorter
    (backtracking), so the cost never increases and a finite input never produces NaN.
``"plain"``
    The paper's pipeline as it reproduces the paper's numbers: the plain Newton step every
    iteration, no acceptance test. Only a non-positive-definite Hessian is regularised (as
    above), since inverting it would otherwise produce inf/NaN.
``"literal"``
    Algorithm 1 read literally: ``alpha = H^-1 grad L`` then ``x <- x - alpha_1 dL/dx``,
    ``y <- y - alpha_2 dL/dy``. Kept only to document that this reading diverges
    (see ``docs/paper-readings.md``).

The gradient and Hessian below drop the common factor 2 of Eq. 2's derivatives; it cancels in
``H^-1 grad``.
"""

from __future__ import annotations

from typing import Any, Literal, NamedTuple, Protocol

import numpy as np

from uwbloc._validation import FloatArray

UpdateRule = Literal["damped", "plain", "literal"]


class CostModel(Protocol):
    """A cost other than Eq. 2 (robust loss, bias unknown): :class:`.losses.Model`."""

    def evaluate(
        self, ax: FloatArray, ay: FloatArray, r: FloatArray, w: FloatArray | None, x: Any, y: Any
    ) -> FloatArray: ...

    def take(self, keep: np.ndarray) -> CostModel: ...


_MIN_DISTANCE_M = 1e-12
# Smallest eigenvalue, relative to sum(w), below which the Hessian counts as not PD.
_PD_RTOL = 1e-6
# Robust losses: a Hessian that is not PD is shifted to a smallest eigenvalue of this fraction
# of its trace (see _step).
SHIFT_RTOL = 1e-3
# A ridge this small (relative to sum(w)) only guards the 2x2 solve against exact singularity.
_RIDGE_RTOL = 1e-12
# A trial may exceed the current cost by this rounding allowance and still be accepted.
_ACCEPT_RTOL = 1.0 + 1e-13
# Compact the working set once this share of its problems has converged.
_COMPACT_SHARE = 0.5
# A second start closer than this fraction of the smallest range to the first start's minimum
# lies in that minimum's basin (the cost bends on the scale of the range circles), so refining
# it again would only find the same point. Over 4e5 random problems the closest second start
# that led to a *different, better* minimum was at 0.096 of the smallest range: a 5x margin.
SAME_BASIN_RTOL = 0.02
# Two refined starts whose final costs differ by less than this (relative) found one minimum.
TIE_RTOL = 1e-9
#: Default step tolerance, relative to the problem's size (``_problem.problem_scale``): about
#: 1e-6 m for a 100 m problem. Newton converges quadratically, so the error left after that last
#: (applied) step is of the order of its square: machine precision.
DEFAULT_TOL_RTOL = 1e-8
# An explicit ``tol_m`` is floored at this fraction of the problem's size: below it a step is
# lost in rounding (a 1e9 m problem cannot resolve 1e-6 m steps), so it could never converge.
TOL_FLOOR_RTOL = 1e-13


def unit_offsets(
    ax: FloatArray, ay: FloatArray, x: FloatArray, y: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Distances ``d`` (N, m) from the way-points to (x, y), ``1 / d`` (floored at
    ``_MIN_DISTANCE_M``, so a way-point at (x, y) stays finite) and the unit vectors
    ``(ux, uy)`` along them."""
    dx = x - ax
    dy = y - ay
    d = np.sqrt(dx * dx + dy * dy)
    inv = 1.0 / np.maximum(d, _MIN_DISTANCE_M)
    return d, inv, dx * inv, dy * inv


def rowsum(values: FloatArray) -> FloatArray:
    """Sum over the way-point axis 0 of an (N, m) array.

    For the few way-points of a localisation, N - 1 contiguous row additions beat numpy's
    generic reduction by a wide margin.
    """
    if values.shape[0] > 16:
        return np.sum(values, axis=0)
    total = values[0] + values[1]
    for row in values[2:]:
        total += row
    return total


def row_argmin(values: FloatArray) -> np.ndarray:
    """``argmin`` over axis 0 of an (K, m) array, first index on ties.

    ``np.argmin(axis=0)`` walks the short axis with a stride, one problem at a time; K - 1
    contiguous row comparisons are several times faster for the few rows here.
    """
    best = values[0]
    index = np.zeros(values.shape[1], dtype=np.intp)
    for k in range(1, values.shape[0]):
        lower = values[k] < best
        best = np.minimum(best, values[k])
        index = np.where(lower, k, index)
    return index


def row_argmax(values: FloatArray) -> np.ndarray:
    """``argmax`` over axis 0 of an (K, m) array, first index on ties (see row_argmin)."""
    return row_argmin(-values)


# Rows of the state array kept per problem by ``refine``.
_X, _Y, _COST, _GX, _GY, _HXX, _HXY, _HYY, _GXX, _GXY, _GYY = range(11)
_STATE_ROWS = 11


def _evaluate(
    ax: FloatArray,
    ay: FloatArray,
    r: FloatArray,
    w: FloatArray | None,
    x: FloatArray,
    y: FloatArray,
) -> FloatArray:
    """State at (x, y): position, cost, gradient, Hessian and Gauss-Newton matrix, (11, m)."""
    out = np.empty((_STATE_ROWS, x.shape[0]))
    out[_X] = x
    out[_Y] = y
    d, inv, ux, uy = unit_offsets(ax, ay, x, y)
    res = d - r
    q = res * inv
    if w is not None:
        res_w = w * res
        wux, wuy, wq = w * ux, w * uy, w * q
    else:
        res_w, wux, wuy, wq = res, ux, uy, q
    out[_COST] = rowsum(res_w * res)
    out[_GX] = rowsum(res_w * ux)
    out[_GY] = rowsum(res_w * uy)
    uxx = wux * ux
    uxy = wux * uy
    uyy = wuy * uy
    out[_GXX] = rowsum(uxx)
    out[_GXY] = rowsum(uxy)
    out[_GYY] = rowsum(uyy)
    # Full Hessian: sum w [q I + (1 - q) u u^T] with q = (d - r)/d, i.e. the Gauss-Newton
    # matrix plus sum w q [[uy^2, -ux uy], [-ux uy, ux^2]] (as ux^2 + uy^2 = 1).
    sq = rowsum(wq)
    q_uyy = rowsum(q * uyy)
    out[_HXX] = out[_GXX] + q_uyy
    out[_HXY] = out[_GXY] - rowsum(q * uxy)
    out[_HYY] = out[_GYY] + sq - q_uyy
    return out


def cost_at(
    ax: FloatArray,
    ay: FloatArray,
    r: FloatArray,
    w: FloatArray | None,
    x: FloatArray,
    y: FloatArray,
) -> FloatArray:
    """Eq. 2 cost at (x, y) for each column, shape (m,)."""
    res = np.sqrt((x - ax) ** 2 + (y - ay) ** 2) - r
    return rowsum(res * res if w is None else w * res * res)


def residuals_and_information(
    ax: FloatArray,
    ay: FloatArray,
    r: FloatArray,
    w: FloatArray | None,
    fisher_w: FloatArray | float,
    x: FloatArray,
    y: FloatArray,
) -> tuple[FloatArray, ...]:
    """Residuals (N, m), cost (m,) and Fisher information ``sum fisher_w u u^T`` at (x, y)."""
    dx = x - ax
    dy = y - ay
    d = np.sqrt(dx * dx + dy * dy)
    res = d - r
    cost = rowsum(res * res if w is None else w * res * res)
    inv = np.where(d > 0, 1.0 / np.where(d > 0, d, 1.0), 0.0)
    ux = dx * inv
    uy = dy * inv
    wux = fisher_w * ux
    return res, cost, rowsum(wux * ux), rowsum(wux * uy), rowsum(fisher_w * uy * uy)


def _curvature(
    hxx: FloatArray,
    hxy: FloatArray,
    hyy: FloatArray,
    gxx: FloatArray,
    gxy: FloatArray,
    gyy: FloatArray,
    weight_sum: FloatArray,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The Hessian where it is PD, else the (always PSD) Gauss-Newton matrix."""
    pd = smallest_eigenvalue(hxx, hxy, hyy) > _PD_RTOL * weight_sum
    return np.where(pd, hxx, gxx), np.where(pd, hxy, gxy), np.where(pd, hyy, gyy)


def _solve(
    gx: FloatArray,
    gy: FloatArray,
    axx: FloatArray,
    axy: FloatArray,
    ayy: FloatArray,
    ridge: FloatArray,
) -> tuple[FloatArray, FloatArray]:
    """Step ``-(A + ridge I)^-1 g`` for 2x2 symmetric ``A``; 0 where singular."""
    a = axx + ridge
    c = ayy + ridge
    det = a * c - axy * axy
    safe = np.where(det > 0, det, 1.0)
    sx = np.where(det > 0, -(c * gx - axy * gy) / safe, 0.0)
    sy = np.where(det > 0, -(a * gy - axy * gx) / safe, 0.0)
    return sx, sy


def _step(
    state: FloatArray, weight_sum: FloatArray, rule: UpdateRule, shifted: bool = False
) -> tuple[FloatArray, FloatArray]:
    """The full step of ``rule`` at ``state`` (before any backtracking).

    ``shifted`` (robust losses): where the Hessian is not positive definite, shift it by just
    enough to make it so (``H + (SHIFT_RTOL trace - lambda_min) I``) instead of falling back to
    the IRLS matrix, whose steps crawl through the non-convex band where a range's residual
    crosses the loss's soft threshold.
    """
    gx, gy = state[_GX], state[_GY]
    ridge = _RIDGE_RTOL * weight_sum
    if rule == "literal":
        alpha_x, alpha_y = _solve(gx, gy, state[_HXX], state[_HXY], state[_HYY], ridge)
        # Algorithm 1 as printed: alpha = H^-1 grad, x <- x - alpha_1 dL/dx (sign in _solve).
        return alpha_x * gx, alpha_y * gy
    hxx, hxy, hyy = state[_HXX], state[_HXY], state[_HYY]
    if shifted:
        low = smallest_eigenvalue(hxx, hxy, hyy)
        shift = np.maximum(SHIFT_RTOL * (np.abs(hxx) + np.abs(hyy)) - 2.0 * low, 0.0)
        shift = np.where(low > _PD_RTOL * weight_sum, 0.0, shift)
        return _solve(gx, gy, hxx + shift, hxy, hyy + shift, ridge)
    axx, axy, ayy = _curvature(hxx, hxy, hyy, state[_GXX], state[_GXY], state[_GYY], weight_sum)
    return _solve(gx, gy, axx, axy, ayy, ridge)


class Refined(NamedTuple):
    """Outcome of :func:`refine` per problem."""

    x: FloatArray
    y: FloatArray
    cost: FloatArray
    nit: np.ndarray
    converged: np.ndarray
    state: FloatArray  # (11, B): the last evaluated state (see _evaluate)
    abandoned: np.ndarray | None = None  # stopped on entering ``home`` (see refine)

    @property
    def indefinite(self) -> np.ndarray:
        """True where the Hessian at the end is not positive definite (a saddle, a ridge)."""
        hxx, hxy, hyy = self.state[_HXX], self.state[_HXY], self.state[_HYY]
        return smallest_eigenvalue(hxx, hxy, hyy) <= 0.0


def smallest_eigenvalue(hxx: FloatArray, hxy: FloatArray, hyy: FloatArray) -> FloatArray:
    """Smallest eigenvalue of symmetric 2x2 matrices."""
    return 0.5 * (hxx + hyy) - np.sqrt(0.25 * (hxx - hyy) ** 2 + hxy * hxy)


def refine(
    ax: FloatArray,
    ay: FloatArray,
    r: FloatArray,
    w: FloatArray | None,
    x0: FloatArray,
    y0: FloatArray,
    *,
    max_iterations: int,
    tol: FloatArray,
    rule: UpdateRule = "damped",
    model: CostModel | None = None,
    home: tuple[FloatArray, ...] | None = None,
) -> Refined:
    """Refine starting points ``(x0, y0)`` (shape (B,)).

    Each iteration computes the step at the current point; a problem whose step is at most
    ``tol`` (shape (B,), in the scaled frame's units) long has converged and stops there (the
    step is not evaluated). Otherwise the trial point is evaluated (one iteration) and, for the
    damped rule, accepted only if the cost does not rise. ``model`` replaces Eq. 2 by a robust
    and/or bias-profiled cost (:class:`.losses.Model`). ``home = (x, y, jxx, jxy, jyy)``
    abandons a problem as soon as an accepted point enters the ellipse ``(p - home)^T J (p -
    home) < 1`` around a minimum already known (it would only find that one again).

    Returns
    -------
    Refined
        ``x, y, cost`` (B,); ``nit`` (B,), the trial points evaluated; ``converged`` (B,), the
        next step was at most ``tol`` long (and was taken unevaluated), or a rejected step was
        (the floating-point floor; with ``tol == 0`` only an exactly zero step); ``state``.
    """
    size = x0.shape[0]
    out = np.empty((_STATE_ROWS, size))
    out_nit = np.zeros(size, dtype=np.int64)
    out_conv = np.zeros(size, dtype=bool)
    ids = np.arange(size)
    weight_sum = np.full(size, float(r.shape[0])) if w is None else rowsum(w)
    evaluate = _evaluate if model is None else model.evaluate
    shifted = model is not None and getattr(model, "loss", "linear") != "linear"
    state = evaluate(ax, ay, r, w, np.asarray(x0, dtype=float), np.asarray(y0, dtype=float))
    scale = np.ones(size)
    nit = np.zeros(size, dtype=np.int64)
    finished = np.zeros(size, dtype=bool)
    abandoned = np.zeros(size, dtype=bool)
    out_abandoned = np.zeros(size, dtype=bool)
    tol2 = np.square(np.broadcast_to(tol, (size,)))
    for iteration in range(max_iterations + 1):
        sx, sy = _step(state, weight_sum, rule, shifted)
        newly = ~finished & (sx * sx + sy * sy <= tol2)
        if np.any(newly):
            # Converged: take the last, tiny step without evaluating it (the result's cost is
            # recomputed by the caller); it squares the remaining error.
            state[_X] += np.where(newly, sx, 0.0)
            state[_Y] += np.where(newly, sy, 0.0)
            finished |= newly
        n_finished = int(np.count_nonzero(finished))
        if n_finished == finished.shape[0] or iteration == max_iterations:
            break
        if n_finished >= _COMPACT_SHARE * finished.shape[0]:
            fin = ids[finished]
            out[:, fin] = state[:, finished]
            out_nit[fin], out_conv[fin] = nit[finished], ~abandoned[finished]
            out_abandoned[fin] = abandoned[finished]
            keep = ~finished
            ids = ids[keep]
            ax, ay, r = ax[:, keep], ay[:, keep], r[:, keep]
            w = None if w is None else w[:, keep]
            if model is not None:
                model = model.take(keep)
                evaluate = model.evaluate
            state, sx, sy = state[:, keep], sx[keep], sy[keep]
            scale, nit, weight_sum, tol2 = scale[keep], nit[keep], weight_sum[keep], tol2[keep]
            finished, abandoned = finished[keep], abandoned[keep]
            if home is not None:
                home = tuple(h[keep] for h in home)
        if rule == "damped":
            sx, sy = scale * sx, scale * sy
        trial = evaluate(ax, ay, r, w, state[_X] + sx, state[_Y] + sy)
        active = ~finished
        nit += active
        if rule == "damped":
            # Backtracking along the Newton (or Gauss-Newton) direction: a step that raises
            # the cost is retried at a quarter of its length; after a success the length grows
            # back. Unlike a Levenberg-Marquardt term this keeps the direction, which is what
            # crosses the long flat valleys of near-collinear geometry quickly.
            accept = (trial[_COST] <= state[_COST] * _ACCEPT_RTOL) & active
            scale = np.where(accept, np.minimum(2.0 * scale, 1.0), 0.25 * scale)
            # A rejected step no longer than tol_m: the cost cannot fall any further in
            # floating point (ill-conditioned problems reach this floor before tol_m).
            finished |= ~accept & active & (sx * sx + sy * sy <= tol2)
        else:
            accept = np.isfinite(trial[_COST]) & active
        np.copyto(state, trial, where=accept)
        if home is not None:
            hx, hy, jxx, jxy, jyy = home
            dx, dy = state[_X] - hx, state[_Y] - hy
            back = accept & (jxx * dx * dx + 2.0 * jxy * dx * dy + jyy * dy * dy < 1.0)
            abandoned |= back
            finished |= back
    out[:, ids] = state
    out_nit[ids], out_conv[ids] = nit, finished & ~abandoned
    out_abandoned[ids] = abandoned
    return Refined(out[_X], out[_Y], out[_COST], out_nit, out_conv, out, out_abandoned)
