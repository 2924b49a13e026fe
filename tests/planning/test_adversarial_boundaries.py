"""Planning at its boundary (second adversarial pass, issue 12): wrong types, malformed plans,
absurd sizes and a loose precision target, each a crash or a silent result before."""

from __future__ import annotations

import numpy as np
import pytest

from uwbloc import Deployment, FlightPlan, SurveyScenario, evaluate_mission, plan_for, solve_tsp
from uwbloc.cli.main import main
from uwbloc.planning import dir_error_bound, dmin_for_target, omni_error_bound
from uwbloc.planning.deployment import MAX_SENSORS

SCENARIO = SurveyScenario(area_m=(200.0, 200.0))


@pytest.mark.parametrize("scenario", [None, {"area_m": (1.0, 1.0)}, "400x400"])
def test_plan_for_names_a_scenario_of_the_wrong_type(scenario):
    """Was ``AttributeError: 'NoneType' object has no attribute 'area_m'``."""
    with pytest.raises(TypeError, match="`scenario` must be a SurveyScenario"):
        plan_for("scan", scenario)


def test_evaluate_mission_names_a_deployment_of_the_wrong_type():
    with pytest.raises(TypeError, match="`deployment` must be a Deployment"):
        evaluate_mission("scan", None)
    with pytest.raises(TypeError, match="`scenario` must be a SurveyScenario"):
        Deployment(None, np.zeros((2, 2)))


@pytest.mark.parametrize(
    ("waypoints", "message"),
    [
        ([[0.0, 0.0], [10.0, 0.0], [np.nan, 5.0]], "`waypoints_m` must be finite"),
        (np.zeros((3, 3)), r"`waypoints_m` must have shape \(n, 2\)"),
        (np.zeros(3), r"`waypoints_m` must have shape \(n, 2\)"),
    ],
)
def test_a_malformed_flight_plan_is_refused(waypoints, message):
    """A NaN way-point gave an evaluation with every error NaN; (n, 3) points were accepted."""
    with pytest.raises(ValueError, match=message):
        FlightPlan("scan", waypoints, np.zeros((2, 2)))
    with pytest.raises(ValueError, match=message.replace("waypoints_m", "path_m")):
        FlightPlan("scan", np.zeros((2, 2)), waypoints)


def test_sensor_count_has_a_documented_limit():
    """10^12 sensors was a 14.6 TiB MemoryError."""
    with pytest.raises(ValueError, match=f"`n_sensors` must be <= {MAX_SENSORS}"):
        Deployment.uniform(SCENARIO, 10**12)
    assert Deployment.uniform(SCENARIO, 10, rng=1).n_sensors == 10


@pytest.mark.parametrize("area", [5.0, "400x400", (1.0, 2.0, 3.0)])
def test_scenario_area_of_the_wrong_form_is_named(area):
    with pytest.raises(ValueError, match=r"`area_m` must be \(Qx, Qy\)"):
        SurveyScenario(area_m=area)


@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        (dict(duration_s=0.0), ValueError, "`duration_s` must be finite and > 0"),
        (dict(duration_s=np.nan), ValueError, "`duration_s` must be finite and > 0"),
        (dict(start=1.5), TypeError, "`start` must be an integer"),
        (dict(start=True), TypeError, "`start` must be an integer"),
    ],
)
def test_tsp_options_are_checked(kwargs, error, message):
    """``duration_s=0`` reached fast-tsp ("Duration must be strictly positive")."""
    points = np.random.default_rng(1).uniform(0, 10, (6, 2))
    with pytest.raises(error, match=message):
        solve_tsp(points, **kwargs)


@pytest.mark.parametrize("planner", ["dir", "omni"])
def test_a_loose_precision_target_gives_the_smallest_d_min(planner):
    """A target above the bound at the smallest d_min raised scipy's "f(a) and f(b) must have
    different signs". The smallest allowed d_min meets it, and a tighter target needs more."""
    geometry = dict(eps_s_m=0.1, altitude_m=20.0, iw_m=10.0)
    bound = dir_error_bound if planner == "dir" else omni_error_bound
    loose = dmin_for_target(planner, 1e20, **geometry)
    assert float(bound(0.1, 20.0, loose, 10.0)) <= 1e20
    assert dmin_for_target(planner, 1e21, **geometry) == loose  # looser still: the same
    assert dmin_for_target(planner, 1.0, **geometry) > dmin_for_target(planner, 1e3, **geometry)
    assert dmin_for_target(planner, 1e3, **geometry) >= loose


def test_plan_with_a_loose_target_error_through_the_cli(tmp_path, capsys):
    code = main(["plan", "dir", "--target-error", "1e9", "--no-plot", "--out", str(tmp_path)])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    assert "different signs" not in captured.err
