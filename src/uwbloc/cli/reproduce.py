"""``uwbloc reproduce NAME ...``: run the papers' experiments, compare with the paper, write files.

Several experiments run in parallel, one per process (``--workers``, default: every core), or on
a dask.distributed cluster (``--dask``); a single experiment spreads its sweep's tasks instead.
Every experiment seeds its trials from its own ``SeedSequence``, so the numbers are the same
whatever runs them. Each result is printed (paper beside ours) before its CSV and PNG are
written; the output folder is checked before any work starts.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable, Iterator
from concurrent.futures import FIRST_COMPLETED, Executor, Future, wait
from typing import Any

from uwbloc.cli._common import (
    add_output_flags,
    folder,
    int_in,
    positive_int,
    print_json,
    show_progress,
)
from uwbloc.cli._parallel import default_workers, open_executor
from uwbloc.cli._progress import ProgressBar
from uwbloc.experiments.experiment_result import ExperimentResult
from uwbloc.experiments.paper_experiments import EXPERIMENTS
from uwbloc.experiments.survey_experiments import SURVEY_EXPERIMENTS
from uwbloc.io.atomic import prepare_output_dir

#: Above these, ``--trials``/``--missions`` need ``--force`` (10x the papers' largest counts;
#: at the limit the slowest experiment, fig8a, runs about a minute on one core).
MAX_TRIALS = 10_000
MAX_MISSIONS = 200
#: Rough single-core seconds of each experiment at its default count (benchmarks/
#: bench_reproduce.py); the longest are started first so the workers finish together.
_COST_S = {
    "survey-fig11": 11.0,
    "survey-fig12": 9.5,
    "survey-fig10a": 9.0,
    "survey-fig10c": 5.0,
    "survey-fig10b": 4.6,
    "global-min": 1.5,
    "survey-fig9": 1.1,
    "fig8a": 0.8,
}


def registry() -> dict[str, Callable[..., ExperimentResult]]:
    """Every experiment ``uwbloc reproduce`` knows, FWF first."""
    return {**EXPERIMENTS, **SURVEY_EXPERIMENTS}


def _is_survey(name: str) -> bool:
    return name in SURVEY_EXPERIMENTS


def run_experiment(
    name: str, kwargs: dict[str, Any], plot: bool
) -> tuple[ExperimentResult, bytes | None, float]:
    """Run one experiment (in whatever process) and render its PNG; returns both and seconds."""
    start = time.perf_counter()
    result = registry()[name](**kwargs)
    elapsed = time.perf_counter() - start
    png = None
    if plot:
        from uwbloc.plot import figure_png

        png = figure_png(result.figure())
    return result, png, elapsed


def _verdicts(result: ExperimentResult) -> list[str]:
    lines = []
    for comp in result.comparisons:
        paper = "qualitative" if comp.paper is None else f"{comp.paper:g}"
        verdict = comp.verdict
        tol = "" if comp.paper is None else f" (tolerance {comp.rtol:.0%})"
        lines.append(
            f"  {comp.quantity}: paper {paper}, ours {comp.ours:.4g} {comp.unit} -> {verdict}{tol}"
        )
        if comp.note:
            lines.append(f"      note: {comp.note}")
    return lines


def _print_result(result: ExperimentResult, elapsed_s: float) -> None:
    print(f"== {result.name}: {result.title} ({elapsed_s:.1f} s)")
    cols = [c for c in result.columns if c not in ("n_failed",)]
    widths = [max(len(c), 10) for c in cols]
    print("  ".join(c.rjust(w) for c, w in zip(cols, widths, strict=True)))
    for row in result.rows:
        cells = []
        for c, w in zip(cols, widths, strict=True):
            v = row.get(c, "")
            text = "-" if v is None else f"{v:.4g}" if isinstance(v, float) else str(v)
            cells.append(text.rjust(w))
        print("  ".join(cells))
    if result.comparisons:
        print("paper vs ours:")
        for line in _verdicts(result):
            print(line)


def _check_counts(args: argparse.Namespace, names: list[str]) -> None:
    if args.trials is not None and not any(not _is_survey(n) for n in names):
        raise ValueError(
            "`--trials` sets the FWF experiments' trials; the survey experiments take `--missions`"
        )
    if args.missions is not None and not any(_is_survey(n) for n in names):
        raise ValueError(
            "`--missions` sets the survey experiments' missions; the FWF experiments take "
            "`--trials`"
        )
    for flag, value, limit in (
        ("--trials", args.trials, MAX_TRIALS),
        ("--missions", args.missions, MAX_MISSIONS),
    ):
        if value is not None and value > limit and not args.force:
            raise ValueError(
                f"`{flag}` {value} is above {limit}, 10x the papers' counts (the run time grows "
                "in proportion); add `--force` to run it anyway"
            )


def _kwargs(args: argparse.Namespace, name: str) -> dict[str, Any]:
    kwargs: dict[str, Any] = {}
    if args.seed is not None:
        kwargs["seed"] = args.seed
    if _is_survey(name):
        if args.missions is not None:
            kwargs["missions"] = args.missions
    elif args.trials is not None:
        kwargs["trials"] = args.trials
    return kwargs


def _in_order(
    names: list[str], futures: dict[str, Future[Any]], bar: ProgressBar
) -> Iterator[tuple[str, Any]]:
    """Yield each experiment's outcome in ``names`` order; the bar moves as any one finishes."""
    pending = set(futures.values())
    for name in names:
        target = futures[name]
        while not target.done():
            _, pending = wait(pending, return_when=FIRST_COMPLETED)
            bar(len(futures) - len(pending))
        yield name, target.result()


def _outcomes(
    args: argparse.Namespace, names: list[str], executor: Executor | None, bar: ProgressBar
) -> Iterator[tuple[str, tuple[ExperimentResult, bytes | None, float]]]:
    plot = not args.no_plot
    if len(names) == 1 or executor is None:
        # One experiment (or no pool): run here; a pool runs its sweep's tasks.
        for i, name in enumerate(names):
            kwargs = {**_kwargs(args, name), "executor": executor}
            if len(names) == 1:
                kwargs["progress"] = bar
            else:
                bar(i)
            yield name, run_experiment(name, kwargs, plot)
        bar(len(names))
        return
    order = sorted(names, key=lambda n: -_COST_S.get(n, 0.5))
    futures = {n: executor.submit(run_experiment, n, _kwargs(args, n), plot) for n in order}
    try:
        yield from _in_order(names, futures, bar)
    finally:
        for future in futures.values():
            future.cancel()


def run(args: argparse.Namespace) -> int:
    known = registry()
    for name in args.names:
        if name != "all" and name not in known:
            raise ValueError(f"`NAME` must be one of {', '.join(['all', *known])}; got {name!r}")
    names = list(known) if "all" in args.names or not args.names else list(args.names)
    names = list(dict.fromkeys(names))
    _check_counts(args, names)
    out = prepare_output_dir(args.out)  # before any work: an unwritable --out fails at once
    workers = args.workers or default_workers()
    unit = "tasks" if len(names) == 1 else "experiments"
    bar = ProgressBar(
        f"reproduce {names[0] if len(names) == 1 else 'all'}",
        None if len(names) == 1 else len(names),
        enabled=show_progress(args),
        unit=unit,
    )
    payload: list[dict[str, Any]] = []
    failed = 0
    with open_executor(args.dask, workers, len(names)) as executor, bar:
        for name, (result, png, elapsed) in _outcomes(args, names, executor, bar):
            files = [str(out / f"{name}.csv")] + ([] if png is None else [str(out / f"{name}.png")])
            failed += not all(c.reproduced for c in result.comparisons)
            if args.json:
                payload.append({**result.as_dict(), "elapsed_s": elapsed, "files": files})
            else:
                bar.close()
                _print_result(result, elapsed)
            written = result.write(out, plot=png is not None, png=png)
            if not args.json:
                print("wrote " + ", ".join(str(p) for p in written) + "\n")
    if args.json:
        print_json(payload if len(payload) > 1 else payload[0])
    elif len(names) > 1:
        print(
            f"{len(names)} experiments, {len(names) - failed} with every paper number "
            f"reproduced (survey: holding under fitted settings); files in {out}/"
        )
    return 0


def register(sub: Any) -> None:
    """Add the ``reproduce`` subcommand."""
    names = ["all", *registry()]
    rep = sub.add_parser(
        "reproduce",
        help="reproduce the papers' figures and tables",
        description="Run the papers' experiments (FWF: fig7a fig8a fig9a fig14 altitude "
        "global-min; survey: survey-fig9 survey-fig10a|b|c survey-fig11 survey-fig12), print "
        "each table with the paper's numbers beside ours, and write NAME.csv and NAME.png into "
        "--out. Experiments run in parallel, one per process; results do not depend on how they "
        "are run.",
    )
    rep.add_argument(
        "names",
        nargs="*",
        default=["all"],
        metavar="NAME",
        help=f"experiments to run: {', '.join(names)}",
    )
    rep.add_argument(
        "--trials",
        type=positive_int,
        default=None,
        help=f"FWF experiments: trials per parameter value (default: each experiment's paper "
        f"count, 300 or 1000; above {MAX_TRIALS} needs --force)",
    )
    rep.add_argument(
        "--missions",
        type=positive_int,
        default=None,
        help=f"survey experiments: missions per point (default: 20, survey-fig9 5; above "
        f"{MAX_MISSIONS} needs --force)",
    )
    rep.add_argument(
        "--seed",
        type=int_in(0, 2**63 - 1, what="an integer seed"),
        default=None,
        help="root seed (default: each experiment's fixed seed)",
    )
    rep.add_argument(
        "--out", type=folder, default="uwbloc-out", help="folder for the CSV and PNG files"
    )
    rep.add_argument("--no-plot", action="store_true", help="write the CSV files only")
    rep.add_argument(
        "--workers",
        type=int_in(1, 256),
        default=None,
        help="processes (default: one per core; 1 runs everything in this process)",
    )
    rep.add_argument(
        "--dask",
        metavar="SCHEDULER",
        default=None,
        help="run on dask.distributed: 'local' starts a LocalCluster of --workers processes, "
        "an address (tcp://host:8786) connects to a running scheduler; needs "
        "pip install 'uwbloc[distributed]'",
    )
    rep.add_argument("--force", action="store_true", help="allow counts above the limits")
    add_output_flags(rep, json_help="print the results (rows, paper comparisons) as JSON")
    rep.set_defaults(func=run, flag_names={"n_trials": "--trials", "missions": "--missions"})
