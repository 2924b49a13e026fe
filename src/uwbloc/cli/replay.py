"""``uwbloc replay LOG``: localise a flight log's node, whole flight and policy windows."""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

from uwbloc.cli._common import (
    add_output_flags,
    folder,
    int_in,
    number_in,
    print_json,
)
from uwbloc.experiments.flight_replay import (
    DEFAULT_GPS_SIGMA_M,
    MAX_REPLAY_WAYPOINTS,
    MAX_RESIDUAL_SCALE,
    FlightReplay,
    replay_flight,
)
from uwbloc.experiments.replay_outputs import WINDOW_COLUMNS, replay_features, window_rows
from uwbloc.io.atomic import atomic_write_bytes, prepare_output_dir, write_csv_rows
from uwbloc.io.flight_log import DEFAULT_TAKEOFF_ALTITUDE_M, FORMATS, read_flight_log
from uwbloc.io.flight_waypoints import SELECTIONS
from uwbloc.io.geojson import feature_collection, write_geojson
from uwbloc.localization.multilateration import METHODS
from uwbloc.localization.uncertainty import error_ellipse

_FILES = ("replay.geojson", "replay_windows.csv", "replay.png")
#: Largest known range offset ``--range-bias`` takes: DW1000 antenna-delay errors are tens of
#: centimetres and NLOS excesses a few metres; more is a unit mistake.
MAX_RANGE_BIAS_M = 10.0
#: Largest take-off threshold, node distance and GPS error the flags take (sanity limits, m).
MAX_TAKEOFF_ALTITUDE_M = 100.0
MAX_TRUTH_AHEAD_M = 1000.0
MAX_GPS_SIGMA_M = 100.0
_SCALE_95 = math.sqrt(-2.0 * math.log(0.05))


def _range_bias(text: str) -> float | str:
    if text in ("auto", "estimate"):
        return text
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"must be 'auto', 'estimate' or a number of metres, got {text!r}"
        ) from None
    if not (math.isfinite(value) and abs(value) <= MAX_RANGE_BIAS_M):
        raise argparse.ArgumentTypeError(
            f"must be 'auto', 'estimate' or metres in [-{MAX_RANGE_BIAS_M:g}, "
            f"{MAX_RANGE_BIAS_M:g}], got {text!r}"
        )
    return value


def _print_text(replay: FlightReplay) -> None:
    log = replay.log.summary()
    wp = replay.waypoints
    dropped = ", ".join(f"{v} {k}" for k, v in log["dropped_rows"].items() if v) or "none"
    lost = "no counter" if log["lost_packets"] is None else f"{log['lost_packets']} lost packets"
    print(f"log            {log['file']} ({log['format']}): {log['rows']} rows, ", end="")
    print(f"{log['duration_s']:.1f} s")
    print(f"               dropped rows: {dropped}; {lost}")
    if log["takeoff_time_s"] is not None:
        print(
            f"take-off       at {log['takeoff_time_s']:.1f} s (barometer reads "
            f"{log['ground_altitude_m']:.2f} m on the ground); {log['airborne_rows']} rows airborne"
        )
    origin = "take-off point" if wp.origin == "takeoff" else "first fix: no ground phase"
    print(
        f"ENU origin     lat {wp.frame.latitude_deg:.7f} deg, lon {wp.frame.longitude_deg:.7f} "
        f"deg ({origin})"
    )
    rule = "one per new GPS fix while airborne" if wp.selection == "new-fix" else "marked"
    fate = "dropped" if wp.selection == "new-fix" else "clipped to r = 0"
    short = (
        f"; {wp.short_slant} more {fate}: slant shorter than the height" if wp.short_slant else ""
    )
    print(f"way-points     {wp.n_waypoints} ({rule}){short}")
    if replay.range_bias_m:
        print(f"range bias     {replay.range_bias_m:+.3f} m (removed from every slant range)")
    x, y = replay.estimate.position_m
    print(f"estimate       east {x:.3f} m, north {y:.3f} m of the origin")
    print(f"               lat {replay.latitude_deg:.7f} deg, lon {replay.longitude_deg:.7f} deg")
    major, minor, angle = error_ellipse(replay.covariance_m2)
    print(
        f"95 % ellipse   {_SCALE_95 * float(major):.2f} m x {_SCALE_95 * float(minor):.2f} m "
        f"(semi-axes), major axis at {math.degrees(float(angle)):.0f} deg from east"
    )
    print(f"status         {replay.estimate.message}")
    scale = replay.residual_scale
    if replay.fit_warning:
        print(f"fit            {replay.fit_warning}")
    else:
        limit = f"limit {MAX_RESIDUAL_SCALE:g}"
        print(f"fit            ok: residuals typically {scale:.1f} sigma ({limit})")
    if replay.truth_m is not None:
        tx, ty = replay.truth_m
        inside = "inside" if replay.inside_95 else "OUTSIDE"
        print(
            f"truth          east {tx:.3f} m, north {ty:.3f} m: error {replay.error_m:.3f} m, "
            f"{inside} the 95 % ellipse"
        )
    summary = replay.as_dict(windows=False)["window_summary"]
    opts = replay.options
    print(
        f"windows        {replay.n_windows} of {opts['n_waypoints']} way-points each (policy "
        f"edge for an alpha sum of {opts['min_alpha_sum_deg']:g} deg)"
    )
    if replay.truth_m is not None and replay.n_windows:
        print(
            f"               median error {summary['median_error_m']:.2f} m, max "
            f"{summary['max_error_m']:.2f} m, truth inside the 95 % ellipse in "
            f"{100 * summary['inside_95']:.0f} % ({summary['n_failed']} failed)"
        )
        print("error by alpha sum (FWF Fig. 13):")
        heads = ("alpha sum", "windows", "mean m", "median m", "max m", "in 95 %")
        print("  " + " ".join(h.rjust(w) for h, w in zip(heads, (10, 8, 8, 9, 7, 8), strict=True)))
        for row in replay.error_table():
            if not row["n_windows"]:
                print(f"  {row['alpha_sum_deg']:>10} {0:>8}")
                continue
            print(
                f"  {row['alpha_sum_deg']:>10} {row['n_windows']:>8} {row['mean_error_m']:>8.2f} "
                f"{row['median_error_m']:>9.2f} {row['max_error_m']:>7.2f} "
                f"{100 * row['inside_95']:>7.0f}%"
            )


def _write(replay: FlightReplay, out: Path, plot: bool) -> list[str]:
    files = [
        write_geojson(
            out / "replay.geojson",
            feature_collection(replay_features(replay), name=f"uwbloc replay {replay.log.source}"),
        ),
        write_csv_rows(out / "replay_windows.csv", window_rows(replay), WINDOW_COLUMNS),
    ]
    if plot:
        from uwbloc.plot import figure_png, replay_figure

        figure = replay_figure(replay, title=f"Replay of {Path(replay.log.source).name}")
        files.append(atomic_write_bytes(out / "replay.png", figure_png(figure)))
    return [str(f) for f in files]


def run(args: argparse.Namespace) -> int:
    out = prepare_output_dir(args.out) if args.out else None
    log = read_flight_log(args.log, args.format, takeoff_altitude_m=args.takeoff_altitude_m)
    replay = replay_flight(
        log,
        n_waypoints=args.waypoints,
        min_alpha_sum_deg=args.min_alpha_sum,
        truth_ahead_m=args.truth_ahead_m,
        gps_sigma_m=args.gps_sigma_m,
        range_bias_m=args.range_bias,
        select=args.select,
        method=args.method,
        robust=args.robust,
        domain=args.domain,
    )
    if args.json:
        planned = [str(out / n) for n in _FILES[: len(_FILES) - args.no_plot]] if out else []
        print_json({**replay.as_dict(windows=not args.no_windows), "files": planned})
    else:
        _print_text(replay)
    if out:
        written = _write(replay, out, not args.no_plot)
        if not args.json:  # -q quiets progress only, as in every other command
            print("wrote          " + ", ".join(written))
    return 0 if replay.estimate.success else 1


def register(sub: Any) -> None:
    """Add the ``replay`` subcommand."""
    p = sub.add_parser(
        "replay",
        help="localise the node of a flight log (whole flight and policy windows)",
        description="Replay a flight log: way-points (one per new GPS fix while airborne), the "
        "node's estimate from the whole flight with lat/lon and covariance, and the flight "
        "policy's windows of N way-points (FWF Figs. 12-13).",
    )
    p.add_argument("log", help="the log file (FWF's 10-column CSV, or a headed CSV)")
    p.add_argument("--format", choices=FORMATS, default="fwf", help="log format")
    p.add_argument(
        "--waypoints",
        type=int_in(3, MAX_REPLAY_WAYPOINTS),
        default=3,
        metavar="N",
        help="way-points per window",
    )
    p.add_argument(
        "--min-alpha-sum",
        type=number_in(0.0, 60.0, low_open=True, high_open=True),
        default=30.0,
        metavar="DEG",
        help="alpha sum whose triangle edge (Eq. 4 up to 30 deg, the exact wide-angle edge "
        "beyond, as mission --alpha-sum) spaces a window's way-points [deg]",
    )
    p.add_argument(
        "--truth-ahead-m",
        type=number_in(0.0, MAX_TRUTH_AHEAD_M),
        default=None,
        metavar="D",
        help="the node was D m ahead of the drone's heading at take-off (FWF: 1.1): report errors",
    )
    p.add_argument(
        "--gps-sigma-m",
        type=number_in(0.0, MAX_GPS_SIGMA_M),
        default=DEFAULT_GPS_SIGMA_M,
        metavar="S",
        help="GPS error per axis relative to the take-off fix [m]: the covariance adds S^2 per "
        "axis for the drift all way-points share, the fit weights each fix's own error with "
        "S/sqrt(2) per axis",
    )
    p.add_argument(
        "--domain",
        choices=("ground", "slant"),
        default="ground",
        help="fit the ground-projected ranges (FWF's) or the slant ranges with the node at "
        "height 0 and GPS/barometer error per axis (the ML fit near overhead)",
    )
    p.add_argument(
        "--robust",
        action="store_true",
        help="whole flight: reject ranges that disagree with the rest (NLOS, a second node's) "
        "and refit (uwbloc.ROBUST_UWB)",
    )
    p.add_argument(
        "--range-bias",
        type=_range_bias,
        default="auto",
        metavar="auto|estimate|M",
        help="slant-range offset to remove: fit it to the whole flight ('estimate'), a known "
        "value in metres, or 'auto' (estimate unless --select marked)",
    )
    p.add_argument(
        "--select",
        choices=SELECTIONS,
        default="new-fix",
        help="way-points: one per new GPS fix while airborne, or the rows a simulated drone "
        "marked as its own (uwbloc's mission logs)",
    )
    p.add_argument("--method", choices=METHODS, default="newton", help="solver")
    p.add_argument(
        "--takeoff-altitude-m",
        type=number_in(0.0, MAX_TAKEOFF_ALTITUDE_M, low_open=True),
        default=DEFAULT_TAKEOFF_ALTITUDE_M,
        metavar="A",
        help="height above the ground reading that counts as airborne [m]",
    )
    p.add_argument(
        "--out", type=folder, default=None, metavar="DIR", help="write replay.geojson, a PNG, a CSV"
    )
    p.add_argument("--no-plot", action="store_true", help="with --out: no PNG")
    p.add_argument("--no-windows", action="store_true", help="with --json: leave out the windows")
    add_output_flags(p, json_help="print one JSON object")
    p.set_defaults(
        func=run,
        flag_names={"path": "LOG", "log": "LOG"},
        flag_phrases={
            "use format 'csv'": "add --format csv",
            "use format 'fwf'": "drop --format csv",
            "select 'new-fix' instead": "use --select new-fix instead",
            "`robust=True` needs method='newton'": "--robust needs --method newton",
            "outliers='reject' needs": "--robust needs",
            "`domain='slant'` applies to select='new-fix' without `robust`": "--domain slant "
            "applies to --select new-fix without --robust",
        },
    )
