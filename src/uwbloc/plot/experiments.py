"""Figures of the papers' experiments (:class:`uwbloc.experiments.ExperimentResult` tables)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Protocol

import numpy as np

from uwbloc.plot._style import (
    axes_or_new,
    check_has,
    legend_outside,
    new_figure,
    plain_ticks,
    scale_for,
    words,
)

__all__ = ["AXIS_LABELS", "ExperimentTable", "experiment_figure", "plot_experiment"]

#: Axis words (with units) for the experiments' parameter and metric columns.
AXIS_LABELS = {
    "alpha_deg": "angle alpha = alpha1 = alpha2 [deg]",
    "alpha1_deg": "angle alpha1 [deg]",
    "alpha2_deg": "angle alpha2 [deg]",
    "n_waypoints": "number of way-points",
    "radius_m": "distance from the node to the way-points [m]",
    "altitude_m": "drone height above the node [m]",
    "n_sensors": "number of sensors n",
    "range_m": "communication range r [m]",
    "mean_error_m": "mean localisation error [m]",
    "error_bound_m": "error bound: mean of per-mission max error [m]",
    "path_length_m": "path length [m]",
}
#: Legend words for the localisation methods of the FWF experiments.
METHOD_LABELS = {
    "newton": "uwbloc default (ML, damped Newton)",
    "paper": "FWF Algorithm 1",
    "rbmml": "RB-MML (closed form, FWF Eq. 1)",
    "two-circle": "two-circle initialiser",
    "lm": "scipy least_squares",
}
_VARIANT_SUFFIX = {"base": "", "6": "6", "6opt": "6_OPT"}
# Columns of a survey row that are results, not what tells one series from another.
_SURVEY_METRICS = {
    "error_bound_m",
    "error_bound_ci95_m",
    "mean_error_m",
    "path_length_m",
    "n_not_localised_mean",
    "min_distance_m",
    "min_beta_deg",
    "d_min_m",
    "a_priori_bound_m",
}


class ExperimentTable(Protocol):
    """What a figure needs of an experiment's result table.

    :class:`uwbloc.experiments.ExperimentResult` is one; the plot layer sits below the
    experiments layer, so it names the shape instead of importing the class.
    """

    @property
    def name(self) -> str: ...
    @property
    def title(self) -> str: ...
    @property
    def rows(self) -> Sequence[dict[str, Any]]: ...
    @property
    def parameters(self) -> Sequence[str]: ...
    @property
    def plot_kind(self) -> str: ...
    @property
    def columns(self) -> Sequence[str]: ...

    def select(self, **match: Any) -> list[dict[str, Any]]: ...


def _methods(result: ExperimentTable) -> list[str]:
    return list(dict.fromkeys(r["method"] for r in result.rows if "method" in r))


def plot_experiment(result: ExperimentTable, *, ax: Any = None, method: str | None = None) -> Any:
    """Draw an experiment's table on one axes, as its ``plot_kind`` says.

    Parameters
    ----------
    result : ExperimentResult
    ax : matplotlib Axes, optional
        Where to draw; default: a new pyplot figure.
    method : str, optional
        For the two-parameter grid (Fig. 8a): which method's map (default: the first).
        :func:`experiment_figure` draws one panel per method.

    Returns
    -------
    matplotlib.axes.Axes
    """
    check_has(result, "result", ("plot_kind", "rows", "name"), "an ExperimentResult")
    kind = result.plot_kind
    ax = axes_or_new(ax, (8.0, 4.5))
    if kind == "grid":
        _grid(result, ax, method or _methods(result)[0])
    elif kind in ("survey", "survey-length"):
        _survey(result, ax, "path_length_m" if kind == "survey-length" else "error_bound_m")
    elif kind == "table" or not result.parameters:
        _global_min(result, ax)
    else:
        _lines(result, ax)
    return ax


def experiment_figure(result: ExperimentTable) -> Any:
    """A :class:`~matplotlib.figure.Figure` (outside pyplot) with the experiment's figure."""
    check_has(result, "result", ("plot_kind", "rows", "name"), "an ExperimentResult")
    if result.plot_kind == "grid":
        methods = _methods(result)
        fig, axes = new_figure((5.2 * len(methods), 4.4), ncols=len(methods))
        for ax, method in zip(axes, methods, strict=True):
            plot_experiment(result, ax=ax, method=method)
        fig.suptitle(f"{result.name}: {result.title}")
        return fig
    fig, (ax,) = new_figure((8.0, 4.5))
    plot_experiment(result, ax=ax)
    return fig


def _lines(result: ExperimentTable, ax: Any) -> None:
    """Mean error (band: +- one standard deviation) against the swept parameter, per method."""
    param = result.parameters[0]
    means = []
    for method in _methods(result):
        rows = sorted(result.select(method=method), key=lambda r: r[param])
        x = np.array([r[param] for r in rows], dtype=float)
        mean = np.array([r["mean_error_m"] for r in rows], dtype=float)
        std = np.array([r["std_error_m"] for r in rows], dtype=float)
        means.append(mean)
        (line,) = ax.plot(x, mean, marker="o", ms=3, label=METHOD_LABELS.get(method, method))
        ax.fill_between(
            x, np.maximum(mean - std, 0.05 * mean), mean + std, color=line.get_color(), alpha=0.15
        )
    if scale_for(np.concatenate(means)) == "log":
        ax.set_yscale("log")
    ax.plot([], [], color="gray", alpha=0.3, lw=6, label="± 1 standard deviation")
    ax.set_xlabel(words(param, AXIS_LABELS))
    ax.set_ylabel("mean localisation error [m]")
    ax.set_title(f"{result.name}: {result.title}")
    ax.grid(True, alpha=0.3)
    plain_ticks(ax)
    legend_outside(ax)


def _grid(result: ExperimentTable, ax: Any, method: str) -> None:
    """Fig. 8(a): log10 of the mean error over the (alpha1, alpha2) grid."""
    px, py = result.parameters[:2]
    xs = sorted({r[px] for r in result.rows})
    ys = sorted({r[py] for r in result.rows})
    grid = np.full((len(ys), len(xs)), np.nan)
    for r in result.select(method=method):
        grid[ys.index(r[py]), xs.index(r[px])] = r["mean_error_m"]
    step_x = (xs[-1] - xs[0]) / max(len(xs) - 1, 1)
    step_y = (ys[-1] - ys[0]) / max(len(ys) - 1, 1)
    image = ax.imshow(
        np.log10(grid),
        origin="lower",
        extent=(
            xs[0] - step_x / 2,
            xs[-1] + step_x / 2,
            ys[0] - step_y / 2,
            ys[-1] + step_y / 2,
        ),
        aspect="auto",
        cmap="viridis",
    )
    ax.set_xlabel(words(px, AXIS_LABELS))
    ax.set_ylabel(words(py, AXIS_LABELS))
    ax.set_title(METHOD_LABELS.get(method, method), fontsize="medium")
    bar = ax.figure.colorbar(image, ax=ax)
    bar.set_label("log10 of the mean error [m]")


def _series_label(row: dict[str, Any], param: str) -> str:
    label = row["planner"].upper() + _VARIANT_SUFFIX.get(row["variant"], row["variant"])
    extras = []
    for column, value in row.items():
        if column in (param, "planner", "variant") or column in _SURVEY_METRICS:
            continue
        if column == "iw_m":
            extras.append(f"I_w = {value:g} m")
        elif column == "d_min_relaxed":
            if value:  # the relaxed series is the exception; the others are the planner as is
                extras.append("d_min = 0")
        else:
            extras.append(f"{words(column, AXIS_LABELS)} = {value}")
    return label + (f" ({', '.join(extras)})" if extras else "")


def _survey(result: ExperimentTable, ax: Any, metric: str) -> None:
    """Survey figures: one line per planner (and setting), error bound or path length."""
    param = result.parameters[0]
    series: dict[str, list[dict[str, Any]]] = {}
    for r in result.rows:
        series.setdefault(_series_label(r, param), []).append(r)
    log = scale_for([r[metric] for r in result.rows]) == "log"
    if log:
        ax.set_yscale("log")
    xs = sorted({float(r[param]) for r in result.rows})
    step = (xs[-1] - xs[0]) / max(len(xs) - 1, 1) if len(xs) > 1 else 1.0
    for i, (label, rows) in enumerate(series.items()):
        rows = sorted(rows, key=lambda r: r[param])
        x = np.array([r[param] for r in rows], dtype=float)
        y = np.array([r[metric] for r in rows], dtype=float)
        if metric == "error_bound_m":
            x = x + step * 0.04 * (i - (len(series) - 1) / 2)  # side by side: no bar hides another
            ci = np.nan_to_num(np.array([r["error_bound_ci95_m"] for r in rows], dtype=float))
            # On a log axis a whisker below zero cannot be drawn: clip it just above zero.
            lower = np.minimum(ci, 0.9 * y) if log else ci
            ax.errorbar(x, y, yerr=np.stack([lower, ci]), marker="o", ms=3, capsize=3, label=label)
        else:
            ax.plot(x, y, marker="o", ms=3, label=label)
    ax.set_xlabel(words(param, AXIS_LABELS))
    ylabel = words(metric, AXIS_LABELS)
    if metric == "error_bound_m":
        ylabel += "\n(bars: 95 % confidence interval)"
    ax.set_ylabel(ylabel)
    ax.set_title(f"{result.name}: {result.title}")
    ax.grid(True, alpha=0.3)
    plain_ticks(ax)
    legend_outside(ax)


def _global_min(result: ExperimentTable, ax: Any) -> None:
    """FWF Sec. 3.2: share of problems where each method reaches the grid's global minimum."""
    methods = [r["method"] for r in result.rows]
    share = [100.0 * r["n_at_global_min"] / r["n_experiments"] for r in result.rows]
    bars = ax.bar(
        [METHOD_LABELS.get(m, m) for m in methods],
        share,
        color=["tab:blue", "tab:orange"][: len(methods)],
    )
    for bar, r in zip(bars, result.rows, strict=True):
        inside = bar.get_height() > 30  # a short bar gets its words above it
        ax.annotate(
            f"{r['n_at_global_min']} / {r['n_experiments']} problems\n"
            f"farthest from the grid minimum: {r['max_distance_m']:.2f} m",
            (bar.get_x() + bar.get_width() / 2, bar.get_height()),
            textcoords="offset points",
            xytext=(0, -30 if inside else 6),
            ha="center",
            va="bottom",
            fontsize="small",
            color="white" if inside else "black",
        )
    ax.set_ylim(0, 110)
    ax.set_ylabel("problems at the global minimum [%]")
    ax.set_title(f"{result.name}: {result.title}")
    ax.grid(True, axis="y", alpha=0.3)
