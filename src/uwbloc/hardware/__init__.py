"""Hardware (layer 3): the simulated DW1000 (UWB), CC1200 -> WUR wake-up link, radio channels,
the drone's sensors and limits, the beacon duty-cycle limit, the node's protocol state machine
and energy model, and the hardware profiles ("fwf", "datasheet").

Imports :mod:`uwbloc.planning` and below.
"""

from uwbloc.hardware.drone import BEBOP2_ENDURANCE_S, Drone, DroneSensors
from uwbloc.hardware.duty_cycle import (
    ETSI_G3_DUTY_CYCLE,
    DutyCycleLimiter,
    busiest_window_duty_cycle,
)
from uwbloc.hardware.dw1000 import (
    SPEED_OF_LIGHT_M_S,
    TIMESTAMP_TICK_M,
    DsTwrTimeline,
    RangingErrorModel,
    data_frame_duration_s,
    ds_twr_timeline,
    ds_twr_tof_s,
    frame_duration_s,
    measure_range_m,
    shr_duration_s,
    ss_twr_tof_s,
)
from uwbloc.hardware.node_energy import (
    POWER_W,
    EnergyMeter,
    Module,
    NodeState,
    fig10_energy_mj,
    table3_energy_mj,
)
from uwbloc.hardware.node_protocol import (
    TRANSITIONS,
    TRANSITIONS_NODE_SLEEP,
    Action,
    Event,
    NodeStateMachine,
    ProtocolError,
    Transition,
)
from uwbloc.hardware.profiles import HARDWARE_PROFILES, HardwareProfile, hardware_profile
from uwbloc.hardware.radio_channel import (
    BernoulliLoss,
    GilbertElliottLoss,
    LossModel,
    bursty_loss,
)
from uwbloc.hardware.wakeup_radio import (
    ANTENNA_PATTERNS,
    Beacon,
    Opcode,
    WakeUpLink,
    free_space_path_loss_db,
)

__all__ = [
    "ANTENNA_PATTERNS",
    "BEBOP2_ENDURANCE_S",
    "ETSI_G3_DUTY_CYCLE",
    "HARDWARE_PROFILES",
    "POWER_W",
    "SPEED_OF_LIGHT_M_S",
    "TIMESTAMP_TICK_M",
    "TRANSITIONS",
    "TRANSITIONS_NODE_SLEEP",
    "Action",
    "Beacon",
    "BernoulliLoss",
    "Drone",
    "DroneSensors",
    "DsTwrTimeline",
    "DutyCycleLimiter",
    "EnergyMeter",
    "Event",
    "GilbertElliottLoss",
    "HardwareProfile",
    "LossModel",
    "Module",
    "NodeState",
    "NodeStateMachine",
    "Opcode",
    "ProtocolError",
    "RangingErrorModel",
    "Transition",
    "WakeUpLink",
    "bursty_loss",
    "busiest_window_duty_cycle",
    "data_frame_duration_s",
    "ds_twr_timeline",
    "ds_twr_tof_s",
    "fig10_energy_mj",
    "frame_duration_s",
    "free_space_path_loss_db",
    "hardware_profile",
    "measure_range_m",
    "shr_duration_s",
    "ss_twr_tof_s",
    "table3_energy_mj",
]
