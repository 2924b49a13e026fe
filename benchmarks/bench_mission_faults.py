"""Issue 15, "finish the job": missions under faults, measured with ``uwbloc mission --json``.

For every loss P in {0.1, 0.2, 0.3}, independent and bursty, and seeds 1..10 on the default
scenario: is every node delivered, is no byte lost (data conservation), is every found node within
3 m, and does every found node have ``alpha_sum_deg >= guaranteed_alpha_sum_deg >= requested``?
Then the closed-form ``method``s without faults (seeds 0-30): how many nodes they find, and
that none is over 3 m; and vertical dipoles at 5-11 m (seeds 0-40): how many are delivered.

Run: ``python benchmarks/bench_mission_faults.py [--seeds 10] [--alpha-sum 30]``.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import time

from uwbloc.cli.main import main as uwbloc_main
from uwbloc.hardware import WakeUpLink
from uwbloc.simulation import MissionConfig, run_mission

#: A found node farther off than this is a wrong fix (issue 15's bound).
MAX_ERROR_M = 3.0


def mission_json(*flags: str) -> dict:
    """Run ``uwbloc mission ... --json`` in-process and parse its output."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        code = uwbloc_main(["mission", *flags, "--json", "--quiet"])
    if code != 0:
        raise RuntimeError(f"uwbloc mission {' '.join(flags)} exited {code}")
    return json.loads(out.getvalue())


def check_nodes(report: dict, requested_deg: float) -> dict:
    """The issue's per-node properties for one mission report."""
    nodes = report["nodes"]
    found = [n for n in nodes if n["found"]]
    return {
        "nodes": len(nodes),
        "delivered": sum(n["status"] == "delivered" for n in nodes),
        "conserved": all(
            not n["data_lost"]
            and n["data_delivered_bytes"] + n["data_held_bytes"] == n["data_collected_bytes"]
            for n in nodes
        ),
        "max_error_m": max((n["error_m"] for n in found), default=0.0),
        "errors_m": [n["error_m"] for n in found],
        "alpha_sums_deg": [n["alpha_sum_deg"] for n in found],
        "alpha_ok": all(
            n["alpha_sum_deg"] >= n["guaranteed_alpha_sum_deg"] >= requested_deg for n in found
        ),
        "max_attempts": max((n["attempts"] for n in nodes), default=0),
        "energy_mj": [n["energy_mj"] for n in nodes],
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--alpha-sum", type=float, default=30.0)
    args = parser.parse_args()
    start = time.perf_counter()
    failures = 0
    worst = 0.0
    print(
        f"{'loss':>5} {'bursty':>6} {'delivered':>11} {'conserved':>9} {'max err m':>9} "
        f"{'alpha ok':>8} {'max tries':>9} {'mean err m':>10} {'mean mJ':>8}"
    )
    for bursty in (False, True):
        for loss in (0.1, 0.2, 0.3):
            rows = []
            for seed in range(1, args.seeds + 1):
                flags = [
                    "--loss",
                    str(loss),
                    "--seed",
                    str(seed),
                    "--alpha-sum",
                    str(args.alpha_sum),
                ]
                rows.append(
                    check_nodes(
                        mission_json(*flags, *(["--bursty"] if bursty else [])), args.alpha_sum
                    )
                )
            nodes = sum(r["nodes"] for r in rows)
            delivered = sum(r["delivered"] for r in rows)
            conserved = all(r["conserved"] for r in rows)
            max_err = max(r["max_error_m"] for r in rows)
            alpha_ok = all(r["alpha_ok"] for r in rows)
            errors = [e for r in rows for e in r["errors_m"]]
            energy = [e for r in rows for e in r["energy_mj"]]
            ok = delivered == nodes and conserved and max_err <= MAX_ERROR_M and alpha_ok
            failures += not ok
            worst = max(worst, max_err)
            print(
                f"{loss:>5g} {bursty!s:>6} {delivered:>5}/{nodes:<5} {conserved!s:>9} "
                f"{max_err:>9.2f} {alpha_ok!s:>8} {max(r['max_attempts'] for r in rows):>9} "
                f"{sum(errors) / len(errors):>10.3f} {sum(energy) / len(energy):>8.1f}"
            )
    print(
        f"{'PASS' if not failures else 'FAIL'}: {failures} failing configuration(s); worst error "
        f"{worst:.2f} m (bound {MAX_ERROR_M:g} m); {time.perf_counter() - start:.1f} s wall"
    )
    # The closed-form methods, whose answers the mission reports when asked (no CLI flag:
    # MissionConfig.method), no faults, seeds 0-30: found, and none over the bound.
    for method in ("two-circle", "rbmml", "srls", "paper"):
        found = []
        for seed in range(31):
            report = run_mission(MissionConfig(method=method), rng=seed)
            found += [n.error_m for n in report.nodes if n.found]
        over = sum(e > MAX_ERROR_M for e in found)
        print(
            f"method {method:<10} seeds 0-30: {len(found)}/155 found, {over} over "
            f"{MAX_ERROR_M:g} m, largest {max(found, default=0.0):.2f} m"
        )
    # Vertical dipoles (a ring of wake-up reach, a null overhead), 10 m scan spacing, seeds 0-40.
    for altitude in (5.0, 8.0, 10.0, 11.0):
        config = MissionConfig(
            altitude_m=altitude, scan_spacing_m=10.0, wur=WakeUpLink(antenna_pattern="dipole")
        )
        nodes = [n for seed in range(41) for n in run_mission(config, rng=seed).nodes]
        delivered = sum(n.status == "delivered" for n in nodes)
        largest = max((n.error_m for n in nodes if n.found), default=0.0)
        print(
            f"dipoles at {altitude:g} m, seeds 0-40: {delivered}/{len(nodes)} delivered, "
            f"largest error {largest:.2f} m"
        )


if __name__ == "__main__":
    main()
