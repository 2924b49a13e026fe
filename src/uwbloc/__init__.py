"""uwbloc: find and query wireless sensor nodes from a drone with UWB ranging and a wake-up radio.

The reference algorithms of Niculescu et al., "Fly, Wake-up, Find" (2022) and Betti Sorbelli &
Pinotti (2018), batch first and in SI units. Start with :func:`localize` (multilateration),
:func:`plan_triangle` (the flight policy), :func:`plan_for` / :func:`evaluate_mission` (the
survey's planners) and :func:`run_mission` (the simulated closed loop). The experiments that
reproduce the papers live in :mod:`uwbloc.paper_experiments` and
:mod:`uwbloc.survey_experiments`.
"""

from uwbloc import synthetic
from uwbloc.cost import range_cost, range_cost_gradient, range_cost_hessian, range_residuals
from uwbloc.deployment import Deployment, SurveyScenario
from uwbloc.energy_session import SessionEnergy, simulate_session
from uwbloc.error_bounds import (
    dir_error_bound,
    dmin_for_target,
    localization_precision,
    max_ground_error,
    omni_error_bound,
)
from uwbloc.flight_plan import FlightPlan
from uwbloc.flight_policy import (
    alpha_angles,
    guaranteed_alpha_sum,
    plan_triangle,
    policy_case,
    triangle_edge_m,
    triangle_waypoints,
)
from uwbloc.grid_search import GridSearchResult, grid_search_minimum
from uwbloc.mission import FaultConfig, MissionConfig, MissionReport, NodeReport, run_mission
from uwbloc.mission_evaluation import (
    MissionResult,
    MissionSummary,
    evaluate_mission,
    evaluate_missions,
    plan_for,
    select_waypoints,
)
from uwbloc.montecarlo import SweepTask, run_sweep
from uwbloc.multilateration import DEFAULT_MAX_ITERATIONS, DEFAULT_TOL_M, METHODS, localize
from uwbloc.result import FAILURE_FLAGS, LocalizationResult, Status, status_message
from uwbloc.synthetic import SyntheticProblems, noisy_ranges, random_problems
from uwbloc.tsp import TspTour, solve_tsp
from uwbloc.uncertainty import (
    DEFAULT_RANGE_SIGMA_M,
    covariance_from_fisher,
    crlb_m,
    error_ellipse,
    fisher_information,
    gdop,
)
from uwbloc.waypoint_io import read_waypoints_csv
from uwbloc.waypoints import Waypoints, ground_range_from_slant

__version__ = "0.1.0"

__all__ = [
    "DEFAULT_MAX_ITERATIONS",
    "DEFAULT_RANGE_SIGMA_M",
    "DEFAULT_TOL_M",
    "FAILURE_FLAGS",
    "METHODS",
    "Deployment",
    "FaultConfig",
    "FlightPlan",
    "GridSearchResult",
    "LocalizationResult",
    "MissionConfig",
    "MissionReport",
    "MissionResult",
    "MissionSummary",
    "NodeReport",
    "SessionEnergy",
    "Status",
    "SurveyScenario",
    "SweepTask",
    "SyntheticProblems",
    "TspTour",
    "Waypoints",
    "__version__",
    "alpha_angles",
    "covariance_from_fisher",
    "crlb_m",
    "dir_error_bound",
    "dmin_for_target",
    "error_ellipse",
    "evaluate_mission",
    "evaluate_missions",
    "fisher_information",
    "gdop",
    "grid_search_minimum",
    "ground_range_from_slant",
    "guaranteed_alpha_sum",
    "localization_precision",
    "localize",
    "max_ground_error",
    "noisy_ranges",
    "omni_error_bound",
    "plan_for",
    "plan_triangle",
    "policy_case",
    "random_problems",
    "range_cost",
    "range_cost_gradient",
    "range_cost_hessian",
    "range_residuals",
    "read_waypoints_csv",
    "run_mission",
    "run_sweep",
    "select_waypoints",
    "simulate_session",
    "solve_tsp",
    "status_message",
    "synthetic",
    "triangle_edge_m",
    "triangle_waypoints",
]
