"""Serving one node: approach, new way-points, the fix and its gates, download, DONE.

One *attempt* (FWF Sec. 3.3 and 4.2, with issue 15's retries and gates):

1. **Approach** along the current line until the ground range is at most half the wake-up
   radio's, taking a range at each step; every range taken here is a way-point of the fix.
2. **New way-points**: with two or more ranges, the fewest new way-points that reach the alpha sum
   for every position still consistent with them (:mod:`uwbloc.simulation._waypoint_planner`);
   with one range, or when no such plan exists, the paper's equilateral triangle from the last
   way-point, its edge planned from an *upper bound* of the ground range (slant range plus three
   sigma against the barometric altitude minus three sigma), so the guarantee holds near
   overhead too (:func:`uwbloc.planning.triangle_edge_m`).
3. **Fix and gates** (:mod:`uwbloc.simulation._gates`); a rejected fix gets up to
   ``max_extra_waypoints`` more way-points, planned for the fix's own consistency cloud, before
   the attempt is given up (the node is released with ABORT and revisited later).
4. **Download** above the estimate: ACQUIRE with exponential back-off, then DONE.

A failed ranging request is re-beaconed (``beacon_attempts``) and retried after a back-off
(``retry_backoff_s``, doubling) before the way-point is skipped.
"""

from __future__ import annotations

from collections.abc import Generator
from typing import TYPE_CHECKING, Any

import numpy as np

from uwbloc.hardware.wakeup_radio import Opcode
from uwbloc.localization.multilateration import localize
from uwbloc.planning.flight_policy import bearing_span, guaranteed_alpha_sum, triangle_edge_m
from uwbloc.simulation._gates import (
    Fix,
    consistency_cloud,
    evaluate_fix,
    ground_range_sigma_m,
    mirror_starts,
)
from uwbloc.simulation._waypoint_planner import WaypointPlan, plan_waypoints
from uwbloc.simulation.records import (
    common_gps_sigma_m,
    fix_weights,
    gps_sigma_m,
    range_sigmas_m,
    shared_range_error_m,
    slant_sigma_m,
)

if TYPE_CHECKING:
    from uwbloc.simulation._drone_process import DroneProcess
    from uwbloc.simulation._node_process import NodeProcess

__all__ = ["download", "serve"]

#: Margin kept inside the wake-up radio's ground range when placing way-points.
REACH_MARGIN_M = 2.0
#: Ranging retries (after the re-beacons) per way-point.
RANGING_RETRIES = 1
#: A branch of the consistency cloud whose centre lies this far outside the mission area (where
#: the nodes are deployed) is not planned for, when another branch remains.
AREA_MARGIN_M = 5.0
#: Inflation of the consistency cloud used for planning (the gates use a wider one).
PLAN_INFLATION = 2.0


def _reach_m(m: DroneProcess) -> float:
    return m.config.wur_ground_range_m - REACH_MARGIN_M


def _sigmas(m: DroneProcess, indices: list[int]) -> np.ndarray:
    return range_sigmas_m([m.ranging_log[k] for k in indices], m.config)


def _sigma_at(m: DroneProcess, gps_sigma_m: float) -> Any:
    """Standard deviation of a ground range a way-point at ground distance ``g`` would give."""
    cfg = m.config
    a = cfg.altitude_m

    def sigma(ground_m: np.ndarray) -> np.ndarray:
        g = np.asarray(ground_m, dtype=float)
        return ground_range_sigma_m(
            np.hypot(g, a),
            g,
            np.full_like(g, a),
            # The fix's own slant sigma (an assumed NLOS share included): the planner places
            # the way-points the gates will judge by it.
            range_sigma_m=slant_sigma_m(cfg),
            # The plan counts the barometer's bias as noise too (the gates count it once, as
            # shared): conservative, a plan reaching its precision so covers the shared part.
            altitude_sigma_m=float(np.hypot(cfg.baro_sigma_m, cfg.baro_bias_sigma_m)),
            gps_sigma_m=gps_sigma_m,
        )

    return sigma


def _gps_sigma(m: DroneProcess, indices: list[int]) -> float:
    return gps_sigma_m([m.ranging_log[k] for k in indices], m.config)


def _in_area(m: DroneProcess, points: np.ndarray, margin_m: float = AREA_MARGIN_M) -> np.ndarray:
    qx, qy = m.config.area_m
    return (
        (points[:, 0] >= -margin_m)
        & (points[:, 0] <= qx + margin_m)
        & (points[:, 1] >= -margin_m)
        & (points[:, 1] <= qy + margin_m)
    )


def _ground_upper_bound_m(m: DroneProcess, index: int) -> float:
    """An upper bound of the true ground range of one record (three sigma each way)."""
    cfg = m.config
    rec = m.ranging_log[index]
    slant = rec.slant_range_m + 3.0 * cfg.range_sigma_m + cfg.antenna_residual_m
    altitude = rec.baro_altitude_m - 3.0 * float(np.hypot(cfg.baro_sigma_m, cfg.baro_bias_sigma_m))
    bound = np.sqrt(max(slant**2 - max(altitude, 0.0) ** 2, 0.0))
    return float(max(bound, rec.ground_range_m, 0.5))


def _anchors(m: DroneProcess, indices: list[int]) -> tuple[np.ndarray, np.ndarray]:
    log = m.ranging_log
    return (
        np.array([log[k].gps_enu_m[:2] for k in indices]),
        np.array([log[k].ground_range_m for k in indices]),
    )


def _range_at(
    m: DroneProcess, node: NodeProcess, target_bel: np.ndarray, phase: str
) -> Generator[Any, Any, int | None]:
    m.check_limits(m.drone.flight_time_s(target_bel))
    yield from m.fly_to_believed(target_bel)
    index = yield from m.request_range(node, phase, retries=RANGING_RETRIES)
    return index


def _approach(
    m: DroneProcess, node: NodeProcess, used: list[int], direction: np.ndarray, leg_end: np.ndarray
) -> Generator[Any, Any, tuple[float, WaypointPlan | None]]:
    """Approach along the line, appending the ranges taken, until a way-point plan exists or
    the node is close; returns the last ground range and the plan (or None)."""
    cfg = m.config
    # Half the reach, but outside a dipole's null overhead, where beacons do not wake the node.
    target = max(cfg.wur_ground_range_m / 2.0, cfg.wur_inner_ground_m + REACH_MARGIN_M)
    ground = m.ranging_log[used[-1]].ground_range_m
    previous = ground
    plan = None
    last_heard = m.drone.position_m.copy()
    while ground > target:
        left = float(np.dot(leg_end - m.drone.position_m, direction))
        if left <= 0:
            break
        # Flying s along the line shortens the range by at most s: aim half a step inside the
        # target so one step usually suffices.
        step = min(max(cfg.approach_step_m, ground - target + cfg.approach_step_m / 2.0), left)
        m.check_limits(step / cfg.speed_m_s)
        yield from m.fly_to(m.drone.position_m + step * direction)
        index = yield from m.request_range(node, "approach")
        if index is None:
            # Probably out of reach already: back to where the node last answered.
            yield from m.fly_to(last_heard)
            break
        last_heard = m.drone.position_m.copy()
        used.append(index)
        ground = m.ranging_log[index].ground_range_m
        if ground > previous + 3 * cfg.range_sigma_m:
            break  # moving away: the closest approach has passed
        previous = ground
        plan = _plan(m, used)
        if plan is not None:
            break  # enough to plan the rest from here
    if plan is None and len(used) >= 2:
        plan = _plan(m, used)
    return ground, plan


def _plan(m: DroneProcess, used: list[int]) -> WaypointPlan | None:
    """A way-point plan for the positions consistent with the ranges in ``used``, or None."""
    anchors, ranges = _anchors(m, used)
    if len(used) < 2 or np.max(np.linalg.norm(anchors - anchors[0], axis=1)) < 3.0:
        return None
    gps = _gps_sigma(m, used)
    cloud, branches = consistency_cloud(
        anchors,
        ranges,
        _sigmas(m, used),
        gps,
        mirror_starts(anchors, ranges),
        m.rng,
        inflation=PLAN_INFLATION,
    )
    labels = np.unique(branches)
    if len(labels) > 1:
        inside = [b for b in labels if _in_area(m, cloud[branches == b].mean(axis=0)[None])[0]]
        if 0 < len(inside) < len(labels):
            keep = np.isin(branches, inside)
            cloud, branches = cloud[keep], branches[keep]
    return plan_waypoints(
        anchors,
        cloud,
        branches,
        m.believed_position(),
        alpha_sum_rad=float(np.radians(m.config.alpha_sum_deg)),
        reach_m=_reach_m(m),
        range_sigma=_sigma_at(m, 0.0),
    )


def _triangle(m: DroneProcess, first: int, heading: float) -> tuple[list[np.ndarray], float]:
    """B and C of the equilateral triangle from the record ``first`` (believed frame)."""
    alpha = float(np.radians(m.config.alpha_sum_deg))
    r_up = _ground_upper_bound_m(m, first)
    edge = float(triangle_edge_m(r_up, alpha))
    cap = max(_reach_m(m) - r_up, 1.0)
    # Uncapped, the edge guarantees the alpha sum by construction (exactly, not to rounding).
    guarantee = alpha if edge <= cap else float(guaranteed_alpha_sum(cap, r_up))
    edge = min(edge, cap)
    origin = np.array(m.ranging_log[first].gps_enu_m[:2])
    targets = [
        origin + edge * np.array([np.cos(a), np.sin(a)]) for a in (heading, heading + np.pi / 3)
    ]
    return targets, guarantee


def _fix(m: DroneProcess, used: list[int], starts: np.ndarray) -> Fix:
    anchors, ranges = _anchors(m, used)
    return evaluate_fix(
        anchors,
        ranges,
        _sigmas(m, used),
        _gps_sigma(m, used),
        starts=starts,
        alpha_sum_rad=float(np.radians(m.config.alpha_sum_deg)),
        reach_m=m.config.wur_ground_range_m,
        method=m.config.method,
        rng=m.rng,
        max_radius_m=m.config.max_fix_radius_m,
        shared_range_m=shared_range_error_m([m.ranging_log[k] for k in used], m.config),
    )


def serve(
    m: DroneProcess,
    node: NodeProcess,
    contact: int,
    direction: np.ndarray,
    leg_end: np.ndarray,
    last_leg: bool,
) -> Generator[Any, Any, str]:
    """One attempt at a node first ranged at record ``contact`` while flying ``direction``.

    Returns ``"deferred"`` (too far from this line; a later line passes closer), ``"failed"``
    (attempt given up, reason recorded), ``"undelivered"`` (localised, download failed) or
    ``"delivered"``.
    """
    rec = m.records[node.id]
    rec.contacted = True
    if rec.first_contact_s is None:
        rec.first_contact_s = m.env.now
    start_time = m.env.now
    rec.attempts += 1
    rec.in_service = True
    try:
        outcome = yield from _attempt(m, node, contact, direction, leg_end, last_leg)
    finally:
        rec.in_service = False
    if outcome == "deferred":
        rec.attempts -= 1
    elif outcome == "delivered":
        rec.session_s = m.env.now - start_time
    return outcome


def _attempt(
    m: DroneProcess,
    node: NodeProcess,
    contact: int,
    direction: np.ndarray,
    leg_end: np.ndarray,
    last_leg: bool,
) -> Generator[Any, Any, str]:
    cfg = m.config
    rec = m.records[node.id]
    used = [contact]
    ground, plan = yield from _approach(m, node, used, direction, leg_end)
    if plan is None and ground > cfg.wur_ground_range_m / 2.0 and not last_leg:
        rec.deferrals += 1
        for _ in range(2):  # no acknowledgement: twice, so the node rarely waits for nothing
            yield from m.beacon(node, Opcode.ABORT, m.seq)
        return "deferred"
    # The reported guarantee: the triangle's (exact given the range bound); a plan for the
    # consistency cloud is checked by the posterior gate instead.
    guarantee = 0.0
    if plan is not None:
        targets = list(plan.targets_m)
    else:
        targets, guarantee = _triangle(m, used[-1], float(np.arctan2(direction[1], direction[0])))
    for target in targets:
        index = yield from _range_at(m, node, target, "triangle")
        if index is not None:
            used.append(index)
    anchors, ranges = _anchors(m, used)
    starts = mirror_starts(anchors, ranges)
    fix = _fix(m, used, starts) if len(used) >= 3 else None
    extra = 0
    while (fix is None or not fix.accepted) and extra < cfg.max_extra_waypoints:
        extra += 1
        if fix is not None:
            anchors, _ = _anchors(m, used)
            more = plan_waypoints(
                anchors,
                fix.cloud,
                fix.branches,
                m.believed_position(),
                alpha_sum_rad=float(np.radians(cfg.alpha_sum_deg)),
                reach_m=_reach_m(m),
                range_sigma=_sigma_at(m, 0.0),
            )
            goal = (
                more.targets_m[0]
                if more is not None
                else fix.position_m + 8.0 * np.array([np.cos(extra), np.sin(extra)])
            )
        else:
            # Too few ranges: one more way-point towards the last one's circle centre.
            goal = np.array(m.ranging_log[used[-1]].gps_enu_m[:2]) + 6.0 * np.array(
                [np.cos(2.0 * extra), np.sin(2.0 * extra)]
            )
        index = yield from _range_at(m, node, goal, "extra")
        if index is not None:
            used.append(index)
        if len(used) >= 3:
            anchors, ranges = _anchors(m, used)
            seeds = starts if fix is None else np.concatenate([starts, fix.position_m[None]])
            fix = _fix(m, used, seeds)
    if fix is None or not fix.accepted:
        reason = "ranging failed" if fix is None else f"fix rejected: {fix.reason}"
        rec.reason = reason
        rec.history.append(reason)
        if fix is not None:
            rec.hint_m = fix.position_m.copy()
        elif used:
            rec.hint_m = np.array(m.ranging_log[used[-1]].gps_enu_m[:2])
        yield from m.beacon(node, Opcode.ABORT, m.seq)
        return "failed"
    _accept(m, node, [used[k] for k in fix.used], fix, guarantee)
    delivered = yield from download(m, node)
    return "delivered" if delivered else "undelivered"


def _accept(m: DroneProcess, node: NodeProcess, used: list[int], fix: Fix, plan_guarantee: float):
    """Record an accepted fix: estimate, replayable localize options, guarantees."""
    rec = m.records[node.id]
    cfg = m.config
    anchors, ranges = _anchors(m, used)
    records = [m.ranging_log[k] for k in used]
    # The fix's weights as one sigma per way-point (records.fix_weights): the gates' range
    # sigmas with the way-points' GPS part (anchor_sigma_m there) folded in - the same weights.
    kwargs: dict[str, Any] = {
        "method": cfg.method,
        **fix_weights(records, cfg),
    }
    if cfg.method in ("newton", "lm"):
        kwargs["x0_m"] = [float(v) for v in fix.position_m]
    final = localize(anchors, ranges, **kwargs)
    estimate = np.asarray(final.position_m, dtype=float)
    # The fix's own covariance (ranges and the GPS error that differs between its way-points)
    # plus what they share and no residual reveals: the GPS offset, the barometer's bias.
    own = final.covariance_m2 if cfg.method in ("newton", "lm") else fix.covariance_m2
    rec.covariance_m2 = (
        np.asarray(own, dtype=float)
        + fix.shared_covariance_m2
        + common_gps_sigma_m(records, cfg) ** 2 * np.eye(2)
    )
    m.mark_waypoints(used)
    # Evaluation only (never fed back): the true positions the drone ranged from, and the true
    # alpha sum they give.
    true_points = np.array([m.true_positions[k] for k in used])
    rec.estimate = estimate
    rec.localize_kwargs = kwargs
    rec.alpha_sum_deg = float(np.degrees(bearing_span(true_points, node.position)))
    # The guarantee: the triangle's, exact given the range bound (Eq. 4 and its wide-angle form);
    # otherwise the requested sum, which the gate verified over the whole (twice-inflated)
    # consistency cloud - the cloud's own minimum is a sample statistic, not a bound.
    # (Degrees compared as given: a round trip through radians would land a hair below.)
    rec.guaranteed_alpha_sum_deg = max(float(np.degrees(plan_guarantee)), cfg.alpha_sum_deg)
    rec.waypoints = [(float(x), float(y)) for x, y in true_points]
    rec.reason = None


def _download_spot(m: DroneProcess, estimate: np.ndarray) -> np.ndarray:
    """Above the estimate; with a null overhead (dipoles), just outside it, on the drone's side."""
    inner = m.config.wur_inner_ground_m
    if inner <= 0:
        return estimate
    away = m.believed_position() - estimate
    length = float(np.linalg.norm(away))
    direction = away / length if length > 1e-9 else np.array([1.0, 0.0])
    offset = min(inner + REACH_MARGIN_M, 0.5 * (inner + m.config.wur_ground_range_m))
    return estimate + offset * direction


def download(m: DroneProcess, node: NodeProcess) -> Generator[Any, Any, bool]:
    """Fly to the estimate (:func:`_download_spot`), ACQUIRE (exponential back-off), DONE."""
    cfg = m.config
    rec = m.records[node.id]
    assert rec.estimate is not None
    spot = _download_spot(m, rec.estimate)
    m.check_limits(m.drone.flight_time_s(spot))
    yield from m.fly_to_believed(spot)
    delivered = False
    backoff = cfg.retry_backoff_s
    frames = -(-cfg.data_bytes // 1011)
    timeout = 2.0 + 0.01 * frames
    for k in range(cfg.acquire_attempts):
        if k:
            yield from m.hover(backoff)
            backoff *= 2.0
        # The reply may take the whole timeout (a large transfer): it must fit the endurance.
        m.check_limits(timeout + cfg.wur.beacon_duration_s)
        yield from m.beacon(node, Opcode.ACQUIRE, m.seq)
        reply = yield from m.await_message(node, ("transfer",), timeout)
        if reply is not None and reply[1]:
            delivered = True
            break
    if delivered:
        for _ in range(cfg.beacon_attempts):
            yield from m.beacon(node, Opcode.DONE, m.seq)
            yield m.env.timeout(cfg.wur.latency_s)
        rec.delivered = True
    else:
        rec.reason = "download failed"
        rec.history.append("download failed")
        yield from m.beacon(node, Opcode.ABORT, m.seq)
    return delivered
