"""uwbloc: find and query wireless sensor nodes from a drone with UWB ranging and a wake-up radio.

The reference algorithms of Niculescu et al., "Fly, Wake-up, Find" (2022) and Betti Sorbelli &
Pinotti (2018), batch first and in SI units. Start with :func:`localize`.
"""

from uwbloc import synthetic
from uwbloc.cost import range_cost, range_cost_gradient, range_cost_hessian, range_residuals
from uwbloc.grid_search import GridSearchResult, grid_search_minimum
from uwbloc.multilateration import DEFAULT_MAX_ITERATIONS, DEFAULT_TOL_M, METHODS, localize
from uwbloc.result import FAILURE_FLAGS, LocalizationResult, Status, status_message
from uwbloc.synthetic import SyntheticProblems, noisy_ranges, random_problems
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
    "GridSearchResult",
    "LocalizationResult",
    "Status",
    "SyntheticProblems",
    "Waypoints",
    "__version__",
    "covariance_from_fisher",
    "crlb_m",
    "error_ellipse",
    "fisher_information",
    "gdop",
    "grid_search_minimum",
    "ground_range_from_slant",
    "localize",
    "noisy_ranges",
    "random_problems",
    "range_cost",
    "range_cost_gradient",
    "range_cost_hessian",
    "range_residuals",
    "read_waypoints_csv",
    "status_message",
    "synthetic",
]
