"""What a simulated mission reports: one :class:`NodeReport` per node, found or not, and totals.

A node's ``status`` is ``"delivered"``, ``"localised, data ...: <reason>"`` (not delivered,
partly received, or received but not confirmed: see Data) or ``"not found: <reason>"``;
``reason`` repeats why it was not served (``"battery_exhausted"``, ``"event_limit"``,
``"ranging failed"``, ``"fix rejected: <gate>"``, ``"download failed"``, ``"no response in N scan
pass(es)"``, ``"no response on revisit"``), ``attempts`` how often it was tried and
``battery_died`` whether its battery ran out (the status then says what was done before).

Data. ``data_collected_bytes = data_delivered_bytes + data_held_bytes`` for every node, or
``data_lost`` is set: *delivered* bytes are stored on the drone, *held* bytes only on the node.
``data_unconfirmed_bytes`` are delivered bytes whose acknowledgement the node never received: it
keeps a copy (and would send them again, de-duplicated, on a revisit). A download that failed
after some or all bytes arrived reads ``"localised, data partly received: ..."`` or
``"localised, data received, not confirmed to the node: ..."``.

Uncertainty. A found node carries ``covariance_m2``, the drone's own error estimate (never the
truth): its fix's covariance (the ranges' sigmas and the GPS error that differs between the
way-points) plus the GPS offset the way-points share (:func:`~uwbloc.simulation.records.
common_gps_sigma_m`), which moves the estimate without showing in any residual. Its
``uncertainty_95_m`` is the semi-major axis of the 95 % ellipse, ``sqrt(5.991 lambda_max)``:
the node lies within that distance of the estimate with at least 95 % probability if the
error model holds (over 200 default missions the truth was inside the ellipse for 95 % of the
nodes; ``benchmarks/bench_mission_gps.py``). It is the radius to search when coming back.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from uwbloc.hardware.node_energy import NodeState
from uwbloc.simulation._gates import CHI2_2DOF_95, error_radius_95_m
from uwbloc.simulation.config import MissionConfig
from uwbloc.simulation.records import RangingRecord

if TYPE_CHECKING:
    from uwbloc.simulation._drone_process import DroneProcess

__all__ = ["CHI2_2DOF_95", "MissionReport", "NodeReport", "build_report", "config_summary"]


@dataclass
class NodeReport:
    """What the mission learnt about one node."""

    id: int
    found: bool
    status: str
    true_position_m: tuple[float, float]
    estimated_position_m: tuple[float, float] | None
    error_m: float | None
    alpha_sum_deg: float | None
    guaranteed_alpha_sum_deg: float | None
    n_ranging_exchanges: int
    n_completed_exchanges: int
    n_ranging_rounds: int
    waypoints_m: list[tuple[float, float]] | None
    energy_mj: float
    energy_by_state_mj: dict[str, float]
    energy_by_module_mj: dict[str, float]
    data_collected_bytes: int
    data_delivered_bytes: int
    data_held_bytes: int
    data_unconfirmed_bytes: int
    #: The node's battery ran out during the mission (its status says what was done before).
    battery_died: bool
    data_lost: bool
    first_contact_s: float | None
    session_s: float | None
    beacons_refused: int
    attempts: int = 0
    reason: str | None = None
    #: Keyword arguments of the ``localize`` call that gave ``estimated_position_m`` from this
    #: node's way-point records (see :mod:`uwbloc.simulation.records`); None when not found.
    localize_kwargs: dict[str, Any] | None = None
    #: The drone's covariance of ``estimated_position_m`` [m^2], shared GPS offset included
    #: (module docstring); None when not found.
    covariance_m2: list[list[float]] | None = None
    #: Semi-major axis of the 95 % ellipse of ``covariance_m2`` [m]; None when not found.
    uncertainty_95_m: float | None = None

    def as_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)


@dataclass
class MissionReport:
    """Per-node reports and mission totals."""

    nodes: list[NodeReport]
    duration_s: float
    flight_distance_m: float
    nodes_found: int
    nodes_not_found: int
    data_delivered_bytes: int
    events: int
    wall_time_s: float
    path_m: np.ndarray
    transitions: dict[int, list[Any]]
    config: MissionConfig
    #: Every UWB range the drone received, in arrival order.
    ranging_records: list[RangingRecord]
    #: Why the mission ended before every node was served or given up (or None).
    ended_reason: str | None = None
    scan_passes: int = 1
    beacons: int = 0
    beacon_airtime_s: float = 0.0
    beacon_duty_cycle_busiest: float = 0.0
    beacon_duty_cycle_window_s: float = 60.0
    beacon_wait_s: float = 0.0
    beacons_delayed: int = 0
    hardware: str = "fwf"
    node_sleep: bool = False

    def records_for(self, node_id: int) -> list[RangingRecord]:
        """The ranging records of one node, in arrival order."""
        return [r for r in self.ranging_records if r.node_id == node_id]

    def waypoint_records(self, node_id: int) -> list[RangingRecord]:
        """The records the node's accepted fix was computed from, in way-point order."""
        used = [
            r for r in self.ranging_records if r.node_id == node_id and r.waypoint_index is not None
        ]
        return sorted(used, key=lambda r: r.waypoint_index or 0)

    @property
    def events_per_s(self) -> float:
        return self.events / self.wall_time_s if self.wall_time_s > 0 else float("inf")

    @property
    def beacon_duty_cycle_mean(self) -> float:
        return self.beacon_airtime_s / self.duration_s if self.duration_s > 0 else 0.0

    def totals(self) -> dict[str, Any]:
        return {
            "hardware": self.hardware,
            "node_sleep": self.node_sleep,
            "ended_reason": self.ended_reason,
            "scan_passes": self.scan_passes,
            "duration_s": self.duration_s,
            "flight_distance_m": self.flight_distance_m,
            "nodes_found": self.nodes_found,
            "nodes_not_found": self.nodes_not_found,
            "data_delivered_bytes": self.data_delivered_bytes,
            "events": self.events,
            "wall_time_s": self.wall_time_s,
            "events_per_s": self.events_per_s,
            "beacons": self.beacons,
            "beacon_duty_cycle_mean": self.beacon_duty_cycle_mean,
            "beacon_duty_cycle_busiest": self.beacon_duty_cycle_busiest,
            "beacon_duty_cycle_window_s": self.beacon_duty_cycle_window_s,
            "beacon_duty_cycle_limit": self.config.duty_cycle_limit,
            "beacon_wait_s": self.beacon_wait_s,
            "beacons_delayed": self.beacons_delayed,
        }

    def as_dict(self) -> dict[str, Any]:
        return {
            "config": config_summary(self.config),
            "nodes": [n.as_dict() for n in self.nodes],
            **self.totals(),
            "ranging_records": [r.as_dict() for r in self.ranging_records],
        }


def config_summary(config: MissionConfig) -> dict[str, Any]:
    """The mission's settings as plain JSON values (the node positions are in the node reports)."""
    summary: dict[str, Any] = {}
    for f in dataclasses.fields(config):
        if f.name.startswith("_") or f.name == "node_positions_m":
            continue
        value = getattr(config, f.name)
        if f.name == "hardware":
            summary[f.name] = config.profile.name
        elif dataclasses.is_dataclass(value) and not isinstance(value, type):
            summary[f.name] = dataclasses.asdict(value)
        else:
            summary[f.name] = list(value) if isinstance(value, tuple) else value
    return summary


def _uncertainty(covariance_m2: np.ndarray | None) -> dict[str, Any]:
    if covariance_m2 is None or not np.all(np.isfinite(covariance_m2)):
        return {"covariance_m2": None, "uncertainty_95_m": None}
    return {
        "covariance_m2": np.asarray(covariance_m2, dtype=float).tolist(),
        "uncertainty_95_m": error_radius_95_m(covariance_m2),
    }


def build_report(mission: DroneProcess, events: int, wall_s: float) -> MissionReport:
    """Every node's report, found or not, and the mission totals."""
    reports = []
    for node in mission.nodes:
        node._rest_until_now()
        rec = mission.records[node.id]
        estimate = rec.estimate
        delivered = sum(mission.stored.get(node.id, {}).values())
        held = node.held_bytes
        # Stored but unacknowledged frames are still held too: count each byte once.
        unacked_stored = sum(
            size for seq, size in node.frames if seq in mission.stored.get(node.id, {})
        )
        held_only = held - unacked_stored
        accounted = delivered + held_only
        status = rec.status or "not found: not served"
        reports.append(
            NodeReport(
                id=node.id,
                found=estimate is not None,
                status=status,
                true_position_m=(float(node.position[0]), float(node.position[1])),
                estimated_position_m=None
                if estimate is None
                else (float(estimate[0]), float(estimate[1])),
                error_m=None
                if estimate is None
                else float(np.linalg.norm(estimate - node.position)),
                alpha_sum_deg=rec.alpha_sum_deg,
                guaranteed_alpha_sum_deg=rec.guaranteed_alpha_sum_deg,
                n_ranging_exchanges=node.exchanges,
                n_completed_exchanges=node.completed_exchanges,
                n_ranging_rounds=len(node.completed_rounds),
                waypoints_m=rec.waypoints,
                energy_mj=1e3 * node.meter.energy_j(),
                energy_by_state_mj=node.meter.by_state_mj(),
                energy_by_module_mj=node.meter.by_module_mj(),
                data_collected_bytes=node.collected,
                data_delivered_bytes=delivered,
                data_held_bytes=held_only,
                data_unconfirmed_bytes=unacked_stored,
                battery_died=node.fsm.state == NodeState.DEAD,
                data_lost=accounted != node.collected,
                first_contact_s=rec.first_contact_s,
                session_s=rec.session_s,
                beacons_refused=node.refused,
                attempts=rec.attempts,
                reason=rec.reason,
                localize_kwargs=rec.localize_kwargs,
                **_uncertainty(rec.covariance_m2 if estimate is not None else None),
            )
        )
    found = sum(r.found for r in reports)
    return MissionReport(
        nodes=reports,
        duration_s=float(mission.env.now),
        flight_distance_m=mission.drone.flown_m,
        nodes_found=found,
        nodes_not_found=len(reports) - found,
        data_delivered_bytes=sum(r.data_delivered_bytes for r in reports),
        events=events,
        wall_time_s=wall_s,
        path_m=np.array(mission.drone.path_m),
        transitions={n.id: list(n.fsm.history) for n in mission.nodes},
        config=mission.config,
        ranging_records=list(mission.ranging_log),
        ended_reason=mission.ended,
        scan_passes=mission.scan_passes,
        beacons=mission.limiter.transmissions,
        beacon_airtime_s=mission.limiter.airtime_s,
        beacon_duty_cycle_busiest=mission.limiter.busiest_window(),
        beacon_duty_cycle_window_s=mission.limiter.window_s,
        beacon_wait_s=mission.limiter.waited_s,
        beacons_delayed=mission.limiter.delayed,
        hardware=mission.profile.name,
        node_sleep=mission.config.node_sleep,
    )
