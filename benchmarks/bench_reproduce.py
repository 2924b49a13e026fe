"""Wall time of ``uwbloc reproduce all`` at the default (paper) trial counts.

Run: ``python benchmarks/bench_reproduce.py``. Prints each experiment's time and the total.
"""

import time

from uwbloc._cli_reproduce import _registry


def main() -> None:
    total = 0.0
    for name, experiment in _registry().items():
        start = time.perf_counter()
        experiment()
        elapsed = time.perf_counter() - start
        total += elapsed
        print(f"{name:14s} {elapsed:6.2f} s")
    print(f"{'all':14s} {total:6.2f} s")


if __name__ == "__main__":
    main()
