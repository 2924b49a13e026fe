"""Travelling-salesman ordering of way-points (SHORT's way-point ordering phase).

Two solvers:

* ``"numpy"``: deterministic nearest neighbour, then 2-opt and Or-opt local search to a local
  optimum, vectorised over candidate moves. Reproducible; what the tests use. Typically ~5 %
  above the best known tour on random instances.
* ``"fast-tsp"``: the `fast-tsp <https://pypi.org/project/fast-tsp/>`_ Lin-Kernighan solver
  (optional extra ``uwbloc[tsp]``), within ~0.1 % of the best known tour, but it runs on a time
  budget, so its tours are not reproducible run to run.

* ``"nearest"``: the nearest-neighbour tour alone (from point 0 or ``start``), the classic
  baseline; the survey's SHORT path lengths match it (see ``docs/paper-readings.md``).

``"auto"`` picks fast-tsp when installed, else numpy. The planners and experiments default to
``"numpy"`` so that their results are reproducible; ``uwbloc plan`` defaults to ``"auto"``.
An open path (free ends) is solved as a closed tour with a dummy city at distance 0 from every
other.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from uwbloc._validation import (
    FloatArray,
    as_float_array,
    check_choice,
    check_finite,
    check_int,
    check_positive_scalar,
)

__all__ = [
    "MAX_TSP_POINTS",
    "TspSolver",
    "TspTour",
    "fast_tsp_available",
    "solve_tsp",
    "tour_length",
]

TspSolver = Literal["auto", "numpy", "fast-tsp", "nearest"]
#: Largest instance :func:`solve_tsp` accepts by default: every solver holds the n x n distance
#: matrix (72 MB at 3000 points), and the numpy local search grows about as n^2.5 (4 s at 2000
#: points on one core, ~10 s at 3000).
MAX_TSP_POINTS = 3000
_IMPROVE_EPS = 1e-9


@dataclass(frozen=True)
class TspTour:
    """An ordering of the input points.

    Attributes
    ----------
    order : ndarray of int, shape (n,)
        Visiting order (a permutation of ``range(n)``); for a closed tour the return to
        ``order[0]`` is implied.
    length_m : float
        Tour length (closed) or path length (open).
    closed : bool
    solver : str
    """

    order: np.ndarray
    length_m: float
    closed: bool
    solver: str


def fast_tsp_available() -> bool:
    """True when the optional fast-tsp package can be imported."""
    try:
        import fast_tsp  # noqa: F401
    except ImportError:
        return False
    return True


def tour_length(points_m: ArrayLike, order: ArrayLike, *, closed: bool = True) -> float:
    """Length of visiting ``points_m`` (shape (n, 2)) in ``order``."""
    pts = as_float_array(points_m, "points_m")[np.asarray(order, dtype=int)]
    legs = np.linalg.norm(np.diff(pts, axis=0), axis=1).sum()
    if closed and len(pts) > 1:
        legs += np.linalg.norm(pts[-1] - pts[0])
    return float(legs)


def _nearest_neighbour(dist: FloatArray, start: int) -> np.ndarray:
    n = dist.shape[0]
    visited = np.zeros(n, dtype=bool)
    order = np.empty(n, dtype=np.int64)
    current = start
    for k in range(n):
        order[k] = current
        visited[current] = True
        if k + 1 < n:
            row = np.where(visited, np.inf, dist[current])
            current = int(np.argmin(row))
    return order


def _two_opt(dist: FloatArray, order: np.ndarray) -> tuple[np.ndarray, bool]:
    """Best-improvement 2-opt per position until no move shortens the closed tour."""
    n = order.size
    improved_any = False
    improved = True
    while improved:
        improved = False
        for i in range(n - 2):
            a, b = order[i], order[i + 1]
            c = order[i + 2 :]
            d = np.roll(order, -1)[i + 2 :]
            if i == 0:
                c, d = c[:-1], d[:-1]  # the edge (order[-1], order[0]) shares a
            if c.size == 0:
                continue
            gain = dist[a, b] + dist[c, d] - dist[a, c] - dist[b, d]
            j = int(np.argmax(gain))
            if gain[j] > _IMPROVE_EPS:
                k = i + 2 + j
                order[i + 1 : k + 1] = order[i + 1 : k + 1][::-1]
                improved = improved_any = True
    return order, improved_any


def _or_opt(dist: FloatArray, order: np.ndarray) -> tuple[np.ndarray, bool]:
    """Move segments of 1-3 cities (either orientation) to their best other position."""
    n = order.size
    improved_any = False
    improved = True
    while improved:
        improved = False
        for length in (1, 2, 3):
            if n < length + 3:
                continue
            for i in range(n):
                seg = np.take(order, np.arange(i, i + length), mode="wrap")
                prev, nxt = order[(i - 1) % n], order[(i + length) % n]
                removal = dist[prev, seg[0]] + dist[seg[-1], nxt] - dist[prev, nxt]
                rest = np.take(order, np.arange(i + length, i + n), mode="wrap")
                p, q = rest[:-1], rest[1:]
                forward = dist[p, seg[0]] + dist[seg[-1], q] - dist[p, q]
                backward = dist[p, seg[-1]] + dist[seg[0], q] - dist[p, q]
                best_f, best_b = int(np.argmin(forward)), int(np.argmin(backward))
                reverse = backward[best_b] < forward[best_f]
                pos, cost = (best_b, backward[best_b]) if reverse else (best_f, forward[best_f])
                if removal - cost > _IMPROVE_EPS:
                    piece = seg[::-1] if reverse else seg
                    order = np.concatenate([rest[: pos + 1], piece, rest[pos + 1 :]])
                    improved = improved_any = True
    return order, improved_any


def _solve_numpy(dist: FloatArray, start: int) -> np.ndarray:
    order = _nearest_neighbour(dist, start)
    while True:
        order, changed_2 = _two_opt(dist, order)
        order, changed_or = _or_opt(dist, order)
        if not (changed_2 or changed_or):
            return order


def _solve_fast_tsp(dist: FloatArray, duration_s: float) -> np.ndarray:
    import fast_tsp

    scale = 65000.0 / max(float(dist.max()), 1e-12)  # fast-tsp needs integers <= 65535
    ints = np.rint(dist * scale).astype(np.int64)
    return np.asarray(
        fast_tsp.find_tour(ints.tolist(), duration_seconds=duration_s), dtype=np.int64
    )


def solve_tsp(
    points_m: ArrayLike,
    *,
    closed: bool = True,
    solver: TspSolver = "auto",
    start: int | None = None,
    duration_s: float = 1.0,
    max_points: int | None = MAX_TSP_POINTS,
) -> TspTour:
    """Order ``points_m`` (shape (n, 2)) as a short closed tour or open path.

    Parameters
    ----------
    closed : bool
        Closed tour (return to the start) or open path with free ends.
    solver : {"auto", "numpy", "fast-tsp", "nearest"}
    start : int, optional
        Make ``order[0] == start`` (for an open path: the path starts there).
    duration_s : float
        Time budget of fast-tsp.
    max_points : int or None
        Refuse larger instances (``ValueError``) before allocating the distance matrix; None:
        no limit.
    """
    check_choice(solver, "solver", ("auto", "numpy", "fast-tsp", "nearest"))
    check_positive_scalar(duration_s, "duration_s")
    pts = as_float_array(points_m, "points_m")
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ValueError(f"`points_m` must have shape (n, 2), got {pts.shape}")
    check_finite(pts, "points_m")
    n = pts.shape[0]
    if max_points is not None and n > max_points:
        raise ValueError(
            f"`points_m` holds {n} points, above `max_points` = {max_points}: the solvers hold "
            "an n x n distance matrix (pass max_points=None to lift the limit)"
        )
    if start is not None and not 0 <= check_int(start, "start", minimum=0) < max(n, 1):
        raise ValueError(f"`start` must index a point, got {start}")
    use = "fast-tsp" if solver == "auto" and fast_tsp_available() else solver
    use = "numpy" if use == "auto" else use
    if use == "fast-tsp" and not fast_tsp_available():
        raise ValueError(
            "`solver` 'fast-tsp' needs the optional package: pip install 'uwbloc[tsp]'"
        )
    if n <= 3:
        order = np.arange(n)
        if start is not None:
            order = np.roll(order, -start)
        return TspTour(order, tour_length(pts, order, closed=closed) if n else 0.0, closed, use)

    dist = np.sqrt(np.sum((pts[:, None, :] - pts[None, :, :]) ** 2, axis=-1))
    free_ends = not closed and start is None
    if not closed:
        # Dummy city n at distance 0 from all (and, with a fixed start, only reachable from it
        # cheaply) turns the open path into a closed tour.
        big = np.zeros((n + 1, n + 1))
        big[:n, :n] = dist
        if not free_ends:
            big[n, :n] = big[:n, n] = 10.0 * dist.max() + 1.0
            big[n, start] = big[start, n] = 0.0
        dist = big
    first = 0 if start is None else start
    if use == "numpy":
        order = _solve_numpy(dist, first)
    elif use == "nearest":
        order = _nearest_neighbour(dist, first)
    else:
        order = _solve_fast_tsp(dist, duration_s)
    if not closed:
        cut = int(np.flatnonzero(order == n)[0])
        order = np.concatenate([order[cut + 1 :], order[:cut]])
        if start is not None and order[0] != start:
            order = order[::-1]
    elif start is not None:
        order = np.roll(order, -int(np.flatnonzero(order == start)[0]))
    return TspTour(order, tour_length(pts, order, closed=closed), closed, use)
