"""``uwbloc replay`` on the synthetic ~4-minute, ~12,000-row FWF-format flight: time and accuracy.

Run: ``python benchmarks/bench_replay.py [--seeds 30] [--repeat 3]``.

1. Times the command of issue 10's Done-when, ``uwbloc replay LOG --truth-ahead-m 1.1 --json``,
   as a subprocess (interpreter start-up and imports included; goal < 10 s), on the default seed.
2. Replays the flights of seeds 0..N-1 in-process and reports the Done-when numbers over them:
   the whole-flight error (goal < 1 m), the largest window error (goal < 100 m), the share of
   windows whose 95 % ellipse holds the truth (goal: most), with the range bias estimated (the
   default), without, and with the slant-domain fit (``domain="slant"``).

The log is synthetic (``uwbloc.experiments.synthetic_flight``), not FWF's field data: the
numbers say how the replay behaves on realistic data, not what it gives on their flight.
"""

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from uwbloc.experiments import replay_flight, synthetic_fwf_flight
from uwbloc.io import read_flight_log


def time_cli(path: Path, repeat: int) -> list[float]:
    command = [sys.executable, "-m", "uwbloc", "replay", str(path), "--truth-ahead-m", "1.1"]
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        subprocess.run([*command, "--json"], check=True, capture_output=True)
        times.append(time.perf_counter() - start)
    return times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--seeds", type=int, default=30, help="flights in the accuracy sweep")
    parser.add_argument("--repeat", type=int, default=3, help="timed CLI runs")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "flight.csv"
        flight = synthetic_fwf_flight(rng=2022)
        flight.write(path)
        log = read_flight_log(path)
        times = time_cli(path, args.repeat)
        print(
            f"uwbloc replay on {log.n_rows:,} rows ({log.duration_s:.0f} s of flight): median "
            f"{statistics.median(times):.2f} s over {args.repeat} runs (goal < 10 s), "
            f"min {min(times):.2f} s"
        )
        start = time.perf_counter()
        replay = replay_flight(read_flight_log(path), truth_ahead_m=1.1)
        print(
            f"  in-process read + replay: {time.perf_counter() - start:.3f} s "
            f"({replay.waypoints.n_waypoints} way-points, {replay.n_windows} windows)"
        )
        variants = (
            ("range bias estimated", {"range_bias_m": "auto"}),
            ("no range-bias correction", {"range_bias_m": 0.0}),
            ("slant domain, range bias estimated", {"domain": "slant"}),
        )
        for label, options in variants:
            rows = []
            for seed in range(args.seeds):
                synthetic_fwf_flight(rng=seed).write(path)
                r = replay_flight(read_flight_log(path), truth_ahead_m=1.1, **options)
                rows.append(
                    (
                        r.error_m,
                        np.max(r.window_error_m),
                        np.mean(r.window_inside_95),
                        np.median(r.window_error_m),
                        bool(r.inside_95),
                    )
                )
            a = np.array(rows, dtype=float)
            print(
                f"{label}, seeds 0-{args.seeds - 1}: whole-flight error median "
                f"{np.median(a[:, 0]):.2f} m, max {a[:, 0].max():.2f} m, "
                f"{np.mean(a[:, 0] < 1.0):.0%} within 1 m, truth in "
                f"its 95 % ellipse {a[:, 4].mean():.0%}; windows: largest error "
                f"{a[:, 1].max():.1f} m, median error {np.median(a[:, 3]):.2f} m, truth in the "
                f"95 % ellipse {a[:, 2].mean():.0%} on average (worst flight {a[:, 2].min():.0%})"
            )


if __name__ == "__main__":
    main()
