"""The replay's whole-flight fit helpers: the slant-range bias and each residual's sigma."""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import least_squares

from uwbloc._validation import FloatArray
from uwbloc.io.flight_waypoints import LogWaypoints
from uwbloc.localization.uncertainty import DEFAULT_RANGE_SIGMA_M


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


def residual_sigma(
    select: str, sigma: FloatArray, fix_sigma_m: FloatArray | None, gps_sigma_m: float
) -> FloatArray:
    """Per way-point sigma of a whole-flight residual, as the fit weighted it (range and GPS)."""
    if select == "marked":
        given = DEFAULT_RANGE_SIGMA_M if fix_sigma_m is None else fix_sigma_m
        return np.broadcast_to(np.asarray(given, dtype=float), sigma.shape).copy()
    return np.hypot(sigma, gps_sigma_m / math.sqrt(2.0))
