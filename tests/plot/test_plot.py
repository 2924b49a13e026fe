"""uwbloc.plot: object-oriented figures with titles, axis words with units, legends off the data."""

from pathlib import Path

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.figure import Figure

import uwbloc
from uwbloc.experiments.paper_experiments import fig14, global_min
from uwbloc.plot import (
    experiment_figure,
    figure_png,
    new_figure,
    plot_experiment,
    plot_localization,
    plot_mission,
    plot_plan,
)
from uwbloc.plot.localization import ELLIPSE_95_SCALE

PLOT_SRC = Path(uwbloc.__file__).parent / "plot"
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _check_conventions(ax):
    assert ax.get_title(), "every figure has a title"
    for label in (ax.get_xlabel(), ax.get_ylabel()):
        assert label and "_" not in label, "axis words, not column names"
    legend = ax.get_legend()
    assert legend is not None
    # Outside the data: anchored right of the axes (x >= 1 in axes coordinates).
    anchor = legend.get_bbox_to_anchor().transformed(ax.transAxes.inverted())
    assert anchor.x0 >= 1.0


@pytest.fixture
def axes():
    fig = Figure(figsize=(6, 4))
    return fig.add_subplot()


def test_no_backend_switch_in_library_code():
    for path in PLOT_SRC.glob("*.py"):
        text = path.read_text()
        assert "matplotlib.use(" not in text and "switch_backend" not in text, path


def test_drawing_into_given_axes_leaves_pyplot_alone(axes):
    before = plt.get_fignums()
    backend = matplotlib.get_backend()
    plan = uwbloc.plan_for("scan", uwbloc.SurveyScenario(area_m=(100.0, 100.0)))
    assert plot_plan(plan, (100.0, 100.0), ax=axes) is axes
    assert plt.get_fignums() == before and matplotlib.get_backend() == backend
    _check_conventions(axes)
    assert axes.get_xlabel() == "east x [m]" and "SCAN plan" in axes.get_title()


def test_without_ax_a_pyplot_figure_is_made():
    plan = uwbloc.plan_for("hilbert", uwbloc.SurveyScenario(area_m=(100.0, 100.0)))
    ax = plot_plan(plan)
    try:
        assert ax.figure.number in plt.get_fignums()
    finally:
        plt.close(ax.figure)


def test_plot_mission(axes):
    report = uwbloc.run_mission(uwbloc.MissionConfig(n_nodes=3), rng=1)
    assert plot_mission(report, ax=axes) is axes
    _check_conventions(axes)
    labels = axes.get_legend_handles_labels()[1]
    assert "estimate" in labels and "ranging way-points" in labels
    assert "3/3 nodes localised" in axes.get_title()


def test_plot_localization_draws_the_ellipse(axes):
    anchors = np.array([[0.0, 0.0], [10.0, 0.0], [5.0, 8.7]])
    node = np.array([12.0, -7.5])
    ranges = np.linalg.norm(anchors - node, axis=1) + np.array([0.05, -0.03, 0.02])
    result = uwbloc.localize(anchors, ranges)
    assert plot_localization(anchors, ranges, result, true_position_m=node, ax=axes) is axes
    _check_conventions(axes)
    from matplotlib.patches import Circle, Ellipse

    circles = [p for p in axes.patches if isinstance(p, Circle)]
    (ellipse,) = [p for p in axes.patches if isinstance(p, Ellipse) and type(p) is Ellipse]
    assert len(circles) == 3
    major, _, _ = uwbloc.error_ellipse(result.covariance_m2)
    assert max(ellipse.width, ellipse.height) == pytest.approx(2 * ELLIPSE_95_SCALE * major)
    assert np.allclose(ellipse.center, result.position_m)


def test_plot_localization_rejects_bad_input(axes):
    with pytest.raises(ValueError, match="`ranges_m` must have shape"):
        plot_localization(np.zeros((3, 2)), np.ones(4), ax=axes)
    with pytest.raises(ValueError, match="`confidence`"):
        plot_localization(np.zeros((3, 2)), np.ones(3), confidence=1.5, ax=axes)


def test_plot_experiment_lines_and_table(axes):
    result = fig14(trials=20)
    assert plot_experiment(result, ax=axes) is axes
    _check_conventions(axes)
    assert axes.get_xlabel() == "distance from the node to the way-points [m]"
    # Values spanning less than a decade stay on a linear axis with plain tick labels.
    assert axes.get_yscale() == "linear"
    table = global_min(trials=30)
    fig, (ax,) = new_figure((6, 4))
    plot_experiment(table, ax=ax)
    assert ax.get_ylabel() == "problems at the global minimum [%]" and ax.get_title()
    assert figure_png(fig).startswith(PNG_MAGIC)


def test_experiment_figure_is_outside_pyplot():
    before = plt.get_fignums()
    fig = experiment_figure(fig14(trials=10))
    assert isinstance(fig, Figure) and plt.get_fignums() == before
    assert figure_png(fig).startswith(PNG_MAGIC)


def test_plot_localization_zooms_on_a_small_ellipse(axes):
    anchors = np.array([[0.0, 0.0], [10.0, 0.0], [5.0, 8.7]])
    ranges = np.linalg.norm(anchors - np.array([12.0, -7.5]), axis=1)
    result = uwbloc.localize(anchors, ranges + 0.05)
    plot_localization(anchors, ranges + 0.05, result, ax=axes)
    (inset,) = axes.child_axes
    assert inset.get_title() == "zoom on the estimate" and inset.get_xlabel() == "east x [m]"
    x0, x1 = inset.get_xlim()
    assert x0 < result.position_m[0] < x1 and (x1 - x0) < 5.0


def _tick_texts(axis):
    axis.figure.canvas.draw()
    return [t.get_text() for t in axis.get_ticklabels() if t.get_text()]


def test_log_colour_bar_and_log_error_axis_have_plain_tick_labels(tmp_path):
    """The evaluation map's colour bar and the replay's error panel showed 10^-1 labels."""
    from uwbloc.experiments.synthetic_flight import SyntheticFlightConfig, synthetic_fwf_flight
    from uwbloc.io.flight_log import read_flight_log
    from uwbloc.plot import plot_replay_errors

    scenario = uwbloc.SurveyScenario()
    deployment = uwbloc.Deployment.uniform(scenario, 200, rng=1)
    result = uwbloc.evaluate_mission("scan", deployment, rng=1)  # errors over > 1 decade
    fig = Figure(figsize=(8, 6))
    ax = plot_plan(
        uwbloc.plan_for("scan", scenario),
        scenario.area_m,
        ax=fig.add_subplot(),
        sensors_m=result.sensors_m,
        errors_m=result.errors_m,
    )
    (bar_ax,) = [a for a in fig.axes if a is not ax]
    labels = _tick_texts(bar_ax.yaxis)
    assert labels and not any("$" in t or "times" in t for t in labels), labels
    flight = synthetic_fwf_flight(SyntheticFlightConfig(duration_s=100.0), rng=4)
    replay = uwbloc.replay_flight(
        read_flight_log(flight.write(tmp_path / "f.csv")), truth_ahead_m=1.1
    )
    err_ax = plot_replay_errors(replay, Figure().add_subplot())
    assert err_ax.get_yscale() == "log"
    labels = _tick_texts(err_ax.yaxis)
    assert labels and not any("$" in t for t in labels), labels
