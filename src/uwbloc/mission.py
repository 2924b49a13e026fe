"""The closed-loop mission of FWF Sec. 5.2, simulated on SimPy.

The drone scans the area in a lawnmower pattern (line spacing below the wake-up radio's range),
sending addressed RANGE beacons round-robin to the nodes it has not served yet. A node whose WUR
hears its beacon wakes its DW1000 and ranges (DS-TWR). The drone keeps ranging that node along
its scan until the ground range is at most half the WUR's ground range, then flies the
equilateral-triangle flight policy (Eq. 4) for the required alpha sum (edge capped so B and C stay
in wake-up range), localises the node with the core solver, flies above it, downloads its data
over UWB (6.8 Mbps, cumulative ACKs, retransmissions) and sends DONE; then it resumes the scan.

Every exchange, beacon and frame is a SimPy event with its DW1000/CC1200 timing; losses, range
errors, GPS and barometer noise, clock offsets and battery faults are drawn from the mission's
seeded generator. The node's energy is its simulated time per state and activity times the power
of :mod:`uwbloc.node_energy`. Nothing a node collected is dropped: bytes are either stored by the
drone (de-duplicated by sequence number) or still held by the node, and every node is reported,
found or not.
"""

from __future__ import annotations

import time as wallclock
from collections.abc import Generator
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import simpy

from uwbloc._validation import RngLike, as_generator, check_int, check_positive_scalar
from uwbloc.drone_model import Drone, DroneSensors
from uwbloc.dw1000 import (
    SPEED_OF_LIGHT_M_S,
    RangingErrorModel,
    data_frame_duration_s,
    ds_twr_timeline,
    measure_range_m,
)
from uwbloc.flight_policy import alpha_angles, triangle_edge_m
from uwbloc.multilateration import localize
from uwbloc.node_energy import (
    CONTROL_FRAME_S,
    TURNAROUND_S,
    UWB_WAKE_S,
    EnergyMeter,
    NodeState,
)
from uwbloc.node_protocol import Action, Event, NodeStateMachine, ProtocolError
from uwbloc.radio_channel import BernoulliLoss, GilbertElliottLoss
from uwbloc.wakeup_radio import Beacon, Opcode, WakeUpLink
from uwbloc.waypoints import ground_range_from_slant

__all__ = ["FaultConfig", "MissionConfig", "MissionReport", "NodeReport", "run_mission"]

MAX_PAYLOAD_BYTES = 1011


@dataclass(frozen=True)
class FaultConfig:
    """Faults to inject (all seeded by the mission's generator).

    Attributes
    ----------
    wur_beacon_loss : float
        Probability that a wake-up beacon is lost.
    uwb_frame_loss : float
        Probability that a UWB frame (POLL, RESP, FINAL, data, ACK) is lost.
    bursty : bool
        UWB losses come in bursts (Gilbert-Elliott with ``uwb_frame_loss`` as its mean).
    nlos_probability : float
        Share of ranges with the NLOS bias (FWF Sec. 6: +0.5 m).
    battery_death_probability : float
        Each node's battery dies at a uniformly random time of the scan with this probability.
    out_of_range_nodes : int
        Extra nodes placed beyond the wake-up range of the scan (they must be reported as not
        found, never dropped).
    """

    wur_beacon_loss: float = 0.0
    uwb_frame_loss: float = 0.0
    bursty: bool = False
    nlos_probability: float = 0.0
    battery_death_probability: float = 0.0
    out_of_range_nodes: int = 0


@dataclass(frozen=True)
class MissionConfig:
    """A closed-loop mission. Defaults: the paper's 40 x 40 m field at 15 m altitude, 5 nodes."""

    area_m: tuple[float, float] = (40.0, 40.0)
    n_nodes: int = 5
    node_positions_m: tuple[tuple[float, float], ...] | None = None
    altitude_m: float = 15.0
    speed_m_s: float = 3.0
    scan_spacing_m: float = 20.0
    alpha_sum_deg: float = 30.0
    data_bytes: int = 1000
    battery_j: float = 50.0
    gps_rmse_m: float = 0.6
    baro_sigma_m: float = 0.1
    range_sigma_m: float = 0.1
    clock_offset_ppm: float = 20.0
    antenna_residual_m: float = 0.05
    wur: WakeUpLink = field(default_factory=WakeUpLink)
    faults: FaultConfig = field(default_factory=FaultConfig)
    poll_window_s: float = 0.005
    ranging_attempts: int = 3
    beacon_attempts: int = 3
    range_timeout_s: float = 0.06
    wait_timer_s: float = 30.0
    max_retransmissions: int = 5
    acquire_attempts: int = 3
    approach_step_m: float = 2.0
    method: str = "newton"

    def __post_init__(self) -> None:
        check_int(self.n_nodes, "n_nodes", minimum=0)
        check_positive_scalar(self.altitude_m, "altitude_m", allow_zero=True)
        check_positive_scalar(self.speed_m_s, "speed_m_s")
        check_positive_scalar(self.scan_spacing_m, "scan_spacing_m")
        check_int(self.data_bytes, "data_bytes", minimum=0)
        if not 0 < self.alpha_sum_deg <= 30:
            raise ValueError(
                f"`alpha_sum_deg` must lie in (0, 30] (Eq. 4), got {self.alpha_sum_deg}"
            )
        if self.wur.range_m <= self.altitude_m:
            raise ValueError("`altitude_m` must be below the wake-up radio's range")
        if self.scan_spacing_m >= self.wur_ground_range_m:
            raise ValueError(
                f"`scan_spacing_m` ({self.scan_spacing_m:g} m) must be below the wake-up radio's "
                f"ground range ({self.wur_ground_range_m:.1f} m at this altitude)"
            )

    @property
    def wur_ground_range_m(self) -> float:
        return float(np.sqrt(self.wur.range_m**2 - self.altitude_m**2))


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
    data_lost: bool
    first_contact_s: float | None
    session_s: float | None
    beacons_refused: int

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

    @property
    def events_per_s(self) -> float:
        return self.events / self.wall_time_s if self.wall_time_s > 0 else float("inf")

    def totals(self) -> dict[str, Any]:
        return {
            "duration_s": self.duration_s,
            "flight_distance_m": self.flight_distance_m,
            "nodes_found": self.nodes_found,
            "nodes_not_found": self.nodes_not_found,
            "data_delivered_bytes": self.data_delivered_bytes,
            "events": self.events,
            "wall_time_s": self.wall_time_s,
            "events_per_s": self.events_per_s,
        }

    def as_dict(self) -> dict[str, Any]:
        return {"nodes": [n.as_dict() for n in self.nodes], **self.totals()}


class _CountingEnvironment(simpy.Environment):
    """A SimPy environment that counts the events it processes."""

    def __init__(self) -> None:
        super().__init__()
        self.processed = 0

    def step(self) -> None:
        self.processed += 1
        super().step()


# Node-side activities per resting state: (mcu, uwb).
_RESTING = {NodeState.LISTENING: ("sleep", "sleep"), NodeState.WAITING: ("slow", "sleep")}


class _Node:
    """A sensor node: WUR, DW1000, MCU, battery and data, driven by the protocol table."""

    def __init__(self, sim: _Mission, node_id: int, position: np.ndarray, dies_at: float | None):
        self.sim = sim
        self.id = node_id
        self.position = position
        self.fsm = NodeStateMachine()
        self.meter = EnergyMeter()
        self.inbox: simpy.Store = simpy.Store(sim.env)
        self.uplink: simpy.Store = simpy.Store(sim.env)  # messages to the drone
        self.rested_since = 0.0
        self.dies_at = dies_at
        cfg = sim.config
        self.frames: list[tuple[int, int]] = []
        left, seq = cfg.data_bytes, 0
        while left > 0:
            size = min(left, MAX_PAYLOAD_BYTES)
            self.frames.append((seq, size))
            left -= size
            seq += 1
        self.collected = cfg.data_bytes
        self.completed_rounds: set[int] = set()
        self.exchanges = 0  # DS-TWR attempts
        self.completed_exchanges = 0  # POLL, RESP and FINAL all received
        self.refused = 0
        rng = sim.rng
        ppm = cfg.clock_offset_ppm
        self.ranging = RangingErrorModel(
            sigma_m=cfg.range_sigma_m,
            antenna_delay_residual_m=float(
                rng.uniform(-cfg.antenna_residual_m, cfg.antenna_residual_m)
            ),
            clock_offset_ppm=(float(rng.uniform(-ppm, ppm)), sim.drone_ppm),
        )
        self.process = sim.env.process(self.run())

    # -- energy ---------------------------------------------------------------------------
    def _rest_until_now(self) -> None:
        state = self.fsm.state
        if state in _RESTING:
            mcu, uwb = _RESTING[state]
            self.meter.spend(state, self.sim.env.now - self.rested_since, mcu=mcu, uwb=uwb)
        self.rested_since = self.sim.env.now

    def _spend(self, state: NodeState, duration: float, uwb: str) -> None:
        self.meter.spend(state, duration, mcu="run", uwb=uwb)

    def battery_left_j(self) -> float:
        return self.sim.config.battery_j - self.meter.energy_j()

    def _fire(self, event: Event) -> Action:
        self._rest_until_now()
        return self.fsm.fire(event, self.sim.env.now)

    # -- main loop ------------------------------------------------------------------------
    def run(self) -> Generator[Any, Any, None]:
        env = self.sim.env
        try:
            while True:
                get = self.inbox.get()
                if self.fsm.state == NodeState.WAITING:
                    timer = env.timeout(self.sim.config.wait_timer_s)
                    outcome = yield get | timer
                    if get not in outcome:
                        get.cancel()
                        self._fire(Event.WAIT_TIMEOUT)
                        continue
                    beacon = outcome[get]
                else:
                    beacon = yield get
                yield from self._handle(beacon)
        except simpy.Interrupt:
            self._rest_until_now()
            if self.fsm.state != NodeState.DEAD:
                self.fsm.fire(Event.BATTERY_DEAD, env.now)

    def _handle(self, beacon: Beacon) -> Generator[Any, Any, None]:
        cfg = self.sim.config
        yield self.sim.env.timeout(cfg.wur.latency_s)
        if beacon.opcode in (Opcode.RANGE, Opcode.ACQUIRE) and self._low_battery():
            self._fire(Event.LOW_BATTERY_BEACON)
            self.refused += 1
            return
        event = {
            Opcode.RANGE: Event.BEACON_RANGE,
            Opcode.ACQUIRE: Event.BEACON_ACQUIRE,
            Opcode.DONE: Event.BEACON_DONE,
            Opcode.ABORT: Event.BEACON_ABORT,
        }[beacon.opcode]
        action = self._fire(event)
        if action == Action.WAKE_UWB:
            yield from self._ranging(beacon.seq)
        elif action == Action.START_TRANSFER:
            yield from self._transfer()

    def _low_battery(self) -> bool:
        # Enough stored energy for a session: three exchanges, a minute of waiting, a transfer.
        reserve_j = 3 * 2.939e-3 + 60 * 1.2e-3 + 1e-3
        return self.battery_left_j() < 2.0 * reserve_j

    def _check_battery(self) -> None:
        if self.battery_left_j() <= 0 or (
            self.dies_at is not None and self.sim.env.now >= self.dies_at
        ):
            raise simpy.Interrupt("battery")

    # -- DS-TWR (node = initiator) --------------------------------------------------------
    def _ranging(self, seq: int) -> Generator[Any, Any, None]:
        env, cfg, sim = self.sim.env, self.sim.config, self.sim
        yield env.timeout(UWB_WAKE_S)
        self._spend(NodeState.WAKE, UWB_WAKE_S, "wake")
        self._fire(Event.UWB_READY)
        tof = sim.drone.slant_to(self.position) / SPEED_OF_LIGHT_M_S
        tl = ds_twr_timeline(tof_s=tof)
        for _ in range(cfg.ranging_attempts):
            self.exchanges += 1
            poll_lost = sim.uwb_lost()
            resp_lost = sim.uwb_lost()
            final_lost = sim.uwb_lost()
            if not poll_lost:
                self.uplink.put(("poll", seq))
            if poll_lost or resp_lost:
                # POLL sent, the receive window times out; back off and retry.
                window = tl.rx_s + 0.2e-3
                backoff = float(sim.rng.uniform(0.0, 2e-3))
                self._spend(NodeState.RANGING, tl.poll_s, "tx")
                self._spend(NodeState.RANGING, tl.rx_on_early_s, "idle")
                self._spend(NodeState.RANGING, window, "rx")
                self._spend(NodeState.RANGING, backoff, "idle")
                yield env.timeout(tl.poll_s + tl.rx_on_early_s + window + backoff)
                self._check_battery()
                continue
            self._spend(NodeState.RANGING, tl.tx_s, "tx")
            self._spend(NodeState.RANGING, tl.rx_s, "rx")
            self._spend(NodeState.RANGING, tl.idle_s, "idle")
            yield env.timeout(tl.total_s)
            self._check_battery()
            if not final_lost:
                self.completed_exchanges += 1
                z = measure_range_m(
                    sim.drone.slant_to(self.position), self.ranging, sim.rng, nlos=sim.nlos()
                )
                self.uplink.put(("range", seq, z))
            # The node cannot tell a lost FINAL: the drone re-beacons with the same sequence
            # number, and the rounds are counted by sequence number, once each.
            self.completed_rounds.add(seq)
            self._fire(Event.RANGING_OK)
            return
        self.uplink.put(("fail", seq))
        self._fire(Event.RANGING_FAILED)

    # -- data transfer --------------------------------------------------------------------
    def _transfer(self) -> Generator[Any, Any, None]:
        env, cfg, sim = self.sim.env, self.sim.config, self.sim
        state = NodeState.ACQUISITION
        yield env.timeout(UWB_WAKE_S)
        self._spend(state, UWB_WAKE_S, "wake")
        # DATA_REQ from the drone.
        self._spend(state, CONTROL_FRAME_S, "rx")
        yield env.timeout(CONTROL_FRAME_S)
        if sim.uwb_lost():
            self.uplink.put(("transfer", False))
            self._fire(Event.TRANSFER_FAILED)
            return
        while self.frames:
            seq, size = self.frames[0]
            for _ in range(cfg.max_retransmissions):
                duration = data_frame_duration_s(size)
                self._spend(state, duration, "tx")
                self._spend(state, TURNAROUND_S, "idle")
                self._spend(state, CONTROL_FRAME_S, "rx")
                self._spend(state, TURNAROUND_S, "idle")
                yield env.timeout(duration + CONTROL_FRAME_S + 2 * TURNAROUND_S)
                self._check_battery()
                if sim.uwb_lost():
                    continue  # data frame lost: no ACK
                sim.store(self.id, seq, size)  # the drone stores before acknowledging
                if sim.uwb_lost():
                    continue  # ACK lost: the frame stays held and is sent again
                self.frames.pop(0)  # acknowledged: only now may the node drop it
                break
            else:
                self.uplink.put(("transfer", False))
                self._fire(Event.TRANSFER_FAILED)
                return
        self.uplink.put(("transfer", True))
        self._fire(Event.TRANSFER_DONE)

    @property
    def held_bytes(self) -> int:
        return sum(size for _, size in self.frames)


class _Mission:
    """The drone (localisation unit) and the nodes of one mission."""

    def __init__(self, config: MissionConfig, rng: np.random.Generator):
        self.config = config
        self.rng = rng
        self.env = _CountingEnvironment()
        self.drone_ppm = float(rng.uniform(-config.clock_offset_ppm, config.clock_offset_ppm))
        self.sensors = DroneSensors(config.gps_rmse_m, config.baro_sigma_m)
        faults = config.faults
        if faults.bursty and faults.uwb_frame_loss > 0:
            # A Gilbert-Elliott channel with the requested mean loss and mean burst of ~3 frames.
            p_bg, loss_bad = 1.0 / 3.0, 0.9
            p_gb = faults.uwb_frame_loss * p_bg / max(loss_bad - faults.uwb_frame_loss, 1e-9)
            self.uwb_channel: Any = GilbertElliottLoss(min(p_gb, 1.0), p_bg, 0.0, loss_bad)
        else:
            self.uwb_channel = BernoulliLoss(faults.uwb_frame_loss)
        self.wur_channel = BernoulliLoss(faults.wur_beacon_loss)
        self.scan_path = self._lawnmower()
        self.drone = Drone(self.scan_path[0], config.altitude_m, config.speed_m_s)
        self.stored: dict[int, dict[int, int]] = {}
        self.nodes = self._deploy()
        self.records: dict[int, dict[str, Any]] = {n.id: {} for n in self.nodes}
        self.seq = 0

    # -- set-up ---------------------------------------------------------------------------
    def _lawnmower(self) -> np.ndarray:
        qx, qy = self.config.area_m
        s = self.config.scan_spacing_m
        xs = np.arange(s / 2.0, qx, s) if qx > s else np.array([qx / 2.0])
        pts = []
        for k, x in enumerate(xs):
            ys = (0.0, qy) if k % 2 == 0 else (qy, 0.0)
            pts += [(x, ys[0]), (x, ys[1])]
        return np.array(pts)

    def _deploy(self) -> list[_Node]:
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
        scan_time = _polyline_length(self.scan_path) / cfg.speed_m_s
        nodes = []
        for k, p in enumerate(positions):
            dies = None
            if self.rng.random() < cfg.faults.battery_death_probability:
                dies = float(self.rng.uniform(0.0, scan_time))
            nodes.append(_Node(self, k, p, dies))
            if dies is not None:
                self.env.process(self._kill_at(nodes[-1], dies))
        return nodes

    def _kill_at(self, node: _Node, at: float) -> Generator[Any, Any, None]:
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

    # -- drone actions --------------------------------------------------------------------
    def beacon(self, node: _Node, opcode: Opcode, seq: int) -> Generator[Any, Any, None]:
        """Send one wake-up beacon (its air time), delivered if in range and not lost."""
        yield self.env.timeout(self.config.wur.beacon_duration_s)
        in_range = self.config.wur.reaches(self.drone.slant_to(node.position))
        if in_range and not self.wur_channel.lost(self.rng) and node.process.is_alive:
            node.inbox.put(Beacon(node.id, opcode, seq))

    def _await(
        self, node: _Node, kinds: tuple[str, ...], timeout: float, seq: int | None = None
    ) -> Generator[Any, Any, tuple[Any, ...] | None]:
        """Wait for a message of ``kinds`` (for ``seq``) from the node, or time out."""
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
        self, node: _Node, *, attempts: int | None = None
    ) -> Generator[Any, Any, float | None]:
        """Beacon RANGE and wait for the exchange; re-beacon with the same sequence number."""
        cfg = self.config
        self.seq += 1
        seq = self.seq
        for _ in range(attempts or cfg.beacon_attempts):
            yield from self.beacon(node, Opcode.RANGE, seq)
            heard = yield from self._await(node, ("poll",), cfg.poll_window_s + UWB_WAKE_S, seq)
            if heard is None:
                continue
            reply = yield from self._await(node, ("range", "fail"), cfg.range_timeout_s, seq)
            if reply is not None and reply[0] == "range":
                return float(reply[2])
        return None

    def fly_to(self, target: np.ndarray) -> Generator[Any, Any, None]:
        yield self.env.timeout(self.drone.flight_time_s(target))
        self.drone.move_to(target)

    def measured_waypoint(self, slant: float) -> tuple[np.ndarray, float]:
        """The drone's believed position (GPS) and the ground range (barometer altitude)."""
        position = self.sensors.gps(self.drone.position_m, self.rng)
        altitude = self.sensors.barometer(self.drone.altitude_m, self.rng)
        ground, _ = ground_range_from_slant(slant, max(altitude, 0.0), short_slant="clip")
        return position, float(ground)

    # -- the mission ----------------------------------------------------------------------
    def run(self) -> Generator[Any, Any, None]:
        cfg = self.config
        pending = [n for n in self.nodes]
        slot_s = cfg.wur.beacon_duration_s + cfg.poll_window_s + UWB_WAKE_S
        legs = list(zip(self.scan_path[:-1], self.scan_path[1:], strict=True))
        for leg, (start, end) in enumerate(legs):
            last_leg = leg == len(legs) - 1
            direction = (end - start) / max(np.linalg.norm(end - start), 1e-12)
            deferred: list[_Node] = []  # too far from this line: retried on the next ones
            while pending:
                left = float(np.dot(end - self.drone.position_m, direction))
                if left <= 1e-9:
                    break
                node = pending.pop(0)
                contact = yield from self.request_range(node, attempts=1)
                if contact is None:
                    pending.append(node)
                    step = min(cfg.speed_m_s * slot_s, left)
                    self.drone.move_to(self.drone.position_m + step * direction)
                    continue
                resume = self.drone.position_m.copy()
                served = yield from self.serve(node, contact, direction, end, last_leg)
                if not served:
                    deferred.append(node)
                yield from self.fly_to(resume)
            pending += deferred
            if not pending:
                break
            yield from self.fly_to(end)

    def serve(
        self, node: _Node, slant: float, direction: np.ndarray, leg_end: np.ndarray, last_leg: bool
    ) -> Generator[Any, Any, bool]:
        """Approach, triangle, localise, download, DONE (FWF Sec. 3.3 and 4.2).

        Returns False when the node stays too far from this scan line for a safe triangle and a
        later line may pass closer (the node is released with ABORT and served later).
        """
        cfg = self.config
        rec = self.records[node.id]
        rec.setdefault("first_contact_s", self.env.now)
        start_time = self.env.now
        r_max_start = cfg.wur_ground_range_m / 2.0
        position, ground = self.measured_waypoint(slant)
        true_a = self.drone.position_m.copy()
        previous = ground
        # Approach along the scan line until the node is close enough for a safe triangle.
        while ground > r_max_start:
            left = float(np.dot(leg_end - self.drone.position_m, direction))
            if left <= 0:
                break
            # Flying s along the line shortens the range by at most s: this step never
            # overshoots the target range, and few exchanges are spent on the approach.
            step = min(max(cfg.approach_step_m, ground - r_max_start), left)
            yield from self.fly_to(self.drone.position_m + step * direction)
            z = yield from self.request_range(node)
            if z is None:
                continue
            position, ground = self.measured_waypoint(z)
            true_a = self.drone.position_m.copy()
            if ground > previous + 3 * cfg.range_sigma_m:
                break  # moving away: the closest approach has passed
            previous = ground
        if ground > r_max_start and not last_leg:
            yield from self.beacon(node, Opcode.ABORT, self.seq)
            return False
        alpha = np.radians(cfg.alpha_sum_deg)
        edge = float(triangle_edge_m(max(ground, 0.5), alpha))
        edge = min(edge, max(cfg.wur_ground_range_m - ground - 1.0, 1.0))
        guaranteed = np.degrees(np.arctan2(np.sqrt(3.0) * edge, 2.0 * max(ground, 0.5) + edge))
        heading = float(np.arctan2(direction[1], direction[0]))
        believed, ranges, true_points = [position], [ground], [true_a]
        for angle in (heading, heading + np.pi / 3.0):
            target = true_a + edge * np.array([np.cos(angle), np.sin(angle)])
            yield from self.fly_to(target)
            z = yield from self.request_range(node)
            if z is None:
                continue
            p, g = self.measured_waypoint(z)
            believed.append(p)
            ranges.append(g)
            true_points.append(self.drone.position_m.copy())
        rec["guaranteed_alpha_sum_deg"] = float(guaranteed)
        if len(ranges) < 3:
            # Fewer than three ranges: one more way-point at the triangle's centre.
            yield from self.fly_to(
                true_a
                + edge
                / np.sqrt(3.0)
                * np.array([np.cos(heading + np.pi / 6), np.sin(heading + np.pi / 6)])
            )
            z = yield from self.request_range(node)
            if z is not None:
                p, g = self.measured_waypoint(z)
                believed.append(p)
                ranges.append(g)
                true_points.append(self.drone.position_m.copy())
        if len(ranges) < 3:
            rec["status"] = "not found: ranging failed"
            yield from self.beacon(node, Opcode.ABORT, self.seq)
            return True
        result = localize(np.array(believed), np.array(ranges), method=cfg.method)
        estimate = np.asarray(result.position_m, dtype=float)
        a1, a2 = alpha_angles(np.array(true_points[:3]), node.position)
        rec.update(
            estimate=estimate,
            alpha_sum_deg=float(np.degrees(a1 + a2)),
            waypoints=[(float(x), float(y)) for x, y in true_points],
        )
        # Fly above the node and download its data.
        yield from self.fly_to(estimate)
        delivered = False
        for _ in range(cfg.acquire_attempts):
            yield from self.beacon(node, Opcode.ACQUIRE, self.seq)
            reply = yield from self._await(node, ("transfer",), 2.0 + 0.01 * cfg.data_bytes / 100)
            if reply is not None and reply[1]:
                delivered = True
                break
        for _ in range(cfg.beacon_attempts):
            yield from self.beacon(node, Opcode.DONE, self.seq)
            yield self.env.timeout(cfg.wur.latency_s)
        rec["status"] = "delivered" if delivered else "localised, data not delivered"
        rec["session_s"] = self.env.now - start_time
        return True

    # -- report ---------------------------------------------------------------------------
    def report(self, wall_s: float) -> MissionReport:
        reports = []
        for node in self.nodes:
            node._rest_until_now()
            rec = self.records[node.id]
            estimate = rec.get("estimate")
            delivered = sum(self.stored.get(node.id, {}).values())
            held = node.held_bytes
            # Stored but unacknowledged frames are still held too: count each byte once.
            unacked_stored = sum(
                size for seq, size in node.frames if seq in self.stored.get(node.id, {})
            )
            accounted = delivered + held - unacked_stored
            status = rec.get("status", "not found: no response")
            if node.fsm.state == NodeState.DEAD:
                status += " (battery died)"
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
                    alpha_sum_deg=rec.get("alpha_sum_deg"),
                    guaranteed_alpha_sum_deg=rec.get("guaranteed_alpha_sum_deg"),
                    n_ranging_exchanges=node.exchanges,
                    n_completed_exchanges=node.completed_exchanges,
                    n_ranging_rounds=len(node.completed_rounds),
                    waypoints_m=rec.get("waypoints"),
                    energy_mj=1e3 * node.meter.energy_j(),
                    energy_by_state_mj=node.meter.by_state_mj(),
                    energy_by_module_mj=node.meter.by_module_mj(),
                    data_collected_bytes=node.collected,
                    data_delivered_bytes=delivered,
                    data_held_bytes=held,
                    data_lost=accounted != node.collected,
                    first_contact_s=rec.get("first_contact_s"),
                    session_s=rec.get("session_s"),
                    beacons_refused=node.refused,
                )
            )
        found = sum(r.found for r in reports)
        return MissionReport(
            nodes=reports,
            duration_s=float(self.env.now),
            flight_distance_m=self.drone.flown_m,
            nodes_found=found,
            nodes_not_found=len(reports) - found,
            data_delivered_bytes=sum(r.data_delivered_bytes for r in reports),
            events=self.env.processed,
            wall_time_s=wall_s,
            path_m=np.array(self.drone.path_m),
            transitions={n.id: list(n.fsm.history) for n in self.nodes},
            config=self.config,
        )


def _polyline_length(points: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum())


def run_mission(config: MissionConfig | None = None, rng: RngLike = None) -> MissionReport:
    """Simulate one closed-loop mission; every random draw comes from ``rng``."""
    cfg = config or MissionConfig()
    start = wallclock.perf_counter()
    mission = _Mission(cfg, as_generator(rng))
    done = mission.env.process(mission.run())
    try:
        mission.env.run(until=done)
    except ProtocolError:  # pragma: no cover - a bug, surfaced loudly
        raise
    return mission.report(wallclock.perf_counter() - start)
