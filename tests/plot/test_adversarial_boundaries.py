"""Figures at their boundary (second adversarial pass, issue 12): objects of the wrong type
gave AttributeErrors, bad sizes reached matplotlib (a MemoryError at dpi 10^6), malformed
overlays were drawn or crashed with an IndexError."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.figure import Figure

import uwbloc
import uwbloc.plot as up
from uwbloc import SurveyScenario, plan_for
from uwbloc.plot._style import MAX_DPI

POS = np.array([[0.0, 0.0], [30.0, 0.0], [0.0, 30.0]])
RANGES = np.array([20.0, 20.0, 20.0])
PLAN = plan_for("scan", SurveyScenario(area_m=(200.0, 200.0)))


@pytest.mark.parametrize(
    ("call", "name"),
    [
        (lambda: up.plot_localization(POS, RANGES, "result"), "result"),
        (lambda: up.plot_localization(POS, RANGES, ax="ax"), "ax"),
        (lambda: up.plot_plan("scan"), "plan"),
        (lambda: up.plot_mission("report"), "report"),
        (lambda: up.replay_figure("replay"), "replay"),
        (lambda: up.plot_replay_map(None), "replay"),
        (lambda: up.plot_experiment("table"), "result"),
        (lambda: up.experiment_figure(None), "result"),
        (lambda: up.figure_png("figure"), "figure"),
    ],
)
def test_objects_of_the_wrong_type_are_named(call, name):
    with pytest.raises(TypeError, match=f"`{name}` must be a"):
        call()


@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        (dict(dpi=0), ValueError, "`dpi` must be >= 1"),
        (dict(dpi=10**6), ValueError, f"`dpi` must be <= {MAX_DPI}"),
        (dict(dpi=1.5), TypeError, "`dpi` must be an integer"),
    ],
)
def test_png_resolution_is_checked(kwargs, error, message):
    figure = Figure()
    with pytest.raises(error, match=message):
        up.figure_png(figure, **kwargs)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (((-1.0, 3.0),), "`figsize` must be"),
        (((1e6, 3.0),), "`figsize` must be"),
        (((np.nan, 3.0),), "`figsize` must be"),
        ((5.0,), "`figsize` must be"),
        (((4.0, 3.0), 0), "`ncols` must be >= 1"),
    ],
)
def test_new_figure_sizes_are_checked(args, message):
    with pytest.raises(ValueError, match=message):
        up.new_figure(*args)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (dict(area_m=(0.0, -1.0)), r"`area_m` must be \(width, height\) > 0"),
        (dict(area_m=(np.nan, 10.0)), r"`area_m` must be \(width, height\) > 0"),
        (dict(sensors_m=np.zeros((3, 2))), "give both or neither"),
        (dict(errors_m=np.zeros(3)), "give both or neither"),
        (
            dict(sensors_m=np.zeros(3), errors_m=np.zeros(3)),
            r"`sensors_m` must have shape \(n, 2\)",
        ),
        (dict(sensors_m=np.zeros((4, 2)), errors_m=np.zeros(3)), r"`errors_m` \(n,\)"),
    ],
)
def test_plan_overlays_are_checked(kwargs, message):
    with pytest.raises(ValueError, match=message):
        up.plot_plan(PLAN, ax=Figure().subplots(), **kwargs)


def test_plan_errors_with_nan_still_draw():
    ax = up.plot_plan(
        PLAN, ax=Figure().subplots(), sensors_m=np.zeros((3, 2)), errors_m=[np.nan, 1.0, 2.0]
    )
    assert "localised" in ax.get_title() or ax.collections


def test_localization_truth_of_the_wrong_shape_is_named():
    """Was numpy's "cannot reshape array of size 3 into shape (2,)"."""
    with pytest.raises(ValueError, match=r"`true_position_m` must have shape \(2,\)"):
        up.plot_localization(POS, RANGES, true_position_m=[1.0, 2.0, 3.0], ax=Figure().subplots())


@pytest.mark.parametrize("half_width_m", [0.0, -1.0, np.nan])
def test_replay_zoom_half_width_is_checked(tmp_path, half_width_m):
    from uwbloc.experiments.synthetic_flight import SyntheticFlightConfig

    flight = uwbloc.synthetic_fwf_flight(SyntheticFlightConfig(duration_s=30.0), rng=3)
    replay = uwbloc.replay_flight(uwbloc.read_flight_log(flight.write(tmp_path / "f.csv")))
    with pytest.raises(ValueError, match="`half_width_m` must be finite and > 0"):
        up.plot_replay_zoom(replay, Figure().subplots(), half_width_m=half_width_m)


@pytest.mark.parametrize("scale", [1e20, 1e200])
def test_the_zoom_inset_at_huge_coordinates_has_distinct_limits(scale):
    """Was matplotlib's "identical low and high xlims" warning: the inset's half-width (from a
    0.1 m ellipse) fell below the float spacing of the coordinates."""
    import warnings

    anchors, ranges = POS * scale, RANGES * scale
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ax = up.plot_localization(anchors, ranges, uwbloc.localize(anchors, ranges))
    inset = ax.figure.axes[-1]
    low, high = inset.get_xlim()
    assert high > low
