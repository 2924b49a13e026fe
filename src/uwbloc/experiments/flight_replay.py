"""Replay a flight log: localise its node from the whole flight and window by window.

:func:`replay_flight` takes a :class:`~uwbloc.io.flight_log.FlightLog`, picks its way-points
(:func:`~uwbloc.io.flight_waypoints.log_waypoints`: one per new GPS fix while airborne, ENU from
the take-off point, slant -> ground with the barometer) and localises the node

* from the whole flight (every way-point), and
* window by window: every run of N way-points the flight policy would have used
  (:mod:`uwbloc.experiments._replay_windows`), FWF's Fig. 12-13 analysis of its field flight.

Error model. Each estimate is :func:`~uwbloc.localize`'s (Newton on Eq. 2, the ranges weighted
by their ground sigma - the slant sigma carried through the projection - and each fix's own GPS
error as errors-in-variables, ``anchor_sigma_m = gps_sigma_m / sqrt(2)`` per axis). GPS errors
also *drift* (a u-blox fix wanders over minutes): relative to the take-off fix, the origin of
the frame and of the truth, every way-point of a window - or of the whole flight - shares an
offset that moves the estimate by itself. The reported covariance adds it, ``gps_sigma_m**2 I``;
with FWF's 0.6 m GPS RMSE (0.42 m per axis) the offset between two fixes minutes apart has about
0.6 m per axis, the default. ``range_bias_m="estimate"`` first fits a constant slant-range offset
(``z = |p - a| (3-D, with the barometric height) + b``, robust soft-L1 loss against NLOS
outliers) to the whole flight and removes it from every range: FWF's field ranges read ~0.5 m
short, which the ground projection amplifies near the node.

A window's alpha sum is measured at the whole-flight estimate (no oracle). With a known truth
(``truth_ahead_m``: the node that far ahead of the drone's heading on the ground, as FWF placed
it 1.1 m ahead) the replay reports each error and whether the truth lies inside the estimate's
95 % ellipse (Mahalanobis distance squared <= ``-2 ln 0.05 = 5.99``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from uwbloc._validation import FloatArray, check_int, check_positive_scalar
from uwbloc.experiments._replay_fit import (
    MAX_ESTIMATED_BIAS_M,
    MAX_REJECTED_SHARE,
    MAX_RESIDUAL_SCALE,
    MIN_BIAS_WAYPOINTS,
    check_fit_options,
    estimate_slant_bias,
    fit_warning,
    residual_sigma,
    resolve_range_bias,
    robust_residual_scale,
    slant_fit,
)
from uwbloc.experiments._replay_windows import alpha_sums_deg, error_by_alpha_sum, policy_windows
from uwbloc.io.flight_log import FlightLog
from uwbloc.io.flight_waypoints import LogWaypoints, log_track_m, log_waypoints
from uwbloc.localization.multilateration import ROBUST_UWB, localize
from uwbloc.localization.result import LocalizationResult
from uwbloc.localization.uncertainty import DEFAULT_RANGE_SIGMA_M

__all__ = [
    "CHI2_95_2D",
    "DEFAULT_BARO_SIGMA_M",
    "DEFAULT_GPS_SIGMA_M",
    "MAX_ESTIMATED_BIAS_M",
    "MAX_REJECTED_SHARE",
    "MAX_REPLAY_WAYPOINTS",
    "MAX_RESIDUAL_SCALE",
    "MIN_BIAS_WAYPOINTS",
    "FlightReplay",
    "estimate_slant_bias",
    "replay_flight",
]

#: Per-axis GPS error of a fix relative to the take-off fix (FWF Sec. 5.2: RMSE 0.6 m a fix).
DEFAULT_GPS_SIGMA_M = 0.6
#: Barometric height error of a fix for ``domain="slant"`` (0.1 m: an MS5611's resolution).
DEFAULT_BARO_SIGMA_M = 0.1
#: 95 % quantile of the chi-square distribution with 2 degrees of freedom: -2 ln(0.05).
CHI2_95_2D = -2.0 * math.log(0.05)
#: Largest window size accepted.
MAX_REPLAY_WAYPOINTS = 50


@dataclass(frozen=True, eq=False)
class FlightReplay:
    """What :func:`replay_flight` found (see the module docstring).

    Attributes
    ----------
    log : FlightLog
    waypoints : LogWaypoints
    estimate : LocalizationResult
        The whole flight's fix (single problem).
    covariance_m2 : ndarray, shape (2, 2)
        Its covariance, GPS drift included.
    latitude_deg, longitude_deg : float
    range_bias_m : float
        The slant offset removed from every range (0 unless given or estimated).
    window_index : ndarray of int, shape (W, N)
        Way-point indices of each window.
    windows : LocalizationResult
        The windows' fixes (batch of W).
    window_covariance_m2 : ndarray, shape (W, 2, 2)
    window_alpha_sum_deg : ndarray, shape (W,)
    truth_m : ndarray, shape (2,), or None
    options : dict
        The arguments of the replay.
    residual_sigma_m : ndarray, shape (n,), or None
        Each whole-flight residual's sigma as the fit weighted it (range and GPS error), for
        :attr:`residual_scale`; None: 0.1 m.
    """

    log: FlightLog
    waypoints: LogWaypoints
    estimate: LocalizationResult
    covariance_m2: FloatArray
    latitude_deg: float
    longitude_deg: float
    range_bias_m: float
    window_index: np.ndarray
    windows: LocalizationResult
    window_covariance_m2: FloatArray
    window_alpha_sum_deg: FloatArray
    truth_m: FloatArray | None
    options: dict[str, Any] = field(default_factory=dict)
    residual_sigma_m: FloatArray | None = None

    @property
    def n_windows(self) -> int:
        return int(self.window_index.shape[0])

    @property
    def residual_scale(self) -> float:
        """Robust scale of the whole flight's residuals in units of their sigma (~1 when the
        ranges fit as stated): ``1.4826 median |res_i / sigma_i|``, over the ranges kept."""
        return robust_residual_scale(self.estimate, self.residual_sigma_m)

    @property
    def fit_warning(self) -> str:
        """Empty when the ranges fit, else why the whole-flight estimate is suspect."""
        jumped = self.log.dropped_rows.get("range_jump", 0)
        return fit_warning(
            self.estimate, self.residual_scale, jumped / max(self.log.n_rows + jumped, 1)
        )

    @property
    def error_m(self) -> float | None:
        if self.truth_m is None:
            return None
        return float(np.hypot(*(np.asarray(self.estimate.position_m) - self.truth_m)))

    @property
    def window_error_m(self) -> FloatArray | None:
        if self.truth_m is None:
            return None
        return np.hypot(*(np.asarray(self.windows.position_m) - self.truth_m).T)

    @property
    def window_inside_95(self) -> np.ndarray | None:
        """Whether the truth lies inside each window's 95 % ellipse."""
        if self.truth_m is None:
            return None
        return _inside_95(
            np.asarray(self.windows.position_m) - self.truth_m, self.window_covariance_m2
        )

    @property
    def inside_95(self) -> bool | None:
        if self.truth_m is None:
            return None
        offset = np.asarray(self.estimate.position_m) - self.truth_m
        return bool(_inside_95(offset[None], self.covariance_m2[None])[0])

    @property
    def track_m(self) -> FloatArray:
        """Distinct GPS fixes of the whole log, east/north of the replay's origin, (F, 2)."""
        return log_track_m(self.log, self.waypoints.frame)

    @property
    def waypoints_m(self) -> FloatArray:
        return self.waypoints.waypoints.positions_m

    def error_table(self) -> list[dict[str, Any]]:
        """Windows binned by alpha sum with their mean/median error (needs the truth)."""
        if self.truth_m is None:
            raise ValueError("the error table needs the truth (`truth_ahead_m`)")
        assert self.window_error_m is not None and self.window_inside_95 is not None
        return error_by_alpha_sum(
            self.window_alpha_sum_deg,
            self.window_error_m,
            self.window_inside_95,
            np.asarray(self.windows.success, dtype=bool).reshape(-1),
        )

    def as_dict(self, *, windows: bool = True) -> dict[str, Any]:
        """The replay as plain data (what ``uwbloc replay --json`` prints)."""
        est = self.estimate
        payload: dict[str, Any] = {
            "log": self.log.summary(),
            "waypoints": self.waypoints.summary(),
            "options": dict(self.options),
            "range_bias_m": self.range_bias_m,
            "position_m": np.asarray(est.position_m).tolist(),
            "latitude_deg": self.latitude_deg,
            "longitude_deg": self.longitude_deg,
            "covariance_m2": self.covariance_m2.tolist(),
            "n_waypoints": self.waypoints.n_waypoints,
            "status": int(est.status),
            "success": bool(est.success),
            "message": str(est.message),
            "residual_scale": self.residual_scale,
            "fit_warning": self.fit_warning or None,
        }
        if self.truth_m is not None:
            payload.update(
                truth_m=self.truth_m.tolist(), error_m=self.error_m, inside_95=self.inside_95
            )
        errors, inside = self.window_error_m, self.window_inside_95
        summary: dict[str, Any] = {"n_windows": self.n_windows}
        if errors is not None and inside is not None and self.n_windows:
            ok = np.asarray(self.windows.success, dtype=bool).reshape(-1)
            summary.update(
                n_failed=int(np.count_nonzero(~ok)),
                median_error_m=float(np.median(errors[ok])) if ok.any() else None,
                max_error_m=float(np.max(errors)),
                inside_95=float(np.mean(inside)),
            )
            payload["error_by_alpha_sum"] = self.error_table()
        payload["window_summary"] = summary
        if windows:
            payload["windows"] = self._window_rows()
        return payload

    def _window_rows(self) -> list[dict[str, Any]]:
        t = self.waypoints.time_s
        pos = np.asarray(self.windows.position_m).reshape(-1, 2)
        status = np.asarray(self.windows.status).reshape(-1)
        ok = np.asarray(self.windows.success, dtype=bool).reshape(-1)
        errors, inside = self.window_error_m, self.window_inside_95
        rows = []
        for k, idx in enumerate(self.window_index):
            row: dict[str, Any] = {
                "t_start_s": float(t[idx[0]]),
                "t_end_s": float(t[idx[-1]]),
                "n_waypoints": int(idx.size),
                "alpha_sum_deg": float(self.window_alpha_sum_deg[k]),
                "position_m": pos[k].tolist(),
                "covariance_m2": self.window_covariance_m2[k].tolist(),
                "status": int(status[k]),
                "success": bool(ok[k]),
            }
            if errors is not None and inside is not None:
                row.update(error_m=float(errors[k]), inside_95=bool(inside[k]))
            rows.append(row)
        return rows


def _inside_95(offset: FloatArray, covariance: FloatArray) -> np.ndarray:
    """Mahalanobis test per row; a non-finite covariance (no information) contains everything."""
    finite = np.all(np.isfinite(covariance), axis=(-2, -1))
    cov = np.where(finite[..., None, None], covariance, 1.0)
    a, b, c = cov[..., 0, 0], cov[..., 0, 1], cov[..., 1, 1]
    det = a * c - b * b
    usable = finite & (det > 0)
    safe_det = np.where(usable, det, 1.0)
    x, y = offset[..., 0], offset[..., 1]
    with np.errstate(invalid="ignore", over="ignore"):
        m2 = (c * x * x - 2 * b * x * y + a * y * y) / safe_det
    return np.where(usable, m2 <= CHI2_95_2D, ~finite)


def replay_flight(
    log: FlightLog,
    *,
    n_waypoints: int = 3,
    min_alpha_sum_deg: float = 30.0,
    truth_ahead_m: float | None = None,
    gps_sigma_m: float = DEFAULT_GPS_SIGMA_M,
    slant_sigma_m: float = DEFAULT_RANGE_SIGMA_M,
    range_bias_m: float | Literal["auto", "estimate"] = "auto",
    select: Literal["new-fix", "marked"] = "new-fix",
    method: str = "newton",
    window_max_s: float = 60.0,
    robust: bool = False,
    domain: Literal["ground", "slant"] = "ground",
    baro_sigma_m: float = DEFAULT_BARO_SIGMA_M,
) -> FlightReplay:
    """Replay ``log`` (see the module docstring).

    Parameters
    ----------
    log : FlightLog
    n_waypoints : int
        Way-points per window (3 to :data:`MAX_REPLAY_WAYPOINTS`; the policy uses 3).
    min_alpha_sum_deg : float
        The alpha sum the policy's triangle edge guarantees, in (0, 60) degrees (Eq. 4 up to
        30, the exact wide-angle edge of :func:`uwbloc.triangle_edge_m` beyond); sets the
        spacing of a window's way-points.
    truth_ahead_m : float, optional
        The node this far ahead of the drone's heading on the ground before take-off (FWF:
        1.1 m): adds errors and the error-by-alpha-sum table.
    gps_sigma_m : float
        Per-axis GPS error relative to the take-off fix (>= 0; default 0.6 m).
    slant_sigma_m : float
        Standard deviation of a slant range (default 0.1 m).
    range_bias_m : float, "estimate" or "auto"
        Slant offset to remove, or ``"estimate"`` to fit it to the whole flight. ``"auto"``
        (default): estimate it for ``select="new-fix"`` when the flight has at least
        :data:`MIN_BIAS_WAYPOINTS` way-points, else 0 (a simulated drone's marked way-points
        are replayed as it used them). A fitted bias beyond :data:`MAX_ESTIMATED_BIAS_M` is a
        ``ValueError`` (pass a known offset to replay such a log anyway).
    select : {"new-fix", "marked"}
        Way-point selection (see :mod:`uwbloc.io.flight_waypoints`). ``"marked"`` replays a
        simulated drone's own way-points with its own estimator: its weights (FWF column 3 of
        uwbloc's logs) or Eq. 2's equal ones, no errors-in-variables term; its covariance is
        that estimator's plus the GPS drift.
    method : str
        :func:`~uwbloc.localize` method.
    window_max_s : float
        Longest window (seconds from its first to its last way-point).
    robust : bool
        Fit the whole flight with :data:`~uwbloc.ROBUST_UWB` (ranges inconsistent with the rest
        rejected, as NLOS or a second node's would be; windows have none to spare); needs
        ``method="newton"``.
    domain, baro_sigma_m : {"ground", "slant"}, float
        ``"ground"`` (FWF's): fit the ground ranges ``sqrt(z^2 - a^2)``; ``"slant"``: the slant
        ranges from (east, north, height) with the node at height 0 (the ML fit near overhead),
        GPS and ``baro_sigma_m`` (0.1 m) as errors-in-variables.

    Returns
    -------
    FlightReplay
        The whole flight's ``estimate`` (east/north metres of the ENU origin, also as
        ``latitude_deg``/``longitude_deg``) with ``covariance_m2``, the policy ``windows`` and,
        with ``truth_ahead_m``, ``error_m`` and ``error_table()`` (FWF Fig. 13).
    """
    if not isinstance(log, FlightLog):
        raise TypeError(
            f"`log` must be a FlightLog (see read_flight_log), got {type(log).__name__}"
        )
    n = check_int(n_waypoints, "n_waypoints", minimum=3)
    check_positive_scalar(min_alpha_sum_deg, "min_alpha_sum_deg")
    if n > MAX_REPLAY_WAYPOINTS:
        raise ValueError(f"`n_waypoints` must be <= {MAX_REPLAY_WAYPOINTS}, got {n}")
    if not 0 < min_alpha_sum_deg < 60:
        raise ValueError(
            f"`min_alpha_sum_deg` must lie in (0, 60) (no triangle guarantees 60 deg or more), "
            f"got {min_alpha_sum_deg}"
        )
    gps = check_positive_scalar(gps_sigma_m, "gps_sigma_m", allow_zero=True)
    check_positive_scalar(slant_sigma_m, "slant_sigma_m")
    check_positive_scalar(window_max_s, "window_max_s")
    check_fit_options(robust, method, domain, baro_sigma_m, select)
    if truth_ahead_m is not None:
        check_positive_scalar(truth_ahead_m, "truth_ahead_m", allow_zero=True)
    bias = resolve_range_bias(log, range_bias_m, select, slant_sigma_m, method)
    wp = log_waypoints(log, select=select, slant_sigma_m=slant_sigma_m, range_bias_m=bias)
    truth = None
    if truth_ahead_m is not None:
        if wp.heading_rad is None or wp.origin != "takeoff":
            late_fix = log.takeoff_index == 0 and log.ground_altitude_m != 0.0
            why = "has no GPS fix before take-off" if late_fix else "has no ground phase with yaw"
            raise ValueError(
                "`truth_ahead_m` needs the drone's position and heading on the ground before "
                f"take-off, and {log.source!r} {why}"
            )
        truth = float(truth_ahead_m) * np.array([np.sin(wp.heading_rad), np.cos(wp.heading_rad)])

    def solve(
        anchors: FloatArray, ranges: FloatArray, sigma: FloatArray, *, whole: bool = False
    ) -> LocalizationResult:
        # Windows of 3 way-points have no range to spare: the rejection is the whole flight's.
        kwargs: dict[str, Any] = {"method": method, **(ROBUST_UWB if robust and whole else {})}
        if select == "marked":
            # The simulated drone's own estimator: its weights, or Eq. 2's equal ones.
            if whole and wp.fix_sigma_m is not None:
                kwargs["sigma_m"] = wp.fix_sigma_m
        else:
            kwargs["sigma_m"] = sigma
            if gps > 0:
                kwargs["anchor_sigma_m"] = gps / math.sqrt(2.0)
        if domain == "slant":
            return slant_fit(anchors, ranges, method, gps, baro_sigma_m, slant_sigma_m)
        with np.errstate(all="ignore"):
            return localize(anchors, ranges, **kwargs)

    points, ranges, sigma = wp.waypoints.positions_m, wp.waypoints.ranges_m, wp.waypoints.sigma_m
    assert sigma is not None
    fit_points, fit_ranges, fit_sigma = points, ranges, sigma
    if domain == "slant":  # 3-D way-points (east, north, height) and the slant ranges
        fit_points, fit_ranges = np.c_[points, wp.height_m], wp.slant_range_m
        fit_sigma = np.full(fit_ranges.shape, float(slant_sigma_m))
    whole = solve(fit_points, fit_ranges, fit_sigma, whole=True)
    drift = gps * gps * np.eye(2)
    covariance = np.asarray(whole.covariance_m2) + drift
    lat, lon = wp.frame.to_geodetic(*np.asarray(whole.position_m))
    index = policy_windows(  # the policy's windows on the ground, whichever domain fits them
        points,
        ranges,
        wp.time_s,
        n_waypoints=n,
        alpha_sum_rad=math.radians(min_alpha_sum_deg),
        max_s=window_max_s,
    )
    if index.shape[0]:
        windows = solve(fit_points[index], fit_ranges[index], fit_sigma[index])
        window_cov = np.asarray(windows.covariance_m2) + drift
        alpha = alpha_sums_deg(points[index], np.asarray(whole.position_m))
    else:
        windows = solve(np.zeros((0, n, fit_points.shape[-1])), np.zeros((0, n)), np.ones((0, n)))
        window_cov, alpha = np.zeros((0, 2, 2)), np.zeros(0)
    options = {
        "n_waypoints": n,
        "min_alpha_sum_deg": float(min_alpha_sum_deg),
        "truth_ahead_m": truth_ahead_m,
        "gps_sigma_m": gps,
        "slant_sigma_m": float(slant_sigma_m),
        "range_bias": range_bias_m,
        "select": select,
        "method": method,
        "window_max_s": float(window_max_s),
        "robust": bool(robust),
        "domain": domain,
    }
    return FlightReplay(
        log=log,
        waypoints=wp,
        estimate=whole,
        covariance_m2=covariance,
        latitude_deg=float(lat),
        longitude_deg=float(lon),
        range_bias_m=bias,
        window_index=index,
        windows=windows,
        window_covariance_m2=window_cov,
        window_alpha_sum_deg=alpha,
        truth_m=truth,
        options=options,
        residual_sigma_m=residual_sigma(select, sigma, wp.fix_sigma_m, gps),
    )
