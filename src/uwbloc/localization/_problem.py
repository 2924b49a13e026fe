"""Validation and internal layout of a batch of multilateration problems.

Public shapes are ``(..., N, 2)`` / ``(..., N)``. The kernels work on flat arrays laid out
``(N, B)`` (the sum over way-points is then a handful of contiguous row additions rather than a
strided reduction), in a *scaled frame*: every problem is centred on its way-points' centroid
and divided by its size ``s`` (the RMS of the way-points' distances from that centroid and of
the ranges). Every kernel tolerance is then relative, so a problem gives the same answer (in its
own units) at 1e-7 m and at 1e9 m, GPS-sized coordinates stay well conditioned, and nothing
overflows at 1e200 m.

Weights are normalised too: ``w_i = (sigma_ref / sigma_i)**2`` with ``sigma_ref`` the problem's
smallest sigma, so ``w`` lies in (0, 1] and a sigma of 1e-200 m neither overflows nor swamps
the others.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from uwbloc._validation import FloatArray, as_float_array, check_choice
from uwbloc.localization._kernels.newton import rowsum
from uwbloc.localization.result import Status

InvalidPolicy = Literal["auto", "raise", "flag"]

# Way-points whose spread is below this (relative to the problem's size) coincide.
DEGENERATE_RTOL = 1e-12
# Smallest/largest eigenvalue ratio of the way-points' scatter below which they are collinear.
COLLINEAR_RTOL = 1e-12
# Noise the default method's search assumes when no sigma is given, relative to the problem's
# size (Chunk.search_factor): 0.0025 is the default 0.1 m at 40 m.
SEARCH_SIGMA_RTOL = 0.0025
# Smallest normalised weight (sigma_ref / sigma)**2: keeps weights of wildly different sigma
# (1e-200 m beside 0.1 m) representable.
WEIGHT_FLOOR = 1e-150


@dataclass(frozen=True)
class Options:
    """Validated solver options (see :func:`uwbloc.localize`).

    ``tol`` is the step tolerance in the scaled frame's units *relative to the problem size*:
    ``None`` means the default ``DEFAULT_TOL_RTOL``; a user's ``tol_m`` in metres is converted
    per problem (:meth:`Chunk.tolerance`).
    """

    method: str
    max_iterations: int
    tol_m: float | None
    loss: str = "linear"
    f_scale_m: float | None = None
    outliers: str = "keep"
    estimate_bias: bool = False

    @property
    def plain(self) -> bool:
        """True for the plain least-squares fit (no robust loss, rejection or bias unknown)."""
        return self.loss == "linear" and self.outliers == "keep" and not self.estimate_bias


@dataclass
class Chunk:
    """Flat, centred, scaled problems.

    ``ax, ay, r, w`` are (N, m) in units of ``scale`` (m,) metres about ``centre`` (m, 2); ``w``
    is None for equal weights. The true weight of range i is ``w_i / sigma_ref**2``.
    """

    ax: FloatArray
    ay: FloatArray
    r: FloatArray
    w: FloatArray | None
    centre: FloatArray
    scale: FloatArray
    sigma_ref: FloatArray  # (m,) metres
    weighted: bool  # cost reported as sum ((d - r) / sigma)**2 rather than in m^2
    status: np.ndarray  # (m,) int flags known before solving
    range_var: FloatArray | None = None  # (N, m) range variance / var_ref**2 (per-axis EIV)
    anchor_var: FloatArray | None = None  # (2, N, m) per-axis way-point variance / var_ref**2
    var_ref: FloatArray | None = None  # (m,) metres: the sigma range_var and anchor_var are in

    @property
    def size(self) -> int:
        return int(self.r.shape[1])

    @property
    def chi2_factor(self) -> FloatArray:
        """Multiplies a scaled-frame cost ``sum w res**2`` into ``sum (res / sigma)**2``."""
        return np.square(self.scale / self.sigma_ref)

    @property
    def search_factor(self) -> FloatArray:
        """Like ``chi2_factor``, for the default method's search decisions only.

        With sigma given (weights), the search measures costs in its units. Without, the
        search assumes a noise of ``SEARCH_SIGMA_RTOL`` times the problem's size (0.1 m at the
        40 m of typical problems) instead of the default 0.1 m, so that which starts it tries,
        and so its answer, does not depend on the unit of length; the reported statistics
        (covariance, ``ambiguity_chi2``) still use the 0.1 m.
        """
        if self.weighted:
            return self.chi2_factor
        return np.full(self.size, 1.0 / (SEARCH_SIGMA_RTOL * SEARCH_SIGMA_RTOL))

    @property
    def cost_factor(self) -> FloatArray:
        """Multiplies a scaled-frame cost into the reported cost (chi^2 units, or m^2)."""
        return self.chi2_factor if self.weighted else np.square(self.scale)

    def tolerance(self, tol_m: float | None, default_rtol: float, floor_rtol: float) -> FloatArray:
        """Step tolerance per problem in scaled units (0 stays 0: fixed iterations)."""
        if tol_m is None:
            return np.full(self.size, default_rtol)
        if tol_m == 0.0:
            return np.zeros(self.size)
        return np.maximum(tol_m / self.scale, floor_rtol)


@dataclass
class Batch:
    """Validated problems, flat: anchors (B, N, 2), ranges and sigma (B, N).

    ``anchor_sigma`` is None, (B, N) (isotropic) or (B, N, 2) (per axis).
    """

    anchors: FloatArray
    ranges: FloatArray
    sigma: FloatArray | None
    batch_shape: tuple[int, ...]
    default_sigma_m: float
    anchor_sigma: FloatArray | None = None

    @property
    def size(self) -> int:
        return int(self.ranges.shape[0])

    @property
    def n_waypoints(self) -> int:
        return int(self.ranges.shape[1])

    def subset(self, rows: np.ndarray) -> Batch:
        """The problems ``rows`` as a flat batch of their own."""
        return Batch(
            self.anchors[rows],
            self.ranges[rows],
            None if self.sigma is None else self.sigma[rows],
            (len(rows),),
            self.default_sigma_m,
            None if self.anchor_sigma is None else self.anchor_sigma[rows],
        )

    def chunk(self, sl: slice) -> Chunk:
        """The internal (N, m) layout of problems ``sl``: centred, scaled, with their flags."""
        n = self.n_waypoints
        a = self.anchors[sl]
        ax = np.ascontiguousarray(a[:, :, 0].T)
        ay = np.ascontiguousarray(a[:, :, 1].T)
        r = np.ascontiguousarray(self.ranges[sl].T)
        s = None if self.sigma is None else np.ascontiguousarray(self.sigma[sl].T)
        sa = None if self.anchor_sigma is None else np.ascontiguousarray(self.anchor_sigma[sl].T)
        bad = _invalid(ax, ay, r, s, sa)
        status = np.where(bad, int(Status.INVALID_INPUT), 0).astype(np.int64)
        if np.any(bad):
            ax = np.where(bad, 0.0, ax)
            ay = np.where(bad, 0.0, ay)
            r = np.where(bad, 1.0, r)
            s = None if s is None else np.where(bad, 1.0, s)
            sa = None if sa is None else np.where(bad, 0.0, sa)
        centre_x = column_mean(ax, n)
        centre_y = column_mean(ay, n)
        ax -= centre_x
        ay -= centre_y
        scale = problem_scale((ax, ay), r)
        ax /= scale
        ay /= scale
        r = r / scale
        # Invalid problems were replaced by placeholders: their geometry means nothing.
        status |= np.where(bad, 0, _geometry_flags(ax, ay, r))
        chunk = Chunk(
            ax=ax,
            ay=ay,
            r=r,
            w=None,
            centre=np.stack([centre_x, centre_y], axis=-1),
            scale=scale,
            sigma_ref=np.full(r.shape[1], self.default_sigma_m),
            weighted=s is not None or sa is not None,
            status=status,
        )
        if chunk.weighted:
            _set_weights(chunk, self.default_sigma_m if s is None else s, sa)
        return chunk


def column_mean(column: FloatArray, n: int) -> FloatArray:
    """Mean of each (N, m) column; summed after dividing where the plain sum overflows."""
    with np.errstate(over="ignore", invalid="ignore"):
        centre = rowsum(column) / n
    lost = ~np.isfinite(centre)
    if np.any(lost):
        # Coordinates near the float maximum (~1e307 m): the sum of N of them is inf.
        centre[lost] = rowsum(column[:, lost] / n)
    return centre


def problem_scale(coords: Sequence[FloatArray], r: FloatArray) -> FloatArray:
    """Size of each centred problem: RMS of the way-point offsets and the ranges (1 if all 0).

    ``coords`` are the centred (N, m) coordinate columns (x, y, and z in 3-D), ``r`` the (N, m)
    ranges. Taken relative to the largest coordinate first, so that squaring neither
    overflows (1e200 m) nor underflows (1e-200 m).
    """
    n = r.shape[0]
    peak = _rowmax(r)
    for c in coords:
        peak = np.maximum(peak, _rowmax(np.abs(c)))
    peak = np.where(peak > 0, peak, 1.0)
    offsets = np.zeros_like(r)
    for c in coords:
        offsets = offsets + np.square(c / peak)
    br = r / peak
    scale = peak * np.sqrt(rowsum(offsets) / n + rowsum(br * br) / n)
    return np.where(scale > 0, scale, 1.0)


def _set_weights(chunk: Chunk, sigma: FloatArray | float, anchor_sigma: FloatArray | None) -> None:
    """Normalised weights ``(sigma_ref / sigma_eff)**2`` with the errors-in-variables variance.

    An isotropic way-point error (std ``sigma_a`` per axis) moves range i by ``u_i . delta_i``
    to first order, variance ``sigma_a**2`` whatever the direction ``u_i``: the effective range
    variance is ``sigma_r**2 + sigma_a**2``. Per-axis errors give ``sigma_r**2 + ux**2
    sigma_x**2 + uy**2 sigma_y**2``, which depends on the estimate: the isotropic mean is used
    first and the weights are re-evaluated at the estimate (``range_var``/``anchor_var``).
    """
    sigma_r = np.broadcast_to(np.asarray(sigma, dtype=float), chunk.r.shape)
    if anchor_sigma is None:
        effective = sigma_r
    elif anchor_sigma.ndim == 2:
        effective = np.hypot(sigma_r, anchor_sigma)
    else:
        effective = np.sqrt(sigma_r**2 + 0.5 * (anchor_sigma[0] ** 2 + anchor_sigma[1] ** 2))
    ref = np.min(effective, axis=0)
    # A problem whose every sigma is 0 (exact data) gets unit weights.
    ref = np.where(ref > 0, ref, 1.0)
    chunk.sigma_ref = ref
    # Floored so that a range 1e200 times less certain still breaks ties instead of vanishing.
    chunk.w = np.maximum(np.square(ref / np.where(effective > 0, effective, ref)), WEIGHT_FLOOR)
    if anchor_sigma is not None and anchor_sigma.ndim == 3:
        chunk.range_var = np.square(sigma_r / ref)
        chunk.anchor_var = np.square(anchor_sigma / ref)
        chunk.var_ref = ref


def _invalid(
    ax: FloatArray,
    ay: FloatArray,
    r: FloatArray,
    s: FloatArray | None,
    sa: FloatArray | None,
) -> np.ndarray:
    """Problems (columns) holding NaN/inf, a negative range or sigma, or a bad anchor sigma."""
    # One pass finds NaN/inf anywhere in a problem: they survive the sum.
    bad = not_finite(ax, ay, r) | (_rowmin(r) < 0)
    if s is not None:
        bad |= not_finite(s) | (_rowmin(s) <= 0)
    if sa is not None:
        flat = sa.reshape(-1, sa.shape[-1])
        bad |= not_finite(flat) | (np.min(flat, axis=0) < 0)
    return bad


def not_finite(*columns: FloatArray) -> np.ndarray:
    """Problems (columns) holding NaN or inf in any of ``columns`` (each (N, m))."""
    with np.errstate(over="ignore", invalid="ignore"):
        total = columns[0] if len(columns) == 1 else sum(columns[1:], columns[0])
        suspect = ~np.isfinite(rowsum(total))
    if np.any(suspect):
        # The fast sum also overflows for finite values near the float maximum: look again.
        cols = np.flatnonzero(suspect)
        suspect[cols] = ~np.all(
            np.logical_and.reduce([np.isfinite(c[:, cols]) for c in columns]), axis=0
        )
    return suspect


def prepare(
    anchors_m: ArrayLike,
    ranges_m: ArrayLike,
    sigma_m: ArrayLike | None,
    *,
    invalid: InvalidPolicy,
    default_sigma_m: float,
    anchor_sigma_m: ArrayLike | None = None,
) -> Batch:
    """Check shapes (and, when raising, values) and flatten the batch."""
    check_choice(invalid, "invalid", ("auto", "raise", "flag"))
    anchors = as_float_array(anchors_m, "anchors_m")
    ranges = as_float_array(ranges_m, "ranges_m")
    if anchors.ndim < 2 or anchors.shape[-1] != 2:
        # (..., N, 3) never gets here: localize() sends it to the 3-D path.
        raise ValueError(
            f"`anchors_m` must have shape (..., N, 2) or (..., N, 3), got {anchors.shape}"
        )
    n = anchors.shape[-2]
    if n < 3:
        raise ValueError(f"`anchors_m` needs at least 3 way-points per problem, got N = {n}")
    if ranges.shape != anchors.shape[:-1]:
        raise ValueError(
            f"`ranges_m` must have shape {anchors.shape[:-1]} to match `anchors_m` "
            f"{anchors.shape}, got {ranges.shape}"
        )
    batch_shape = ranges.shape[:-1]
    sigma = None
    if sigma_m is not None:
        sigma = broadcast_named(sigma_m, "sigma_m", ranges.shape, against="`ranges_m`").reshape(
            -1, n
        )
    anchor_sigma = None
    if anchor_sigma_m is not None:
        anchor_sigma = as_float_array(anchor_sigma_m, "anchor_sigma_m")
        if anchor_sigma.ndim >= 1 and anchor_sigma.shape[-1] == 2:
            anchor_sigma = broadcast_named(
                anchor_sigma, "anchor_sigma_m", anchors.shape, against="`ranges_m` or `anchors_m`"
            )
            anchor_sigma = anchor_sigma.reshape(-1, n, 2)
        else:
            anchor_sigma = broadcast_named(
                anchor_sigma, "anchor_sigma_m", ranges.shape, against="`ranges_m` or `anchors_m`"
            )
            anchor_sigma = anchor_sigma.reshape(-1, n)
    a = anchors.reshape(-1, n, 2)
    r = ranges.reshape(-1, n)
    if invalid == "raise" or (invalid == "auto" and not batch_shape):
        _raise_first_problem(a, r, sigma, anchor_sigma)
    else:
        # A sigma without batch axes of its own (a scalar, (N,), or (2,) per axis) is one value
        # shared by every problem: a bad one is a bad argument, not one bad problem to flag.
        _raise_bad_shared_sigma(sigma_m, anchor_sigma_m)
    return Batch(a, r, sigma, batch_shape, float(default_sigma_m), anchor_sigma)


def broadcast_named(
    value: ArrayLike, name: str, shape: tuple[int, ...], *, against: str = ""
) -> FloatArray:
    """``value`` as a float array broadcast to ``shape``, or a ``ValueError`` naming ``name``
    (and ``against``, what ``shape`` is the shape of)."""
    array = as_float_array(value, name)
    try:
        return np.broadcast_to(array, shape)
    except ValueError:
        raise ValueError(
            f"`{name}` with shape {array.shape} does not broadcast to {shape}"
            + (f" ({against})" if against else "")
        ) from None


def _rowmax(values: FloatArray) -> FloatArray:
    """Maximum over the way-point axis 0 of an (N, m) array."""
    high = np.maximum(values[0], values[1])
    for row in values[2:]:
        np.maximum(high, row, out=high)
    return high


def _rowmin(values: FloatArray) -> FloatArray:
    """Minimum over the way-point axis 0 of an (N, m) array."""
    low = np.minimum(values[0], values[1])
    for row in values[2:]:
        np.minimum(low, row, out=low)
    return low


def _raise_bad_shared_sigma(sigma_m: ArrayLike | None, anchor_sigma_m: ArrayLike | None) -> None:
    """Raise for a bad value in a sigma that has no batch axes (shared by every problem)."""
    shared_sigma = None
    if sigma_m is not None and np.ndim(sigma_m) <= 1:
        shared_sigma = as_float_array(sigma_m, "sigma_m")
    shared_anchor = None
    if anchor_sigma_m is not None:
        array = as_float_array(anchor_sigma_m, "anchor_sigma_m")
        if array.ndim <= 1 or (array.ndim == 2 and array.shape[-1] == 2):
            shared_anchor = array
    _raise_bad_sigma(shared_sigma, shared_anchor)


def _raise_first_problem(
    a: FloatArray, r: FloatArray, s: FloatArray | None, sa: FloatArray | None
) -> None:
    """Raise ``ValueError`` naming the first argument holding a bad value, if any."""
    if not np.all(np.isfinite(a)):
        raise ValueError("`anchors_m` must be finite; it holds NaN or inf")
    if not np.all(np.isfinite(r)):
        raise ValueError("`ranges_m` must be finite; it holds NaN or inf")
    if np.any(r < 0):
        raise ValueError(f"`ranges_m` must be >= 0; smallest value is {r.min():g}")
    _raise_bad_sigma(s, sa)


def _raise_bad_sigma(s: FloatArray | None, sa: FloatArray | None) -> None:
    if s is not None:
        if not np.all(np.isfinite(s)):
            raise ValueError("`sigma_m` must be finite; it holds NaN or inf")
        if np.any(s <= 0):
            raise ValueError(f"`sigma_m` must be > 0; smallest value is {s.min():g}")
    if sa is not None:
        if not np.all(np.isfinite(sa)):
            raise ValueError("`anchor_sigma_m` must be finite; it holds NaN or inf")
        if np.any(sa < 0):
            raise ValueError(f"`anchor_sigma_m` must be >= 0; smallest value is {sa.min():g}")


def _geometry_flags(ax: FloatArray, ay: FloatArray, r: FloatArray) -> np.ndarray:
    """DEGENERATE where all way-points coincide, COLLINEAR where they lie on one line.

    In the scaled frame, so both tests are relative to the problem's size.
    """
    n = ax.shape[0]
    sxx = rowsum(ax * ax) / n
    sxy = rowsum(ax * ay) / n
    syy = rowsum(ay * ay) / n
    mean = 0.5 * (sxx + syy)
    spread = np.sqrt(0.25 * (sxx - syy) ** 2 + sxy**2)
    largest, smallest = mean + spread, np.maximum(mean - spread, 0.0)
    degenerate = largest <= DEGENERATE_RTOL
    collinear = ~degenerate & (smallest <= COLLINEAR_RTOL * largest)
    return np.where(degenerate, int(Status.DEGENERATE), 0) | np.where(
        collinear, int(Status.COLLINEAR), 0
    )
