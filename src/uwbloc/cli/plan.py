"""``uwbloc plan PLANNER``: a static flight plan over an area, as CSV + PNG (+ JSON summary).

With ``--evaluate`` the plan is also flown over ``--sensors`` uniform random sensors (``--missions``
times, seeded by ``--seed``): the measurements are drawn with the scenario's noise model (uniform
slant error in [-eps_s, eps_s]), every sensor is localised from its measurements only, and the
errors are printed beside the path length; the PNG colours each localised sensor by its error.
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from uwbloc.cli._common import (
    add_origin_flag,
    add_output_flags,
    area,
    folder,
    int_in,
    nonnegative_float,
    number_in,
    positive_float,
    print_json,
    show_progress,
)
from uwbloc.cli._common import seed as seed_flag
from uwbloc.cli._progress import ProgressBar
from uwbloc.experiments.mission_sweeps import MissionSummary, run_missions, summarize_missions
from uwbloc.io.atomic import atomic_write_bytes, prepare_output_dir, write_csv_rows
from uwbloc.io.geojson import feature_collection, plan_features, write_geojson
from uwbloc.io.qgc_plan import qgc_plan, write_qgc_plan
from uwbloc.planning.deployment import SurveyScenario
from uwbloc.planning.flight_plan import WAYPOINT_COLUMNS, FlightPlan, PlanTooLargeError
from uwbloc.planning.mission_evaluation import PLANNERS, MissionResult, plan_for
from uwbloc.plot import figure_png, new_figure, plot_plan

#: Kept for callers of 0.2's ``uwbloc.cli.plan.parse_area``; new code uses ``_common.area``.
parse_area = area

#: Default precision of DIR and OMNI when neither ``--target-error`` nor ``--d-min`` is given.
DEFAULT_TARGET_ERROR_M = 1.0

#: Largest ``--sensors`` and ``--missions`` accepted (a sanity limit: 10^6 sensors on the
#: survey's 400 x 400 m area is one per 0.16 m^2).
MAX_SENSORS = 1_000_000
MAX_MISSIONS = 10_000
#: Largest evaluation accepted: way-points x sensors x missions (the evaluation handles about
#: 20 million (way-point, sensor) pairs per second on one core: about 25 s).
MAX_EVALUATION_PAIRS = 500_000_000
DEFAULT_SENSORS = 300
# Library argument -> the flag a user typed (for size errors).
_FLAGS = {
    "area_m": "--area",
    "iw_m": "--iw",
    "d_max_m": "--range/--altitude",
    "side_m": "--range/--altitude",
    "radius_m": "--range/--altitude",
    "level": "--hilbert-level",
}


def _check_evaluate_flags(args: argparse.Namespace) -> None:
    # The flag types check the ranges; what is left is the combination.
    options = (("--sensors", args.sensors), ("--missions", args.missions), ("--seed", args.seed))
    given = [flag for flag, value in options if value is not None]
    if not args.evaluate and given:
        raise ValueError(f"`{given[0]}` needs `--evaluate`")


def _plan(args: argparse.Namespace, scenario: SurveyScenario) -> FlightPlan:
    try:
        return plan_for(
            args.planner, scenario, tsp_solver=args.tsp, hilbert_level=args.hilbert_level
        )
    except PlanTooLargeError as exc:
        flags = sorted({_FLAGS.get(p, p) for p in exc.parameters})
        others = [f for f in flags if f != "--area"]
        # The planners' spacing follows from the other flags (range, altitude, beacon spacing).
        fix = "use a smaller --area" + (
            f" or change {' / '.join(others)} (they set the spacing)" if others else ""
        )
        raise ValueError(
            f"{' and '.join(f'`{f}`' for f in flags)} give ~{exc.count:.3g} {exc.what} for "
            f"{args.planner}, above the limit of {exc.limit:,} (uwbloc.planning."
            f"{exc.limit_name.upper()}): {fix}"
        ) from None


def _evaluation(summary: MissionSummary, n_sensors: int, seed: int) -> dict[str, Any]:
    return {
        "n_sensors": summary.n_sensors * summary.n_missions,
        "n_localized": summary.n_localized,
        "mean_error_m": summary.mean_error_m,
        "p95_error_m": summary.p95_error_m,
        "max_error_m": summary.max_error_m,
        "n_missions": summary.n_missions,
        "sensors_per_mission": n_sensors,
        "error_bound_m": summary.error_bound_m,
        "seed": seed,
    }


def _print_evaluation(ev: dict[str, Any], bound_m: float | None) -> None:
    missions = ev["n_missions"]
    per = "" if missions == 1 else f" x {missions} missions"
    print(
        f"evaluation     {ev['sensors_per_mission']} uniform sensors{per} (seed {ev['seed']}): "
        f"{ev['n_localized']} of {ev['n_sensors']} localised"
    )
    bound = "" if bound_m is None else f" (a-priori bound {bound_m:.3f} m)"
    print(
        f"error          mean {ev['mean_error_m']:.3f} m, p95 {ev['p95_error_m']:.3f} m, "
        f"max {ev['max_error_m']:.3f} m{bound}"
    )


def run(args: argparse.Namespace) -> int:
    _check_evaluate_flags(args)
    target = args.target_error
    if target is None and args.d_min is None:
        target = DEFAULT_TARGET_ERROR_M
    scenario = SurveyScenario(
        area_m=args.area,
        altitude_m=args.altitude,
        range_m=args.range,
        eps_s_m=args.eps_s,
        iw_m=args.iw,
        target_eps_l_m=target,
        d_min_m=args.d_min,
    )
    out = prepare_output_dir(args.out)
    plan = _plan(args, scenario)
    csv_path = out / f"plan_{args.planner}.csv"
    png_path = out / f"plan_{args.planner}.png"
    geojson_path = out / f"plan_{args.planner}.geojson"
    qgc_path = out / f"plan_{args.planner}.plan"
    files = [str(csv_path), str(geojson_path), str(qgc_path)]
    files += [] if args.no_plot else [str(png_path)]
    shown: MissionResult | None = None
    evaluation: dict[str, Any] = {}
    if args.evaluate:
        n_sensors = args.sensors or DEFAULT_SENSORS
        missions = args.missions or 1
        seed = 0 if args.seed is None else args.seed
        pairs = float(plan.n_waypoints) * n_sensors * missions
        if pairs > MAX_EVALUATION_PAIRS:
            raise ValueError(
                f"`--evaluate` would range {pairs:.3g} (way-point, sensor) pairs "
                f"({plan.n_waypoints} way-points x `--sensors` {n_sensors} x `--missions` "
                f"{missions}), above the "
                f"limit of {MAX_EVALUATION_PAIRS:.0e} (about 25 s): use fewer sensors or missions"
                " or a smaller `--area`"
            )
        bar = ProgressBar("plan --evaluate", missions, enabled=show_progress(args), unit="missions")
        with bar:
            results = run_missions(
                args.planner,
                scenario,
                n_sensors=n_sensors,
                missions=missions,
                seed=np.random.SeedSequence(seed),
                plan=plan,
                progress=bar,
            )
        shown = results[0]
        evaluation = _evaluation(summarize_missions(results), n_sensors, seed)

    def write() -> None:
        write_csv_rows(csv_path, plan.waypoint_rows(), WAYPOINT_COLUMNS)
        write_geojson(
            geojson_path,
            feature_collection(
                plan_features(plan, args.origin, scenario.area_m),
                name=f"uwbloc plan {args.planner}",
            ),
        )
        # QGroundControl flies the path's vertices at the plan's altitude above home.
        write_qgc_plan(qgc_path, qgc_plan(plan.path_m, scenario.altitude_m, args.origin))
        if not args.no_plot:
            fig, (ax,) = new_figure((7.5, 6.0))
            if shown is None:
                plot_plan(plan, scenario.area_m, ax=ax)
            else:
                plot_plan(
                    plan, scenario.area_m, ax=ax, sensors_m=shown.sensors_m, errors_m=shown.errors_m
                )
            atomic_write_bytes(png_path, figure_png(fig))

    summary = {**plan.summary(), **evaluation, "d_max_m": scenario.d_max_m, "files": files}
    if args.json:
        print_json(summary)  # results first: a failed write must not lose them
        write()
        return 0
    print(f"planner        {plan.planner}")
    print(
        f"area           {scenario.area_m[0]:g} x {scenario.area_m[1]:g} m, h = "
        f"{scenario.altitude_m:g} m, r = {scenario.range_m:g} m (d_max = {scenario.d_max_m:.2f} m)"
    )
    print(f"path length    {plan.length_m:.1f} m through {plan.n_waypoints} way-points")
    if plan.d_min_m is not None:
        print(f"d_min          {plan.d_min_m:.2f} m")
    if plan.bound_m is not None:
        print(f"error bound    {plan.bound_m:.3f} m (a priori, Eq. 8 / Eq. 10)")
    if evaluation:
        _print_evaluation(evaluation, plan.bound_m)
    write()
    print("wrote          " + ", ".join(files))
    return 0


def register(sub: Any) -> None:
    """Add the ``plan`` subcommand."""
    p = sub.add_parser(
        "plan",
        help="plan a static drone path (SHORT, DIR, OMNI, baselines)",
        description="Plan a static flight over a rectangular field (survey Sec. 2-3), print its "
        "length and a-priori error bound, write its way-points as CSV and a PNG map.",
    )
    p.add_argument("planner", choices=PLANNERS, help="the planner")
    p.add_argument("--area", type=area, default=(400.0, 400.0), help="field size")
    p.add_argument(
        "--altitude",
        type=nonnegative_float,
        default=20.0,
        help="flight height h above the sensors [m]",
    )
    p.add_argument(
        "--range", type=positive_float, default=100.0, help="communication range r (slant) [m]"
    )
    p.add_argument("--eps-s", type=nonnegative_float, default=0.1, help="slant precision eps_s [m]")
    p.add_argument(
        "--iw",
        type=number_in(0.01, 10_000.0),
        default=10.0,
        help="inter-way-point distance I_w [m]",
    )
    precision = p.add_mutually_exclusive_group()
    precision.add_argument(
        "--target-error",
        type=positive_float,
        default=None,
        help=f"DIR/OMNI: required precision eps_L [m], sets d_min (default: "
        f"{DEFAULT_TARGET_ERROR_M:g} when --d-min is not given)",
    )
    precision.add_argument(
        "--d-min",
        type=nonnegative_float,
        default=None,
        help="DIR/OMNI: the smallest ground distance of a measurement d_min [m], instead",
    )
    p.add_argument(
        "--tsp",
        default="auto",
        choices=("auto", "numpy", "fast-tsp", "nearest"),
        help="SHORT's TSP solver (auto: fast-tsp when installed, else numpy)",
    )
    p.add_argument("--hilbert-level", type=int_in(1, 10), default=3, help="HILBERT: curve order")
    p.add_argument(
        "--evaluate",
        action="store_true",
        help="also fly the plan over random sensors and report the localisation errors",
    )
    p.add_argument(
        "--sensors",
        type=int_in(1, MAX_SENSORS),
        default=None,
        help=f"--evaluate: sensors per mission, uniform in the area (default {DEFAULT_SENSORS})",
    )
    p.add_argument(
        "--missions",
        type=int_in(1, MAX_MISSIONS),
        default=None,
        help="--evaluate: missions to pool (default 1)",
    )
    p.add_argument("--seed", type=seed_flag, default=None, help="--evaluate: root seed (default 0)")
    p.add_argument(
        "--out",
        type=folder,
        default="uwbloc-out",
        help="folder for the CSV, GeoJSON, QGroundControl .plan and PNG files",
    )
    p.add_argument("--no-plot", action="store_true", help="no PNG")
    add_origin_flag(p)
    add_output_flags(p)
    p.set_defaults(
        func=run,
        flag_names={"target_eps_l_m": "--target-error", "altitude_m": "--altitude"},
    )
