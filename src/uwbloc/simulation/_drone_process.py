"""The drone's process (the localisation unit of FWF Sec. 4): its radios, flight and log.

It owns the mission's channels, the beacon duty-cycle limit, the navigation sensors, the nodes it
serves and the ranging log. The mission itself - scan passes and revisits - is in
:mod:`uwbloc.simulation._scan`; serving one node (approach, way-points, gates, download) in
:mod:`uwbloc.simulation._service`; :mod:`uwbloc.simulation.report` turns the records into the
mission report.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Generator
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import simpy

from uwbloc.hardware.drone import Drone, DroneSensors
from uwbloc.hardware.duty_cycle import DutyCycleLimiter
from uwbloc.hardware.radio_channel import BernoulliLoss, bursty_loss
from uwbloc.hardware.wakeup_radio import Beacon, Opcode
from uwbloc.localization.waypoints import ground_range_from_slant
from uwbloc.planning.flight_plan import polyline_length
from uwbloc.simulation._node_process import NodeProcess
from uwbloc.simulation.config import MissionConfig
from uwbloc.simulation.records import RangingPhase, RangingRecord

__all__ = ["DroneProcess", "MissionEnded", "NodeLog", "lawnmower"]

#: Flight-time reserve kept for the return home.
HOME_RESERVE_S = 20.0


class MissionEnded(Exception):
    """Raised inside the drone's process when the battery or the event budget runs out."""

    def __init__(self, reason: str):
        super().__init__(reason)
        self.reason = reason


@dataclass
class NodeLog:
    """What the drone has learnt about one node so far."""

    attempts: int = 0
    deferrals: int = 0
    contacted: bool = False
    status: str | None = None
    reason: str | None = None
    estimate: np.ndarray | None = None
    localize_kwargs: dict[str, Any] | None = None
    covariance_m2: np.ndarray | None = None
    alpha_sum_deg: float | None = None
    guaranteed_alpha_sum_deg: float | None = None
    waypoints: list[tuple[float, float]] | None = None
    first_contact_s: float | None = None
    session_s: float | None = None
    hint_m: np.ndarray | None = None  # believed position hint for a revisit
    delivered: bool = False
    in_service: bool = False
    history: list[str] = field(default_factory=list)


def lawnmower(config: MissionConfig) -> np.ndarray:
    """The scan: lines at ``scan_spacing_m``, half a spacing in from the edges, alternating."""
    qx, qy = config.area_m
    s = config.scan_spacing_m
    xs = np.arange(s / 2.0, qx, s) if qx > s else np.array([qx / 2.0])
    pts = []
    for k, x in enumerate(xs):
        ys = (0.0, qy) if k % 2 == 0 else (qy, 0.0)
        pts += [(x, ys[0]), (x, ys[1])]
    return np.array(pts)


class DroneProcess:
    """The drone (localisation unit) and the nodes of one mission."""

    def __init__(
        self,
        config: MissionConfig,
        rng: np.random.Generator,
        env: simpy.Environment,
        progress: Callable[[int, int], None] | None = None,
    ):
        self.config = config
        self.profile = config.profile
        self.rng = rng
        self.env = env
        self.progress = progress
        self.drone_ppm = float(rng.uniform(-config.clock_offset_ppm, config.clock_offset_ppm))
        self.sensors = DroneSensors(
            config.gps_rmse_m, config.baro_sigma_m, config.gps_tau_s, config.baro_bias_sigma_m
        )
        faults = config.faults
        if faults.bursty:
            self.uwb_channel: Any = bursty_loss(faults.uwb_frame_loss)
        else:
            self.uwb_channel = BernoulliLoss(faults.uwb_frame_loss)
        self.wur_channel = BernoulliLoss(faults.wur_beacon_loss)
        self.limiter = DutyCycleLimiter(config.duty_cycle_limit, config.duty_cycle_window_s)
        self.scan_path = lawnmower(config)
        self.home = self.scan_path[0].copy()
        #: Whether the endurance binds (False for the energy session: a drone hovering beside
        #: one node for as long as the node listens, not a flight).
        self.endurance_binds = True
        first_leg = self.scan_path[1] - self.scan_path[0]
        self.drone = Drone(
            self.home.copy(),
            config.altitude_m,
            config.speed_m_s,
            yaw_rad=float(np.arctan2(first_leg[1], first_leg[0])),
        )
        self.stored: dict[int, dict[int, int]] = {}
        self.nodes = self._deploy()
        self.records: dict[int, NodeLog] = {n.id: NodeLog() for n in self.nodes}
        self.seq = 0
        #: Every UWB range the drone received, in order (see :mod:`uwbloc.simulation.records`).
        self.ranging_log: list[RangingRecord] = []
        #: The drone's true position at each record (for the report's evaluation only).
        self.true_positions: list[np.ndarray] = []
        self.ended: str | None = None  # why the mission ended early, if it did
        self.scan_passes = 0
        self._fix_here: tuple[np.ndarray, np.ndarray] | None = None  # (true, believed)

    # -- set-up ---------------------------------------------------------------------------
    def _deploy(self) -> list[NodeProcess]:
        cfg = self.config
        qx, qy = cfg.area_m
        if cfg.node_positions_m is not None:
            positions = np.array(cfg.node_positions_m, dtype=float).reshape(-1, 2)
        else:
            positions = self.rng.uniform((0.0, 0.0), (qx, qy), size=(cfg.n_nodes, 2))
        extra = cfg.faults.out_of_range_nodes
        if extra:
            far = cfg.wur_ground_range_m + max(qx, qy)
            angle = self.rng.uniform(0, 2 * np.pi, size=extra)
            outside = np.array([qx / 2, qy / 2]) + far * np.stack([np.cos(angle), np.sin(angle)], 1)
            positions = np.concatenate([positions, outside])
        scan_time = polyline_length(self.scan_path) / cfg.speed_m_s
        nodes = []
        for k, p in enumerate(positions):
            dies = None
            if self.rng.random() < cfg.faults.battery_death_probability:
                dies = float(self.rng.uniform(0.0, min(scan_time, cfg.endurance_s)))
            nodes.append(NodeProcess(self, k, p, dies))
            if dies is not None:
                self.env.process(self._kill_at(nodes[-1], dies))
        return nodes

    def _kill_at(self, node: NodeProcess, at: float) -> Generator[Any, Any, None]:
        yield self.env.timeout(at)
        if node.process.is_alive:
            node.process.interrupt("battery")

    # -- channels -------------------------------------------------------------------------
    def uwb_lost(self) -> bool:
        return self.uwb_channel.lost(self.rng)

    def nlos(self) -> bool:
        return bool(self.rng.random() < self.config.faults.nlos_probability)

    def store(self, node_id: int, seq: int, size: int) -> None:
        # De-duplicated by sequence number: a frame whose ACK was lost arrives again.
        self.stored.setdefault(node_id, {})[seq] = size

    # -- limits ---------------------------------------------------------------------------
    def time_to_home_s(self, from_m: np.ndarray | None = None) -> float:
        start = self.drone.position_m if from_m is None else from_m
        return float(np.linalg.norm(start - self.home) / self.config.speed_m_s)

    def time_left_s(self) -> float:
        """Flight time left once the return home and its reserve are set aside."""
        return self.config.endurance_s - self.env.now - self.time_to_home_s() - HOME_RESERVE_S

    def check_limits(self, needed_s: float = 0.0) -> None:
        """End the mission (MissionEnded) if ``needed_s`` more would not leave time for home."""
        env: Any = self.env
        if getattr(env, "processed", 0) >= self.config.max_events:
            raise MissionEnded("event_limit")
        if self.endurance_binds and self.time_left_s() < needed_s:
            raise MissionEnded("battery_exhausted")

    def hover(self, seconds: float) -> Generator[Any, Any, None]:
        """Hover for ``seconds`` (a back-off, a duty-cycle wait): the mission ends first if the
        wait would not leave time to fly home (waiting burns flight time like flying)."""
        self.check_limits(seconds)
        yield self.env.timeout(seconds)

    def report_progress(self) -> None:
        """Tell the progress callback how many nodes are done (served or given up)."""
        if self.progress is None:
            return
        cap = self.config.max_attempts
        done = sum(r.delivered or r.attempts >= cap for r in self.records.values())
        self.progress(done, len(self.nodes))

    # -- drone actions --------------------------------------------------------------------
    def beacon(self, node: NodeProcess, opcode: Opcode, seq: int) -> Generator[Any, Any, None]:
        """Send one wake-up beacon (its air time) when the duty-cycle limit allows it."""
        airtime = self.config.wur.beacon_duration_s
        asked = self.env.now
        start = self.limiter.earliest_start(asked, airtime)
        if start > asked:
            yield from self.hover(start - asked)
        self.limiter.record(self.env.now, airtime, asked)
        yield self.env.timeout(airtime)
        slant = self.drone.slant_to(node.position)
        elevation = float(np.arcsin(min(self.drone.altitude_m / max(slant, 1e-9), 1.0)))
        reached = self.config.wur.reaches(slant, elevation, self.rng)
        if reached and not self.wur_channel.lost(self.rng) and node.process.is_alive:
            node.inbox.put(Beacon(node.id, opcode, seq))

    def await_message(
        self, node: NodeProcess, kinds: tuple[str, ...], timeout: float, seq: int | None = None
    ) -> Generator[Any, Any, tuple[Any, ...] | None]:
        """Wait for a message of ``kinds`` (for ``seq``) from the node, or time out (the whole
        wait counts against the endurance, like :meth:`hover`)."""
        self.check_limits(timeout)
        deadline = self.env.now + timeout
        while True:
            left = deadline - self.env.now
            if left <= 0:
                return None
            get = node.uplink.get()
            outcome = yield get | self.env.timeout(left)
            if get not in outcome:
                get.cancel()
                return None
            message = outcome[get]
            if message[0] in kinds and (seq is None or message[1] == seq):
                return message

    def request_range(
        self,
        node: NodeProcess,
        phase: RangingPhase,
        *,
        attempts: int | None = None,
        retries: int = 0,
    ) -> Generator[Any, Any, int | None]:
        """Beacon RANGE and wait for the exchange; re-beacon with the same sequence number.

        After ``attempts`` beacons without a range, hover for the back-off (``retry_backoff_s``,
        doubling) and try again, ``retries`` times. Returns the index of the new record in
        :attr:`ranging_log`, or None when no range came.
        """
        cfg = self.config
        self.seq += 1
        seq = self.seq
        window = cfg.poll_window_s + self.profile.uwb_wake_s + cfg.wur.latency_s
        backoff = cfg.retry_backoff_s
        for round_ in range(retries + 1):
            if round_:
                yield from self.hover(backoff)
                backoff *= 2.0
            for _ in range(attempts or cfg.beacon_attempts):
                yield from self.beacon(node, Opcode.RANGE, seq)
                heard = yield from self.await_message(node, ("poll",), window, seq)
                if heard is None:
                    continue
                reply = yield from self.await_message(
                    node, ("range", "fail"), cfg.range_timeout_s, seq
                )
                if reply is not None and reply[0] == "range":
                    return self._log_range(node, seq, float(reply[2]), phase)
        return None

    def believed_position(self) -> np.ndarray:
        """Where the drone believes it is: a GPS fix, reused while it has not moved."""
        if self._fix_here is not None and np.array_equal(self._fix_here[0], self.drone.position_m):
            return self._fix_here[1]
        reading = self.sensors.gps(self.drone.position_m, self.rng, self.env.now)
        self._fix_here = (self.drone.position_m.copy(), reading)
        return reading

    def _log_range(self, node: NodeProcess, seq: int, slant: float, phase: RangingPhase) -> int:
        """Read GPS and barometer as the range arrives and log what the drone knows."""
        position = self.sensors.gps(self.drone.position_m, self.rng, self.env.now)
        self._fix_here = (self.drone.position_m.copy(), position)
        altitude = self.sensors.barometer(self.drone.altitude_m, self.rng)
        ground, _ = ground_range_from_slant(slant, max(altitude, 0.0), short_slant="clip")
        self.ranging_log.append(
            RangingRecord(
                time_s=float(self.env.now),
                node_id=node.id,
                seq=seq,
                slant_range_m=slant,
                baro_altitude_m=altitude,
                gps_enu_m=(float(position[0]), float(position[1]), altitude),
                yaw_rad=self.drone.yaw_rad,
                ground_range_m=float(ground),
                range_sigma_m=self.config.range_sigma_m,
                phase=phase,
                attempt=self._attempt_number(node.id),
            )
        )
        self.true_positions.append(self.drone.position_m.copy())
        return len(self.ranging_log) - 1

    def _attempt_number(self, node_id: int) -> int:
        rec = self.records[node_id]
        return rec.attempts if rec.in_service else rec.attempts + 1

    def mark_waypoints(self, indices: list[int]) -> None:
        """Flag the records a fix was computed from, in way-point order."""
        for k, index in enumerate(indices):
            self.ranging_log[index] = dataclasses.replace(self.ranging_log[index], waypoint_index=k)

    def fly_to(self, target: np.ndarray, *, home: bool = False) -> Generator[Any, Any, None]:
        """Fly straight to a (true) target; the mission ends first (``check_limits``) if the
        drone could not fly home from there (``home=True``: the flight home itself)."""
        flight_s = self.drone.flight_time_s(target)
        if not home:
            self.check_limits(flight_s + self.time_to_home_s(target) - self.time_to_home_s())
        yield self.env.timeout(flight_s)
        self.drone.move_to(target)

    def fly_to_believed(self, target_bel: np.ndarray) -> Generator[Any, Any, None]:
        """Fly to a target given in the believed (GPS) frame, by the displacement from the
        believed position here: relative navigation over a short hop."""
        here = self.believed_position()
        yield from self.fly_to(self.drone.position_m + (np.asarray(target_bel) - here))

    def return_home(self) -> Generator[Any, Any, None]:
        yield from self.fly_to(self.home, home=True)
