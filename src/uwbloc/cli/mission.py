"""``uwbloc mission``: the closed-loop mission (the main job; no arguments = default scenario)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from uwbloc.cli._common import (
    Area,
    add_node_hardware_flags,
    add_origin_flag,
    add_output_flags,
    folder,
    int_in,
    nonnegative_float,
    number_in,
    positive_float,
    print_json,
    probability,
    seed,
    show_progress,
)
from uwbloc.cli._progress import ProgressBar
from uwbloc.hardware.drone import BEBOP2_ENDURANCE_S
from uwbloc.hardware.duty_cycle import ETSI_G3_DUTY_CYCLE
from uwbloc.hardware.wakeup_radio import ANTENNA_PATTERNS, WakeUpLink
from uwbloc.io.atomic import atomic_write_bytes, prepare_output_dir, write_csv_rows
from uwbloc.io.fwf_log import mission_fwf_logs, write_fwf_log
from uwbloc.io.geodetic import EnuFrame
from uwbloc.io.geojson import feature_collection, mission_features, write_geojson
from uwbloc.plot import figure_png, new_figure, plot_mission
from uwbloc.simulation.config import MAX_AREA_SIDE_M, MAX_ENDURANCE_S, MAX_RETRY_COUNT
from uwbloc.simulation.mission import (
    FaultConfig,
    MissionConfig,
    MissionReport,
    NodeReport,
    run_mission,
)

#: The most nodes ``--nodes`` accepts (the mission benchmark runs 100 in ~2 s).
MAX_NODES = 10_000
#: Largest ``--shadowing-db``: measured outdoor shadowing is 4-12 dB; 30 dB already makes the
#: 35 m link reach anywhere from 1 m to 1 km at one sigma.
MAX_SHADOWING_DB = 30.0
#: Largest ``--gps-rmse``. Fixes already stop passing the precision gate (``--max-fix-radius``)
#: from 3-5 m of white GPS error; 50 m is a limit on the input, not a useful setting.
MAX_GPS_RMSE_M = 50.0
#: The most data ``--data-bytes`` gives each node: 10 MB (FWF's nodes hold kilobytes; each MB
#: costs the simulation about 1000 events per node).
MAX_DATA_BYTES = 10_000_000
MAP_SIZE_IN = (7.5, 6.0)
_OUTPUT_NAMES = ("mission_nodes.csv", "mission_path.csv", "mission.geojson", "mission_map.png")
NODE_COLUMNS = (
    "id",
    "found",
    "status",
    "true_x_m",
    "true_y_m",
    "est_x_m",
    "est_y_m",
    "error_m",
    "uncertainty_95_m",
    "alpha_sum_deg",
    "n_ranging_exchanges",
    "energy_mj",
    "data_collected_bytes",
    "data_delivered_bytes",
    "data_held_bytes",
    "data_unconfirmed_bytes",
    "data_lost",
    "attempts",
    "battery_died",
    "reason",
)


# Why a mission ended early, in words (the report keeps the code).
_ENDED = {
    "battery_exhausted": "battery_exhausted (the drone's endurance ran out; see --endurance)",
    "event_limit": "event_limit (the simulated-event budget ran out)",
}


def _non_default_model(config: MissionConfig) -> list[str]:
    """The error-model and radio settings that differ from the default scenario, in words."""
    default = MissionConfig()
    items = []
    if config.gps_rmse_m != default.gps_rmse_m or config.gps_tau_s != default.gps_tau_s:
        items.append(f"GPS {config.gps_rmse_m:g} m RMSE, tau {config.gps_tau_s:g} s")
    if config.faults.nlos_probability:
        items.append(f"NLOS {config.faults.nlos_probability:g}")
    if config.assumed_nlos_share:
        items.append(f"assumed NLOS {config.assumed_nlos_share:g}")
    if config.max_fix_radius_m != default.max_fix_radius_m:
        items.append(f"max fix radius {config.max_fix_radius_m:g} m")
    if config.wur.antenna_pattern != default.wur.antenna_pattern:
        items.append(f"{config.wur.antenna_pattern} antennas")
    if config.wur.shadowing_sigma_db:
        items.append(f"shadowing {config.wur.shadowing_sigma_db:g} dB")
    return items


def _percent(share: float) -> str:
    """A share as a percentage to three significant digits (0.0167 %, not 0.0 %)."""
    return f"{100 * share:.3g} %"


def _node_row(n: NodeReport) -> dict[str, Any]:
    est = n.estimated_position_m or (None, None)
    return {
        "id": n.id,
        "found": n.found,
        "status": n.status,
        "true_x_m": n.true_position_m[0],
        "true_y_m": n.true_position_m[1],
        "est_x_m": est[0],
        "est_y_m": est[1],
        "error_m": n.error_m,
        "uncertainty_95_m": n.uncertainty_95_m,
        "alpha_sum_deg": n.alpha_sum_deg,
        "n_ranging_exchanges": n.n_ranging_exchanges,
        "energy_mj": f"{n.energy_mj:.3f}",
        "data_collected_bytes": n.data_collected_bytes,
        "data_delivered_bytes": n.data_delivered_bytes,
        "data_held_bytes": n.data_held_bytes,
        "data_unconfirmed_bytes": n.data_unconfirmed_bytes,
        "attempts": n.attempts,
        "battery_died": n.battery_died,
        "reason": n.reason,
        "data_lost": n.data_lost,
    }


def _write_outputs(report: MissionReport, out: Path, plot: bool, frame: EnuFrame) -> list[str]:
    files = [
        write_csv_rows(out / "mission_nodes.csv", map(_node_row, report.nodes), NODE_COLUMNS),
        write_csv_rows(
            out / "mission_path.csv",
            ({"x_m": x, "y_m": y} for x, y in report.path_m.tolist()),
            ("x_m", "y_m"),
        ),
        write_geojson(
            out / "mission.geojson",
            feature_collection(mission_features(report, frame), name="uwbloc mission"),
        ),
    ]
    if plot:
        fig, (ax,) = new_figure(MAP_SIZE_IN)
        plot_mission(report, ax=ax)
        files.append(atomic_write_bytes(out / "mission_map.png", figure_png(fig)))
    return [str(f) for f in files]


def _write_logs(report: MissionReport, folder: Path, frame: EnuFrame) -> list[str]:
    """One FWF-format flight log per node that returned a range (``node_<id>.csv``)."""
    logs = mission_fwf_logs(report, frame)
    return [str(write_fwf_log(folder / f"node_{k}.csv", text)) for k, text in logs.items()]


def _config(args: argparse.Namespace) -> MissionConfig:
    return MissionConfig(
        area_m=args.area,
        n_nodes=args.nodes,
        altitude_m=args.altitude,
        scan_spacing_m=args.spacing,
        alpha_sum_deg=args.alpha_sum,
        data_bytes=args.data_bytes,
        hardware=args.hardware,
        node_sleep=args.node_sleep,
        max_attempts=args.max_attempts,
        max_fix_radius_m=args.max_fix_radius,
        assumed_nlos_share=args.assume_nlos,
        duty_cycle_limit=args.duty_cycle_limit,
        endurance_s=args.endurance,
        gps_rmse_m=args.gps_rmse,
        gps_tau_s=args.gps_tau,
        wur=WakeUpLink(shadowing_sigma_db=args.shadowing_db, antenna_pattern=args.antenna),
        faults=FaultConfig(
            wur_beacon_loss=args.loss,
            uwb_frame_loss=args.loss,
            bursty=args.bursty,
            nlos_probability=args.nlos,
        ),
    )


def run(args: argparse.Namespace) -> int:
    config = _config(args)
    out = prepare_output_dir(args.out) if args.out else None
    log_out = prepare_output_dir(args.log_out, name="--log-out") if args.log_out else None
    with ProgressBar("mission", unit="nodes", enabled=show_progress(args)) as bar:
        report = run_mission(config, rng=args.seed, progress=bar)
    if args.json:
        names = _OUTPUT_NAMES[: len(_OUTPUT_NAMES) - args.no_plot]
        planned = [str(out / name) for name in names] if out else []
        if log_out:
            ranged = sorted({r.node_id for r in report.ranging_records})
            planned += [str(log_out / f"node_{k}.csv") for k in ranged]
        print_json({**report.as_dict(), "files": planned})
        if out:
            _write_outputs(report, out, not args.no_plot, args.origin)
        if log_out:
            _write_logs(report, log_out, args.origin)
        return 0
    print(
        f"mission: {config.area_m[0]:g} x {config.area_m[1]:g} m, {len(report.nodes)} nodes, "
        f"altitude {config.altitude_m:g} m, alpha sum >= {config.alpha_sum_deg:g} deg, "
        f"loss {args.loss:g}, hardware {report.hardware}"
        f"{', node sleep' if config.node_sleep else ''}, seed {args.seed}"
        + "".join(f", {item}" for item in _non_default_model(config))
    )
    statuses = [n.status + (" (battery died)" if n.battery_died else "") for n in report.nodes]
    width = max([30, *(len(st) for st in statuses)])
    header = (
        f"{'id':>3} {'status':<{width}} {'error m':>8} {'95% m':>6} {'alpha deg':>9} "
        f"{'ranges ok/tried':>15} {'tries':>5} {'energy mJ':>10} {'data got/all B':>15}"
    )
    print(header)
    for n, status in zip(report.nodes, statuses, strict=True):
        err = "-" if n.error_m is None else f"{n.error_m:.2f}"
        radius = "-" if n.uncertainty_95_m is None else f"{n.uncertainty_95_m:.2f}"
        alpha = "-" if n.alpha_sum_deg is None else f"{n.alpha_sum_deg:.0f}"
        ranges = f"{n.n_completed_exchanges}/{n.n_ranging_exchanges}"
        data = f"{n.data_delivered_bytes}/{n.data_collected_bytes}"
        print(
            f"{n.id:>3} {status:<{width}} {err:>8} {radius:>6} {alpha:>9} {ranges:>15} "
            f"{n.attempts:>5} {n.energy_mj:>10.2f} {data:>15}"
        )
    errors = [n.error_m for n in report.nodes if n.error_m is not None]
    accuracy = f"mean error {sum(errors) / len(errors):.2f} m" if errors else "none localised"
    total = report.totals()
    energy = sum(n.energy_mj for n in report.nodes) / max(len(report.nodes), 1)
    delivered = sum(n.status == "delivered" for n in report.nodes)
    print(
        f"found {total['nodes_found']}/{len(report.nodes)} nodes, {accuracy}, {delivered} "
        f"delivered; mean energy per node {energy:.1f} mJ, {total['data_delivered_bytes']} B "
        f"received, {total['duration_s']:.0f} s, {total['flight_distance_m']:.0f} m flown"
        + (
            f", ended early: {_ENDED.get(report.ended_reason, report.ended_reason)}"
            if report.ended_reason
            else ""
        )
    )
    print(
        f"beacons: {total['beacons']}, busiest {total['beacon_duty_cycle_window_s']:g} s "
        f"{_percent(total['beacon_duty_cycle_busiest'])} (limit "
        f"{_percent(config.duty_cycle_limit)}), {total['beacon_wait_s']:.1f} s waited; "
        f"{total['events']} events in {total['wall_time_s']:.2f} s"
    )
    imprecise = sum(n.reason == "fix rejected: precision" for n in report.nodes)
    if imprecise:
        print(
            f"hint: {imprecise} node(s) given up because no fix got its own 95 % error radius "
            f"(the GPS offset its way-points share left out) within --max-fix-radius "
            f"{config.max_fix_radius_m:g} m; raise it, or give the drone better GPS "
            "(--gps-rmse: the GPS error that differs between way-points does count)"
        )
    if out:
        print("wrote " + ", ".join(_write_outputs(report, out, not args.no_plot, args.origin)))
    if log_out:
        print("flight logs " + ", ".join(_write_logs(report, log_out, args.origin)))
    return 0


def register(sub: Any) -> None:
    """Add the ``mission`` subcommand."""
    p = sub.add_parser(
        "mission",
        help="simulate a closed-loop find-localise-download mission",
        description="Simulate the closed-loop mission of FWF: the drone scans the field, wakes "
        "each node with its wake-up radio, flies the triangle flight policy, localises the node "
        "and downloads its data. No flags: the paper's default scenario. In the table: 'error m' "
        "is against the simulated truth (evaluation only); '95% m' the drone's own 95 % error "
        "radius (its fix plus the GPS offset its way-points share, which --max-fix-radius leaves "
        "out); 'alpha deg' the alpha sum "
        "the fix achieved (the smallest sector, seen from the node, holding its way-points), at "
        "least the --alpha-sum the flight policy guarantees; 'ranges ok/tried' the UWB exchanges "
        "completed and started; 'tries' the service attempts; 'data got/all B' the bytes the "
        "drone received of those the node collected.",
    )
    p.add_argument("--nodes", type=int_in(0, MAX_NODES), default=5, help="sensor nodes")
    p.add_argument("--area", type=Area(MAX_AREA_SIDE_M), default=(40.0, 40.0), help="field size")
    p.add_argument(
        "--altitude",
        type=positive_float,
        default=15.0,
        help="flight height above the nodes [m] (the nodes are assumed on one plane); below the "
        "wake-up radio's 35 m range, and low enough that --spacing stays below the ground range",
    )
    p.add_argument(
        "--spacing",
        type=number_in(1.0, 1000.0),
        default=20.0,
        help="scan line spacing [m]; below the wake-up radio's ground range (31.6 m at 15 m)",
    )
    p.add_argument(
        "--alpha-sum",
        type=number_in(0.0, 60.0, low_open=True, high_open=True),
        default=30.0,
        help="required alpha sum of every accepted fix [deg]; the triangle's edge diverges at 60; "
        "30 is the largest Eq. 4 covers (FWF Fig. 13 wants > 40 for sub-metre errors, but with "
        "the paper's GPS the error barely changes: bench_mission_gps.py)",
    )
    p.add_argument(
        "--data-bytes",
        type=int_in(0, MAX_DATA_BYTES),
        default=1000,
        help="data held by each node [B]",
    )
    p.add_argument("--seed", type=seed, default=2022, help="random seed")
    p.add_argument("--loss", type=probability, default=0.0, help="beacon and UWB frame loss")
    p.add_argument("--bursty", action="store_true", help="bursty (Gilbert-Elliott) UWB loss")
    p.add_argument(
        "--nlos", type=probability, default=0.0, help="share of ranges with the +0.5 m NLOS bias"
    )
    p.add_argument(
        "--assume-nlos",
        type=number_in(0.0, 0.5),
        default=0.0,
        metavar="P",
        help="share of NLOS ranges the drone assumes (its error model; --nlos is the simulated "
        "one): widens every range's sigma by the +0.5 m bias's spread, so a fix resting on a "
        "biased range near overhead fails the precision gate instead of being reported (at most "
        "0.5, where that spread is largest)",
    )
    p.add_argument(
        "--max-attempts",
        type=int_in(1, MAX_RETRY_COUNT),
        default=3,
        help="service attempts per node (first try, revisits) before it is given up on",
    )
    p.add_argument(
        "--max-fix-radius",
        type=number_in(0.1, 1000.0),
        default=3.0,
        metavar="M",
        help="reject a fix whose own 95 %% error radius exceeds this [m] and fly more way-points; "
        "this radius leaves out the GPS offset all its way-points share, which no way-point "
        "reduces, so the table's '95%% m' (which includes it) can be larger",
    )
    add_node_hardware_flags(p)
    p.add_argument(
        "--duty-cycle-limit",
        type=number_in(0.0, 1.0, low_open=True),
        default=ETSI_G3_DUTY_CYCLE,
        help="beacon transmit-time limit over every 60 s (ETSI EN 300 220 g3: 0.1)",
    )
    p.add_argument(
        "--endurance",
        type=number_in(1.0, MAX_ENDURANCE_S),
        default=BEBOP2_ENDURANCE_S,
        help="drone flight time [s] (Parrot Bebop 2: 1500); the drone returns home in time",
    )
    p.add_argument(
        "--gps-rmse",
        type=number_in(0.0, MAX_GPS_RMSE_M),
        default=0.6,
        help="horizontal RMSE of the drone's GPS fixes [m] (FWF Sec. 5.2: 0.6; RTK GNSS: a few cm)",
    )
    p.add_argument(
        "--gps-tau",
        type=nonnegative_float,
        default=60.0,
        help="correlation time of the GPS error (Gauss-Markov) [s]; 0: white",
    )
    p.add_argument(
        "--shadowing-db",
        type=number_in(0.0, MAX_SHADOWING_DB),
        default=0.0,
        help="log-normal shadowing of the wake-up link, sigma [dB]",
    )
    p.add_argument(
        "--antenna",
        choices=ANTENNA_PATTERNS,
        default="isotropic",
        help="wake-up antennas: isotropic (the paper's -2.3 dBi) or vertical dipoles "
        "(null overhead)",
    )
    p.add_argument(
        "--out",
        type=folder,
        default=None,
        help="write CSVs, a GeoJSON map and a PNG map into this folder",
    )
    p.add_argument("--no-plot", action="store_true", help="with --out: no PNG map")
    p.add_argument(
        "--log-out",
        type=folder,
        default=None,
        metavar="DIR",
        help="write one FWF-format flight log per node into this folder (see uwbloc replay)",
    )
    add_origin_flag(p)
    add_output_flags(p)
    p.set_defaults(
        func=run,
        flag_names={
            "n_nodes": "--nodes",
            "scan_spacing_m": "--spacing",
            "uwb_frame_loss": "--loss",
            "wur_beacon_loss": "--loss",
            "nlos_probability": "--nlos",
            "gps_rmse_m": "--gps-rmse",
            "max_fix_radius_m": "--max-fix-radius",
            "assumed_nlos_share": "--assume-nlos",
            "gps_tau_s": "--gps-tau",
            "shadowing_sigma_db": "--shadowing-db",
            "antenna_pattern": "--antenna",
        },
    )
