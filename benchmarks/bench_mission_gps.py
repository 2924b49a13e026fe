"""Issue 15, the default scenario's mean error and what sets it: the drone's GPS.

The default scenario (``uwbloc mission``: 40 x 40 m, 5 nodes, 15 m, alpha sum 30 deg, ``--hardware
fwf``, no loss) on seed 2022 (the CLI's default, through ``--json``) and on seeds 1..N (the
library's ``run_mission``, the same code), with:

* the mean node error, its 95 % confidence interval over seeds (1.96 standard errors of the
  per-seed means) and the share of seeds whose five-node mean is <= 0.6 m (issue 15's goal, the
  paper's field figure);
* where seed 2022 falls among the seeds;
* the floor the GPS sets: a way-point error shared by the way-points of one fix moves the
  estimate by itself and shows in no residual; for a zero-mean Gaussian offset of sigma per
  axis (0.6 m horizontal RMSE -> 0.424 m) its mean length is ``sigma sqrt(pi / 2)`` = 0.532 m;
* the same missions without GPS error (UWB and barometer only), without range and barometer
  error (GPS only), with white GPS (``--gps-tau 0``) and with RTK-grade GPS (``--gps-rmse 0.02``);
* under faults: 30 % bursty loss, 10 % and 30 % NLOS ranges, without and with the drone
  assuming that share (``--assume-nlos``), and the assumption's cost when there is no NLOS;
* the largest error of a found node in each row;
* for each, the share of found nodes whose truth lies inside the drone's own 95 % ellipse
  (``covariance_m2``; ``uncertainty_95_m`` is its semi-major axis) and the mean node energy.

Run: ``python benchmarks/bench_mission_gps.py [--seeds 200]``.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
from bench_mission_faults import mission_json

from uwbloc.simulation import FaultConfig, MissionConfig, run_mission
from uwbloc.simulation.report import CHI2_2DOF_95

GOAL_M = 0.6
DEFAULT_SEED = 2022
ROWS: dict[str, dict] = {
    "the paper's 0.6 m RMSE, drifting (tau = 60 s; default)": {},
    "0.6 m RMSE, white (--gps-tau 0)": {"gps_tau_s": 0.0},
    "RTK grade, 0.02 m (--gps-rmse 0.02)": {"gps_rmse_m": 0.02},
    "none (ranges and barometer only)": {"gps_rmse_m": 0.0},
    "GPS only (no range or barometer error)": {
        "range_sigma_m": 0.0,
        "clock_offset_ppm": 0.0,
        "antenna_residual_m": 0.0,
        "baro_sigma_m": 0.0,
        "baro_bias_sigma_m": 0.0,
    },
    "default GPS, 30 % bursty loss": {
        "faults": FaultConfig(wur_beacon_loss=0.3, uwb_frame_loss=0.3, bursty=True)
    },
    "default GPS, 10 % NLOS ranges (+0.5 m)": {"faults": FaultConfig(nlos_probability=0.1)},
    "default GPS, 30 % NLOS ranges": {"faults": FaultConfig(nlos_probability=0.3)},
    "10 % NLOS, the drone assuming it (--assume-nlos 0.1)": {
        "faults": FaultConfig(nlos_probability=0.1),
        "assumed_nlos_share": 0.1,
    },
    "30 % NLOS, --assume-nlos 0.3": {
        "faults": FaultConfig(nlos_probability=0.3),
        "assumed_nlos_share": 0.3,
    },
    "no NLOS, --assume-nlos 0.3 (the assumption's cost)": {"assumed_nlos_share": 0.3},
}


def _inside(node) -> bool:
    offset = np.subtract(node.estimated_position_m, node.true_position_m)
    return bool(offset @ np.linalg.solve(np.asarray(node.covariance_m2), offset) <= CHI2_2DOF_95)


def sweep(config: MissionConfig, seeds: range) -> dict:
    per_seed, inside, energy, errors = [], [], [], []
    for seed in seeds:
        report = run_mission(config, rng=seed)
        found = [n for n in report.nodes if n.found]
        errors += [n.error_m for n in found]
        per_seed.append(float(np.mean([n.error_m for n in found])))
        inside += [_inside(n) for n in found]
        energy += [n.energy_mj for n in report.nodes]
    means = np.array(per_seed)
    half = 1.96 * means.std(ddof=1) / math.sqrt(len(means))
    return {
        "mean_m": float(np.mean(errors)),
        "ci_m": (float(means.mean() - half), float(means.mean() + half)),
        "seed_std_m": float(means.std(ddof=1)),
        "share_seeds_ok": float(np.mean(means <= GOAL_M)),
        "per_seed_m": means,
        "inside_95": float(np.mean(inside)),
        "energy_mj": float(np.mean(energy)),
        "max_m": float(np.max(errors)),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--seeds", type=int, default=200)
    args = parser.parse_args()
    seeds = range(1, args.seeds + 1)
    start = time.perf_counter()
    cli = mission_json()
    found = [n for n in cli["nodes"] if n["found"]]
    default_mean = float(np.mean([n["error_m"] for n in found]))
    print(
        f"seed {DEFAULT_SEED} (uwbloc mission --json): mean error {default_mean:.3f} m (goal <= "
        f"{GOAL_M}), mean node energy {np.mean([n['energy_mj'] for n in cli['nodes']]):.2f} mJ, "
        f"mean 95 % radius {np.mean([n['uncertainty_95_m'] for n in found]):.2f} m"
    )
    sigma_axis = MissionConfig().gps_rmse_m / math.sqrt(2.0)
    print(
        f"floor of a shared GPS offset ({sigma_axis:.3f} m per axis): mean length "
        f"{sigma_axis * math.sqrt(math.pi / 2.0):.3f} m"
    )
    print(
        f"seeds 1..{args.seeds}, as the README's table: row | mean error | 95 % CI of the mean | "
        "seeds with mean <= 0.6 m | truth in the drone's 95 % ellipse | node energy | largest "
        "error | (per-seed sd)"
    )
    for label, overrides in ROWS.items():
        s = sweep(MissionConfig(**overrides), seeds)
        low, high = s["ci_m"]
        print(
            f"| {label} | {s['mean_m']:.3f} m | {low:.3f}-{high:.3f} m | "
            f"{100 * s['share_seeds_ok']:.0f} % | {100 * s['inside_95']:.1f} % | "
            f"{s['energy_mj']:.1f} mJ | {s['max_m']:.2f} m | ({s['seed_std_m']:.3f} m)"
        )
        if not overrides:
            rank = float(np.mean(s["per_seed_m"] < default_mean))
            share = f"{100 * rank:.0f} %"
            print(f"  seed {DEFAULT_SEED}'s {default_mean:.3f} m is above {share} of these seeds")
    print(f"{time.perf_counter() - start:.0f} s")


if __name__ == "__main__":
    main()
