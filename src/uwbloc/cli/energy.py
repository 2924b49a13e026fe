"""``uwbloc energy``: a node's energy for one session, from the simulated timeline."""

from __future__ import annotations

import argparse
from typing import Any

from uwbloc.cli._common import (
    add_node_hardware_flags,
    add_output_flags,
    int_in,
    number_in,
    print_json,
)
from uwbloc.simulation.energy_session import simulate_session

#: Limits of the flags (FWF uses 3-13 way-points, 100-1000 B and one hour of listening).
MAX_WAYPOINTS = 1000
MAX_PACKET_BYTES = 1_000_000
MAX_LISTEN_S = 86_400.0
#: Table 3 of FWF: one hour of listening, then the session, 100 B.
TABLE3_LISTEN_S = 3600.0
TABLE3_WAYPOINTS = (3, 8, 13)
#: Table 3 as printed (mJ); the 1 % / 3 way-points cell reads 8549, a typo for 8649
#: (docs/paper-readings.md).
TABLE3_PAPER_MJ: dict[float | None, tuple[float, float, float]] = {
    None: (17.0, 31.0, 46.0),
    0.015: (12969.0, 12983.0, 12997.0),
    0.01: (8649.0, 8663.0, 8677.0),
    0.005: (4329.0, 4343.0, 4357.0),
}


def _table3(args: argparse.Namespace) -> int:
    """FWF Table 3: UWB + WUR energy of 1 h listening + a session, paper beside simulation."""
    fixed = [
        flag
        for flag, value, default in (
            ("--waypoints", args.waypoints, 3),
            ("--listen-s", args.listen_s, 0.0),
            ("--duty-cycle", args.duty_cycle, None),
        )
        if value != default
    ]
    if fixed:
        raise ValueError(
            f"`--table3` sets {', '.join(f'`{f}`' for f in fixed)} itself (3/8/13 way-points, "
            "1 h of listening, WUR and three duty cycles); leave them out"
        )
    rows = []
    for duty_cycle, paper in TABLE3_PAPER_MJ.items():
        for n, paper_mj in zip(TABLE3_WAYPOINTS, paper, strict=True):
            session = simulate_session(
                n,
                args.packet_bytes,
                listen_s=TABLE3_LISTEN_S,
                duty_cycle=duty_cycle,
                hardware=args.hardware,
                node_sleep=args.node_sleep,
                battery_j=args.battery_j,
            )
            rows.append(
                {
                    "listening": "WUR" if duty_cycle is None else f"UWB {duty_cycle:.1%} DC",
                    "duty_cycle": duty_cycle,
                    "n_waypoints": n,
                    "hardware": session.hardware,
                    "paper_mj": paper_mj,
                    "uwb_and_wur_mj": session.uwb_and_wur_mj,
                }
            )
    if args.json:
        print_json(rows)
        return 0
    print(
        f"FWF Table 3: UWB + WUR energy [mJ] of {TABLE3_LISTEN_S:g} s listening and one session "
        f"({args.packet_bytes} B), simulated with hardware {args.hardware}"
        f"{', node sleep' if args.node_sleep else ''} (paper in brackets)"
    )
    if args.hardware == "fwf":
        print("(--hardware fwf: powers fitted to this table and Fig. 10: it checks the timeline)")
    print(f"{'listening':<14}" + "".join(f"{f'{n} way-points':>22}" for n in TABLE3_WAYPOINTS))
    for label in dict.fromkeys(r["listening"] for r in rows):
        cells = [r for r in rows if r["listening"] == label]
        print(
            f"{label:<14}"
            + "".join(f"{r['uwb_and_wur_mj']:>12.1f} ({r['paper_mj']:>7g})" for r in cells)
        )
    print("(paper's 1 % / 3 way-points cell reads 8549, a typo for 8649)")
    return 0


def run(args: argparse.Namespace) -> int:
    if args.table3:
        return _table3(args)
    if args.duty_cycle is not None and args.listen_s == 0:
        raise ValueError(
            "`--duty-cycle` sets how the node listens before the session, and `--listen-s` is 0: "
            "give `--listen-s` too (Table 3 listens 3600 s; `uwbloc energy --table3` prints it)"
        )
    session = simulate_session(
        args.waypoints,
        args.packet_bytes,
        listen_s=args.listen_s,
        duty_cycle=args.duty_cycle,
        hardware=args.hardware,
        node_sleep=args.node_sleep,
        battery_j=args.battery_j,
    )
    payload = session.as_dict()
    if args.json:
        print_json(payload)
        return 0
    listening = "WUR" if args.duty_cycle is None else f"UWB at {args.duty_cycle:.1%} duty cycle"
    print(
        f"{args.waypoints} way-points, {args.packet_bytes} B, {args.listen_s:g} s listening "
        f"({listening}); hardware {session.hardware}"
        f"{', node sleep between way-points' if args.node_sleep else ''}"
    )
    if session.battery_depleted:
        print(
            f"warning: the node's {args.battery_j:g} J battery ran too low during the session: "
            f"{session.ranges_received} of {args.waypoints} ranges received, "
            f"{session.data_delivered_bytes} of {args.packet_bytes} B delivered (the rest is "
            "still held by the node)"
        )
    print(f"node energy          {session.node_energy_mj:10.3f} mJ (all electronics, all states)")
    print(
        f"session (Fig. 10)    {session.session_energy_mj:10.3f} mJ (ranging+waiting+acquisition)"
    )
    note = (
        "Table 3's quantity"
        if args.listen_s == TABLE3_LISTEN_S
        else f"Table 3's quantity after {TABLE3_LISTEN_S:g} s listening: add --listen-s "
        f"{TABLE3_LISTEN_S:g}, or see --table3"
    )
    print(f"UWB + WUR            {session.uwb_and_wur_mj:10.3f} mJ ({note})")
    print("by state and module (mJ):")
    for state, modules in payload["by_state_and_module_mj"].items():
        cells = "  ".join(f"{m} {v:9.4f}" for m, v in modules.items())
        print(f"  {state:<12} {cells}")
    return 0


def register(sub: Any) -> None:
    """Add the ``energy`` subcommand."""
    p = sub.add_parser(
        "energy",
        help="node energy of one localisation-acquisition session",
        description="Simulate one session of FWF Sec. 5.1 and print the node's energy: the node "
        "listens for --listen-s (wake-up radio, or a duty-cycled UWB receiver), the drone ranges "
        "at --waypoints way-points and downloads --packet-bytes.",
    )
    p.add_argument(
        "--waypoints", type=int_in(1, MAX_WAYPOINTS), default=3, help="ranging way-points"
    )
    p.add_argument(
        "--packet-bytes",
        type=int_in(0, MAX_PACKET_BYTES),
        default=100,
        help="data downloaded from the node [B]",
    )
    p.add_argument(
        "--listen-s",
        type=number_in(0.0, MAX_LISTEN_S),
        default=0.0,
        help="listening before the session [s] (Table 3: 3600)",
    )
    p.add_argument(
        "--duty-cycle",
        type=number_in(0.0, 1.0, low_open=True),
        default=None,
        help="listen with a UWB receiver on this duty cycle instead of the WUR (e.g. 0.01); "
        "needs --listen-s > 0",
    )
    add_node_hardware_flags(p)
    p.add_argument(
        "--battery-j",
        type=number_in(0.0, 1e6, low_open=True),
        default=50.0,
        help="energy stored in the node's battery [J]",
    )
    p.add_argument(
        "--table3",
        action="store_true",
        help="print FWF Table 3 (3/8/13 way-points; WUR and 1.5/1/0.5 %% duty-cycled UWB "
        "listening for 1 h) beside the paper",
    )
    add_output_flags(p)
    p.set_defaults(func=run, flag_names={"n_waypoints": "--waypoints"})
