"""Flight plans: the path a drone flies and the way-points where it sends beacons.

Size limits. Every planner predicts its way-point count from its arguments *before* it allocates
anything and refuses a plan above :data:`MAX_WAYPOINTS` with a :class:`PlanTooLargeError` (a
``ValueError``) that names the arguments responsible; pass ``max_waypoints=`` to a planner to
move the limit. One million way-points at the survey's ``I_w = 10 m`` is a 10,000 km flight,
hundreds of times what a drone battery allows, so the limit only stops mistakes (an area typed
in millimetres, ``I_w = 1e-4``), which would otherwise fill the memory or run for minutes.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from uwbloc._validation import FloatArray, as_float_array, check_finite, check_positive_scalar

__all__ = [
    "MAX_WAYPOINTS",
    "WAYPOINT_COLUMNS",
    "FlightPlan",
    "PlanTooLargeError",
    "check_plan_size",
    "polyline_length",
    "sample_polyline",
]

#: Columns of :meth:`FlightPlan.waypoint_rows` (and of ``uwbloc plan``'s CSV).
WAYPOINT_COLUMNS = ("index", "x_m", "y_m", "scan")
#: Default limit on the way-points (or path vertices) of one plan; see the module docstring.
MAX_WAYPOINTS = 1_000_000


class PlanTooLargeError(ValueError):
    """A plan whose predicted size exceeds its limit (raised before anything is allocated).

    Attributes
    ----------
    planner : str
    count : float
        The predicted number of way-points (or points, see ``what``).
    limit : int
    parameters : tuple of str
        The arguments that set the size, e.g. ``("area_m", "iw_m")``.
    what : str
        What was counted: ``"way-points"``, ``"path vertices"``, ``"TSP points"``.
    """

    def __init__(
        self,
        planner: str,
        count: float,
        limit: int,
        parameters: tuple[str, ...],
        what: str = "way-points",
        limit_name: str = "max_waypoints",
    ) -> None:
        self.planner = planner
        self.count = count
        self.limit = limit
        self.parameters = parameters
        self.what = what
        self.limit_name = limit_name
        quoted = [f"`{p}`" for p in parameters]
        names = " and ".join([", ".join(quoted[:-1]), quoted[-1]] if len(quoted) > 1 else quoted)
        super().__init__(
            f"{planner.upper()}: {names} give ~{count:.3g} {what}, above `{limit_name}` = {limit:,}"
        )


def check_plan_size(
    planner: str,
    count: float,
    limit: int | None,
    parameters: tuple[str, ...],
    what: str = "way-points",
    limit_name: str = "max_waypoints",
) -> None:
    """Raise :class:`PlanTooLargeError` if ``count`` (a float: may be huge or inf) > ``limit``.

    ``limit=None`` disables the check. NaN counts are refused too (they come from NaN sizes).
    """
    if limit is None:
        return
    if not count <= limit:  # also catches NaN
        raise PlanTooLargeError(planner, float(count), int(limit), parameters, what, limit_name)


def polyline_length(path_m: ArrayLike) -> float:
    """Length of the polyline through ``path_m`` (shape (P, 2))."""
    pts = as_float_array(path_m, "path_m")
    if len(pts) < 2:
        return 0.0
    return float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum())


def sample_polyline(path_m: ArrayLike, spacing_m: float) -> FloatArray:
    """Points every ``spacing_m`` of arc length along a polyline, its start and end included."""
    pts = as_float_array(path_m, "path_m")
    step = check_positive_scalar(spacing_m, "spacing_m")
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    total = cum[-1]
    s = np.arange(0.0, total, step)
    if total - (s[-1] if s.size else 0.0) > 1e-9 * max(total, 1.0) or s.size == 0:
        s = np.append(s, total)
    return np.stack([np.interp(s, cum, pts[:, 0]), np.interp(s, cum, pts[:, 1])], axis=1)


@dataclass(frozen=True)
class FlightPlan:
    """A static flight plan.

    Attributes
    ----------
    planner : str
    waypoints_m : ndarray, shape (W, 2)
        Beacon positions in flight (time) order.
    path_m : ndarray, shape (P, 2)
        Vertices of the flown polyline (the way-points lie on it).
    scan_index : ndarray of int, shape (W,), or None
        For scan-based plans, the vertical scan each way-point belongs to.
    scan_x_m : ndarray, shape (K,), or None
        x of each vertical scan.
    d_min_m, bound_m : float or None
        The planner's minimum ground distance and a-priori error bound (Eq. 8/10), if any.
    params : dict
        Planner-specific quantities (H, F_x, F_y, T_x, T_y, ...).
    """

    planner: str
    waypoints_m: FloatArray
    path_m: FloatArray
    scan_index: np.ndarray | None = None
    scan_x_m: FloatArray | None = None
    d_min_m: float | None = None
    bound_m: float | None = None
    params: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name in ("waypoints_m", "path_m"):
            points = as_float_array(getattr(self, name), name)
            if points.ndim != 2 or points.shape[1] != 2:
                raise ValueError(f"`{name}` must have shape (n, 2), got {points.shape}")
            check_finite(points, name)
            object.__setattr__(self, name, points)

    @property
    def length_m(self) -> float:
        """Length of the flown path."""
        return polyline_length(self.path_m)

    @property
    def n_waypoints(self) -> int:
        return int(self.waypoints_m.shape[0])

    def arrival_times_s(self, speed_m_s: float) -> FloatArray:
        """When the drone, flying the path at ``speed_m_s``, sends each beacon (W,)."""
        speed = check_positive_scalar(speed_m_s, "speed_m_s")
        seg = np.linalg.norm(np.diff(self.path_m, axis=0), axis=1)
        cum = np.concatenate([[0.0], np.cumsum(seg)])
        # Arc length of each way-point: its position along the first segment it lies on.
        along = np.empty(self.n_waypoints)
        start = 0
        for k, w in enumerate(self.waypoints_m):
            for s in range(start, len(seg)):
                a, b = self.path_m[s], self.path_m[s + 1]
                length = seg[s]
                t = 0.0 if length == 0 else float(np.dot(w - a, b - a) / length**2)
                off = np.linalg.norm(a + np.clip(t, 0, 1) * (b - a) - w)
                if off <= 1e-6 * max(length, 1.0) and -1e-9 <= t <= 1 + 1e-9:
                    along[k] = cum[s] + np.clip(t, 0, 1) * length
                    start = s
                    break
            else:
                raise ValueError(f"way-point {k} does not lie on the path")
        return along / speed

    def summary(self) -> dict[str, Any]:
        """The plan's headline numbers (what ``uwbloc plan --json`` prints)."""
        return {
            "planner": self.planner,
            "path_length_m": self.length_m,
            "n_waypoints": self.n_waypoints,
            "d_min_m": self.d_min_m,
            "bound_m": self.bound_m,
            **{k: v for k, v in self.params.items() if np.isscalar(v)},
        }

    def waypoint_rows(self) -> list[dict[str, Any]]:
        """The way-points in flight order, one dict per row (:data:`WAYPOINT_COLUMNS`)."""
        scans = self.scan_index if self.scan_index is not None else [""] * self.n_waypoints
        return [
            {"index": k, "x_m": f"{x:.3f}", "y_m": f"{y:.3f}", "scan": s}
            for k, ((x, y), s) in enumerate(zip(self.waypoints_m, scans, strict=True))
        ]
