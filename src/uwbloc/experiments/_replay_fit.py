"""The replay's fit helpers: the slant-range bias (given or fitted), each residual's sigma, the
fit warning and the slant-domain fit."""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np
from scipy.optimize import least_squares

from uwbloc._validation import FloatArray, check_choice, check_positive_scalar
from uwbloc.io.flight_log import FlightLog
from uwbloc.io.flight_waypoints import LogWaypoints, Selection, log_waypoints
from uwbloc.localization.multilateration import localize
from uwbloc.localization.result import AMBIGUITY_CHI2, LocalizationResult, Status
from uwbloc.localization.uncertainty import DEFAULT_RANGE_SIGMA_M

#: ``FlightReplay.fit_warning`` is raised where the whole flight's residuals are typically
#: this many times their sigma (robust scale 1.4826 median |res / sigma|): well above the ~1.3
#: correlated GPS drift gives, well below a second node mixed in (~7) or a GPS glitch (~20).
MAX_RESIDUAL_SCALE = 2.5
#: ``FlightReplay.fit_warning`` is raised where more than this share of the log's rows were
#: dropped as range jumps (heavy NLOS drops under 1 %; two nodes' ranges interleaved, 41 %).
MAX_JUMPED_SHARE = 0.10
#: Largest range bias the fit may find before the log is refused (m): a calibrated DW1000's
#: antenna-delay residual and received-power bias are tens of centimetres (Decawave APS011),
#: an uncalibrated unit's up to about 2 m (a review replayed -1.8 m biases whose fits spread
#: to -2.03 m); a fitted offset beyond is the fit absorbing something else - ranges in another
#: unit, a barometer not zeroed on the ground, a GPS step - into a plausible-looking estimate.
MAX_ESTIMATED_BIAS_M = 3.0
#: Fewest way-points the range-bias fit (3 unknowns) accepts.
MIN_BIAS_WAYPOINTS = 10
#: With ``robust=True``, ``FlightReplay.fit_warning`` is raised where more than this share of
#: the ranges was rejected: NLOS on one range in ten rejects ~12 %, a second node interleaved
#: ~33 % (and then the fit may have kept the wrong node's).
MAX_REJECTED_SHARE = 0.25


def robust_residual_scale(estimate: LocalizationResult, sigma_m: FloatArray | None) -> float:
    """``1.4826 median |res_i / sigma_i|`` over the ranges the fit kept (0.1 m if None)."""
    res = np.asarray(estimate.residuals_m, dtype=float)
    given = DEFAULT_RANGE_SIGMA_M if sigma_m is None else sigma_m
    sigma = np.broadcast_to(np.asarray(given, dtype=float), res.shape)
    keep = np.asarray(estimate.inliers, dtype=bool).reshape(res.shape)
    return float(1.4826 * np.median(np.abs(res[keep] / sigma[keep]))) if keep.any() else 0.0


def fit_warning(estimate: LocalizationResult, scale: float, jumped_share: float = 0.0) -> str:
    """Empty when the whole-flight fit is plausible, else why it is suspect (many ranges
    dropped as jumps, too many outliers rejected, an ambiguous estimate, residuals far beyond
    their sigmas). ``jumped_share``: the log's rows dropped as range jumps, of all kept or so
    dropped."""
    if jumped_share > MAX_JUMPED_SHARE:
        return (
            f"POOR: {100 * jumped_share:.0f} % of the rows were dropped as range jumps (limit "
            f"{100 * MAX_JUMPED_SHARE:g} %), faster than the flight can change a range: ranges "
            "to two nodes interleaved, or a corrupt range column? The fit used the rest"
        )
    rejected = 1.0 - float(np.mean(np.asarray(estimate.inliers, dtype=bool)))
    if rejected > MAX_REJECTED_SHARE:
        return (
            f"POOR: {100 * rejected:.0f} % of the ranges were rejected as outliers (limit "
            f"{100 * MAX_REJECTED_SHARE:g} %): ranges to another node mixed in? The fit may "
            "have kept the wrong node's"
        )
    if int(np.asarray(estimate.status)) & Status.AMBIGUOUS:
        gap = float(np.asarray(estimate.ambiguity_chi2))
        east, north = np.asarray(estimate.alternative_position_m, dtype=float)
        return (
            f"AMBIGUOUS: a second position fits the ranges almost as well (chi-square gap "
            f"{gap:.1f}, below {AMBIGUITY_CHI2:g}), at east {east:.2f} m, north {north:.2f} m; "
            "the ellipse covers one of the two: the way-points do not surround the node (a "
            "take-off and landing only?)"
        )
    if scale <= MAX_RESIDUAL_SCALE:
        return ""
    return (
        f"POOR: the ranges miss the estimate by {scale:.1f} sigma typically (limit "
        f"{MAX_RESIDUAL_SCALE:g}): ranges to another node mixed in, a GPS or altitude "
        "reference off, NLOS (try robust=True / --robust), or sigmas too small"
    )


def estimate_slant_bias(wp: LogWaypoints, start_m: FloatArray, sigma_m: float) -> float:
    """A constant slant-range offset fitted with the node position (robust, 3 parameters).

    ``z_i = sqrt(|p - a_i|**2 + h_i**2) + b``: the slant range in 3-D with the barometric
    height, so way-points right above the node (whose ground projection is short) count too.
    Soft-L1 loss with scale ``3 sigma`` keeps NLOS outliers from dragging ``b``.
    """
    anchors = wp.waypoints.positions_m
    z, h = wp.slant_range_m, wp.height_m

    def residual(q: FloatArray) -> FloatArray:
        return np.sqrt(np.sum((q[:2] - anchors) ** 2, axis=1) + h * h) + q[2] - z

    fit = least_squares(
        residual,
        np.array([*np.asarray(start_m, dtype=float), 0.0]),
        loss="soft_l1",
        f_scale=3.0 * sigma_m,
    )
    if not fit.success or not np.all(np.isfinite(fit.x)):
        raise ValueError("the range-bias fit did not converge; pass a known `range_bias_m`")
    return float(fit.x[2])


def resolve_range_bias(
    log: FlightLog, range_bias_m: Any, select: Selection, slant_sigma_m: float, method: str
) -> float:
    """``replay_flight``'s ``range_bias_m`` as metres: given, or fitted (``"estimate"``, and
    ``"auto"`` for ``select="new-fix"`` with :data:`MIN_BIAS_WAYPOINTS` way-points or more).

    A fitted bias beyond :data:`MAX_ESTIMATED_BIAS_M` is a ``ValueError``.
    """
    if isinstance(range_bias_m, str) and range_bias_m in ("auto", "estimate"):
        every = log_waypoints(log, select=select, slant_sigma_m=slant_sigma_m, short_slant="clip")
        if range_bias_m == "auto":
            if select != "new-fix" or every.n_waypoints < MIN_BIAS_WAYPOINTS:
                return 0.0
        elif every.n_waypoints < MIN_BIAS_WAYPOINTS:
            raise ValueError(
                f"estimating the range bias needs at least {MIN_BIAS_WAYPOINTS} way-points; "
                f"{log.source!r} has {every.n_waypoints} (pass a known `range_bias_m`)"
            )
        first = localize(every.waypoints.positions_m, every.waypoints.ranges_m, method=method)
        bias = estimate_slant_bias(every, np.asarray(first.position_m), slant_sigma_m)
        if abs(bias) > MAX_ESTIMATED_BIAS_M:
            raise ValueError(
                f"{log.source!r}: the fitted range bias is {bias:+.2f} m, beyond "
                f"+-{MAX_ESTIMATED_BIAS_M:g} m (a DW1000's is centimetres to 2 m): ranges in "
                "another unit (mm vs m), a barometer not zeroed on the ground or a GPS step? "
                "Check the log, or pass a known `range_bias_m` to replay it"
            )
        return bias
    if isinstance(range_bias_m, int | float) and not isinstance(range_bias_m, bool):
        return float(range_bias_m)
    raise ValueError(f"`range_bias_m` must be a number or 'estimate', got {range_bias_m!r}")


def residual_sigma(
    select: str, sigma: FloatArray, fix_sigma_m: FloatArray | None, gps_sigma_m: float
) -> FloatArray:
    """Per way-point sigma of a whole-flight residual, as the fit weighted it (range and GPS)."""
    if select == "marked":
        given = DEFAULT_RANGE_SIGMA_M if fix_sigma_m is None else fix_sigma_m
        return np.broadcast_to(np.asarray(given, dtype=float), sigma.shape).copy()
    return np.hypot(sigma, gps_sigma_m / math.sqrt(2.0))


def slant_fit(
    anchors: FloatArray,
    slant_m: FloatArray,
    method: str,
    gps_sigma_m: float,
    baro_sigma_m: float,
    slant_sigma_m: float,
) -> LocalizationResult:
    """The slant-domain fit (node at height 0) as a ground (east, north) result."""
    axis = np.array([gps_sigma_m / math.sqrt(2.0)] * 2 + [baro_sigma_m])
    with np.errstate(all="ignore"):
        fit = localize(
            anchors,
            slant_m,
            method=method,
            sigma_m=slant_sigma_m,
            node_height_m=0.0,
            anchor_sigma_m=np.broadcast_to(axis, anchors.shape),
        )
    return replace(
        fit,
        position_m=fit.position_m[..., :2],
        covariance_m2=fit.covariance_m2[..., :2, :2],
        alternative_position_m=fit.alternative_position_m[..., :2],
    )


def check_fit_options(
    robust: bool, method: str, domain: str, baro_sigma_m: float, select: str
) -> None:
    """The checks of ``replay_flight``'s ``robust``, ``domain`` and ``baro_sigma_m``."""
    if not isinstance(robust, bool | np.bool_):
        raise TypeError(f"`robust` must be a bool, got {type(robust).__name__}")
    if robust and method != "newton":
        raise ValueError(f"`robust=True` needs method='newton', got {method!r}")
    check_choice(domain, "domain", ("ground", "slant"))
    check_positive_scalar(baro_sigma_m, "baro_sigma_m", allow_zero=True)
    if domain == "slant" and (select == "marked" or robust):
        raise ValueError("`domain='slant'` applies to select='new-fix' without `robust`")
