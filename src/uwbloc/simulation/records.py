"""The drone's log of every UWB range it received: what a flight log of a real mission holds.

One :class:`RangingRecord` per range the localisation unit obtained (a completed DS-TWR exchange
whose FINAL arrived), in the order received, with exactly what the drone *knew* at that moment:
the slant range, its barometric altitude, its believed (GPS) position, its yaw. Records whose
``waypoint_index`` is set are the way-points of the node's accepted fix: replaying them,

    localize(anchors, ground_ranges, **node.localize_kwargs)

with ``anchors = [r.gps_enu_m[:2] ...]`` and ``ground_ranges = [r.ground_range_m ...]`` in
``waypoint_index`` order, gives the node's ``estimated_position_m`` bit for bit (tested).
``ground_range_m`` is ``ground_range_from_slant(slant_range_m, max(baro_altitude_m, 0),
short_slant="clip")``, stored so a replay needs no convention of its own.

The weights of a fix follow from the records and the mission's configuration alone:
:func:`fix_weights` returns the per-way-point ``sigma_m`` of the drone's fix (the same
functions compute it in the mission), so a replay of a flight log needs no private state;
``node.localize_kwargs`` adds the start point ``x0_m`` the drone used.

Frames: ENU metres in the mission's local frame (origin at the area's south-west corner, x east,
y north, z up); ``gps_enu_m[2]`` is the barometric altitude (the drone's only altitude source,
FWF Sec. 4.1). ``yaw_rad`` is the heading the drone flew last, counter-clockwise from east
(ENU convention; a compass heading is ``pi/2 - yaw``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from uwbloc.hardware.dw1000 import TIMESTAMP_TICK_M, RangingErrorModel
from uwbloc.simulation._gates import ground_range_sigma_m, relative_gps_sigma_m
from uwbloc.simulation.config import MissionConfig

#: The NLOS bias the drone assumes when it assumes NLOS ranges: the simulator's (FWF Sec. 6).
NLOS_BIAS_M = RangingErrorModel().nlos_bias_m

__all__ = [
    "RangingPhase",
    "RangingRecord",
    "common_gps_sigma_m",
    "fix_weights",
    "gps_sigma_m",
    "range_sigmas_m",
    "shared_range_error_m",
    "slant_sigma_m",
]

#: Why the range was taken: a scan contact, on the approach along the scan line, at a triangle
#: vertex B or C, at an extra way-point (a lost vertex or a failed sanity gate), or on a revisit.
RangingPhase = str
PHASES = ("contact", "approach", "triangle", "extra")


@dataclass(frozen=True)
class RangingRecord:
    """One UWB range received by the drone.

    Attributes
    ----------
    time_s : float
        Simulated mission time at which the range arrived.
    node_id, seq : int
        The ranged node and the sequence number of the exchange (unique per node).
    slant_range_m : float
        The DS-TWR range drone -> node, as measured.
    baro_altitude_m : float
        The drone's barometric altitude at that moment.
    gps_enu_m : (float, float, float)
        The drone's believed position: GPS east, north, and the barometric altitude.
    yaw_rad : float
        The drone's heading (ENU, counter-clockwise from east).
    ground_range_m : float
        The ground range the drone derived (see the module docstring).
    range_sigma_m : float
        The standard deviation the drone attributes to this range.
    phase : str
        One of ``"contact"``, ``"approach"``, ``"triangle"``, ``"extra"``.
    attempt : int
        The service attempt (1-based) during which the range was taken.
    waypoint_index : int or None
        Position of this range among the way-points of the node's accepted fix, or None when it
        was not used.
    """

    time_s: float
    node_id: int
    seq: int
    slant_range_m: float
    baro_altitude_m: float
    gps_enu_m: tuple[float, float, float]
    yaw_rad: float
    ground_range_m: float
    range_sigma_m: float
    phase: RangingPhase
    attempt: int = 1
    waypoint_index: int | None = None

    def as_dict(self) -> dict[str, Any]:
        return {**self.__dict__, "gps_enu_m": list(self.gps_enu_m)}


def slant_sigma_m(config: MissionConfig) -> float:
    """The standard deviation the drone gives a slant range.

    The noise and the antenna-delay residual in quadrature and, when the drone assumes a share
    ``p = assumed_nlos_share`` of NLOS ranges, the spread of their bias ``b`` (FWF Sec. 6:
    +0.5 m, :class:`~uwbloc.hardware.dw1000.RangingErrorModel`), ``p (1 - p) b^2``: near overhead
    a biased slant range moves the ground range by ``b z / r``, which no residual test with three
    or four ranges sees; the wider sigma makes such fixes fail the precision gate instead.

    One DW1000 timestamp tick (:data:`~uwbloc.hardware.dw1000.TIMESTAMP_TICK_M`, 4.7 mm) is
    always added in quadrature: it bounds what no setting removes - the timestamps' resolution
    and the DS-TWR clock-offset bias (at most ``ppm`` x range, 3 mm at 20 ppm and 150 m) - so
    a model with every noise set to zero still gives the gates a finite sigma (it changes the
    default 0.112 m by 0.1 mm).
    """
    share = config.assumed_nlos_share
    nlos_var = share * (1.0 - share) * NLOS_BIAS_M**2
    return float(
        np.sqrt(
            config.range_sigma_m**2 + config.antenna_residual_m**2 + nlos_var + TIMESTAMP_TICK_M**2
        )
    )


def range_sigmas_m(records: Sequence[RangingRecord], config: MissionConfig) -> np.ndarray:
    """Standard deviation of each record's ground range, without the GPS part (shape (N,)).

    The slant sigma (:func:`slant_sigma_m`) times ``z / r``, and the barometer's noise times
    ``a / r`` (``r`` floored at 0.5 m). Its per-mission bias is not noise - every way-point
    shares it - and is counted once, as a shared error (:func:`shared_range_error_m`).
    """
    return ground_range_sigma_m(
        np.array([r.slant_range_m for r in records], dtype=float),
        np.array([r.ground_range_m for r in records], dtype=float),
        np.array([r.baro_altitude_m for r in records], dtype=float),
        range_sigma_m=slant_sigma_m(config),
        altitude_sigma_m=config.baro_sigma_m,
        gps_sigma_m=0.0,
    )


def shared_range_error_m(records: Sequence[RangingRecord], config: MissionConfig) -> np.ndarray:
    """Each record's ground-range move under one sigma of the barometer's bias (shape (N,)).

    The bias is one per mission: every way-point's altitude is off by the same ``b``, and its
    ground range ``sqrt(z^2 - a^2)`` by ``b a / r``, all in step - an error averaging does not
    shrink. The mission adds this shared part to the fix's covariance and its precision gate
    (:func:`~uwbloc.simulation._gates.shared_range_covariance_m2`). ``a / r`` is the measured
    one (``r`` floored at 0.5 m), so a barometer reading low looks a little more certain than
    one reading high; taking ``a / r`` one sigma higher instead found 62 of 200 nodes at a 1 m
    bias sigma (150 as it is) without holding the truth any more often (93.5 % vs 95.3 %).
    """
    altitude = np.array([r.baro_altitude_m for r in records], dtype=float)
    ground = np.maximum(np.array([r.ground_range_m for r in records], dtype=float), 0.5)
    return config.baro_bias_sigma_m * altitude / ground


def fix_weights(
    records: Sequence[RangingRecord], config: MissionConfig | None = None
) -> dict[str, Any]:
    """The ``localize`` weights the mission's drone uses for these records: ``{"sigma_m": ...}``.

    Each range's sigma (:func:`range_sigmas_m`) and the part of the GPS error that differs between
    the records' times, ``sigma sqrt(2 (1 - exp(-dt / tau)))`` with ``dt`` their time span, in
    quadrature. For an isotropic way-point error this is exactly ``localize``'s errors-in-variables
    weight (``anchor_sigma_m``), folded into ``sigma_m`` so that one number per way-point - what a
    flight log carries - reproduces the fix. ``node.localize_kwargs`` holds these plus ``method``
    and the start point ``x0_m``.
    """
    if not isinstance(records, Sequence) or not all(isinstance(r, RangingRecord) for r in records):
        raise TypeError("`records` must be a sequence of RangingRecord (MissionReport.records_for)")
    if config is not None and not isinstance(config, MissionConfig):
        raise TypeError(f"`config` must be a MissionConfig, got {type(config).__name__}")
    cfg = config or MissionConfig()
    sigma = np.sqrt(range_sigmas_m(records, cfg) ** 2 + gps_sigma_m(records, cfg) ** 2)
    return {"sigma_m": [float(v) for v in sigma]}


def gps_sigma_m(records: Sequence[RangingRecord], config: MissionConfig) -> float:
    """The GPS part of :func:`fix_weights` (the way-points' differing error, per axis)."""
    times = [r.time_s for r in records]
    span = max(times) - min(times) if times else 0.0
    return relative_gps_sigma_m(config.gps_rmse_m / np.sqrt(2.0), config.gps_tau_s, span)


def common_gps_sigma_m(records: Sequence[RangingRecord], config: MissionConfig) -> float:
    """The GPS error the records share, per axis: what their residuals cannot see.

    The stationary per-axis sigma less the differing part the fix already weights
    (:func:`gps_sigma_m`), in variance: ``sqrt(max(sigma^2 - sigma_rel^2, 0))``. White GPS
    (``tau = 0``) shares nothing; fixes taken close together in time share almost all of it.
    """
    sigma = config.gps_rmse_m / np.sqrt(2.0)
    return float(np.sqrt(max(sigma**2 - gps_sigma_m(records, config) ** 2, 0.0)))
