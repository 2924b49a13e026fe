"""Seeded Monte Carlo sweeps: one task per parameter value, one random stream per trial.

A sweep's root :class:`numpy.random.SeedSequence` spawns one child per task (parameter value),
and each task's child spawns one child per trial, so every trial's randomness is fixed by
``(seed, task index, trial index)`` alone: results are identical whatever runs the tasks - a
plain loop, a :class:`concurrent.futures.ProcessPoolExecutor`, or a dask.distributed
``Client.get_executor()`` on a cluster. Inside a task the trials are solved as one batch.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from concurrent.futures import Executor
from dataclasses import dataclass, field
from typing import Any, TextIO, TypeVar

import numpy as np

from uwbloc._validation import as_seed, check_int

__all__ = ["Progress", "ProgressCallback", "SweepTask", "run_sweep", "spawn_seed_sequences"]

T = TypeVar("T")
#: ``progress(done, total)``: called after each finished unit of work.
ProgressCallback = Callable[[int, int], None]


@dataclass(frozen=True)
class SweepTask:
    """One parameter value of a sweep.

    Attributes
    ----------
    index : int
        Position in the sweep.
    params : dict
        The parameter value(s), e.g. ``{"alpha_deg": 7.0}``.
    seed : numpy.random.SeedSequence
        This task's sequence; :meth:`trial_generators` spawns one stream per trial from it.
    n_trials : int
    """

    index: int
    params: dict[str, Any]
    seed: np.random.SeedSequence
    n_trials: int

    def trial_generators(self) -> list[np.random.Generator]:
        """One independent generator per trial (``SeedSequence.spawn``)."""
        return [np.random.default_rng(s) for s in self.seed.spawn(self.n_trials)]

    def standard_normal(self, shape: tuple[int, ...]) -> np.ndarray:
        """Per-trial standard normal draws, stacked: shape ``(n_trials, *shape)``."""
        return np.stack([g.standard_normal(shape) for g in self.trial_generators()])


def spawn_seed_sequences(seed: int | np.random.SeedSequence | None, n: int) -> list[Any]:
    """``n`` independent child sequences of ``seed``."""
    root = as_seed(seed)
    if not isinstance(root, np.random.SeedSequence):
        root = np.random.SeedSequence(root)
    return list(root.spawn(n))


@dataclass
class Progress:
    """A one-line progress display on stderr, shown only once a sweep runs for ``after_s``."""

    label: str
    total: int
    enabled: bool = True
    after_s: float = 2.0
    stream: TextIO = field(default_factory=lambda: sys.stderr)
    _start: float = field(default_factory=time.perf_counter)
    _shown: bool = False

    def update(self, done: int) -> None:
        if not self.enabled:
            return
        elapsed = time.perf_counter() - self._start
        if elapsed < self.after_s and done < self.total:
            return
        if elapsed >= self.after_s:
            self._shown = True
            self.stream.write(f"\r{self.label}: {done}/{self.total} tasks, {elapsed:.1f} s")
            self.stream.flush()

    def report(self, done: int, total: int) -> None:
        """The callback form: ``done`` of ``total`` tasks finished."""
        self.total = total
        self.update(done)

    def close(self) -> None:
        if self._shown:
            self.stream.write("\n")
            self.stream.flush()


def run_sweep(
    task_fn: Callable[[SweepTask], T],
    params: Sequence[dict[str, Any]],
    *,
    n_trials: int,
    seed: int | np.random.SeedSequence | None = 0,
    executor: Executor | None = None,
    progress: bool | ProgressCallback | None = None,
    label: str = "sweep",
) -> list[T]:
    """Run ``task_fn`` on every parameter value; results in the order of ``params``.

    Parameters
    ----------
    task_fn : callable
        Takes a :class:`SweepTask`, returns anything picklable. Must be picklable itself (a
        module-level function or a ``functools.partial`` of one) to run in other processes.
    params : sequence of dict
    n_trials : int
        Trials per task.
    seed : int, SeedSequence or None
        Root of every stream. The same seed gives the same results with any executor.
    executor : concurrent.futures.Executor, optional
        Runs the tasks (``executor.map``); default: in this process.
    progress : bool or callable, optional
        A callable is called as ``progress(done, total)`` after each task (the command line
        passes its progress bar). True shows a progress line on stderr once the sweep has run a
        few seconds; False nothing; default (None): the line when stderr is a terminal.
    label : str
        Name on the progress line.
    """
    n = check_int(n_trials, "n_trials", minimum=1)
    if not callable(task_fn):
        raise TypeError(f"`task_fn` must be callable, got {type(task_fn).__name__}")
    if not isinstance(params, Sequence) or isinstance(params, str):
        raise TypeError(f"`params` must be a sequence of dicts, got {type(params).__name__}")
    if not all(isinstance(p, Mapping) for p in params):
        raise TypeError("`params` must be a sequence of dicts, one per parameter value")
    if executor is not None and not isinstance(executor, Executor):
        raise TypeError(
            f"`executor` must be a concurrent.futures.Executor, got {type(executor).__name__}"
        )
    children = spawn_seed_sequences(seed, len(params))
    tasks = [
        SweepTask(i, dict(p), c, n) for i, (p, c) in enumerate(zip(params, children, strict=True))
    ]
    report: ProgressCallback
    bar: Progress | None = None
    if callable(progress):
        report = progress
    else:
        show = sys.stderr.isatty() if progress is None else bool(progress)
        bar = Progress(label, len(tasks), enabled=show)
        report = bar.report
    mapped: Iterable[T] = map(task_fn, tasks) if executor is None else executor.map(task_fn, tasks)
    results: list[T] = []
    try:
        for result in mapped:
            results.append(result)
            report(len(results), len(tasks))
    finally:
        if bar is not None:
            bar.close()
    return results
