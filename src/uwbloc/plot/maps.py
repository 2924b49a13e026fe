"""Maps in the field's frame (x east, y north, metres): flight plans and simulated missions."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from matplotlib.patches import Circle

from uwbloc._validation import as_float_array
from uwbloc.plot._style import axes_or_new, check_has, legend_outside, plain_ticks

if TYPE_CHECKING:
    from uwbloc.planning.flight_plan import FlightPlan
    from uwbloc.simulation.report import MissionReport

__all__ = ["plot_mission", "plot_plan"]

MAP_SIZE_IN = (7.5, 6.0)


def _area(ax: Any, area_m: tuple[float, float] | None) -> None:
    """The field's outline, equal axes in metres."""
    from matplotlib.patches import Rectangle

    if area_m is not None:
        qx, qy = area_m
        ax.add_patch(Rectangle((0, 0), qx, qy, fill=False, lw=1.2, color="k", label="field"))
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("east x [m]")
    ax.set_ylabel("north y [m]")
    ax.grid(True, alpha=0.25)
    plain_ticks(ax)


def plot_plan(
    plan: FlightPlan,
    area_m: tuple[float, float] | None = None,
    *,
    ax: Any = None,
    title: str | None = None,
    sensors_m: Any = None,
    errors_m: Any = None,
) -> Any:
    """Draw a static flight plan: the flown path and its way-points over the field.

    Parameters
    ----------
    plan : FlightPlan
    area_m : (width, height), optional
        The field, drawn as an outline (metres).
    ax : matplotlib Axes, optional
        Where to draw; default: a new pyplot figure.
    title : str, optional
        Default: the planner, path length and way-point count.
    sensors_m : array_like, shape (n, 2), optional
        Sensor positions of an evaluation (``uwbloc plan --evaluate``), drawn with ``errors_m``.
    errors_m : array_like, shape (n,), optional
        Each sensor's localisation error (NaN: not localised): localised sensors are dots
        coloured by error (log colour scale, colour bar in metres), the others black crosses.

    Returns
    -------
    matplotlib.axes.Axes
    """
    check_has(plan, "plan", ("path_m", "waypoints_m", "planner"), "a FlightPlan")
    if area_m is not None:
        area = as_float_array(area_m, "area_m")
        if area.shape != (2,) or not np.all(np.isfinite(area) & (area > 0)):
            raise ValueError(f"`area_m` must be (width, height) > 0 in metres, got {area_m!r}")
    if (sensors_m is None) != (errors_m is None):
        raise ValueError("`sensors_m` and `errors_m` go together: give both or neither")
    if sensors_m is not None:
        sensors_m = as_float_array(sensors_m, "sensors_m")
        errors_m = as_float_array(errors_m, "errors_m")
        if sensors_m.ndim != 2 or sensors_m.shape[1] != 2 or errors_m.shape != sensors_m.shape[:1]:
            raise ValueError(
                f"`sensors_m` must have shape (n, 2) and `errors_m` (n,), got {sensors_m.shape} "
                f"and {errors_m.shape}"
            )
    ax = axes_or_new(ax, MAP_SIZE_IN)
    _area(ax, area_m)
    ax.plot(plan.path_m[:, 0], plan.path_m[:, 1], lw=0.8, color="tab:blue", label="flight path")
    ax.plot(
        plan.waypoints_m[:, 0],
        plan.waypoints_m[:, 1],
        ".",
        ms=2.5,
        color="tab:red",
        label=f"way-points ({plan.n_waypoints})",
    )
    if title is None:
        title = f"{plan.planner.upper()} plan: {plan.length_m / 1000:.2f} km of flight"
        if plan.bound_m is not None:
            title += f", error bound {plan.bound_m:.2f} m"
    if sensors_m is not None and errors_m is not None:
        suffix = _draw_sensor_errors(ax, sensors_m, errors_m)
        title = title + suffix if title is not None else suffix
    ax.set_title(title)
    legend_outside(ax)
    return ax


def _draw_sensor_errors(ax: Any, sensors_m: np.ndarray, errors_m: np.ndarray) -> str:
    """Sensors coloured by error (log scale) and crosses where not localised; a title suffix."""
    from matplotlib.colors import LogNorm

    ok = np.isfinite(errors_m)
    if ok.any():
        low = max(float(errors_m[ok].min()), 1e-4)
        norm = LogNorm(vmin=low, vmax=max(float(errors_m[ok].max()), 1.01 * low))
        dots = ax.scatter(
            sensors_m[ok, 0],
            sensors_m[ok, 1],
            c=np.maximum(errors_m[ok], low),
            s=9,
            cmap="viridis",
            norm=norm,
            zorder=3,
            label=f"sensor ({int(ok.sum())} localised)",
        )
        bar = ax.figure.colorbar(
            dots, ax=ax, shrink=0.8, label="localisation error [m] (log scale)"
        )
        plain_ticks(bar.ax, "y")
    if (~ok).any():
        ax.plot(
            sensors_m[~ok, 0],
            sensors_m[~ok, 1],
            "x",
            color="k",
            ms=5,
            zorder=4,
            label=f"not localised ({int((~ok).sum())})",
        )
    worst = f", max error {np.nanmax(errors_m):.2f} m" if ok.any() else ""
    return f"\n{int(ok.sum())}/{errors_m.size} sensors localised{worst}"


def plot_mission(report: MissionReport, *, ax: Any = None, title: str | None = None) -> Any:
    """Map of a simulated mission: the flown path, each node's ranging way-points and estimate.

    The path is the whole flight: the scan lines and, for each node found, the detour that
    approaches it, flies the localisation triangle and returns to the scan line.

    Parameters
    ----------
    report : MissionReport
    ax : matplotlib Axes, optional
        Where to draw; default: a new pyplot figure.
    title : str, optional

    Returns
    -------
    matplotlib.axes.Axes
    """
    check_has(report, "report", ("nodes", "path_m", "config"), "a MissionReport")
    ax = axes_or_new(ax, MAP_SIZE_IN)
    _area(ax, report.config.area_m)
    path = np.asarray(report.path_m)
    ax.plot(
        path[:, 0],
        path[:, 1],
        lw=0.7,
        color="tab:blue",
        label="flight path: scan lines, and detours\nfrom where a node answered to it and back",
    )
    ax.plot(*path[0], ">", color="tab:blue", ms=7, label="start")
    shown = {"wp": False, "est": False, "miss": False}
    for n in report.nodes:
        tx, ty = n.true_position_m
        found = n.estimated_position_m is not None
        ax.plot(
            tx,
            ty,
            "o",
            ms=6,
            mfc="tab:green" if found else "none",
            mec="tab:green" if found else "tab:gray",
            label=("true node" if found else "true node, not localised")
            if not shown["est" if found else "miss"]
            else None,
        )
        ax.annotate(str(n.id), (tx, ty), textcoords="offset points", xytext=(4, 4), fontsize=7)
        if n.waypoints_m:
            wp = np.asarray(n.waypoints_m, dtype=float)
            ax.plot(
                wp[:, 0],
                wp[:, 1],
                "^",
                ms=4,
                color="tab:orange",
                label=None if shown["wp"] else "ranging way-points",
            )
            shown["wp"] = True
        if found:
            ex, ey = n.estimated_position_m  # type: ignore[misc]
            ax.plot(ex, ey, "x", color="tab:red", ms=6, label=None if shown["est"] else "estimate")
            radius = getattr(n, "uncertainty_95_m", None)
            if radius is not None and np.isfinite(radius):
                ax.add_patch(
                    Circle(
                        (ex, ey),
                        radius,
                        fill=False,
                        ls="--",
                        lw=0.7,
                        color="tab:red",
                        label=None if shown["est"] else "drone's 95 % error radius",
                    )
                )
            shown["est"] = True
        else:
            shown["miss"] = True
    if title is None:
        errors = [n.error_m for n in report.nodes if n.error_m is not None]
        title = f"Mission: {report.nodes_found}/{len(report.nodes)} nodes localised"
        if errors:
            title += f", mean error {np.mean(errors):.2f} m"
        title += f", {report.flight_distance_m:.0f} m flown"
    ax.set_title(title)
    legend_outside(ax)
    return ax
