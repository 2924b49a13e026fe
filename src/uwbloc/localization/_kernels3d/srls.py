"""Squared-range least squares (SR-LS) of Beck, Stoica & Li (2008, IEEE TSP 56(5), Sec. II).

SR-LS fits the *squared* ranges,

    min_p  sum_i w_i (|p - a_i|^2 - r_i^2)^2,

which is not the ML cost of Eq. 2 but, unlike it, can be minimised *globally* in closed form up
to a 1-D root. With ``y = (p, alpha)`` and ``alpha = |p|^2`` the residual is linear in ``y``,
``A y - b`` with rows ``A_i = (-2 a_i^T, 1)`` and ``b_i = r_i^2 - |a_i|^2``, and the problem
becomes the generalized trust-region subproblem (GTRS)

    min_y  ||A y - b||_W^2   subject to   y^T D y + 2 f^T y = 0,
    D = diag(I_d, 0),  f = (0, ..., 0, -1/2).

Its global minimiser is ``y(lam) = (A^T W A + lam D)^-1 (A^T W b - lam f)`` with ``lam`` the root
of ``phi(lam) = y^T D y + 2 f^T y`` in ``I = (-1 / lambda_1, inf)``, ``lambda_1`` the largest
eigenvalue of ``(A^T W A)^-1/2 D (A^T W A)^-1/2``; ``phi`` is strictly decreasing on ``I``, so
the root is unique (Beck et al., Sec. II, after More 1993). The weighted form replaces ``A, b``
by ``W^1/2 A, W^1/2 b``.

Implementation (all problems at once, internal ``(N, B)`` layout):

* Centring on the weighted centroid makes ``sum w a = 0``, so ``A^T W A = diag(4 S, sum w)`` with
  ``S = sum w a a^T`` the weighted scatter. In the eigenbasis ``S = Q diag(mu) Q^T`` the problem
  is a secular equation in ``s = lam + 4 mu_min > 0`` (``I`` is exactly ``s > 0``)::

      phi(s) = sum_k c_k^2 / (s + delta_k)^2 - (gamma + s) / (2 sum w),
      p(s) = sum_k c_k q_k / (s + delta_k),

  ``c = Q^T g``, ``g = -2 sum w b a``, ``delta_k = 4 (mu_k - mu_min)``, ``gamma = 2 sum w b -
  4 mu_min``.
* ``phi`` is convex and decreasing on ``s > 0``, so the root is found by Newton's method
  safeguarded by a bracket ``[lo, hi]`` (``phi(lo) > 0 > phi(hi)``) for all problems at once:
  see :func:`_root`. ``hi`` is a proven bound (``phi < 0`` there), ``lo = S_MIN_RTOL * 4
  mu_max``. The iteration starts at ``lam = 0`` (the unconstrained linear-LS point), which is
  the root for noise-free ranges; it stops once a step changes ``s`` by less than ``U_TOL``
  relative (the step is still taken: Newton squares the remaining error).
* ``phi(lo) <= 0`` is the GTRS *hard case* (``c_min = 0`` to working precision): anchors on one
  plane (3-D) or line (2-D). Then ``lam = -4 mu_min`` and the minimiser is ``p_rest +- e q_min``
  with ``e^2 = -phi_rest(0)``: two global minima, mirror images across the anchors' plane. Both
  are returned (the second as ``alternative``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from uwbloc._validation import FloatArray
from uwbloc.localization._kernels.newton import rowsum

# Lower end of the multiplier search, relative to 4 * mu_max (the scale of the secular
# equation's poles): roots below it are the hard case.
S_MIN_RTOL = 1e-14
# Stop once a Newton step changes s by less than this relative amount.
U_TOL = 1e-10
# Bound on the root iterations (the geometric-midpoint fallback alone would shrink a bracket
# spanning a factor 1e16 below a factor 4 in 6 steps; Newton then converges from the left).
MAX_ROOT_ITERATIONS = 60
# Fixed cyclic Jacobi sweeps for the 3x3 eigenproblem (quadratic convergence: 4 sweeps reach
# machine precision; checked against numpy.linalg.eigh in the tests).
JACOBI_SWEEPS = 4


@dataclass
class SrlsSolution:
    """SR-LS minimisers in the caller's frame, ``(d, B)`` each.

    ``alternative`` is the hard case's mirror minimiser (NaN elsewhere). ``linear`` is the
    unconstrained linear-LS point (``lam = 0``, the RB-MML analogue; NaN where ``S`` is
    singular). ``centre`` (``(d, B)``) and ``normal`` (``(d, B)``, unit) give the weighted
    best-fit plane (3-D) or line (2-D) of the anchors: the eigenvector of ``S``'s smallest
    eigenvalue. ``eigenvalues`` (``(d, B)``, ascending) are those of ``S``, ``weight_sum`` is
    ``sum w``; ``multiplier`` is ``lam``.
    """

    position: FloatArray
    alternative: FloatArray
    linear: FloatArray
    centre: FloatArray
    normal: FloatArray
    eigenvalues: FloatArray
    weight_sum: FloatArray
    multiplier: FloatArray
    hard: np.ndarray


# srls_weights' guards: the smallest sigma relative to a problem's largest range or sigma, and
# the smallest relative variance it inverts.
_RELATIVE_SIGMA_FLOOR = 1e-75
_VARIANCE_FLOOR = 1e-300


def srls_weights(r: FloatArray, sigma: FloatArray | float) -> FloatArray:
    """Weights making SR-LS approximate ML: ``1 / var(r_i^2)``, for ranges ``r`` of shape (N, B).

    For ``r = d + e``, ``e ~ N(0, sigma^2)``: ``var(r^2) = 4 d^2 sigma^2 + 2 sigma^4``; the
    measured ``r`` stands in for ``d``. (Equal-sigma problems get the 1/r^2 weighting of the
    literature, kept finite at r = 0.) The weights are returned up to a common factor per
    problem, which leaves the SR-LS minimiser unchanged.
    """
    # Only the weights' ratios matter to the minimiser: each problem's ranges and sigmas are
    # taken relative to its largest range or sigma, so every factor below is <= 1 and nothing
    # overflows at any scale or sigma (var = scale^4 * u^2 (4 rho^2 + 2 u^2)).
    s = np.broadcast_to(np.asarray(sigma, dtype=np.float64), r.shape)
    scale = np.maximum(np.max(s, axis=0), np.max(np.abs(r), axis=0))
    scale = np.where((scale > 0) & np.isfinite(scale), scale, 1.0)
    u = np.maximum(s / scale, _RELATIVE_SIGMA_FLOOR)
    rho = r / scale
    var = u * u * (4.0 * rho * rho + 2.0 * u * u)
    var = np.maximum(var, _VARIANCE_FLOOR)
    # Largest weight 1: SR-LS squares weighted sums, which would overflow at weights ~1e150.
    return np.min(var, axis=0) / var


def eig_sym2(sxx: FloatArray, sxy: FloatArray, syy: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Eigenvalues ``(2, B)`` ascending and eigenvectors ``(2, 2, B)`` (``[k]`` = k-th vector)."""
    mean = 0.5 * (sxx + syy)
    spread = np.sqrt(0.25 * (sxx - syy) ** 2 + sxy * sxy)
    angle = 0.5 * np.arctan2(2.0 * sxy, sxx - syy)  # major axis
    cos, sin = np.cos(angle), np.sin(angle)
    values = np.stack([mean - spread, mean + spread])
    vectors = np.stack([np.stack([-sin, cos]), np.stack([cos, sin])])
    return values, vectors


def eig_sym3(s: dict[tuple[int, int], FloatArray]) -> tuple[FloatArray, FloatArray]:
    """Cyclic Jacobi on symmetric 3x3 matrices given by their upper entries ``s[(i, j)]``.

    Returns eigenvalues ``(3, B)`` (in no particular order) and eigenvectors ``(3, 3, B)``
    (``[k]`` = the k-th one's components).
    """
    a = [[s[(min(i, j), max(i, j))].copy() for j in range(3)] for i in range(3)]
    size = a[0][0].shape[0]
    one, zero = np.ones(size), np.zeros(size)
    v = [[one if i == j else zero for j in range(3)] for i in range(3)]  # v[i][k]
    for _ in range(JACOBI_SWEEPS):
        for p, q, r in ((0, 1, 2), (0, 2, 1), (1, 2, 0)):
            apq = a[p][q]
            # tan of the rotation angle zeroing a_pq, the smaller root (Numerical Recipes'
            # formula multiplied through by 2 a_pq: no overflow for tiny a_pq, 0 when a_pq = 0).
            diff = a[q][q] - a[p][p]
            denom = np.abs(diff) + np.sqrt(diff * diff + 4.0 * apq * apq) + 1e-300
            t = np.copysign(2.0, diff) * apq / denom
            c = 1.0 / np.sqrt(t * t + 1.0)
            sn = t * c
            shift = t * apq
            a[p][p] = a[p][p] - shift
            a[q][q] = a[q][q] + shift
            a[p][q] = a[q][p] = zero
            arp, arq = a[r][p], a[r][q]
            a[r][p] = a[p][r] = c * arp - sn * arq
            a[r][q] = a[q][r] = sn * arp + c * arq
            for row in v:
                vip, viq = row[p], row[q]
                row[p] = c * vip - sn * viq
                row[q] = sn * vip + c * viq
    values = np.stack([a[0][0], a[1][1], a[2][2]])
    vectors = np.array([[v[i][k] for i in range(3)] for k in range(3)])  # [k][i]
    return values, vectors


def _secular(
    s: FloatArray, c2: FloatArray, delta: FloatArray, gamma: FloatArray, inv2w: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """``phi(s)`` and ``dphi/ds``."""
    value = -(gamma + s) * inv2w
    slope = -inv2w
    for k in range(c2.shape[0]):
        q = 1.0 / (s + delta[k])
        term = c2[k] * q * q
        value = value + term
        slope = slope - 2.0 * term * q
    return value, slope


def _root(
    c2: FloatArray,
    delta: FloatArray,
    gamma: FloatArray,
    inv2w: FloatArray,
    lo: FloatArray,
    f_lo: FloatArray,
    fp_lo: FloatArray,
    hi: FloatArray,
    s0: FloatArray,
) -> FloatArray:
    """Safeguarded Newton for the root of ``phi`` in ``(lo, hi)`` for every column.

    ``phi`` is convex and decreasing in ``s``, so a Newton step from a point left of the root
    stays left of it and moves towards it (monotone convergence), and one from the right lands
    left of the root. A Newton step that leaves the bracket is replaced by the step from the
    bracket's left end; where that makes less than a doubling of ``s`` while the bracket still
    spans a factor of 4 (close to the pole at ``s = 0``), by the bracket's geometric midpoint.
    """
    out = np.empty_like(s0)
    ids = np.arange(s0.shape[0])
    s, lo, hi = s0.copy(), lo.copy(), hi.copy()
    from_lo = lo - f_lo / fp_lo  # the Newton step from the bracket's left end
    finished = np.zeros(s.shape, dtype=bool)
    for _ in range(MAX_ROOT_ITERATIONS):
        f, fp = _secular(s, c2, delta, gamma, inv2w)
        newton = s - f / fp  # fp < 0 on s > 0
        left = f > 0.0
        lo = np.where(left, s, lo)
        hi = np.where(left, hi, s)
        from_lo = np.where(left, newton, from_lo)
        trial = np.where((newton > lo) & (newton < hi), newton, from_lo)
        slow = (trial < 2.0 * lo) & (hi > 4.0 * lo)
        if np.any(slow):
            trial = np.where(slow, np.sqrt(lo * hi), trial)
        trial = np.where(finished | (f == 0.0), s, trial)
        finished |= (np.abs(trial - s) <= U_TOL * s) | (hi - lo <= U_TOL * hi)
        s = trial
        n_finished = int(np.count_nonzero(finished))
        if n_finished == finished.size:
            break
        if n_finished >= 0.5 * finished.size:
            out[ids[finished]] = s[finished]
            keep = ~finished
            ids, s, lo, hi, from_lo = ids[keep], s[keep], lo[keep], hi[keep], from_lo[keep]
            c2, delta = c2[:, keep], delta[:, keep]
            gamma, inv2w = gamma[keep], inv2w[keep]
            finished = finished[keep]
    out[ids] = s
    return out


def squared_range_ls(
    coords: list[FloatArray], squared_ranges: FloatArray, w: FloatArray | None
) -> SrlsSolution:
    """SR-LS for every column of the ``(N, B)`` layout.

    Parameters
    ----------
    coords : list of d arrays, shape (N, B)
        Anchor coordinates (d = 2 or 3).
    squared_ranges : ndarray, shape (N, B)
        ``r_i^2``; may be negative (a slant range shorter than a known height difference).
    w : ndarray, shape (N, B), or None
        Weights (None: equal weights, Beck et al.'s unweighted SR-LS).
    """
    d = len(coords)
    n = squared_ranges.shape[0]
    wsum = np.full(squared_ranges.shape[1], float(n)) if w is None else rowsum(w)
    centre = np.stack([rowsum(c if w is None else w * c) / wsum for c in coords])
    a = [c - m for c, m in zip(coords, centre, strict=True)]
    b = squared_ranges - sum(ai * ai for ai in a)
    wb = b if w is None else w * b
    wa = a if w is None else [w * ai for ai in a]
    g = np.stack([-2.0 * rowsum(wb * ai) for ai in a])
    scatter = {(i, j): rowsum(wa[i] * a[j]) for i in range(d) for j in range(i, d)}
    if d == 2:
        mu, q = eig_sym2(scatter[(0, 0)], scatter[(0, 1)], scatter[(1, 1)])
    else:
        mu, q = eig_sym3(scatter)
    mu = np.maximum(mu, 0.0)  # rounding can make a zero eigenvalue slightly negative
    cols = np.arange(mu.shape[1])
    smallest = np.argmin(mu, axis=0)  # the pole of the secular equation; no full sort needed
    t = 4.0 * mu
    t_min = t[smallest, cols]
    c = np.einsum("kjb,jb->kb", q, g)
    delta = t - t_min
    gamma = 2.0 * rowsum(wb) - t_min
    inv2w = 0.5 / wsum
    t_max = np.max(t, axis=0)
    s_min = S_MIN_RTOL * np.where(t_max > 0.0, t_max, 1.0)
    c2 = c * c
    f_min, fp_min = _secular(s_min, c2, delta, gamma, inv2w)
    hard = f_min <= 0.0
    c2_norm = rowsum(c2)
    s_hi = 1.01 * np.maximum(np.maximum(-2.0 * gamma, np.cbrt(4.0 * wsum * c2_norm)), 2 * s_min)
    s0 = np.clip(t_min, s_min, s_hi)

    s = np.zeros_like(s_min)
    soft = np.flatnonzero(~hard)
    if soft.size:
        s[soft] = _root(
            c2[:, soft],
            delta[:, soft],
            gamma[soft],
            inv2w[soft],
            s_min[soft],
            f_min[soft],
            fp_min[soft],
            s_hi[soft],
            s0[soft],
        )
    normal = q[smallest, :, cols].T
    # Soft case: p = sum c_k q_k / (s + delta_k). Hard case (s = 0): the other terms, plus +-e
    # along the normal (its delta = 0 would divide by zero; its c is 0 to working precision).
    denom = s + delta
    if np.any(hard):
        pole = (np.arange(d)[:, None] == smallest) | (denom <= 0.0)
        denom = np.where(hard & pole, np.inf, denom)
    coef = c / denom
    offset = np.einsum("kb,kjb->jb", coef, q)
    alternative = np.full_like(offset, np.nan)
    if np.any(hard):
        rest = np.sum(coef * coef, axis=0)
        e = np.sqrt(np.maximum(gamma * inv2w - rest, 0.0))
        sign = np.where(c[smallest, cols] >= 0.0, 1.0, -1.0)
        up = offset + sign * e * normal
        down = offset - sign * e * normal
        offset = np.where(hard, up, offset)
        alternative = np.where(hard, down + centre, np.nan)
    with np.errstate(divide="ignore", invalid="ignore"):
        linear_coef = np.where(t > 0.0, c / np.where(t > 0.0, t, 1.0), np.nan)
    linear = np.einsum("kb,kjb->jb", linear_coef, q) + centre
    return SrlsSolution(
        position=offset + centre,
        alternative=alternative,
        linear=linear,
        centre=centre,
        normal=normal,
        eigenvalues=_ascending(mu),
        weight_sum=wsum,
        multiplier=s - t_min,
        hard=hard,
    )


def _ascending(mu: FloatArray) -> FloatArray:
    """Eigenvalues sorted along axis 0 (d = 2 or 3; min/max arithmetic beats np.sort here)."""
    if mu.shape[0] == 2:
        return np.stack([np.minimum(mu[0], mu[1]), np.maximum(mu[0], mu[1])])
    low = np.minimum(np.minimum(mu[0], mu[1]), mu[2])
    high = np.maximum(np.maximum(mu[0], mu[1]), mu[2])
    return np.stack([low, mu[0] + mu[1] + mu[2] - low - high, high])


def solve_ground(
    ax: FloatArray,
    ay: FloatArray,
    r: FloatArray,
    w: FloatArray | None,
    sigma_ref: FloatArray | float,
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """``method="srls"`` on the 2-D path's scaled chunk: ``(x, y)`` and the hard case's second
    minimiser ``(alt_x, alt_y)`` (collinear way-points; NaN elsewhere), each of shape (B,).

    ``w`` are that path's normalised weights ``(sigma_ref / sigma_i)**2`` (None: equal), and
    ``sigma_ref`` (B,) is in the chunk's units; the SR-LS weights follow from the sigmas.
    """
    sigma = sigma_ref if w is None else sigma_ref / np.sqrt(w)
    solution = squared_range_ls([ax, ay], r * r, srls_weights(r, sigma))
    (x, y), (alt_x, alt_y) = solution.position, solution.alternative
    return x, y, alt_x, alt_y
