"""Configuration of a simulated closed-loop mission and of the faults injected into it.

Every field is checked when the dataclass is built: a bad value raises ``ValueError`` or
``TypeError`` naming the field. Sizes that allocate or loop are bounded by the documented limits
below (a mission beyond them is refused at construction, never left to run for hours or to
exhaust memory); a mission that reaches its drone's endurance or :attr:`MissionConfig.max_events`
ends gracefully and reports the nodes it could not serve.

Limits: :data:`MAX_NODES` nodes, area sides up to :data:`MAX_AREA_SIDE_M`, at most
:data:`MAX_SCAN_LINES` lawnmower lines, :data:`MAX_DATA_BYTES` per node and
:data:`MAX_TOTAL_DATA_BYTES` in all, speeds in [:data:`MIN_SPEED_M_S`, :data:`MAX_SPEED_M_S`],
an endurance up to :data:`MAX_ENDURANCE_S`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from uwbloc._validation import check_choice, check_int, check_positive_scalar
from uwbloc.hardware.drone import BEBOP2_ENDURANCE_S
from uwbloc.hardware.duty_cycle import ETSI_G3_DUTY_CYCLE
from uwbloc.hardware.profiles import HardwareProfile, hardware_profile
from uwbloc.hardware.wakeup_radio import WakeUpLink
from uwbloc.localization.multilateration import METHODS

__all__ = [
    "MAX_AREA_SIDE_M",
    "MAX_DATA_BYTES",
    "MAX_ENDURANCE_S",
    "MAX_NODES",
    "MAX_PAYLOAD_BYTES",
    "MAX_SCAN_LINES",
    "MAX_SPEED_M_S",
    "MAX_TOTAL_DATA_BYTES",
    "MIN_SPEED_M_S",
    "FaultConfig",
    "MissionConfig",
]

# Largest DW1000 data payload per frame (1023 B extended frame minus the 12 B header/CRC).
MAX_PAYLOAD_BYTES = 1011
#: Most nodes a mission simulates (deployed plus out-of-range ones).
MAX_NODES = 100_000
#: Longest side of the mission area.
MAX_AREA_SIDE_M = 20_000.0
#: Most lawnmower lines (area width / line spacing).
MAX_SCAN_LINES = 10_000
#: Most data one node holds (each 1011 B frame is a simulated exchange).
MAX_DATA_BYTES = 16 * 2**20
#: Most data all nodes hold together.
MAX_TOTAL_DATA_BYTES = 2**30
#: Speed range of the drone (a Bebop 2 tops out near 16 m/s).
MIN_SPEED_M_S, MAX_SPEED_M_S = 0.1, 20.0
#: Longest endurance (simulated flight time) accepted: one day.
MAX_ENDURANCE_S = 86_400.0
#: Bounds of the retry counters.
MAX_RETRY_COUNT = 50


def _check_probability(value: float, name: str) -> float:
    p = check_positive_scalar(value, name, allow_zero=True)
    if p > 1:
        raise ValueError(f"`{name}` must be a probability in [0, 1], got {p:g}")
    return p


def _check_count(value: int, name: str, minimum: int, maximum: int) -> int:
    n = check_int(value, name, minimum=minimum)
    if n > maximum:
        raise ValueError(f"`{name}` must be <= {maximum}, got {n}")
    return n


def _check_bool(value: bool, name: str) -> bool:
    if not isinstance(value, bool | np.bool_):
        raise TypeError(f"`{name}` must be True or False, got {type(value).__name__}")
    return bool(value)


#: Largest error sigmas a configuration takes (m): a GPS of 50 m RMSE (the CLI's limit), 10 m of
#: barometer or range noise or bias - no DW1000 or MS5611 comes near them.
MAX_ERROR_SIGMAS_M = {
    "gps_rmse_m": 50.0,
    "baro_sigma_m": 10.0,
    "baro_bias_sigma_m": 10.0,
    "range_sigma_m": 10.0,
    "antenna_residual_m": 10.0,
}
#: Largest protocol waits (s): the node's POLL window and the drone's wait for a range are
#: milliseconds on the DW1000 (a second is generous); the node's waiting timer, an hour.
MAX_PROTOCOL_WAITS_S = {"poll_window_s": 1.0, "range_timeout_s": 1.0, "wait_timer_s": 3600.0}


def _check_bounded(value: float, name: str, low: float, high: float) -> float:
    x = check_positive_scalar(value, name, allow_zero=low <= 0)
    if not low <= x <= high:
        raise ValueError(f"`{name}` must lie in [{low:g}, {high:g}], got {x:g}")
    return x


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
        UWB losses come in bursts (Gilbert-Elliott with ``uwb_frame_loss`` as its exact mean,
        :func:`uwbloc.hardware.bursty_loss`).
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

    def __post_init__(self) -> None:
        for name in (
            "wur_beacon_loss",
            "uwb_frame_loss",
            "nlos_probability",
            "battery_death_probability",
        ):
            _check_probability(getattr(self, name), name)
        _check_bool(self.bursty, "bursty")
        _check_count(self.out_of_range_nodes, "out_of_range_nodes", 0, MAX_NODES)


#: A dipole ring of ground reach narrower than this ratio (outer / inner radius) leaves the
#: triangle flight policy no room: at 11.5 m altitude (16-22 m) 5 of 205 nodes were served over
#: 41 seeds, at 11 m (13.5-24.7 m, ratio 1.8) 183 of 205.
MIN_RING_RATIO = 1.5


def _usable_ring(reach: tuple[float, float] | None) -> bool:
    return reach is not None and reach[1] >= MIN_RING_RATIO * reach[0]


def _highest_reaching_altitude_m(wur: WakeUpLink) -> float:
    """The highest altitude with a usable ring of ground reach (bisection: the ring narrows the
    higher the drone flies)."""
    low, high = 0.0, wur.range_m
    for _ in range(40):
        mid = 0.5 * (low + high)
        low, high = (mid, high) if _usable_ring(wur.ground_reach_m(mid)) else (low, mid)
    return low


def _reach_text(wur: WakeUpLink, altitude_m: float) -> str:
    reach = wur.ground_reach_m(altitude_m)
    if reach is None:
        return "no ground distance reaches"
    return f"{reach[0]:.1f}-{reach[1]:.1f} m at {altitude_m:g} m"


@dataclass(frozen=True)
class MissionConfig:
    """A closed-loop mission. Defaults: the paper's 40 x 40 m field at 15 m altitude, 5 nodes.

    Attributes (beyond the obvious)
    -------------------------------
    alpha_sum_deg : float in (0, 60)
        Required alpha sum of every accepted fix (FWF Sec. 3.3; 60 excluded).
    hardware : {"fwf", "datasheet"} or HardwareProfile
        Power and timing profile of the node (:mod:`uwbloc.hardware.profiles`).
    node_sleep : bool
        Protocol variant: the node returns to WUR listening between way-points
        (:data:`uwbloc.hardware.TRANSITIONS_NODE_SLEEP`); default the paper's WAITING.
    gps_tau_s, baro_bias_sigma_m : float
        GPS Gauss-Markov correlation time (0: white) and the barometer's per-mission bias
        (:class:`uwbloc.hardware.DroneSensors`).
    max_attempts : int
        Service attempts per node (contact to download) before it is given up on.
    retry_backoff_s : float
        First wait of the exponential back-off between retries of a failed ranging request or
        download (doubling each time).
    max_extra_waypoints : int
        Way-points the drone may add to one attempt when a sanity gate rejects the fix.
    assumed_nlos_share : float in [0, 0.5]
        The share of NLOS ranges the drone assumes (not the simulated one, ``faults``): their
        +0.5 m bias widens every slant sigma (:func:`uwbloc.simulation.records.slant_sigma_m`)
        by its spread, ``p (1 - p) 0.25 m^2``, largest at 0.5; beyond that the bias is mostly a
        constant, which a range-bias calibration removes, not a wider sigma. 0 (default): the
        paper's LOS model.
    max_fix_radius_m : float
        A fix whose own 95 % error radius (its ellipse's semi-major axis, without the GPS offset
        all its way-points share) exceeds this is rejected: 3 m, issue 15's bound for a wrong fix.
    duty_cycle_limit, duty_cycle_window_s : float
        Beacon transmit-time limit over every sliding window (ETSI EN 300 220 g3: 10 %).
    endurance_s : float
        Flight time of the drone's battery (Bebop 2: 25 min); the drone returns home in time.
    max_events : int
        Simulated-event budget; a mission reaching it ends gracefully like one whose battery ran
        low.
    """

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
    gps_tau_s: float = 60.0
    baro_sigma_m: float = 0.1
    baro_bias_sigma_m: float = 0.1
    range_sigma_m: float = 0.1
    clock_offset_ppm: float = 20.0
    antenna_residual_m: float = 0.05
    wur: WakeUpLink = field(default_factory=WakeUpLink)
    faults: FaultConfig = field(default_factory=FaultConfig)
    hardware: Any = "fwf"
    node_sleep: bool = False
    poll_window_s: float = 0.005
    ranging_attempts: int = 3
    beacon_attempts: int = 3
    range_timeout_s: float = 0.06
    wait_timer_s: float = 30.0
    max_retransmissions: int = 5
    acquire_attempts: int = 4
    approach_step_m: float = 2.0
    method: str = "newton"
    max_attempts: int = 3
    retry_backoff_s: float = 0.25
    max_extra_waypoints: int = 3
    max_fix_radius_m: float = 3.0
    assumed_nlos_share: float = 0.0
    duty_cycle_limit: float = ETSI_G3_DUTY_CYCLE
    duty_cycle_window_s: float = 60.0
    endurance_s: float = BEBOP2_ENDURANCE_S
    max_events: int = 20_000_000
    #: (inner, outer) ground reach of the wake-up link at ``altitude_m``, set by __post_init__.
    _wur_reach_m: tuple[float, float] = field(
        default=(0.0, 0.0), init=False, repr=False, compare=False
    )

    def __post_init__(self) -> None:
        set_ = object.__setattr__  # frozen: normalise once, here
        set_(self, "area_m", self._checked_area())
        _check_count(self.n_nodes, "n_nodes", 0, MAX_NODES)
        set_(self, "node_positions_m", self._checked_positions())
        if not isinstance(self.wur, WakeUpLink):
            raise TypeError(f"`wur` must be a WakeUpLink, got {type(self.wur).__name__}")
        if not isinstance(self.faults, FaultConfig):
            raise TypeError(f"`faults` must be a FaultConfig, got {type(self.faults).__name__}")
        set_(self, "hardware", hardware_profile(self.hardware))
        check_positive_scalar(self.altitude_m, "altitude_m", allow_zero=True)
        if self.wur.range_m <= self.altitude_m:
            raise ValueError(
                f"`altitude_m` ({self.altitude_m:g} m) must be below the wake-up radio's range "
                f"({self.wur.range_m:g} m)"
            )
        reach = self.wur.ground_reach_m(self.altitude_m)
        if not _usable_ring(reach):
            highest = math.floor(10.0 * _highest_reaching_altitude_m(self.wur)) / 10.0
            example = max(math.floor(0.5 * highest), 1.0)
            now = (
                "no ground distance is within reach"
                if reach is None
                else f"only ground distances of {_reach_text(self.wur, self.altitude_m)} reach, "
                "too narrow a ring for the flight policy"
            )
            raise ValueError(
                f"`antenna_pattern` {self.wur.antenna_pattern!r} cannot serve nodes from "
                f"`altitude_m` {self.altitude_m:g} m: with the dipoles' null overhead {now}; "
                f"fly at most {highest:.1f} m high (the ring widens as the drone descends: "
                f"{_reach_text(self.wur, example)})"
            )
        set_(self, "_wur_reach_m", reach)
        _check_bounded(self.speed_m_s, "speed_m_s", MIN_SPEED_M_S, MAX_SPEED_M_S)
        check_positive_scalar(self.scan_spacing_m, "scan_spacing_m")
        if self.scan_spacing_m >= self.wur_ground_range_m:
            highest = math.sqrt(max(self.wur.range_m**2 - self.scan_spacing_m**2, 0.0))
            advice = (
                f"fly lower (below {highest:.1f} m at this spacing) or space the scan lines closer"
                if highest > 0
                else f"space the scan lines closer: below {self.wur.range_m:g} m, the radio's "
                "range, even at 0 m altitude"
            )
            raise ValueError(
                f"`scan_spacing_m` ({self.scan_spacing_m:g} m) must be below the wake-up radio's "
                f"ground range ({self.wur_ground_range_m:.1f} m at `altitude_m` "
                f"{self.altitude_m:g} m): {advice}"
            )
        lines = math.ceil(self.area_m[0] / self.scan_spacing_m)
        if lines > MAX_SCAN_LINES:
            raise ValueError(
                f"`scan_spacing_m` {self.scan_spacing_m:g} m over a {self.area_m[0]:g} m wide "
                f"area needs {lines} lawnmower lines; the limit is {MAX_SCAN_LINES}"
            )
        check_positive_scalar(self.alpha_sum_deg, "alpha_sum_deg")
        if not 0 < self.alpha_sum_deg < 60:
            raise ValueError(
                f"`alpha_sum_deg` must lie in (0, 60) (the triangle's edge diverges at 60 deg), "
                f"got {self.alpha_sum_deg:g}"
            )
        _check_count(self.data_bytes, "data_bytes", 0, MAX_DATA_BYTES)
        total = self.data_bytes * (self.node_count())
        if total > MAX_TOTAL_DATA_BYTES:
            raise ValueError(
                f"`data_bytes` x nodes = {total} B exceeds the {MAX_TOTAL_DATA_BYTES} B limit"
            )
        check_positive_scalar(self.battery_j, "battery_j")
        check_positive_scalar(self.gps_tau_s, "gps_tau_s", allow_zero=True)
        # Sanity limits: far beyond any real sensor, well before the arithmetic overflows.
        for name, high in MAX_ERROR_SIGMAS_M.items():
            _check_bounded(getattr(self, name), name, 0.0, high)
        _check_bounded(self.clock_offset_ppm, "clock_offset_ppm", 0.0, 1000.0)
        _check_bool(self.node_sleep, "node_sleep")
        for name in ("poll_window_s", "range_timeout_s", "wait_timer_s", "approach_step_m"):
            check_positive_scalar(getattr(self, name), name)
        for name, high in MAX_PROTOCOL_WAITS_S.items():
            _check_bounded(getattr(self, name), name, 0.0, high)
        check_positive_scalar(self.retry_backoff_s, "retry_backoff_s", allow_zero=True)
        for name in (
            "ranging_attempts",
            "beacon_attempts",
            "max_retransmissions",
            "acquire_attempts",
            "max_attempts",
        ):
            _check_count(getattr(self, name), name, 1, MAX_RETRY_COUNT)
        _check_count(self.max_extra_waypoints, "max_extra_waypoints", 0, MAX_RETRY_COUNT)
        check_positive_scalar(self.max_fix_radius_m, "max_fix_radius_m")
        _check_bounded(self.assumed_nlos_share, "assumed_nlos_share", 0.0, 0.5)
        check_choice(self.method, "method", METHODS)
        _check_probability(self.duty_cycle_limit, "duty_cycle_limit")
        if self.duty_cycle_limit == 0:
            raise ValueError("`duty_cycle_limit` must be > 0 (the drone must send beacons)")
        check_positive_scalar(self.duty_cycle_window_s, "duty_cycle_window_s")
        if self.wur.beacon_duration_s > self.duty_cycle_limit * self.duty_cycle_window_s:
            lowest = self.wur.beacon_duration_s / self.duty_cycle_window_s
            raise ValueError(
                f"`duty_cycle_limit` {self.duty_cycle_limit:g} leaves "
                f"{self.duty_cycle_window_s * self.duty_cycle_limit:g} s of air time per "
                f"{self.duty_cycle_window_s:g} s window (`duty_cycle_window_s`), less than one "
                f"beacon ({self.wur.beacon_duration_s:g} s): it must be at least {lowest:.3g}"
            )
        _check_bounded(self.endurance_s, "endurance_s", 1.0, MAX_ENDURANCE_S)
        _check_count(self.max_events, "max_events", 1000, 10**9)

    def _checked_area(self) -> tuple[float, float]:
        try:
            qx, qy = self.area_m
        except (TypeError, ValueError):
            raise TypeError(
                f"`area_m` must be a pair (width, height), got {self.area_m!r}"
            ) from None
        sides = (check_positive_scalar(qx, "area_m"), check_positive_scalar(qy, "area_m"))
        if max(sides) > MAX_AREA_SIDE_M:
            raise ValueError(
                f"`area_m` sides must be <= {MAX_AREA_SIDE_M:g} m, got {sides[0]:g} x {sides[1]:g}"
            )
        return sides

    def _checked_positions(self) -> tuple[tuple[float, float], ...] | None:
        if self.node_positions_m is None:
            return None
        try:
            array = np.asarray(self.node_positions_m, dtype=float)
        except (TypeError, ValueError):
            raise TypeError("`node_positions_m` must be a sequence of (x, y) pairs") from None
        if array.size == 0 and array.ndim <= 2:
            return ()  # no node, like n_nodes=0
        if array.ndim != 2 or array.shape[1] != 2:
            raise ValueError(f"`node_positions_m` must have shape (N, 2), got {array.shape}")
        if not np.all(np.isfinite(array)):
            raise ValueError("`node_positions_m` must be finite; it holds NaN or inf")
        if len(array) > MAX_NODES:
            raise ValueError(f"`node_positions_m` holds {len(array)} nodes; limit {MAX_NODES}")
        return tuple((float(x), float(y)) for x, y in array)

    def node_count(self) -> int:
        """Nodes the mission simulates (deployed and out-of-range)."""
        deployed = self.n_nodes if self.node_positions_m is None else len(self.node_positions_m)
        return deployed + self.faults.out_of_range_nodes

    @property
    def profile(self) -> HardwareProfile:
        """The hardware profile (``hardware`` after normalisation)."""
        profile: HardwareProfile = self.hardware
        return profile

    @property
    def wur_ground_range_m(self) -> float:
        """Farthest ground distance from which the drone wakes a node (mean power)."""
        return self._wur_reach_m[1]

    @property
    def wur_inner_ground_m(self) -> float:
        """Nearest ground distance from which the drone wakes a node: 0, or the radius of the
        dipole pattern's null overhead (:meth:`WakeUpLink.ground_reach_m`)."""
        return self._wur_reach_m[0]
