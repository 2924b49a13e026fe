"""The mission's passes: the lawnmower scan, revisits after it, further scans, the end.

* **Scan pass.** The drone flies the lawnmower over the whole area, sending addressed RANGE
  beacons round-robin to the nodes it has not served, paced at :data:`SCAN_DUTY_SHARE` of the
  duty-cycle limit so that a node's service beacons find budget. So that every node is
  beaconed while the drone passes within its reach, the scan slows down when many nodes are
  pending: each pending node gets :data:`BEACONS_PER_CHORD` beacons per chord of the wake-up
  radio's reach at half a line spacing (``2 sqrt(R^2 - (s/2)^2)``, 60 m by default), at most at
  the cruise speed. A node that answers is served
  at once (:func:`uwbloc.simulation._service.serve`); one too far from this line for its
  ranges to plan from is released and left to a later line (a deferral, not an attempt). The
  scan covers the whole area unless every node has answered (served, or waiting for its
  revisit): the drone knows the nodes' addresses, so nothing is left to find.
* **Revisits.** After the scan the drone goes back to every node it reached but did not serve
  (ranging failed, fix rejected, download failed), nearest first, up to ``max_attempts``
  attempts per node: a node with an accepted fix gets another download above its estimate;
  any other is passed along a short revisit line beside its last known position and served
  like a scan contact.
* **Further scans** for nodes never heard, while attempts (one per pass) remain.
* **The end.** Before every step the drone checks it can still get home (endurance minus the
  flight home and a reserve); when it cannot, or when the event budget is spent, it flies home
  and every node not served is reported with the reason (``battery_exhausted``,
  ``event_limit``).
"""

from __future__ import annotations

import itertools
from collections.abc import Generator
from typing import TYPE_CHECKING, Any

import numpy as np

from uwbloc.simulation._drone_process import MissionEnded
from uwbloc.simulation._service import download, serve

if TYPE_CHECKING:
    from uwbloc.simulation._drone_process import DroneProcess
    from uwbloc.simulation._node_process import NodeProcess

__all__ = ["run_passes"]

#: Share of the duty-cycle budget the scan's beacons may use.
SCAN_DUTY_SHARE = 0.8
#: Time budgeted for one node's service when checking the endurance.
SERVICE_BUDGET_S = 45.0
#: Lateral offset of a revisit line from the node's last known position.
REVISIT_OFFSET_M = 4.0
#: Beacons each pending node gets while the drone crosses its reach (see the module docstring).
BEACONS_PER_CHORD = 3
#: Scan beacons between progress reports.
PROGRESS_EVERY = 200


_REASON_WORDS = {
    "battery_exhausted": "battery_exhausted (drone endurance)",
    "event_limit": "event_limit (simulation budget)",
}


def _service_budget_s(m: DroneProcess) -> float:
    return SERVICE_BUDGET_S * 3.0 / m.config.speed_m_s


def _unserved(m: DroneProcess) -> list[NodeProcess]:
    return [n for n in m.nodes if not m.records[n.id].delivered]


def _scan_pass(m: DroneProcess, pending: list[NodeProcess]) -> Generator[Any, Any, None]:
    cfg = m.config
    airtime = cfg.wur.beacon_duration_s
    pace_s = airtime / (SCAN_DUTY_SHARE * cfg.duty_cycle_limit)
    path = m.scan_path
    yield from m.fly_to(path[0])
    legs = list(itertools.pairwise(path))
    beacons = 0
    reach = cfg.wur_ground_range_m
    chord_m = 2.0 * np.sqrt(max(reach**2 - (cfg.scan_spacing_m / 2.0) ** 2, 1.0))
    for leg, (start, end) in enumerate(legs):
        last_leg = leg == len(legs) - 1
        direction = (end - start) / max(float(np.linalg.norm(end - start)), 1e-12)
        deferred: list[NodeProcess] = []
        while pending:
            left = float(np.dot(end - m.drone.position_m, direction))
            if left <= 1e-9:
                break
            m.check_limits()
            node = pending.pop(0)
            t0 = m.env.now
            contact = yield from m.request_range(node, "contact", attempts=1)
            beacons += 1
            if beacons % PROGRESS_EVERY == 0:
                m.report_progress()
            if contact is None:
                pending.append(node)
                wait = pace_s - (m.env.now - t0)
                if wait > 0:
                    yield from m.hover(wait)
                speed = min(cfg.speed_m_s, chord_m / (BEACONS_PER_CHORD * len(pending) * pace_s))
                step = min(speed * (m.env.now - t0), left)
                m.drone.move_to(m.drone.position_m + step * direction)
                continue
            resume = m.drone.position_m.copy()
            m.check_limits(_service_budget_s(m))
            outcome = yield from serve(m, node, contact, direction, end, last_leg)
            m.report_progress()
            if outcome == "deferred":
                deferred.append(node)
            yield from m.fly_to(resume)
        pending += deferred
        if not _unserved(m) or not pending:
            break
        yield from m.fly_to(end)


def _revisit(m: DroneProcess, node: NodeProcess) -> Generator[Any, Any, None]:
    rec = m.records[node.id]
    if rec.estimate is not None:
        rec.attempts += 1
        m.check_limits(m.time_to_home_s(rec.estimate) + _service_budget_s(m))
        yield from download(m, node)
        return
    hint = rec.hint_m if rec.hint_m is not None else m.believed_position()
    here = m.believed_position()
    u = hint - here
    norm = float(np.linalg.norm(u))
    u = u / norm if norm > 1e-9 else np.array([1.0, 0.0])
    normal = np.array([-u[1], u[0]])
    half = m.config.wur_ground_range_m * 0.9
    start_bel = hint - half * u + REVISIT_OFFSET_M * normal
    m.check_limits(m.time_to_home_s(start_bel) + _service_budget_s(m))
    yield from m.fly_to_believed(start_bel)
    end_true = m.drone.position_m + 2.0 * half * u
    step = max(m.config.approach_step_m * 2.0, 4.0)
    while float(np.dot(end_true - m.drone.position_m, u)) > 1e-9:
        contact = yield from m.request_range(node, "contact")
        if contact is not None:
            outcome = yield from serve(m, node, contact, u, end_true, True)
            if outcome != "deferred":
                return
        m.check_limits()
        left = float(np.dot(end_true - m.drone.position_m, u))
        yield from m.fly_to(m.drone.position_m + min(step, left) * u)
    rec.attempts += 1  # the node never answered along the revisit line
    rec.reason = "no response on revisit"
    rec.history.append(rec.reason)


def _revisits(m: DroneProcess) -> Generator[Any, Any, None]:
    cap = m.config.max_attempts
    while True:
        todo = [
            n for n in _unserved(m) if m.records[n.id].contacted and m.records[n.id].attempts < cap
        ]
        if not todo:
            return
        here = m.believed_position()
        # Fewest attempts first, then nearest: nearest alone kept returning to the node the
        # drone was beside (34 tries on one, 1 on two others before the battery ran out).
        node = min(
            todo,
            key=lambda n: (m.records[n.id].attempts, _distance_to_hint(m, n, here=here)),
        )
        yield from _revisit(m, node)
        m.report_progress()


def _distance_to_hint(m: DroneProcess, node: NodeProcess, *, here: np.ndarray) -> float:
    rec = m.records[node.id]
    hint = rec.estimate if rec.estimate is not None else rec.hint_m
    return float(np.linalg.norm(hint - here)) if hint is not None else 0.0


def run_passes(m: DroneProcess) -> Generator[Any, Any, None]:
    """The whole mission: passes until every node is served or given up, then home."""
    try:
        pending = list(m.nodes)
        while True:
            m.scan_passes += 1
            yield from _scan_pass(m, pending)
            yield from _revisits(m)
            pending = [n for n in _unserved(m) if not m.records[n.id].contacted]
            if not pending or m.scan_passes >= m.config.max_attempts:
                break
    except MissionEnded as end:
        m.ended = end.reason
    yield from m.return_home()
    _finalise(m)


def _finalise(m: DroneProcess) -> None:
    """Every node's final status and, for those not served, the reason."""
    for node in m.nodes:
        rec = m.records[node.id]
        if rec.delivered:
            rec.status, rec.reason = "delivered", None
            continue
        if m.ended and rec.attempts < m.config.max_attempts:
            rec.reason = m.ended
        elif not rec.contacted:
            rec.reason = rec.reason or f"no response in {m.scan_passes} scan pass(es)"
        elif rec.reason is None:
            rec.reason = "not served"
        # The reason stays a code; the status spells out the two that read as the node's fault.
        why = _REASON_WORDS.get(rec.reason, rec.reason)
        stored = sum(m.stored.get(node.id, {}).values())
        if rec.estimate is not None and stored and stored >= node.collected:
            rec.status = f"localised, data received, not confirmed to the node: {why}"
        elif rec.estimate is not None and stored:
            rec.status = f"localised, data partly received: {why}"
        elif rec.estimate is not None:
            rec.status = f"localised, data not delivered: {why}"
        else:
            rec.status = f"not found: {why}"
