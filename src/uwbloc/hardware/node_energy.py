"""Sensor-node power per module and state, and energy accounting (FWF Table 2-3, Figs. 9-11).

Modules: MCU (STM32L433), UWB (DWM1000), WUR. Each spends its time in an *activity*; the node's
protocol state (LISTENING, WAKE, RANGING, WAITING, ACQUISITION) labels the interval. The
simulation reports how long each module spent in each activity in each state
(:class:`EnergyMeter`); energy is that time multiplied by the power below - the accounting comes
out of the simulated timeline.

Power (W), from Table 2 and a calibration fitted to Table 3 and Fig. 10
(``docs/paper-readings.md``):

* Listening (Table 2): MCU 0.2 uW, UWB 1.4 uW, WUR 2.3 uW = 3.9 uW.
* Waiting: 1.2 mW in all (Table 2; the text's "1.2 uW" is the typo: at 1.2 uW Fig. 10's waiting
  energy would be five hours of flight), MCU at 100 kHz taking what UWB and WUR do not.
* UWB: receive 240 mW (Table 3: its 1.5 % and 0.5 % rows differ by exactly 8640 mJ, i.e. 1 % of
  an hour at 240 mW), idle and wake-up 32 mW (assumed), transmit chosen so that one DS-TWR
  exchange (wake-up + the DW1000 timeline of :mod:`uwbloc.hardware.dw1000`) costs the UWB
  2.87 mJ - Table 3's 14.4 mJ step per 5 way-points; it comes out at 382 mW (the paper:
  "400 mW peak").
* MCU running: chosen so that an exchange costs all electronics 2.939 mJ (Fig. 10's slope): 7.2 mW.
"""

from __future__ import annotations

import enum
from collections import defaultdict
from dataclasses import dataclass, field

from uwbloc.hardware.dw1000 import (
    data_frame_duration_s,
    ds_twr_timeline,
    frame_duration_s,
    shr_duration_s,
)

__all__ = [
    "POWER_W",
    "EnergyMeter",
    "Module",
    "NodeState",
    "acquisition_timeline",
    "fig10_energy_mj",
    "table3_energy_mj",
]


class NodeState(enum.Enum):
    """Protocol states of the node (FWF Fig. 4, with the WAKE step of the DW1000)."""

    LISTENING = "listening"
    WAKE = "wake"
    RANGING = "ranging"
    WAITING = "waiting"
    ACQUISITION = "acquisition"
    DEAD = "dead"


class Module(enum.Enum):
    MCU = "mcu"
    UWB = "uwb"
    WUR = "wur"


#: Calibration targets (mJ): UWB energy of one exchange, all electronics per exchange.
UWB_EXCHANGE_MJ = 2.87
NODE_EXCHANGE_MJ = 2.939
#: DW1000 out of deep sleep before every exchange or transfer (wake pulse + oscillator start).
UWB_WAKE_S = 0.5e-3
#: Waiting time of Fig. 10's fixed trajectory: 21.75 mJ at 1.2 mW (54.4 m at 3 m/s).
FIG10_WAITING_S = 21.75e-3 / 1.2e-3

_WUR_W = 2.3e-6
_UWB_SLEEP_W = 1.4e-6
_UWB_RX_W = 0.240
_UWB_IDLE_W = 0.032
_TIMELINE = ds_twr_timeline()


def _calibrated_tx_w() -> float:
    uwb_j = UWB_EXCHANGE_MJ * 1e-3
    rest = _TIMELINE.rx_s * _UWB_RX_W + (_TIMELINE.idle_s + UWB_WAKE_S) * _UWB_IDLE_W
    return (uwb_j - rest) / _TIMELINE.tx_s


def _calibrated_mcu_run_w() -> float:
    duration = _TIMELINE.total_s + UWB_WAKE_S
    return ((NODE_EXCHANGE_MJ - UWB_EXCHANGE_MJ) * 1e-3) / duration - _WUR_W


#: Power (W) per module and activity.
POWER_W: dict[Module, dict[str, float]] = {
    Module.MCU: {
        "sleep": 0.2e-6,
        "slow": 1.2e-3 - _UWB_SLEEP_W - _WUR_W,  # 100 kHz in WAITING: Table 2's 1.2 mW in all
        "run": _calibrated_mcu_run_w(),
    },
    Module.UWB: {
        "sleep": _UWB_SLEEP_W,
        "wake": _UWB_IDLE_W,
        "idle": _UWB_IDLE_W,
        "rx": _UWB_RX_W,
        "rx_payload": _UWB_RX_W,  # the paper's totals do not split preamble and payload
        "tx": _calibrated_tx_w(),
        "tx_payload": _calibrated_tx_w(),
    },
    Module.WUR: {"on": _WUR_W, "off": 0.0},
}


@dataclass(frozen=True)
class AcquisitionTimeline:
    """Node timing of one data transfer of ``payload_bytes`` (FWF Sec. 4.2, 6.8 Mbps).

    ``tx_payload_s``/``rx_payload_s``: the parts of ``tx_s``/``rx_s`` after the frames'
    synchronisation headers.
    """

    rx_s: float
    tx_s: float
    idle_s: float
    frames: int
    tx_payload_s: float = 0.0
    rx_payload_s: float = 0.0

    @property
    def total_s(self) -> float:
        return UWB_WAKE_S + self.rx_s + self.tx_s + self.idle_s


#: Turn-around between receiving and transmitting (and back), per frame hand-over.
TURNAROUND_S = 100e-6
#: Control frames (DATA_REQ, ACK): 12-byte frames at 6.8 Mbps.
CONTROL_FRAME_S = frame_duration_s(12, "6.8M", 128)


def acquisition_timeline(payload_bytes: int, max_payload_bytes: int = 1011) -> AcquisitionTimeline:
    """Wake, receive DATA_REQ, send the frames, receive one cumulative ACK per frame."""
    frames = max(1, -(-payload_bytes // max_payload_bytes))
    tx = 0.0
    left = payload_bytes
    for _ in range(frames):
        chunk = min(left, max_payload_bytes)
        tx += data_frame_duration_s(chunk)
        left -= chunk
    rx = CONTROL_FRAME_S * (1 + frames)
    idle = TURNAROUND_S * 2 * frames
    shr = shr_duration_s("6.8M", 128)
    return AcquisitionTimeline(
        rx, tx, idle, frames, tx_payload_s=tx - frames * shr, rx_payload_s=rx - (1 + frames) * shr
    )


@dataclass
class EnergyMeter:
    """Time per (state, module, activity), accumulated by the simulation.

    ``power_w`` is the power table (W per module and activity) energy is computed with: the
    paper's calibration :data:`POWER_W` by default, or a hardware profile's
    (:mod:`uwbloc.hardware.profiles`).
    """

    seconds: dict[tuple[NodeState, Module, str], float] = field(
        default_factory=lambda: defaultdict(float)
    )
    power_w: dict[Module, dict[str, float]] = field(default_factory=lambda: POWER_W)

    def spend(
        self, state: NodeState, duration_s: float, *, mcu: str, uwb: str, wur: str = "on"
    ) -> None:
        """Account ``duration_s`` in ``state`` with each module in the given activity."""
        if duration_s < 0:
            raise ValueError(f"`duration_s` must be >= 0, got {duration_s}")
        if duration_s == 0:
            return
        for module, activity in ((Module.MCU, mcu), (Module.UWB, uwb), (Module.WUR, wur)):
            if activity not in self.power_w[module]:
                raise ValueError(f"unknown {module.value} activity {activity!r}")
            self.seconds[(state, module, activity)] += duration_s

    def energy_j(
        self,
        *,
        state: NodeState | None = None,
        module: Module | None = None,
        activities: set[str] | None = None,
    ) -> float:
        """Energy in joules, optionally restricted to a state, a module, some activities."""
        total = 0.0
        for (s, m, a), t in self.seconds.items():
            if (
                (state is None or s == state)
                and (module is None or m == module)
                and (activities is None or a in activities)
            ):
                total += t * self.power_w[m][a]
        return total

    def time_s(self, state: NodeState) -> float:
        """Time spent in ``state`` (counted once, on the MCU)."""
        return sum(t for (s, m, _), t in self.seconds.items() if s == state and m == Module.MCU)

    def by_state_mj(self) -> dict[str, float]:
        return {s.value: 1e3 * self.energy_j(state=s) for s in NodeState if self.time_s(s) > 0}

    def by_module_mj(self) -> dict[str, float]:
        return {m.value: 1e3 * self.energy_j(module=m) for m in Module}

    def by_state_and_module_mj(self) -> dict[str, dict[str, float]]:
        return {
            s.value: {m.value: 1e3 * self.energy_j(state=s, module=m) for m in Module}
            for s in NodeState
            if self.time_s(s) > 0
        }

    def merge(self, other: EnergyMeter) -> None:
        for key, t in other.seconds.items():
            self.seconds[key] += t


def table3_energy_mj(
    n_waypoints: int, *, duty_cycle: float | None = None, listen_s: float = 3600.0
) -> float:
    """Table 3's closed form (UWB + WUR only): listening hour + N exchanges of 2.87 mJ.

    ``duty_cycle`` None: WUR listening (2.3 uW); else the UWB polls at 240 mW for that fraction.
    """
    listen = listen_s * (_WUR_W if duty_cycle is None else duty_cycle * _UWB_RX_W)
    return 1e3 * listen + n_waypoints * UWB_EXCHANGE_MJ


def fig10_energy_mj(n_waypoints: int, packet_bytes: int) -> float:
    """Fig. 10's closed form (all electronics): N x 2.939 mJ + waiting 21.75 mJ + acquisition."""
    acq = acquisition_timeline(packet_bytes)
    p = POWER_W
    acquisition_j = (
        UWB_WAKE_S * (p[Module.UWB]["wake"] + p[Module.MCU]["run"])
        + acq.rx_s * (p[Module.UWB]["rx"] + p[Module.MCU]["run"])
        + acq.tx_s * (p[Module.UWB]["tx"] + p[Module.MCU]["run"])
        + acq.idle_s * (p[Module.UWB]["idle"] + p[Module.MCU]["run"])
        + acq.total_s * _WUR_W
    )
    return n_waypoints * NODE_EXCHANGE_MJ + 21.75 + 1e3 * acquisition_j
