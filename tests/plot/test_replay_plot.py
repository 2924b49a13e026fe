"""Replay figures: object-oriented, on the given axes, labelled with units."""

from __future__ import annotations

import pytest

from uwbloc.experiments.flight_replay import replay_flight
from uwbloc.experiments.synthetic_flight import SyntheticFlightConfig, synthetic_fwf_flight
from uwbloc.io.flight_log import read_flight_log
from uwbloc.plot.replay import plot_replay_errors, plot_replay_map, replay_figure

matplotlib = pytest.importorskip("matplotlib")


@pytest.fixture(scope="module")
def replay(tmp_path_factory):
    flight = synthetic_fwf_flight(SyntheticFlightConfig(duration_s=100.0), rng=4)
    path = flight.write(tmp_path_factory.mktemp("plot") / "f.csv")
    return replay_flight(read_flight_log(path), truth_ahead_m=1.1)


def test_draws_on_the_given_axes(replay):
    from matplotlib.figure import Figure

    ax = Figure().add_subplot()
    assert plot_replay_map(replay, ax) is ax
    assert ax.get_xlabel() == "east [m]" and ax.get_ylabel() == "north [m]"
    labels = {t.get_text() for t in ax.get_legend().get_texts()}
    assert {"GPS track", "way-points", "truth", "95 % ellipse"} <= labels


def test_error_panel_and_figure(replay):
    ax = plot_replay_errors(replay)
    assert ax.get_xlabel() == "alpha sum [deg]" and "[m]" in ax.get_ylabel()
    figure = replay_figure(replay, title="t")
    assert len(figure.axes) == 3


def test_error_panel_without_truth(tmp_path):
    flight = synthetic_fwf_flight(SyntheticFlightConfig(duration_s=100.0), rng=4)
    blind = replay_flight(read_flight_log(flight.write(tmp_path / "f.csv")))
    ax = plot_replay_errors(blind)
    assert "no truth" in ax.texts[0].get_text()
    # The whole figure leaves the empty panel out (it was a third of the PNG, blank).
    assert len(replay_figure(blind).axes) == 2


def test_origin_label_says_take_off_or_first_fix(replay, tmp_path):
    from matplotlib.figure import Figure

    from uwbloc.io import EnuFrame, mission_fwf_logs, write_fwf_log
    from uwbloc.simulation import MissionConfig, run_mission

    ax = plot_replay_map(replay, Figure().add_subplot())
    assert "origin (take-off)" in {t.get_text() for t in ax.get_legend().get_texts()}
    # A simulated drone's log starts in the air: no take-off, the origin is its first fix.
    report = run_mission(MissionConfig(n_nodes=1), rng=1)
    (text,) = mission_fwf_logs(report, EnuFrame(47.0, 8.0)).values()
    airborne = replay_flight(read_flight_log(write_fwf_log(tmp_path / "n.csv", text)))
    ax = plot_replay_map(airborne, Figure().add_subplot())
    assert "origin (first GPS fix)" in {t.get_text() for t in ax.get_legend().get_texts()}
