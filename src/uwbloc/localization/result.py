"""The result object every solver returns, and its status codes.

Modelled on :class:`scipy.optimize.OptimizeResult`: ``success``, ``status``, ``message``, plus
the estimate, its cost and residuals and its covariance. Every field is batch shaped: for a
problem batch of shape ``B`` the position is ``B + (2,)``, the cost ``B``, and so on; a single
problem has ``B = ()``. Index a batch result (``result[3]``) to get one problem's result.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from uwbloc._validation import FloatArray

__all__ = ["AMBIGUITY_CHI2", "FAILURE_FLAGS", "LocalizationResult", "Status", "status_message"]


class Status(enum.IntFlag):
    """Bit flags describing how a problem was solved. ``0`` means a clean convergence.

    Informational flags (``success`` stays True):

    ``CIRCLES_DISJOINT``
        The first two range circles miss each other (``|r1 - r2| > d`` or ``r1 + r2 < d``,
        common with noise); the initialiser used the best-fitting point on their line of centres.
    ``COINCIDENT_CENTRES``
        The first two way-points coincide; the initialiser fell back to RB-MML.
    ``COLLINEAR``
        All way-points lie on one line: the node and its mirror image across that line fit the
        ranges equally well. The estimate is one of the two; the other is its reflection.
    ``FIXED_ITERATIONS``
        ``tol_m == 0``: the optimiser ran its full iteration count by request (the paper's
        constant run time), so no convergence test was made.
    ``AMBIGUOUS``
        A second local minimum fits the ranges almost as well as the estimate: its cost exceeds
        the best by less than ``AMBIGUITY_CHI2`` (in units of sigma^2), so the data cannot tell
        the two apart. It is reported in ``alternative_position_m`` (typically the mirror image
        across the way-points' best-fit line) with the cost gap in ``ambiguity_chi2``.
    ``OUTLIERS_REJECTED``
        ``outliers="reject"`` dropped at least one range (see ``inliers``).

    Failure flags (``success`` is False):

    ``MAX_ITERATIONS``
        The step never fell below ``tol_m`` within ``max_iterations``.
    ``DEGENERATE``
        The way-points do not determine a position (all coincide); the estimate is their
        centroid.
    ``INVALID_INPUT``
        The problem holds NaN/inf or a negative range/sigma (only inside a batch; a single bad
        problem raises ``ValueError``). Its estimate is NaN.
    """

    CONVERGED = 0
    CIRCLES_DISJOINT = 1
    COINCIDENT_CENTRES = 2
    COLLINEAR = 4
    FIXED_ITERATIONS = 8
    MAX_ITERATIONS = 16
    DEGENERATE = 32
    INVALID_INPUT = 64
    AMBIGUOUS = 128
    OUTLIERS_REJECTED = 256


FAILURE_FLAGS = Status.MAX_ITERATIONS | Status.DEGENERATE | Status.INVALID_INPUT

#: ``AMBIGUOUS`` is set where a second local minimum's cost exceeds the best one's by less than
#: this, in units of sigma^2 (the log-likelihood-ratio statistic ``-2 log LR`` of the two
#: candidates). For a two-hypothesis choice the gap ``D = L_wrong - L_right`` is roughly
#: ``N(mu, 4 mu)``; a wrong pick (``D < 0``) then goes unflagged (``-D > t``) with probability at
#: most ``exp(-t / 4)`` whatever ``mu``: 0.2 % for ``t = 25`` ("five sigma": ``sqrt(chi2) < 5``).
AMBIGUITY_CHI2 = 25.0

_MESSAGES = {
    Status.CIRCLES_DISJOINT: "circles C1 and C2 do not intersect; initialised on their line of "
    "centres",
    Status.COINCIDENT_CENTRES: "first two way-points coincide; initialised with RB-MML",
    Status.COLLINEAR: "way-points are collinear; the mirror image is an equally good fit",
    Status.FIXED_ITERATIONS: "ran the fixed iteration count (tol_m = 0)",
    Status.AMBIGUOUS: "ambiguous: a second minimum (alternative_position_m) fits almost as well",
    Status.OUTLIERS_REJECTED: "range(s) rejected as outliers (see inliers)",
    Status.MAX_ITERATIONS: "iteration limit reached before the step fell below tol_m",
    Status.DEGENERATE: "way-points coincide; the position is undetermined",
    Status.INVALID_INPUT: "problem holds NaN/inf or a negative range or sigma",
}


def status_message(status: int) -> str:
    """Human-readable message for a status value (any combination of :class:`Status` flags)."""
    flags = Status(int(status))
    if flags == Status.CONVERGED:
        return "converged"
    parts = [text for flag, text in _MESSAGES.items() if flags & flag]
    head = "failed: " if flags & FAILURE_FLAGS else "converged; "
    return head + "; ".join(parts)


@dataclass(frozen=True, eq=False)
class LocalizationResult:
    """Outcome of a localisation, batch shaped.

    Attributes
    ----------
    position_m : ndarray, shape (..., d)
        Estimated node position: (east, north), or (east, north, up) for 3-D way-points.
    cost : ndarray, shape (...)
        Eq. 2 cost at the estimate (weighted by ``1/sigma**2`` when sigma was given per range).
    residuals_m : ndarray, shape (..., N)
        ``|p - a_i| - r_i`` at the estimate.
    nit : ndarray of int, shape (...)
        Optimiser iterations (0 for closed-form methods).
    status : ndarray of int, shape (...)
        :class:`Status` flags.
    covariance_m2 : ndarray, shape (..., d, d)
        Inverse Fisher information at the estimate (the CRLB covariance for the given sigma);
        ``inf`` where the geometry gives no information in some direction.
    crlb_m : ndarray, shape (...)
        ``sqrt(trace(covariance_m2))``: the Cramer-Rao bound on the RMS position error.
    method : str
        The method that produced the result.
    alternative_position_m : ndarray, shape (..., d)
        Where ``AMBIGUOUS`` is set: the second local minimum that fits almost as well (typically
        the mirror image across the way-points' best-fit line). NaN elsewhere.
    ambiguity_chi2 : ndarray, shape (...)
        ``(L_alt - L_best) / sigma^2`` for the best alternative minimum found (the
        log-likelihood-ratio statistic of the two candidates; ``AMBIGUOUS`` below
        ``AMBIGUITY_CHI2``); NaN where no second minimum was found.
    inliers : ndarray of bool, shape (..., N)
        Ranges used by the final fit: all True unless ``outliers="reject"`` dropped some.
    bias_m : ndarray, shape (...)
        Common additive range bias estimated with ``estimate_bias=True`` (``r = |p - a| + b``);
        NaN otherwise.
    bias_std_m : ndarray, shape (...)
        Standard deviation of ``bias_m`` (Cramer-Rao, jointly with the position); NaN otherwise.

    The last five fields default to "none" (NaN, all inliers) when not given, so a solver that
    has no notion of them can build a result without them. The properties ``success`` (no
    failure flag set), ``message`` (the status in words) and ``batch_shape`` derive from them.
    """

    position_m: FloatArray
    cost: FloatArray
    residuals_m: FloatArray
    nit: np.ndarray
    status: np.ndarray
    covariance_m2: FloatArray
    crlb_m: FloatArray
    method: str
    alternative_position_m: FloatArray = None  # type: ignore[assignment]
    ambiguity_chi2: FloatArray = None  # type: ignore[assignment]
    inliers: np.ndarray = None  # type: ignore[assignment]
    bias_m: FloatArray = None  # type: ignore[assignment]
    bias_std_m: FloatArray = None  # type: ignore[assignment]

    def __post_init__(self) -> None:
        # Fill the optional fields with their "none" values, shaped like the batch.
        if self.alternative_position_m is None:
            nan_position = np.full(np.shape(self.position_m), np.nan)
            object.__setattr__(self, "alternative_position_m", nan_position)
        for name in ("ambiguity_chi2", "bias_m", "bias_std_m"):
            if getattr(self, name) is None:
                object.__setattr__(self, name, np.full(np.shape(self.cost), np.nan))
        if self.inliers is None:
            object.__setattr__(self, "inliers", np.ones(np.shape(self.residuals_m), dtype=bool))

    @classmethod
    def _trusted(cls, fields: dict[str, Any]) -> LocalizationResult:
        """Build from a complete, already-shaped field dict, skipping ``__init__`` (whose
        per-field frozen ``__setattr__`` costs microseconds on the single-problem hot path)."""
        result = object.__new__(cls)
        result.__dict__.update(fields)
        return result

    @property
    def success(self) -> np.ndarray | bool:
        """True where no failure flag is set (a bool for a single problem)."""
        ok = (np.asarray(self.status) & int(FAILURE_FLAGS)) == 0
        return bool(ok) if ok.ndim == 0 else ok

    @property
    def message(self) -> str | np.ndarray:
        """Message for the status (a str for a single problem, an array of str for a batch)."""
        status = np.asarray(self.status)
        if status.ndim == 0:
            return status_message(int(status))
        unique, inverse = np.unique(status, return_inverse=True)
        texts = np.array([status_message(int(s)) for s in unique], dtype=object)
        return texts[inverse].reshape(status.shape)

    @property
    def batch_shape(self) -> tuple[int, ...]:
        """Shape of the problem batch (``()`` for a single problem)."""
        return tuple(np.shape(self.cost))

    def __getitem__(self, index: Any) -> LocalizationResult:
        if not self.batch_shape:
            raise IndexError("a single-problem result cannot be indexed")
        values = {
            f.name: (getattr(self, f.name) if f.name == "method" else getattr(self, f.name)[index])
            for f in fields(self)
        }
        return LocalizationResult(**values)

    def __len__(self) -> int:
        if not self.batch_shape:
            raise TypeError("a single-problem result has no len()")
        return self.batch_shape[0]

    def __repr__(self) -> str:
        if not self.batch_shape:
            position = ", ".join(f"{v:.4f}" for v in np.asarray(self.position_m).tolist())
            return (
                f"LocalizationResult(method={self.method!r}, position_m=({position}), "
                f"cost={float(self.cost):.3g}, nit={int(self.nit)}, success={self.success}, "
                f"message={self.message!r})"
            )
        n_ok = int(np.count_nonzero(self.success))
        return (
            f"LocalizationResult(method={self.method!r}, batch_shape={self.batch_shape}, "
            f"success={n_ok}/{int(np.prod(self.batch_shape))})"
        )
