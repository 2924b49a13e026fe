"""Fly a static plan over a deployment, measure, localise, and score the mission (survey Sec. 3).

``plan_for`` builds the flight plan of any planner for a
:class:`~uwbloc.planning.deployment.SurveyScenario`; ``evaluate_mission`` flies it once over a
deployment in three separate steps:

1. measure (:meth:`~uwbloc.planning.deployment.Deployment.fly`, the physical world): every
   (way-point, sensor) pair in range gets one independent measurement;
2. localise (:func:`~uwbloc.planning.sensor_localization.localize_sensors`) from those
   :class:`~uwbloc.planning.deployment.Measurements` alone: each sensor uses the way-points its
   planner and variant choose from what it heard, and the core solver localises all sensors in
   one batch (trilateration: 3 way-points, multilateration: 6);
3. score against the true positions (errors, smallest distance and beta used).

Only step 3 reads the truth (``tests/planning/test_no_oracle.py`` replaces it by NaN after step 1
and checks that nothing changes). :func:`uwbloc.experiments.evaluate_missions` repeats over M
seeded missions and aggregates as the survey does.

Variants (survey Figs. 11-12): ``"base"`` (the planner as published), ``"6"`` (the first six
non-collinear way-points heard: SHORT6, DIR6, OMNI6) and ``"6opt"`` (SHORT6_OPT: triangle vertices
+ side midpoints; DIR6_OPT: all filled registers; OMNI6_OPT: the precise triple twice, re-measured).
Static baselines (SCAN, ...) use the first three (``"base"``) or six (``"6"``) way-points heard.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from uwbloc._validation import FloatArray, RngLike, as_generator, check_choice
from uwbloc.planning.deployment import Deployment, SurveyScenario
from uwbloc.planning.error_bounds import dmin_for_target
from uwbloc.planning.flight_plan import MAX_WAYPOINTS, FlightPlan
from uwbloc.planning.planner_dir import dir_plan
from uwbloc.planning.planner_omni import omni_plan
from uwbloc.planning.planner_short import short_plan
from uwbloc.planning.sensor_localization import (
    OPT_PLANNERS,
    PLANNERS,
    VARIANTS,
    localize_sensors,
)
from uwbloc.planning.static_paths import (
    double_scan,
    double_scan_spacing,
    hilbert,
    lmat,
    s_curves,
    scan,
    scan_spacing,
)
from uwbloc.planning.tsp import TspSolver

__all__ = [
    "PLANNERS",
    "VARIANTS",
    "MissionResult",
    "beta_angle",
    "evaluate_mission",
    "plan_for",
    "resolve_d_min",
]

# Sensors per chunk: at most 500, and few enough that the (way-points x sensors) matrices stay
# at about CHUNK_ELEMENTS entries (a few tens of MB) for plans with many way-points.
SENSOR_CHUNK = 500
CHUNK_ELEMENTS = 4_000_000


def resolve_d_min(planner: str, scenario: SurveyScenario) -> float:
    """``d_min``: the scenario's, else the smallest meeting its target (Eq. 8 / Eq. 10)."""
    if scenario.d_min_m is not None:
        return float(scenario.d_min_m)
    if planner not in ("dir", "omni"):
        return 0.0
    if scenario.target_eps_l_m is None:
        raise ValueError(f"{planner.upper()} needs `target_eps_l_m` or `d_min_m` in the scenario")
    return dmin_for_target(
        planner,  # type: ignore[arg-type]
        scenario.target_eps_l_m,
        eps_s_m=scenario.eps_s_m,
        altitude_m=scenario.altitude_m,
        iw_m=scenario.iw_m,
        d_max_m=scenario.d_max_m,
    )


def plan_for(
    planner: str,
    scenario: SurveyScenario,
    *,
    variant: str = "base",
    tsp_solver: TspSolver | str = "numpy",
    hilbert_level: int = 3,
    max_waypoints: int | None = MAX_WAYPOINTS,
) -> FlightPlan:
    """The static flight plan of ``planner`` for ``scenario``.

    SCAN and DOUBLE SCAN use the widest line spacing at which every sensor hears the
    way-points trilateration needs (:func:`~uwbloc.planning.static_paths.scan_spacing`,
    :func:`~uwbloc.planning.static_paths.double_scan_spacing`); S-CURVES radius ``d_max / 2``;
    LMAT side ``d_max``.

    Parameters
    ----------
    planner : {"short", "dir", "omni", "scan", "double-scan", "hilbert", "s-curves", "lmat"}
        The survey's planners (SHORT, DIR, OMNI) or a static baseline.
    scenario : SurveyScenario
        Field, altitude, range, precision and ``I_w`` (metres); DIR/OMNI also its
        ``target_eps_l_m`` or ``d_min_m``.
    variant : {"base", "6", "6opt"}
        ``"6opt"`` changes SHORT's plan (triangle side midpoints); the others change only which
        way-points a sensor is localised with (see :func:`evaluate_mission`).
    tsp_solver : {"numpy", "fast-tsp", "nearest"} or TspSolver
        SHORT's tour.
    hilbert_level : int
        HILBERT's curve order.
    max_waypoints : int or None
        Refuse a larger plan before anything is allocated
        (:class:`~uwbloc.planning.flight_plan.PlanTooLargeError`); None: no limit.

    Returns
    -------
    FlightPlan
        ``waypoints_m`` (W, 2) in flight order, ``path_m`` the flown polyline, ``length_m``,
        and DIR/OMNI's ``d_min_m`` and a-priori ``bound_m``.

    Examples
    --------
    >>> import uwbloc
    >>> plan = uwbloc.plan_for("dir", uwbloc.SurveyScenario())  # the survey's Fig. 10(b) field
    >>> plan.waypoints_m.shape, round(plan.length_m), round(plan.bound_m, 2)
    ((574, 2), 6014, 1.0)
    """
    check_choice(planner, "planner", PLANNERS)
    check_choice(variant, "variant", VARIANTS)
    if not isinstance(scenario, SurveyScenario):
        raise TypeError(f"`scenario` must be a SurveyScenario, got {type(scenario).__name__}")
    area, d_max, iw = scenario.area_m, scenario.d_max_m, scenario.iw_m
    limit = {"max_waypoints": max_waypoints}
    if planner == "short":
        return short_plan(
            area,
            d_max,
            with_midpoints=variant == "6opt",
            tsp_solver=tsp_solver,  # type: ignore[arg-type]
            **limit,
        )
    if planner in ("dir", "omni"):
        d_min = resolve_d_min(planner, scenario)
        build = dir_plan if planner == "dir" else omni_plan
        return build(
            area,
            d_max,
            d_min,
            iw,
            eps_s_m=scenario.eps_s_m,
            altitude_m=scenario.altitude_m,
            **limit,
        )
    if planner == "scan":
        return scan(area, scan_spacing(area, d_max, iw), iw, **limit)
    if planner == "double-scan":
        return double_scan(area, double_scan_spacing(area, d_max, iw), iw, **limit)
    if planner == "hilbert":
        return hilbert(area, hilbert_level, iw, **limit)
    if planner == "s-curves":
        return s_curves(area, d_max / 2.0, iw, **limit)
    return lmat(area, d_max, iw, **limit)


def beta_angle(
    waypoints_m: FloatArray, sensors_m: FloatArray, present: np.ndarray | None = None
) -> FloatArray:
    """The survey's beta: the smallest angle between the undirected lines sensor -> way-point.

    ``waypoints_m`` (S, k, 2), ``sensors_m`` (S, 2); ``present`` (S, k) marks the slots to use
    (default: all). For k = 3 its maximum is pi/3. A scoring quantity: it needs the true sensor
    positions.
    """
    v = waypoints_m - sensors_m[:, None, :]
    angle = np.mod(np.arctan2(v[..., 1], v[..., 0]), np.pi)
    if present is not None:
        angle = np.where(present, angle, np.nan)
    angle = np.sort(angle, axis=1)  # NaN (absent) last
    count = np.count_nonzero(np.isfinite(angle), axis=1)
    last = np.take_along_axis(angle, np.maximum(count - 1, 0)[:, None], axis=1)[:, 0]
    gaps = np.concatenate([np.diff(angle, axis=1), (angle[:, 0] + np.pi - last)[:, None]], axis=1)
    return np.where(np.isfinite(gaps), gaps, np.inf).min(axis=1)


@dataclass(frozen=True)
class MissionResult:
    """One mission's outcome.

    Attributes
    ----------
    errors_m : ndarray, shape (n,)
        Position error per sensor (NaN where not localised).
    localised : ndarray of bool, shape (n,)
        See :mod:`uwbloc.planning.sensor_localization` for what "localised" means.
    positions_m : ndarray, shape (n, 2)
        The estimates (NaN where not localised).
    sensors_m : ndarray, shape (n, 2)
        The true positions they are scored against.
    min_distance_m : float
        Smallest true ground distance of any measurement used (NaN if none).
    min_beta_rad : float
        Smallest beta (survey Sec. 2) over the localised sensors (NaN if none).
    path_length_m : float
    bound_m : float or None
        The planner's a-priori error bound (Eq. 8 / Eq. 10), if it has one.
    """

    planner: str
    variant: str
    errors_m: FloatArray
    localised: np.ndarray
    min_distance_m: float
    min_beta_rad: float
    path_length_m: float
    n_waypoints: int
    d_min_m: float | None
    bound_m: float | None
    positions_m: FloatArray = field(default_factory=lambda: np.empty((0, 2)), repr=False)
    sensors_m: FloatArray = field(default_factory=lambda: np.empty((0, 2)), repr=False)

    @property
    def n_sensors(self) -> int:
        return int(self.errors_m.size)

    @property
    def n_localized(self) -> int:
        return int(np.count_nonzero(self.localised))

    @property
    def n_not_localised(self) -> int:
        return int(np.count_nonzero(~self.localised))

    def _localised_errors(self) -> FloatArray:
        return self.errors_m[self.localised & np.isfinite(self.errors_m)]

    @property
    def max_error_m(self) -> float:
        e = self._localised_errors()
        return float(e.max()) if e.size else float("nan")

    @property
    def mean_error_m(self) -> float:
        e = self._localised_errors()
        return float(e.mean()) if e.size else float("nan")

    @property
    def p95_error_m(self) -> float:
        """95th percentile of the localised sensors' errors (linear interpolation)."""
        e = self._localised_errors()
        return float(np.percentile(e, 95.0)) if e.size else float("nan")

    def summary(self) -> dict[str, Any]:
        return {
            "planner": self.planner,
            "variant": self.variant,
            "n_sensors": self.n_sensors,
            "n_localized": self.n_localized,
            "mean_error_m": self.mean_error_m,
            "p95_error_m": self.p95_error_m,
            "max_error_m": self.max_error_m,
            "bound_m": self.bound_m,
            "n_not_localised": self.n_not_localised,
            "path_length_m": self.path_length_m,
            "min_distance_m": self.min_distance_m,
            "min_beta_deg": float(np.degrees(self.min_beta_rad)),
        }


def _chunk_size(n_waypoints: int) -> int:
    return int(max(1, min(SENSOR_CHUNK, CHUNK_ELEMENTS // max(n_waypoints, 1))))


def evaluate_mission(
    planner: str,
    deployment: Deployment,
    *,
    variant: str = "base",
    plan: FlightPlan | None = None,
    rng: RngLike = None,
    tsp_solver: TspSolver | str = "numpy",
) -> MissionResult:
    """Fly ``planner``'s plan over ``deployment`` once, localise every sensor, score the result.

    Measure, localise from the measurements only, then score (module docstring). A plan with
    fewer than three way-points localises nobody (every sensor counted as not localised).

    Parameters
    ----------
    planner : str
        One of :data:`PLANNERS` (see :func:`plan_for`).
    deployment : Deployment
        The scenario and the sensors' true positions, e.g.
        :meth:`Deployment.uniform(scenario, n_sensors, rng) <uwbloc.Deployment.uniform>`.
    variant : {"base", "6", "6opt"}
        Which way-points each sensor is localised with (module docstring); ``"6opt"`` for
        short, dir and omni only.
    plan : FlightPlan, optional
        A plan made already (default: :func:`plan_for` of ``planner``).
    rng : numpy.random.Generator, int or None
        The measurement noise.
    tsp_solver : str or TspSolver
        SHORT's tour when ``plan`` is not given.

    Returns
    -------
    MissionResult
        Per sensor ``errors_m`` and ``positions_m`` (NaN where not localised) and ``localised``;
        ``mean_error_m``, ``p95_error_m``, ``max_error_m``, ``path_length_m``, ``bound_m``.

    Examples
    --------
    >>> import uwbloc
    >>> deployment = uwbloc.Deployment.uniform(uwbloc.SurveyScenario(), 300, rng=1)
    >>> result = uwbloc.evaluate_mission("dir", deployment, rng=1)
    >>> int(result.localised.sum()), bool(result.max_error_m < result.bound_m)
    (300, True)
    """
    check_choice(planner, "planner", PLANNERS)
    check_choice(variant, "variant", VARIANTS)
    if variant == "6opt" and planner not in OPT_PLANNERS:
        raise ValueError("`variant` '6opt' exists for short, dir and omni only")
    if not isinstance(deployment, Deployment):
        raise TypeError(f"`deployment` must be a Deployment, got {type(deployment).__name__}")
    if plan is not None and not isinstance(plan, FlightPlan):
        raise TypeError(f"`plan` must be a FlightPlan, got {type(plan).__name__}")
    gen = as_generator(rng)
    if plan is None:
        plan = plan_for(planner, deployment.scenario, variant=variant, tsp_solver=tsp_solver)
    scenario = deployment.scenario
    n = deployment.n_sensors
    positions = np.full((n, 2), np.nan)
    localised = np.zeros(n, dtype=bool)
    used: list[np.ndarray] = []
    beam_width = plan.params.get("theta_rad") if planner == "dir" else None
    repeat = planner == "omni" and variant == "6opt"
    step = _chunk_size(plan.n_waypoints)
    for start in range(0, n, step):
        chunk = slice(start, min(start + step, n))
        # 1. The physical world: the only step that knows where the sensors are.
        measurements = deployment.fly(
            plan.waypoints_m, gen, sensors=chunk, beam_half_width_rad=beam_width, repeat=repeat
        )
        # 2. Measurements only.
        estimate = localize_sensors(planner, plan, measurements, scenario, variant=variant)
        positions[chunk] = estimate.positions_m
        localised[chunk] = estimate.localized
        used.append(estimate.selection.index)
    # 3. Score against the truth.
    return _score(planner, variant, plan, deployment.sensors_m, positions, localised, used)


def _score(
    planner: str,
    variant: str,
    plan: FlightPlan,
    truth_m: FloatArray,
    positions_m: FloatArray,
    localised: np.ndarray,
    used: list[np.ndarray],
) -> MissionResult:
    errors = np.where(localised, np.linalg.norm(positions_m - truth_m, axis=1), np.nan)
    min_dist = min_beta = float("nan")
    if localised.any():
        width = max(u.shape[1] for u in used)
        index = np.concatenate(
            [np.pad(u, ((0, 0), (0, width - u.shape[1])), constant_values=-1) for u in used]
        )[localised]
        sensors = truth_m[localised]
        pts = plan.waypoints_m[np.where(index >= 0, index, 0)]
        dist = np.hypot(pts[..., 0] - sensors[:, None, 0], pts[..., 1] - sensors[:, None, 1])
        dist = np.where(index >= 0, dist, np.inf)
        min_dist = float(np.min(dist))
        min_beta = float(np.min(beta_angle(pts, sensors, index >= 0)))
    return MissionResult(
        plan.planner if variant == "base" else f"{planner}{variant}",
        variant,
        errors,
        localised,
        min_dist,
        min_beta,
        plan.length_m,
        plan.n_waypoints,
        plan.d_min_m,
        plan.bound_m,
        positions_m,
        truth_m,
    )
