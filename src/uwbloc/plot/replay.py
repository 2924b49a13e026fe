"""Figures of a flight-log replay: the map, a close-up of the estimate, error by alpha sum.

Each function draws into the ``ax`` it is given (default: a new pyplot figure with the caller's
backend) and returns the axes; :func:`replay_figure` puts the three panels on one
:class:`~matplotlib.figure.Figure` outside pyplot (for files). Conventions of
:mod:`uwbloc.plot._style`: titles, axis words with units, legends off the data, plain ticks.
"""

from __future__ import annotations

import itertools
from typing import Any, Protocol

import numpy as np

from uwbloc._validation import check_positive_scalar
from uwbloc.io.geojson import ellipse_ring_m
from uwbloc.plot._style import (
    axes_or_new,
    check_has,
    legend_outside,
    matplotlib_module,
    plain_ticks,
    scale_for,
)

__all__ = ["plot_replay_errors", "plot_replay_map", "plot_replay_zoom", "replay_figure"]


class ReplayView(Protocol):
    """What the figures need of a replay (:class:`uwbloc.experiments.FlightReplay` is one)."""

    @property
    def track_m(self) -> np.ndarray: ...
    @property
    def waypoints_m(self) -> np.ndarray: ...
    @property
    def covariance_m2(self) -> np.ndarray: ...
    @property
    def truth_m(self) -> np.ndarray | None: ...
    @property
    def window_alpha_sum_deg(self) -> np.ndarray: ...
    @property
    def window_error_m(self) -> np.ndarray | None: ...
    @property
    def window_inside_95(self) -> np.ndarray | None: ...
    @property
    def error_m(self) -> float | None: ...
    @property
    def n_windows(self) -> int: ...
    @property
    def estimate(self) -> Any: ...
    @property
    def windows(self) -> Any: ...


def _check_replay(replay: Any) -> None:
    check_has(replay, "replay", ("track_m", "waypoints_m", "estimate"), "a FlightReplay")


def _estimate_layers(replay: ReplayView, ax: Any, *, windows: bool) -> None:
    position = np.asarray(replay.estimate.position_m, dtype=float)
    if windows and replay.n_windows:
        w = np.asarray(replay.windows.position_m).reshape(-1, 2)
        ax.plot(w[:, 0], w[:, 1], ".", ms=2, color="tab:orange", alpha=0.35, label="windows")
    ring = ellipse_ring_m(position, replay.covariance_m2, probability=0.95)
    if ring is not None:
        ax.plot(ring[:, 0], ring[:, 1], color="tab:red", lw=1.0, label="95 % ellipse")
    ax.plot(*position, "x", color="tab:red", ms=9, mew=2, label="estimate (whole flight)")
    if replay.truth_m is not None:
        ax.plot(*replay.truth_m, "*", color="tab:green", ms=12, label="truth")


def plot_replay_map(replay: ReplayView, ax: Any = None) -> Any:
    """The flight: GPS track, way-points, take-off point, estimate with its ellipse, truth."""
    _check_replay(replay)
    ax = axes_or_new(ax, (6.5, 5.5))
    track = replay.track_m
    ax.plot(track[:, 0], track[:, 1], color="0.6", lw=0.7, label="GPS track")
    wp = replay.waypoints_m
    ax.plot(wp[:, 0], wp[:, 1], ".", ms=2.5, color="tab:blue", label="way-points")
    # A log that starts in the air (a simulated session) has its origin at the first fix.
    origin = getattr(getattr(replay, "waypoints", None), "origin", "takeoff")
    where = {"takeoff": "take-off", "first-fix": "first GPS fix"}.get(origin, "given")
    ax.plot(0.0, 0.0, "^", color="k", ms=7, label=f"origin ({where})")
    _estimate_layers(replay, ax, windows=False)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set(xlabel="east [m]", ylabel="north [m]", title="flight and node estimate")
    ax.grid(True, alpha=0.3)
    plain_ticks(ax)
    legend_outside(ax)
    return ax


def plot_replay_zoom(replay: ReplayView, ax: Any = None, *, half_width_m: float = 4.0) -> Any:
    """Close-up of the estimate: its 95 % ellipse, the window estimates, the truth."""
    _check_replay(replay)
    check_positive_scalar(half_width_m, "half_width_m")
    ax = axes_or_new(ax, (6.5, 5.5))
    _estimate_layers(replay, ax, windows=True)
    centre = np.asarray(replay.estimate.position_m, dtype=float)
    ax.set_xlim(centre[0] - half_width_m, centre[0] + half_width_m)
    ax.set_ylim(centre[1] - half_width_m, centre[1] + half_width_m)
    ax.set_aspect("equal")
    title = "close-up"
    if replay.error_m is not None:
        title += f": whole-flight error {replay.error_m:.2f} m"
    ax.set(xlabel="east [m]", ylabel="north [m]", title=title)
    ax.grid(True, alpha=0.3)
    plain_ticks(ax)
    legend_outside(ax)
    return ax


def plot_replay_errors(replay: ReplayView, ax: Any = None) -> Any:
    """Window error against alpha sum (FWF Fig. 13's view); needs the truth."""
    _check_replay(replay)
    ax = axes_or_new(ax, (6.5, 5.5))
    errors, inside = replay.window_error_m, replay.window_inside_95
    if errors is None or inside is None or not replay.n_windows:
        ax.text(0.5, 0.5, "no truth given (--truth-ahead-m)", ha="center", transform=ax.transAxes)
        ax.set_axis_off()
        return ax
    alpha = replay.window_alpha_sum_deg
    ax.plot(
        alpha[inside], errors[inside], ".", ms=3, color="tab:blue", label="truth in 95 % ellipse"
    )
    ax.plot(alpha[~inside], errors[~inside], ".", ms=3, color="tab:red", label="truth outside")
    edges = np.arange(0.0, 241.0, 20.0)
    centres, medians = [], []
    for lo, hi in itertools.pairwise(edges):
        sel = (alpha >= lo) & (alpha < hi)
        if np.count_nonzero(sel) >= 3:
            centres.append(0.5 * (lo + hi))
            medians.append(float(np.median(errors[sel])))
    ax.plot(centres, medians, "-o", color="k", ms=4, label="median per 20 deg")
    ax.set_yscale(scale_for(errors))
    ax.set(
        xlabel="alpha sum [deg]",
        ylabel="window localisation error [m]",
        title=f"{replay.n_windows} windows",
        xlim=(0, 240),
    )
    ax.grid(True, alpha=0.3, which="both")
    plain_ticks(ax)
    legend_outside(ax)
    return ax


def replay_figure(replay: ReplayView, *, title: str = "") -> Any:
    """A :class:`~matplotlib.figure.Figure` (outside pyplot) with the map, the close-up and the
    error panel, stacked (each legend to the right of its axes). Without the truth (no
    ``truth_ahead_m``) there are no errors to draw: the map and the close-up only."""
    _check_replay(replay)
    matplotlib_module()
    from matplotlib.figure import Figure

    with_errors = replay.window_error_m is not None and replay.n_windows > 0
    if with_errors:
        figure = Figure(figsize=(9.0, 17.0), layout="constrained")
        axes = figure.subplots(3, 1, gridspec_kw={"height_ratios": [1.2, 1.0, 0.8]})
    else:
        figure = Figure(figsize=(9.0, 12.5), layout="constrained")
        axes = figure.subplots(2, 1, gridspec_kw={"height_ratios": [1.2, 1.0]})
    plot_replay_map(replay, axes[0])
    plot_replay_zoom(replay, axes[1])
    if with_errors:
        plot_replay_errors(replay, axes[2])
    if title:
        figure.suptitle(title)
    return figure
