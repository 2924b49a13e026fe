"""Simulated TI CC1200 wake-up transmitter and the node's wake-up radio (FWF Sec. 4.1).

868 MHz beacons carrying an address and an opcode; only the addressed node wakes. Link budget::

    P_rx = P_tx + G_tx + G_rx - FSPL(d) - L_extra,   FSPL(d) = 20 log10(4 pi d f / c)

with 14 dBm output and two -2.3 dBi antennas. Free space alone gives -52.7 dBm at 35 m and a
45.6 m limit at the WUR's -55 dBm sensitivity; the paper's measured 35 m implies ~2.3 dB of extra
loss, the default ``extra_loss_db`` (calibrated so the range is exactly 35 m). The beacon
duration and the WUR's latency are not in the paper: parameters.

Two optional departures from that hard 35 m threshold:

* **Log-normal shadowing** (``shadowing_sigma_db`` > 0): every beacon's received power gets an
  independent Gaussian term in dB (seeded by the mission's generator), so beacons near the edge
  sometimes fail and sometimes carry beyond 35 m. Default 0 (the paper's measured range).
* **Antenna pattern** (``antenna_pattern="dipole"``): both antennas are vertical half-wave
  dipoles, whose gain falls with elevation, ``|cos(pi/2 sin e) / cos e|`` (0 dB at the horizon,
  a null overhead, floored at -30 dB); the -2.3 dBi of the datasheet is the gain at the horizon.
  A drone straight above a node then cannot wake it. Default ``"isotropic"``.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np

from uwbloc._validation import check_choice, check_positive_scalar
from uwbloc.hardware.dw1000 import SPEED_OF_LIGHT_M_S

__all__ = ["ANTENNA_PATTERNS", "Beacon", "Opcode", "WakeUpLink", "free_space_path_loss_db"]

#: Antenna patterns of :class:`WakeUpLink`.
ANTENNA_PATTERNS = ("isotropic", "dipole")
#: Floor of the dipole pattern's null.
DIPOLE_FLOOR_DB = -30.0


class Opcode(enum.Enum):
    """What a wake-up beacon asks of the addressed node."""

    RANGE = "range"
    ACQUIRE = "acquire"
    DONE = "done"
    ABORT = "abort"


@dataclass(frozen=True)
class Beacon:
    """A wake-up beacon: the node address, the opcode and a sequence number."""

    address: int
    opcode: Opcode
    seq: int


def free_space_path_loss_db(distance_m: float, frequency_hz: float) -> float:
    """Friis free-space path loss in dB."""
    if distance_m <= 0:
        return 0.0
    return 20.0 * math.log10(4.0 * math.pi * distance_m * frequency_hz / SPEED_OF_LIGHT_M_S)


@dataclass(frozen=True)
class WakeUpLink:
    """CC1200 -> WUR link budget.

    Attributes
    ----------
    tx_power_dbm, tx_gain_dbi, rx_gain_dbi, frequency_hz, sensitivity_dbm : float
    range_m : float
        The slant range at which the received power equals the sensitivity (FWF: 35 m);
        ``extra_loss_db`` is derived from it.
    beacon_duration_s : float
        Air time of a beacon (address + opcode + sequence number).
    latency_s : float
        WUR detection to MCU interrupt.
    shadowing_sigma_db : float
        Standard deviation of the log-normal shadowing per beacon (0: none).
    antenna_pattern : {"isotropic", "dipole"}
        See the module docstring.
    """

    tx_power_dbm: float = 14.0
    tx_gain_dbi: float = -2.3
    rx_gain_dbi: float = -2.3
    frequency_hz: float = 868e6
    sensitivity_dbm: float = -55.0
    range_m: float = 35.0
    beacon_duration_s: float = 0.010
    latency_s: float = 0.001
    shadowing_sigma_db: float = 0.0
    antenna_pattern: str = "isotropic"

    def __post_init__(self) -> None:
        for name in ("tx_power_dbm", "tx_gain_dbi", "rx_gain_dbi", "sensitivity_dbm"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise TypeError(f"`{name}` must be a number, got {type(value).__name__}")
            if not math.isfinite(value):
                raise ValueError(f"`{name}` must be finite, got {value}")
        check_positive_scalar(self.frequency_hz, "frequency_hz")
        check_positive_scalar(self.range_m, "range_m")
        check_positive_scalar(self.beacon_duration_s, "beacon_duration_s")
        check_positive_scalar(self.latency_s, "latency_s", allow_zero=True)
        check_positive_scalar(self.shadowing_sigma_db, "shadowing_sigma_db", allow_zero=True)
        check_choice(self.antenna_pattern, "antenna_pattern", ANTENNA_PATTERNS)

    @property
    def extra_loss_db(self) -> float:
        """Loss beyond free space that puts the sensitivity at ``range_m`` (~2.3 dB)."""
        free = (
            self.tx_power_dbm
            + self.tx_gain_dbi
            + self.rx_gain_dbi
            - free_space_path_loss_db(self.range_m, self.frequency_hz)
        )
        return free - self.sensitivity_dbm

    def pattern_gain_db(self, elevation_rad: float) -> float:
        """Gain of both antennas relative to the horizon, at this elevation (<= 0 dB)."""
        if self.antenna_pattern == "isotropic":
            return 0.0
        c = math.cos(elevation_rad)
        if c < 1e-9:
            return 2.0 * DIPOLE_FLOOR_DB
        factor = abs(math.cos(0.5 * math.pi * math.sin(elevation_rad)) / c)
        one = 20.0 * math.log10(factor) if factor > 0 else DIPOLE_FLOOR_DB
        return 2.0 * max(one, DIPOLE_FLOOR_DB)

    def received_power_dbm(self, distance_m: float, elevation_rad: float = 0.0) -> float:
        """Mean power at the WUR for a slant distance (and elevation, for the dipole pattern)."""
        return (
            self.tx_power_dbm
            + self.tx_gain_dbi
            + self.rx_gain_dbi
            + self.pattern_gain_db(elevation_rad)
            - free_space_path_loss_db(distance_m, self.frequency_hz)
            - self.extra_loss_db
        )

    def reaches(
        self,
        distance_m: float,
        elevation_rad: float = 0.0,
        rng: np.random.Generator | None = None,
    ) -> bool:
        """True when a beacon at this slant distance is above the WUR's sensitivity.

        With shadowing, one Gaussian draw from ``rng`` per call (a beacon); without ``rng`` the
        mean power is compared.
        """
        power = self.received_power_dbm(distance_m, elevation_rad)
        if self.shadowing_sigma_db > 0 and rng is not None:
            power += self.shadowing_sigma_db * float(rng.standard_normal())
        return power >= self.sensitivity_dbm - 1e-9

    def mean_range_m(self, elevation_rad: float = 0.0) -> float:
        """Slant range where the mean received power meets the sensitivity."""
        margin = self.pattern_gain_db(elevation_rad)
        return self.range_m * 10.0 ** (margin / 20.0)

    def ground_reach_m(self, altitude_m: float, samples: int = 4001) -> tuple[float, float] | None:
        """Ground distances ``(inner, outer)`` from which a drone ``altitude_m`` above the node
        wakes it (mean power), or None when no distance does.

        Isotropic: ``(0, sqrt(range^2 - altitude^2))``. Dipole: an annulus, the null overhead
        inside it; sampled every ``range / (samples - 1)`` metres.
        """
        a = check_positive_scalar(altitude_m, "altitude_m", allow_zero=True)
        if a >= self.range_m:
            return None
        outer = math.sqrt(self.range_m**2 - a * a)
        if self.antenna_pattern == "isotropic":
            return 0.0, outer
        ground = np.linspace(0.0, outer, samples)
        ok = [math.hypot(g, a) <= self.mean_range_m(math.atan2(a, g)) + 1e-9 for g in ground]
        reach = ground[np.asarray(ok, dtype=bool)]
        if len(reach) == 0:
            return None
        return float(reach[0]), float(reach[-1])
