"""The deployment model of Betti Sorbelli & Pinotti 2018, Sec. 2.

A rectangular area ``Q = [0, Qx] x [0, Qy]`` holds ``n`` sensors on the ground. The drone flies
at altitude ``h`` with communication range ``r``; a sensor hears a way-point iff their slant
distance is at most ``r``, i.e. their ground distance is at most ``d_max = sqrt(r^2 - h^2)``
(Eq. 3). A slant measurement is the true slant distance plus an error bounded by the slant
precision ``eps_s``: by default uniform in ``[-eps_s, eps_s]`` (the survey calls ``eps_s`` the
*maximum* error), optionally Gaussian with standard deviation ``eps_s``. The ground distance is
``d' = sqrt(max(s'^2 - h^2, 0))``. Lengths in metres.

A mission has two halves, and this module is the first: :meth:`Deployment.fly` plays the physical
world (it knows where the sensors are) and returns :class:`Measurements`, what the drone and the
sensors observe. The second half (way-point selection and localisation,
:func:`uwbloc.planning.localize_sensors`) receives only the :class:`Measurements`, whose type
holds no sensor position: a selector cannot read the truth, by construction.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from uwbloc._validation import (
    FloatArray,
    RngLike,
    as_float_array,
    as_generator,
    check_choice,
    check_finite,
    check_int,
    check_positive_scalar,
)
from uwbloc.planning.planner_dir import beam_of

__all__ = ["MAX_SENSORS", "Deployment", "Measurements", "NoiseModel", "SurveyScenario"]

NoiseModel = Literal["uniform", "gaussian"]
_EVERY_SENSOR = slice(None)
#: Most sensors :meth:`Deployment.uniform` places (10 x ``uwbloc plan --sensors``'s limit; the
#: positions alone take 160 MB): a larger count is a typing mistake, not a survey.
MAX_SENSORS = 10_000_000


@dataclass(frozen=True)
class SurveyScenario:
    """Everything a planner and a mission evaluation need, except the sensors.

    Attributes
    ----------
    area_m : (Qx, Qy)
    altitude_m : float
        ``h``.
    range_m : float
        Communication range ``r`` (slant); ``d_max = sqrt(r^2 - h^2)``.
    eps_s_m : float
        Slant precision (maximum slant error).
    iw_m : float
        Inter-way-point distance ``I_w`` along a scan.
    target_eps_l_m : float or None
        DIR/OMNI: required precision; ``d_min`` follows from Eq. 8/10 unless ``d_min_m`` is set.
    d_min_m : float or None
        DIR/OMNI: the smallest ground distance a measurement may have.
    noise : {"uniform", "gaussian"}
    """

    area_m: tuple[float, float] = (400.0, 400.0)
    altitude_m: float = 20.0
    range_m: float = 100.0
    eps_s_m: float = 0.1
    iw_m: float = 10.0
    target_eps_l_m: float | None = 1.0
    d_min_m: float | None = None
    noise: NoiseModel = "uniform"

    def __post_init__(self) -> None:
        if isinstance(self.area_m, str) or np.shape(self.area_m) != (2,):
            raise ValueError(f"`area_m` must be (Qx, Qy), got {self.area_m!r}")
        qx = check_positive_scalar(self.area_m[0], "area_m[0]")
        qy = check_positive_scalar(self.area_m[1], "area_m[1]")
        object.__setattr__(self, "area_m", (qx, qy))
        h = check_positive_scalar(self.altitude_m, "altitude_m", allow_zero=True)
        r = check_positive_scalar(self.range_m, "range_m")
        if r <= h:
            raise ValueError(
                f"`range_m` ({r:g} m) must exceed `altitude_m` ({h:g} m): nothing is heard"
            )
        check_positive_scalar(self.eps_s_m, "eps_s_m", allow_zero=True)
        check_positive_scalar(self.iw_m, "iw_m")
        if self.target_eps_l_m is not None:
            check_positive_scalar(self.target_eps_l_m, "target_eps_l_m")
        if self.d_min_m is not None:
            check_positive_scalar(self.d_min_m, "d_min_m", allow_zero=True)
        check_choice(self.noise, "noise", ("uniform", "gaussian"))

    @property
    def d_max_m(self) -> float:
        """Largest ground distance heard, Eq. 3."""
        return float(np.sqrt(self.range_m**2 - self.altitude_m**2))

    def with_(self, **changes: object) -> SurveyScenario:
        """A copy with some fields changed."""
        return replace(self, **changes)  # type: ignore[arg-type]


@dataclass(frozen=True)
class Measurements:
    """What one flight observed: the ranges each sensor heard, and nothing about where it is.

    Attributes
    ----------
    waypoints_m : ndarray, shape (W, 2)
        The beacon positions in flight order (the drone knows them).
    ranges_m : ndarray, shape (W, S)
        Measured ground range ``d'`` of each (way-point, sensor) pair; NaN where the sensor did
        not hear the beacon (ground distance > ``d_max``).
    beam : ndarray of int8, shape (W, S), or None
        Directional antennas (DIR): the beam ``d`` (orientation ``d pi / 3``) in which the
        exchange happened, -1 where the sensor was in no beam or not heard. None for an
        omnidirectional antenna.
    repeat_ranges_m : ndarray, shape (W, S), or None
        A second, independent measurement of every heard pair (OMNI6_OPT's re-measured "clone"
        triple); NaN where not heard.
    """

    waypoints_m: FloatArray
    ranges_m: FloatArray
    beam: np.ndarray | None = None
    repeat_ranges_m: FloatArray | None = None

    def __post_init__(self) -> None:
        w = np.asarray(self.waypoints_m, dtype=np.float64)
        r = np.asarray(self.ranges_m, dtype=np.float64)
        if w.ndim != 2 or w.shape[1] != 2:
            raise ValueError(f"`waypoints_m` must have shape (W, 2), got {w.shape}")
        if r.ndim != 2 or r.shape[0] != w.shape[0]:
            raise ValueError(
                f"`ranges_m` must have shape (W, S) with W = {w.shape[0]}, got {r.shape}"
            )
        for name in ("beam", "repeat_ranges_m"):
            extra = getattr(self, name)
            if extra is not None and np.shape(extra) != r.shape:
                raise ValueError(f"`{name}` must have the shape of `ranges_m` {r.shape}")
        object.__setattr__(self, "waypoints_m", w)
        object.__setattr__(self, "ranges_m", r)

    @property
    def heard(self) -> np.ndarray:
        """Which (way-point, sensor) pairs exchanged a range, shape (W, S)."""
        return ~np.isnan(self.ranges_m)

    @property
    def n_waypoints(self) -> int:
        return int(self.ranges_m.shape[0])

    @property
    def n_sensors(self) -> int:
        return int(self.ranges_m.shape[1])


@dataclass(frozen=True)
class Deployment:
    """Sensors in an area, and the measurement model that ranges them.

    Attributes
    ----------
    scenario : SurveyScenario
    sensors_m : ndarray, shape (n, 2)
    """

    scenario: SurveyScenario
    sensors_m: FloatArray = field(repr=False)

    def __post_init__(self) -> None:
        if not isinstance(self.scenario, SurveyScenario):
            raise TypeError(
                f"`scenario` must be a SurveyScenario, got {type(self.scenario).__name__}"
            )
        sensors = as_float_array(self.sensors_m, "sensors_m")
        if sensors.ndim != 2 or sensors.shape[1] != 2:
            raise ValueError(f"`sensors_m` must have shape (n, 2), got {sensors.shape}")
        check_finite(sensors, "sensors_m")
        qx, qy = self.scenario.area_m
        if np.any(sensors < 0) or np.any(sensors[:, 0] > qx) or np.any(sensors[:, 1] > qy):
            raise ValueError("`sensors_m` must lie inside the area [0, Qx] x [0, Qy]")
        object.__setattr__(self, "sensors_m", sensors)

    @classmethod
    def uniform(cls, scenario: SurveyScenario, n_sensors: int, rng: RngLike = None) -> Deployment:
        """``n_sensors`` sensors uniform in the area (seeded by ``rng``), at most
        :data:`MAX_SENSORS`."""
        n = check_int(n_sensors, "n_sensors", minimum=1, maximum=MAX_SENSORS)
        if not isinstance(scenario, SurveyScenario):
            raise TypeError(f"`scenario` must be a SurveyScenario, got {type(scenario).__name__}")
        gen = as_generator(rng)
        qx, qy = scenario.area_m
        return cls(scenario, gen.uniform((0.0, 0.0), (qx, qy), size=(n, 2)))

    @property
    def n_sensors(self) -> int:
        return int(self.sensors_m.shape[0])

    def ground_distances(self, waypoints_m: ArrayLike, sensors: slice | np.ndarray) -> FloatArray:
        """True ground distances, shape (W, S) for way-points (W, 2) and the chosen sensors."""
        w = as_float_array(waypoints_m, "waypoints_m")
        p = self.sensors_m[sensors]
        return np.sqrt((w[:, None, 0] - p[None, :, 0]) ** 2 + (w[:, None, 1] - p[None, :, 1]) ** 2)

    def measure(self, true_ground_m: ArrayLike, rng: np.random.Generator) -> FloatArray:
        """Measured ground distances ``d'`` for true ground distances (any shape).

        One independent error per entry: ``s' = sqrt(d^2 + h^2) + e``,
        ``d' = sqrt(max(s'^2 - h^2, 0))``.
        """
        d = as_float_array(true_ground_m, "true_ground_m")
        sc = self.scenario
        if sc.noise == "uniform":
            error = rng.uniform(-sc.eps_s_m, sc.eps_s_m, size=d.shape)
        else:
            error = sc.eps_s_m * rng.standard_normal(d.shape)
        slant = np.sqrt(d * d + sc.altitude_m**2) + error
        return np.sqrt(np.maximum(slant * slant - sc.altitude_m**2, 0.0))

    def fly(
        self,
        waypoints_m: ArrayLike,
        rng: np.random.Generator,
        *,
        sensors: slice | np.ndarray = _EVERY_SENSOR,
        beam_half_width_rad: float | None = None,
        repeat: bool = False,
    ) -> Measurements:
        """Fly over the sensors once and return what was measured (the physical world's half).

        Every sensor within ``d_max`` (ground) of a way-point hears its beacon and gets one
        independent measurement (:meth:`measure`), drawn in way-point-major order of the heard
        pairs. With ``beam_half_width_rad`` the drone carries
        DIR's six directional antennas (orientations ``d pi / 3``, half-width ``theta``): each
        heard pair records the beam it fell in, -1 if none. ``repeat`` measures every heard pair
        a second time (independent noise).

        Parameters
        ----------
        waypoints_m : array_like, shape (W, 2)
        rng : numpy.random.Generator
        sensors : slice or index array
            Which sensors (chunks of a large deployment).
        """
        w = as_float_array(waypoints_m, "waypoints_m")
        p = self.sensors_m[sensors]
        dx = w[:, None, 0] - p[None, :, 0]
        dy = w[:, None, 1] - p[None, :, 1]
        squared = dx * dx + dy * dy
        d_max = self.scenario.d_max_m
        # Only the pairs in range are measured (and drawn, in way-point-major order): the
        # noise of a pair does not depend on how many others are out of range.
        rows, cols = np.nonzero(squared <= d_max * d_max)
        true_m = np.sqrt(squared[rows, cols])
        ranges = np.full(squared.shape, np.nan)
        ranges[rows, cols] = self.measure(true_m, rng)
        beam = None
        if beam_half_width_rad is not None:
            bearing = np.arctan2(-dy[rows, cols], -dx[rows, cols])  # way-point -> sensor
            index, inside = beam_of(bearing, beam_half_width_rad)
            beam = np.full(squared.shape, -1, dtype=np.int8)
            beam[rows, cols] = np.where(inside, index, -1)
        repeated = None
        if repeat:
            repeated = np.full(squared.shape, np.nan)
            repeated[rows, cols] = self.measure(true_m, rng)
        return Measurements(w, ranges, beam, repeated)
