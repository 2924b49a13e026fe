"""Issue 15, energy and accuracy, measured with the CLI's ``--json``.

* Default scenario (``uwbloc mission``: 40 x 40 m, 5 nodes, seed 2022), ``--hardware fwf``, no
  loss: mean node energy (goal <= 31 mJ, FWF Fig. 10 for 3 way-points) and mean error (goal
  <= 0.6 m, the paper's field figure); the same over seeds 1..N, since five nodes of one seed
  are a small sample (a GPS offset shared by a fix's way-points alone gives 0.53 m on average;
  ``bench_mission_gps.py``).
* ``--alpha-sum 45`` against 30 on the same seeds: every found node guaranteed and achieving 45,
  mean error not above the 30 deg run's.
* The datasheet profile and the node-sleep protocol variant on the same seeds.
* ``uwbloc energy`` still reproduces Table 3 (within 1 mJ) and Fig. 10's extremes (0.5 mJ).

Run: ``python benchmarks/bench_mission_energy.py [--seeds 200]``.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json

import numpy as np
from bench_mission_faults import check_nodes, mission_json

from uwbloc.cli.main import main as uwbloc_main

TABLE3_ATOL_MJ = 1.0
FIG10_ATOL_MJ = 0.5
FIG10 = {(3, 100): 30.8, (13, 1000): 60.6}


def energy_json(*flags: str):
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert uwbloc_main(["energy", *flags, "--json", "--quiet"]) == 0
    return json.loads(out.getvalue())


def summary(flags: list[str], seeds: range, requested: float) -> dict:
    errors, energy, alphas, ok = [], [], [], True
    for seed in seeds:
        c = check_nodes(mission_json(*flags, "--seed", str(seed)), requested)
        errors += c["errors_m"]
        energy += c["energy_mj"]
        alphas += c["alpha_sums_deg"]
        ok &= c["alpha_ok"] and c["delivered"] == c["nodes"]
    return {
        "mean_error_m": sum(errors) / len(errors),
        "mean_energy_mj": sum(energy) / len(energy),
        "all_delivered_and_guaranteed": ok,
        "alpha_sum_deg": np.percentile(alphas, [0, 5, 50, 95]),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--seeds", type=int, default=200)
    args = parser.parse_args()
    seeds = range(1, args.seeds + 1)
    default = check_nodes(mission_json(), 30.0)
    print(
        f"default scenario (seed 2022): mean node energy "
        f"{sum(default['energy_mj']) / len(default['energy_mj']):.2f} mJ (goal <= 31), mean "
        f"error {sum(default['errors_m']) / len(default['errors_m']):.3f} m (goal <= 0.6), "
        f"{default['delivered']}/{default['nodes']} delivered"
    )
    rows = {
        "fwf, 30 deg": (["--alpha-sum", "30"], 30.0),
        "fwf, 45 deg": (["--alpha-sum", "45"], 45.0),
        "datasheet, 30 deg": (["--hardware", "datasheet"], 30.0),
        "fwf, node sleep": (["--node-sleep"], 30.0),
        "datasheet, node sleep": (["--hardware", "datasheet", "--node-sleep"], 30.0),
    }
    for label, (flags, requested) in rows.items():
        s = summary(flags, seeds, requested)
        print(
            f"{label:<22} seeds 1..{args.seeds}: mean node energy {s['mean_energy_mj']:6.2f} mJ, "
            f"mean error {s['mean_error_m']:.3f} m, all delivered with alpha >= guaranteed >= "
            f"{requested:g}: {s['all_delivered_and_guaranteed']}"
        )
        low, p5, median, p95 = s["alpha_sum_deg"]
        print(
            f"{'':<22} achieved alpha sum: median {median:.0f} deg, 5 %-95 % {p5:.0f}-{p95:.0f}, "
            f"least {low:.1f}"
        )
    worst = 0.0
    for row in energy_json("--table3"):
        worst = max(worst, abs(row["uwb_and_wur_mj"] - row["paper_mj"]))
    print(f"Table 3: worst cell {worst:.2f} mJ from the paper (tolerance {TABLE3_ATOL_MJ:g})")
    for (n, size), paper in FIG10.items():
        got = energy_json("--waypoints", str(n), "--packet-bytes", str(size))["session_energy_mj"]
        print(
            f"Fig. 10 ({n} way-points, {size} B): {got:.2f} mJ, paper {paper} (tol {FIG10_ATOL_MJ})"
        )


if __name__ == "__main__":
    main()
