"""One localisation problem: way-points, their range circles, the estimate and its ellipse."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from uwbloc._validation import as_float_array, check_finite
from uwbloc.localization.uncertainty import error_ellipse
from uwbloc.plot._style import axes_or_new, check_has, legend_outside, plain_ticks

if TYPE_CHECKING:
    from uwbloc.localization.result import LocalizationResult

__all__ = ["ELLIPSE_95_SCALE", "plot_localization"]

#: Scale from the 1-sigma ellipse to the 95 % one of a 2-D Gaussian: sqrt(chi2_2(0.95)).
ELLIPSE_95_SCALE = float(np.sqrt(-2.0 * np.log(0.05)))


def plot_localization(
    anchors_m: ArrayLike,
    ranges_m: ArrayLike,
    result: LocalizationResult | None = None,
    *,
    true_position_m: ArrayLike | None = None,
    confidence: float = 0.95,
    zoom: bool | None = None,
    ax: Any = None,
    title: str | None = None,
) -> Any:
    """Draw one 2-D problem: way-points, range circles, the estimate and its error ellipse.

    Parameters
    ----------
    anchors_m : array_like, shape (N, 2)
        Way-points (x, y) in metres.
    ranges_m : array_like, shape (N,)
        Ground ranges; each draws a dashed circle around its way-point.
    result : LocalizationResult, optional
        A single problem's result (from :func:`uwbloc.localize`); its estimate is drawn with the
        ``confidence`` ellipse of ``covariance_m2`` (the CRLB at the estimate).
    true_position_m : array_like, shape (2,), optional
        The true node, when known (simulations).
    confidence : float
        Probability mass of the drawn ellipse, in (0, 1): 0.95 by default; the semi-axes are
        the 1-sigma ones times ``sqrt(-2 ln(1 - confidence))``.
    zoom : bool, optional
        Add an inset, right of the axes, zoomed on the estimate so the ellipse is visible;
        default: when the ellipse is under a twentieth of the map.
    ax : matplotlib Axes, optional
        Where to draw; default: a new pyplot figure.
    title : str, optional

    Returns
    -------
    matplotlib.axes.Axes
        The map (the inset, if any, is ``ax.child_axes[0]``).
    """
    anchors = as_float_array(anchors_m, "anchors_m")
    ranges = as_float_array(ranges_m, "ranges_m")
    if anchors.ndim != 2 or anchors.shape[1] != 2:
        raise ValueError(f"`anchors_m` must have shape (N, 2), got {anchors.shape}")
    if ranges.shape != anchors.shape[:1]:
        raise ValueError(
            f"`ranges_m` must have shape ({anchors.shape[0]},) to match `anchors_m`, "
            f"got {ranges.shape}"
        )
    check_finite(anchors, "anchors_m")
    check_finite(ranges, "ranges_m")
    if result is not None:
        check_has(
            result, "result", ("position_m", "covariance_m2", "method"), "a LocalizationResult"
        )
    truth = None
    if true_position_m is not None:
        truth = as_float_array(true_position_m, "true_position_m")
        if truth.shape != (2,):
            raise ValueError(f"`true_position_m` must have shape (2,), got {truth.shape}")
    if not 0 < confidence < 1:
        raise ValueError(f"`confidence` must lie in (0, 1), got {confidence}")
    from matplotlib.patches import Circle

    ax = axes_or_new(ax, (7.0, 6.0))
    for i, (a, r) in enumerate(zip(anchors, ranges, strict=True)):
        ax.add_patch(
            Circle(
                tuple(a),
                float(r),
                fill=False,
                ls="--",
                lw=0.8,
                color="tab:blue",
                alpha=0.6,
                label="measured range" if i == 0 else None,
            )
        )
    ax.plot(anchors[:, 0], anchors[:, 1], "^", color="tab:blue", ms=7, label="way-points")
    for i, a in enumerate(anchors):
        ax.annotate(str(i + 1), tuple(a), textcoords="offset points", xytext=(5, -10), fontsize=8)
    if truth is not None:
        ax.plot(*truth, "o", ms=7, mfc="none", mec="tab:green", mew=1.5, label="true node")
    ellipse = None
    if result is not None:
        position = np.asarray(result.position_m, dtype=float)
        if position.shape != (2,):
            raise ValueError(
                f"`result` must hold one problem (position_m of shape (2,)), got {position.shape}"
            )
        ax.plot(*position, "x", color="tab:red", ms=8, mew=1.5, label="estimate")
        ellipse = _ellipse(result.covariance_m2, position, confidence)
        if ellipse is not None:
            ax.add_patch(ellipse)
    ax.set_aspect("equal", adjustable="datalim")
    ax.autoscale_view()
    if ellipse is not None and result is not None:
        span = max(np.ptp(ax.get_xlim()), np.ptp(ax.get_ylim()))
        if zoom or (zoom is None and max(ellipse.width, ellipse.height) < span / 20):
            _zoom_inset(ax, anchors, ranges, result, ellipse, true_position_m, confidence)
    ax.set_xlabel("east x [m]")
    ax.set_ylabel("north y [m]")
    ax.grid(True, alpha=0.25)
    plain_ticks(ax)
    if title is None:
        title = f"Localisation from {anchors.shape[0]} way-points"
        if result is not None:
            title += f" ({result.method})"
    ax.set_title(title)
    legend_outside(ax)
    return ax


def _ellipse(covariance_m2: Any, position: np.ndarray, confidence: float) -> Any:
    """The ``confidence`` error ellipse patch, or None when the covariance is not finite."""
    from matplotlib.patches import Ellipse

    major, minor, angle = (float(v) for v in error_ellipse(covariance_m2))
    if not (np.isfinite(major) and np.isfinite(minor)):
        return None
    k = float(np.sqrt(-2.0 * np.log(1.0 - confidence)))
    return Ellipse(
        tuple(position),
        2 * k * major,
        2 * k * minor,
        angle=np.degrees(angle),
        fill=False,
        color="tab:red",
        lw=1.2,
        label=f"{confidence:.0%} error ellipse ({k * major:.2f} x {k * minor:.2f} m)",
    )


def _zoom_inset(
    ax: Any,
    anchors: np.ndarray,
    ranges: np.ndarray,
    result: Any,
    ellipse: Any,
    true_position_m: ArrayLike | None,
    confidence: float,
) -> None:
    """An inset right of the map (under the legend) showing the estimate and its ellipse."""
    from matplotlib.patches import Circle

    inset = ax.inset_axes((1.2, 0.0, 0.5, 0.5))
    position = np.asarray(result.position_m, dtype=float)
    # At least a few float steps of the coordinates: a 0.1 m ellipse at 1e20 m is below them.
    peak = float(np.max(np.abs(position))) if np.all(np.isfinite(position)) else 0.0
    resolution = 1e6 * float(np.spacing(peak))
    half = 1.5 * max(ellipse.width, ellipse.height, 1e-6, resolution)
    for a, r in zip(anchors, ranges, strict=True):
        inset.add_patch(Circle(tuple(a), float(r), fill=False, ls="--", lw=0.8, color="tab:blue"))
    inset.add_patch(_ellipse(result.covariance_m2, position, confidence))
    inset.plot(*position, "x", color="tab:red", ms=8, mew=1.5)
    if true_position_m is not None:
        truth = as_float_array(true_position_m, "true_position_m")
        if truth.shape != (2,):
            raise ValueError(f"`true_position_m` must have shape (2,), got {truth.shape}")
        inset.plot(*truth, "o", ms=7, mfc="none", mec="tab:green", mew=1.5)
    inset.set_xlim(position[0] - half, position[0] + half)
    inset.set_ylim(position[1] - half, position[1] + half)
    inset.set_aspect("equal")
    inset.set_title("zoom on the estimate", fontsize="small")
    inset.set_xlabel("east x [m]", fontsize="small")
    inset.set_ylabel("north y [m]", fontsize="small")
    inset.tick_params(labelsize="x-small")
    inset.grid(True, alpha=0.25)
    plain_ticks(inset)
