"""The drone's fix of a node and the sanity gates a fix must pass before it is reported found.

Everything here works from what the drone knows - its believed (GPS) way-points, the ground
ranges it derived and their standard deviations - never from a true position.

Weights. Each ground range ``r = sqrt(z^2 - a^2)`` gets the standard deviation that propagates
the slant-range noise (``z / r * sigma_z``), the barometer's noise (``a / r * sigma_a``, or
where the projection bends more near overhead, that) and the GPS error of its way-point
projected on the range (``sigma_gps`` per axis), in quadrature; near overhead ``r`` is floored
at 0.5 m, so a range taken almost above the node counts for little. The barometer's bias is no
noise - every way-point shares it - and enters the covariance and the precision gate once, as
a shared error (:func:`shared_range_covariance_m2`).

Consistency cloud. The positions consistent with the measurements are sampled: the ranges and the
way-points are perturbed by their standard deviations times an inflation (2 for the gates: a
deliberately wide cloud; 1 for planning) and the weighted problem is solved from every start
given (one per branch: with collinear way-points the node and its mirror image across their line
are both consistent), giving points labelled by branch.

GPS. Only the part of the GPS error that differs between the way-points distorts their geometry:
a common offset shifts the fix, and the residuals cannot see it. With the Gauss-Markov GPS of
:class:`uwbloc.hardware.DroneSensors` the error of two fixes ``dt`` apart differs by
``sigma sqrt(2 (1 - exp(-dt / tau)))``; :func:`relative_gps_sigma_m` uses the records' time span
(capped at ``sigma``; white GPS, ``tau = 0``, gives ``sigma``).

Gates (:func:`evaluate_fix`), each with the reason reported when it fails:

* ``"solver"`` - the solver's status is a failure (or, with loc-errors' statuses, ambiguous);
* ``"ambiguous"`` - another local minimum (the mirror branch) also passes the residual test, or
  fits within :data:`AMBIGUITY_GAP_CHI2` (25) of the best: one NLOS range can push the right
  branch just over the residual threshold and leave the wrong one (30 % NLOS, seed 134: a node
  11.9 m off with three ranges, the right branch 6 behind);
* ``"residuals"`` - chi-square: the weighted residual sum exceeds the 99.9 % quantile with
  ``N - 2`` degrees of freedom (one standardized outlier is dropped and the test repeated when
  ``N >= 4``: an NLOS range);
* ``"unreachable"`` - the estimate lies farther than the wake-up radio's ground range (+ 3 m)
  from a way-point where the node answered a beacon;
* ``"precision"`` - the fix's own 95 % error radius (the semi-major axis of its 95 % ellipse,
  :data:`CHI2_2DOF_95`, from the weighted fit's covariance: ranges and the GPS error that
  differs between the way-points, plus the range error they share - the barometer's bias,
  :func:`shared_range_covariance_m2` - which farther way-points reduce) exceeds
  ``max_radius_m`` (default 3 m, issue 15's bound for a wrong fix): way-points bunched
  together or nearly collinear;
* ``"method"`` - with a ``method`` other than Newton/LM (``"two-circle"``, ``"rbmml"``,
  ``"srls"``, ``"paper"``), whose answer is the one reported, that answer lies farther from the
  gated fix than the fix's 95 % radius; its own spread (Monte Carlo over the ranges' and
  way-points' sigmas, :func:`_method_covariance`) must also pass ``"precision"``, and is the
  covariance the mission reports;
* ``"alpha_sum"`` - the smallest bearing span (the alpha sum, :func:`bearing_span`) of the
  way-points over the fix's consistency cloud is below the requested alpha sum.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.special import chdtri

from uwbloc.localization.multilateration import localize
from uwbloc.localization.result import AMBIGUITY_CHI2, FAILURE_FLAGS
from uwbloc.planning.flight_policy import bearing_span

__all__ = [
    "CHI2_2DOF_95",
    "Fix",
    "consistency_cloud",
    "error_radius_95_m",
    "evaluate_fix",
    "ground_range_sigma_m",
    "mirror_starts",
    "relative_gps_sigma_m",
    "shared_range_covariance_m2",
]

#: Chi-square quantile of 2 degrees of freedom at 95 %: ``-2 ln 0.05`` (a 95 % ellipse).
CHI2_2DOF_95 = -2.0 * math.log(0.05)
#: Chi-square gate level.
RESIDUAL_QUANTILE = 0.999
#: Perturbation scale of the consistency cloud (in standard deviations).
CLOUD_INFLATION = 2.0
#: Perturbed problems per cloud and start.
CLOUD_SAMPLES = 32
#: Perturbed problems for a closed-form method's own covariance.
METHOD_SAMPLES = 64
#: A distinct local minimum within this much chi-square of the best makes the fix ambiguous:
#: localisation's own two-hypothesis margin (a wrong branch unflagged with probability at most
#: exp(-25 / 4) = 0.2 %, :data:`uwbloc.localization.result.AMBIGUITY_CHI2`).
AMBIGUITY_GAP_CHI2 = AMBIGUITY_CHI2
#: Reachability slack beyond the wake-up radio's ground range.
REACH_SLACK_M = 3.0
_MIN_GROUND_M = 0.5


def ground_range_sigma_m(
    slant_m: np.ndarray,
    ground_m: np.ndarray,
    altitude_m: np.ndarray,
    *,
    range_sigma_m: float,
    altitude_sigma_m: float,
    gps_sigma_m: float,
) -> np.ndarray:
    """Standard deviation of each derived ground range (module docstring)."""
    r = np.maximum(np.asarray(ground_m, dtype=float), _MIN_GROUND_M)
    z = np.asarray(slant_m, dtype=float)
    a = np.asarray(altitude_m, dtype=float)
    # The altitude term: the linear a / r sigma, or - where one sigma more altitude shortens
    # the projection by more (near overhead r = sqrt(z^2 - a^2) bends down to 0) - that.
    shorter = np.sqrt(np.maximum(z * z - (a + altitude_sigma_m) ** 2, 0.0))
    altitude_term = np.maximum(
        a / r * altitude_sigma_m, np.asarray(ground_m, dtype=float) - shorter
    )
    var = (z / r * range_sigma_m) ** 2 + altitude_term**2 + gps_sigma_m**2
    return np.sqrt(np.maximum(var, 1e-12))


def relative_gps_sigma_m(sigma_m: float, tau_s: float, span_s: float) -> float:
    """GPS error that differs between fixes ``span_s`` apart (module docstring)."""
    if tau_s <= 0:
        return sigma_m
    return float(sigma_m * min(np.sqrt(2.0 * (1.0 - np.exp(-max(span_s, 0.0) / tau_s))), 1.0))


def mirror_starts(anchors: np.ndarray, ranges: np.ndarray) -> np.ndarray:
    """The two intersections of the range circles of the two farthest-apart way-points, (2, 2).

    When the circles miss each other, their best-fitting point on the line of centres, pushed
    one range-unit to either side, so both branches are still explored.
    """
    diff = anchors[:, None, :] - anchors[None, :, :]
    i, j = np.unravel_index(np.argmax(np.einsum("ijk,ijk->ij", diff, diff)), diff.shape[:2])
    p, q = anchors[i], anchors[j]
    ri, rj = float(ranges[i]), float(ranges[j])
    d = float(np.linalg.norm(q - p))
    u = (q - p) / max(d, 1e-9)
    normal = np.array([-u[1], u[0]])
    along = (d * d + ri * ri - rj * rj) / (2.0 * max(d, 1e-9))
    across = np.sqrt(max(ri * ri - along * along, 0.0))
    across = max(across, 1.0)
    foot = p + along * u
    return np.array([foot + across * normal, foot - across * normal])


def _solve(
    anchors: np.ndarray,
    ranges: np.ndarray,
    range_sigmas: np.ndarray,
    gps_sigma_m: float,
    starts: np.ndarray,
    method: str,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Solve one weighted problem from each start: positions (S, 2), chi-square (S,), ok (S,)
    and covariance (S, 2, 2).

    The weights are the ranges' sigmas and the way-points' (GPS) sigma through ``localize``'s
    errors-in-variables ``anchor_sigma_m``; the chi-square is its weighted cost.
    """
    s = len(starts)
    res = localize(
        np.broadcast_to(anchors, (s, *anchors.shape)),
        np.broadcast_to(ranges, (s, len(ranges))),
        sigma_m=np.broadcast_to(range_sigmas, (s, len(ranges))),
        anchor_sigma_m=gps_sigma_m if gps_sigma_m > 0 else None,
        x0_m=starts,
        method="newton" if method not in ("newton", "lm") else method,
    )
    position = np.asarray(res.position_m, dtype=float).reshape(s, 2)
    chi = np.asarray(res.cost, dtype=float).reshape(s)
    covariance = np.asarray(res.covariance_m2, dtype=float).reshape(s, 2, 2)
    status = np.asarray(res.status).reshape(s)
    ok = (status & int(FAILURE_FLAGS)) == 0
    ok &= np.all(np.isfinite(position), axis=-1) & np.isfinite(chi)
    return position, chi, ok, covariance


def _circle_pairs(anchors: np.ndarray, ranges: np.ndarray) -> np.ndarray:
    """Both intersections of two range circles, batched: anchors (S, 2, 2), ranges (S, 2) ->
    (S, 2, 2); circles that miss give their best-fitting point on the line of centres twice."""
    p, q = anchors[:, 0], anchors[:, 1]
    d = np.maximum(np.linalg.norm(q - p, axis=-1), 1e-9)
    u = (q - p) / d[:, None]
    normal = np.stack([-u[:, 1], u[:, 0]], axis=-1)
    along = (d * d + ranges[:, 0] ** 2 - ranges[:, 1] ** 2) / (2.0 * d)
    across = np.sqrt(np.maximum(ranges[:, 0] ** 2 - along**2, 0.0))
    foot = p + along[:, None] * u
    return np.stack([foot + across[:, None] * normal, foot - across[:, None] * normal], axis=1)


def consistency_cloud(
    anchors: np.ndarray,
    ranges: np.ndarray,
    range_sigmas: np.ndarray,
    gps_sigma_m: float,
    starts: np.ndarray,
    rng: np.random.Generator,
    *,
    samples: int = CLOUD_SAMPLES,
    inflation: float = CLOUD_INFLATION,
) -> tuple[np.ndarray, np.ndarray]:
    """Positions consistent with the measurements: points (P, 2) and their start index (P,).

    With two way-points the two circle intersections of every perturbed problem (labelled by
    the nearer start); with more, the weighted solution from every start.
    """
    n = len(ranges)
    dr = inflation * range_sigmas * rng.standard_normal((samples, n))
    da = inflation * gps_sigma_m * rng.standard_normal((samples, n, 2))
    a = anchors[None] + da
    r = np.maximum(ranges[None] + dr, 0.0)
    if n == 2:
        xy = _circle_pairs(a, r).reshape(-1, 2)
        nearest = np.argmin(np.linalg.norm(xy[:, None] - starts[None], axis=-1), axis=1)
        return xy, nearest
    points, labels = [], []
    sig = np.broadcast_to(range_sigmas, (samples, n))
    for k, start in enumerate(starts):
        res = localize(
            a,
            r,
            sigma_m=sig,
            anchor_sigma_m=gps_sigma_m if gps_sigma_m > 0 else None,
            x0_m=np.broadcast_to(start, (samples, 2)),
        )
        xy = np.asarray(res.position_m, dtype=float).reshape(samples, 2)
        good = np.all(np.isfinite(xy), axis=-1)
        points.append(xy[good])
        labels.append(np.full(int(good.sum()), k))
    return np.concatenate(points), np.concatenate(labels)


@dataclass
class Fix:
    """A fix and its verdict.

    Attributes
    ----------
    position_m : ndarray (2,)
        The estimate (believed frame).
    accepted : bool
    reason : str
        Empty when accepted, else the first failed gate (module docstring).
    used : list[int]
        Positions (into the way-points given) of the ranges the estimate uses.
    sigmas_m : ndarray
        The standard deviations of the used ranges (without the way-points' GPS part).
    chi_square, threshold : float
    min_span_rad : float
        Smallest bearing span over the fix's consistency cloud (the posterior alpha-sum bound).
    cloud : ndarray (P, 2)
        The fix's consistency cloud (for planning more way-points).
    """

    position_m: np.ndarray
    accepted: bool
    reason: str
    used: list[int]
    sigmas_m: np.ndarray
    chi_square: float
    threshold: float
    min_span_rad: float
    cloud: np.ndarray = field(repr=False)
    branches: np.ndarray = field(repr=False)
    #: Covariance (2, 2) of the reported estimate: the weighted fit's, or a closed-form
    #: method's own (Monte Carlo), without the GPS offset the way-points share.
    covariance_m2: np.ndarray = field(default_factory=lambda: np.full((2, 2), np.nan), repr=False)
    #: Covariance (2, 2) of the range error the way-points share (the barometer's bias,
    #: :func:`shared_range_covariance_m2`); the precision gate counts it, the report adds it.
    shared_covariance_m2: np.ndarray = field(default_factory=lambda: np.zeros((2, 2)), repr=False)


def error_radius_95_m(covariance_m2: np.ndarray) -> float:
    """Semi-major axis of the 95 % ellipse of a (2, 2) covariance; inf when not finite."""
    c = np.asarray(covariance_m2, dtype=float)
    if not np.all(np.isfinite(c)):
        return float("inf")
    return float(np.sqrt(CHI2_2DOF_95 * max(float(np.linalg.eigvalsh(c)[-1]), 0.0)))


def shared_range_covariance_m2(
    anchors: np.ndarray, estimate_m: np.ndarray, sigmas_m: np.ndarray, shared_m: np.ndarray
) -> np.ndarray:
    """Covariance (2, 2) an error all ranges share gives the weighted fit: ``J J^T``.

    ``shared_m`` (N,) is each range's move under one standard deviation of the shared error
    (a barometer bias ``b`` moves a ground range by ``b a / r``). The fit follows the moved
    ranges, ``J = (H^T W H)^-1 H^T W shared``, with ``H`` the unit vectors from the way-points to
    the estimate and ``W = diag(sigmas^-2)``; averaging more ranges does not shrink it, and no
    residual reveals the part along the fit's own directions.
    """
    v = np.asarray(estimate_m, dtype=float) - anchors
    h = v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-9)
    w = 1.0 / np.asarray(sigmas_m, dtype=float) ** 2
    normal = (h * w[:, None]).T @ h
    if not np.all(np.isfinite(normal)) or np.linalg.det(normal) <= 1e-18:
        return np.full((2, 2), np.inf)
    j = np.linalg.solve(normal, (h * w[:, None]).T @ np.asarray(shared_m, dtype=float))
    return np.outer(j, j)


def _closed_form(
    anchors: np.ndarray, ranges: np.ndarray, sigmas: np.ndarray, method: str
) -> np.ndarray:
    """The configured method's answers to a batch (S, N, 2) of problems, (S, 2); NaN rows where
    it failed (as the mission weights it: one sigma per way-point, GPS folded in)."""
    res = localize(anchors, ranges, sigma_m=sigmas, method=method)
    position = np.asarray(res.position_m, dtype=float).reshape(len(anchors), 2)
    return np.where(np.all(np.isfinite(position), axis=-1, keepdims=True), position, np.nan)


def _method_covariance(
    anchors: np.ndarray,
    ranges: np.ndarray,
    range_sigmas: np.ndarray,
    gps_sigma_m: float,
    method: str,
    rng: np.random.Generator,
    samples: int = METHOD_SAMPLES,
) -> np.ndarray:
    """Covariance (2, 2) of a method's answer over problems perturbed by one sigma (Monte Carlo):
    a closed-form estimator spreads more than the weighted fit's bound (two-circle 2.8x in y on
    one problem), so its reported uncertainty is its own. Inf when it fails on most of them."""
    n = len(ranges)
    a = anchors[None] + gps_sigma_m * rng.standard_normal((samples, n, 2))
    r = np.maximum(ranges[None] + range_sigmas * rng.standard_normal((samples, n)), 0.0)
    sig = np.broadcast_to(np.sqrt(range_sigmas**2 + gps_sigma_m**2), (samples, n))
    answers = _closed_form(a, r, sig, method)
    good = answers[np.all(np.isfinite(answers), axis=-1)]
    if len(good) < samples // 2:
        return np.full((2, 2), np.inf)
    return np.cov(good.T)


def _threshold(n: int) -> float:
    return float(chdtri(max(n - 2, 1), 1.0 - RESIDUAL_QUANTILE))  # chi2.ppf


def evaluate_fix(
    anchors: np.ndarray,
    ranges: np.ndarray,
    range_sigmas: np.ndarray,
    gps_sigma_m: float,
    *,
    starts: np.ndarray,
    alpha_sum_rad: float,
    reach_m: float,
    method: str,
    rng: np.random.Generator,
    max_radius_m: float = np.inf,
    shared_range_m: np.ndarray | None = None,
) -> Fix:
    """Localise from the way-points (weighted) and run the gates (module docstring).

    ``shared_range_m`` (N,): each range's move under one standard deviation of an error all of
    them share (:func:`shared_range_covariance_m2`), counted by the precision gate.
    """
    sigmas = np.sqrt(range_sigmas**2 + gps_sigma_m**2)  # effective, for the residual test
    used = list(range(len(ranges)))
    all_starts = np.concatenate([starts, mirror_starts(anchors, ranges)])
    position, chi, ok, cov = _solve(anchors, ranges, range_sigmas, gps_sigma_m, all_starts, method)
    best = int(np.argmin(np.where(ok, chi, np.inf)))
    threshold = _threshold(len(ranges))
    reason = "" if ok[best] else "solver"
    if not reason and chi[best] > threshold and len(ranges) >= 4:
        # One outlier (an NLOS range): drop the worst standardized residual and test again.
        resid = (ranges - np.linalg.norm(anchors - position[best], axis=-1)) / sigmas
        worst = int(np.argmax(np.abs(resid)))
        keep = [k for k in used if k != worst]
        p2, c2, ok2, cov2 = _solve(
            anchors[keep], ranges[keep], range_sigmas[keep], gps_sigma_m, all_starts, method
        )
        b2 = int(np.argmin(np.where(ok2, c2, np.inf)))
        if ok2[b2] and c2[b2] <= _threshold(len(keep)):
            used, position, chi, ok, cov, best = keep, p2, c2, ok2, cov2, b2
            threshold = _threshold(len(keep))
    a, r = anchors[used], ranges[used]
    estimate = position[best]
    if not reason and chi[best] > threshold:
        reason = "residuals"
    if not reason:
        # Another, distinct local minimum that fits as well: the fix is ambiguous.
        distinct = np.linalg.norm(position - estimate, axis=-1) > 1.0
        rival = chi <= max(threshold, float(chi[best]) + AMBIGUITY_GAP_CHI2)
        if np.any(ok & distinct & rival):
            reason = "ambiguous"
    if not reason and np.any(np.linalg.norm(a - estimate, axis=-1) > reach_m + REACH_SLACK_M):
        reason = "unreachable"
    shared = np.zeros((2, 2))
    if shared_range_m is not None:
        shared = shared_range_covariance_m2(a, estimate, sigmas[used], shared_range_m[used])
    radius = error_radius_95_m(cov[best] + shared)
    if not reason and not radius <= max_radius_m:
        reason = "precision"
    cloud, branches = consistency_cloud(a, r, range_sigmas[used], gps_sigma_m, estimate[None], rng)
    covariance = cov[best]
    if method not in ("newton", "lm"):
        # The reported answer is the method's: it must agree with the gated fix, and its own
        # spread (not the weighted fit's bound) must pass the precision gate.
        sigmas_used = np.sqrt(range_sigmas[used] ** 2 + gps_sigma_m**2)
        own = _closed_form(a[None], r[None], sigmas_used[None], method)[0]
        covariance = _method_covariance(a, r, range_sigmas[used], gps_sigma_m, method, rng)
        if not reason and not np.linalg.norm(own - estimate) <= radius:
            reason = "method"
        if not reason and not error_radius_95_m(covariance + shared) <= max_radius_m:
            reason = "precision"
    min_span = 0.0
    if len(cloud):
        min_span = float(np.min(bearing_span(np.broadcast_to(a, (len(cloud), *a.shape)), cloud)))
    if not reason and min_span < alpha_sum_rad:
        reason = "alpha_sum"
    return Fix(
        position_m=estimate,
        accepted=not reason,
        reason=reason,
        used=used,
        sigmas_m=range_sigmas[used],
        chi_square=float(chi[best]),
        threshold=threshold,
        min_span_rad=min_span,
        cloud=cloud,
        branches=branches,
        covariance_m2=covariance,
        shared_covariance_m2=shared,
    )
