"""One node's localisation-acquisition session, simulated, for the energy figures of FWF Sec. 5.1.

The node listens for ``listen_s`` (with its wake-up radio, or with a duty-cycled UWB receiver as
in Table 3's "no WUR" rows), then the drone wakes it and ranges at ``n_waypoints`` way-points,
flies to it, downloads ``packet_bytes`` and sends DONE. As in Fig. 10 the drone's trajectory has
a fixed length whatever the number of way-points (54.4 m at 3 m/s: the 18.1 s of waiting that
Fig. 10's 21.75 mJ implies at 1.2 mW), split evenly between the legs.

All timing and energy come from the same simulation as :func:`uwbloc.simulation.mission.run_mission`
(SimPy processes, DW1000 timeline, per-activity accounting), with the node's hardware profile
(``hardware``) and protocol variant (``node_sleep``). The download runs to its end, however large
the packet; if the node's battery runs flat first the result says so (``battery_depleted``) with
the ranges that were still received. The beacon duty-cycle limit is a mission matter and is off
here (Fig. 10's timeline has none).

Limits: ``n_waypoints`` <= :data:`MAX_SESSION_WAYPOINTS`, ``packet_bytes`` <=
:data:`uwbloc.simulation.config.MAX_DATA_BYTES`, ``listen_s`` <= :data:`MAX_LISTEN_S`.
"""

from __future__ import annotations

from collections.abc import Generator
from dataclasses import dataclass
from typing import Any

import numpy as np
import simpy

from uwbloc._validation import RngLike, as_generator, check_int, check_positive_scalar
from uwbloc.hardware.node_energy import (
    FIG10_WAITING_S,
    EnergyMeter,
    Module,
    NodeState,
    acquisition_timeline,
)
from uwbloc.hardware.profiles import HardwareProfile
from uwbloc.hardware.wakeup_radio import Opcode
from uwbloc.simulation._drone_process import DroneProcess
from uwbloc.simulation.config import MAX_DATA_BYTES, FaultConfig, MissionConfig

__all__ = [
    "FIG10_TRAJECTORY_M",
    "MAX_LISTEN_S",
    "MAX_SESSION_WAYPOINTS",
    "SessionEnergy",
    "simulate_session",
]

#: Most way-points one simulated session accepts (each is a simulated DS-TWR exchange).
MAX_SESSION_WAYPOINTS = 20_000
#: Longest listening time before the session (one year).
MAX_LISTEN_S = 365 * 86_400.0

#: Fig. 10's fixed trajectory: 18.125 s of waiting at 3 m/s.
FIG10_TRAJECTORY_M = FIG10_WAITING_S * 3.0
#: Duty-cycled UWB listening polls once per period (FWF: latency below 1 s).
DUTY_PERIOD_S = 1.0


@dataclass(frozen=True)
class SessionEnergy:
    """Energy of a simulated session.

    Attributes
    ----------
    meter : EnergyMeter
        Time per state, module and activity.
    n_waypoints, packet_bytes : int
    listen_s : float
    duty_cycle : float or None
    ranges_received : int
        Ranges the drone obtained (``n_waypoints`` on a loss-free link).
    battery_depleted : bool
        The node's battery ran too low during the session: it died, or it kept its last reserve
        and refused the drone's beacons (``beacons_refused``); its data stays held.
    beacons_refused : int
    data_delivered_bytes : int
    hardware : str
    node_sleep : bool
    """

    meter: EnergyMeter
    n_waypoints: int
    packet_bytes: int
    listen_s: float
    duty_cycle: float | None
    ranges_received: int
    battery_depleted: bool = False
    beacons_refused: int = 0
    data_delivered_bytes: int = 0
    hardware: str = "fwf"
    node_sleep: bool = False

    @property
    def node_energy_mj(self) -> float:
        """All node electronics, every state (listening included)."""
        return 1e3 * self.meter.energy_j()

    @property
    def session_energy_mj(self) -> float:
        """Ranging + waiting + acquisition (Fig. 10's quantity: listening and wake excluded)."""
        states = (NodeState.WAKE, NodeState.RANGING, NodeState.WAITING, NodeState.ACQUISITION)
        return 1e3 * sum(self.meter.energy_j(state=s) for s in states)

    @property
    def uwb_and_wur_mj(self) -> float:
        """Table 3's quantity: the WUR, and the UWB while not in deep sleep."""
        active = {"wake", "idle", "rx", "rx_payload", "tx", "tx_payload"}
        return 1e3 * (
            self.meter.energy_j(module=Module.WUR)
            + self.meter.energy_j(module=Module.UWB, activities=active)
        )

    def as_dict(self) -> dict[str, Any]:
        return {
            "node_energy_mj": self.node_energy_mj,
            "session_energy_mj": self.session_energy_mj,
            "uwb_and_wur_mj": self.uwb_and_wur_mj,
            "by_state_mj": self.meter.by_state_mj(),
            "by_module_mj": self.meter.by_module_mj(),
            "by_state_and_module_mj": self.meter.by_state_and_module_mj(),
            "n_waypoints": self.n_waypoints,
            "packet_bytes": self.packet_bytes,
            "listen_s": self.listen_s,
            "duty_cycle": self.duty_cycle,
            "ranges_received": self.ranges_received,
            "battery_depleted": self.battery_depleted,
            "beacons_refused": self.beacons_refused,
            "data_delivered_bytes": self.data_delivered_bytes,
            "hardware": self.hardware,
            "node_sleep": self.node_sleep,
        }


def simulate_session(
    n_waypoints: int,
    packet_bytes: int,
    *,
    listen_s: float = 0.0,
    duty_cycle: float | None = None,
    trajectory_m: float = FIG10_TRAJECTORY_M,
    speed_m_s: float = 3.0,
    faults: FaultConfig | None = None,
    hardware: str | HardwareProfile = "fwf",
    node_sleep: bool = False,
    battery_j: float = 50.0,
    rng: RngLike = 0,
) -> SessionEnergy:
    """Simulate one session and return its energy accounting (module docstring)."""
    n = check_int(n_waypoints, "n_waypoints", minimum=1)
    if n > MAX_SESSION_WAYPOINTS:
        raise ValueError(f"`n_waypoints` must be <= {MAX_SESSION_WAYPOINTS}, got {n}")
    size = check_int(packet_bytes, "packet_bytes", minimum=0)
    if size > MAX_DATA_BYTES:
        raise ValueError(f"`packet_bytes` must be <= {MAX_DATA_BYTES} ({MAX_DATA_BYTES >> 20} MiB)")
    listen = check_positive_scalar(listen_s, "listen_s", allow_zero=True)
    if listen > MAX_LISTEN_S:
        raise ValueError(f"`listen_s` must be <= {MAX_LISTEN_S:g} s (one year), got {listen:g}")
    if duty_cycle is not None:
        check_positive_scalar(duty_cycle, "duty_cycle")
        if duty_cycle > 1:
            raise ValueError(f"`duty_cycle` must lie in (0, 1], got {duty_cycle}")
    length = check_positive_scalar(trajectory_m, "trajectory_m", allow_zero=True)
    config = MissionConfig(
        n_nodes=0,
        node_positions_m=((0.0, 0.0),),
        data_bytes=size,
        speed_m_s=speed_m_s,
        faults=faults or FaultConfig(),
        hardware=hardware,
        node_sleep=node_sleep,
        battery_j=battery_j,
        duty_cycle_limit=1.0,
    )
    env = simpy.Environment()
    mission = DroneProcess(config, as_generator(rng), env)
    mission.endurance_binds = False  # the session may listen for a year before the drone comes
    node = mission.nodes[0]
    # The drone hovers 10 m from the node, inside every radio's range.
    mission.drone.move_to(node.position + np.array([10.0, 0.0]))
    received = []
    # Long enough for the whole transfer with every retransmission, plus margin.
    transfer_s = acquisition_timeline(size).total_s * (config.max_retransmissions + 1) + 5.0

    def script() -> Generator[Any, Any, None]:
        if duty_cycle is None:
            yield env.timeout(listen)
        else:
            # No WUR: the UWB receiver polls for the drone for duty_cycle of every period
            # (DUTY_PERIOD_S). Nothing else happens while the node listens, so the polls are
            # booked at once: the same energy as one event per period, without a year's
            # worth of events at MAX_LISTEN_S.
            node.meter.spend(
                NodeState.LISTENING, duty_cycle * listen, mcu="sleep", uwb="rx", wur="off"
            )
            node.meter.spend(
                NodeState.LISTENING, (1 - duty_cycle) * listen, mcu="sleep", uwb="sleep", wur="off"
            )
            yield env.timeout(listen)
            node.rested_since = env.now
        leg_s = length / n / speed_m_s
        for _ in range(n):
            if not node.process.is_alive or node.refused:
                return  # the battery ran too low: the node no longer answers
            z = yield from mission.request_range(node, "triangle")
            if z is not None:
                received.append(z)
            yield env.timeout(leg_s)  # flying to the next way-point (or to the node)
        if not node.process.is_alive or node.refused:
            return
        yield from mission.beacon(node, Opcode.ACQUIRE, mission.seq)
        yield from mission.await_message(node, ("transfer",), transfer_s)
        yield from mission.beacon(node, Opcode.DONE, mission.seq)
        yield env.timeout(config.wur.latency_s)

    if duty_cycle is not None:
        # The listening hour is accounted by the script: start the node's clock after it.
        node.rested_since = float("inf")
    done = env.process(script())
    env.run(until=done)
    node._rest_until_now()
    return SessionEnergy(
        node.meter,
        n,
        size,
        listen,
        duty_cycle,
        len(received),
        battery_depleted=node.fsm.state == NodeState.DEAD or node.refused > 0,
        beacons_refused=node.refused,
        data_delivered_bytes=sum(mission.stored.get(node.id, {}).values()),
        hardware=config.profile.name,
        node_sleep=node_sleep,
    )
