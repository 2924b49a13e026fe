"""A synthetic flight log in FWF's format: what a 4-minute field flight over one node looks like.

No real FWF log ships with uwbloc (the authors' sample data is not on this machine), so the
replay is measured on a log this module generates, seeded, with the error sources FWF's field
data shows (FWF Sec. 5.2 and 6). It is *synthetic*: numbers measured on it say how the replay
behaves on realistic data, not what it does on FWF's own flight.

The flight (defaults): 8 s on the ground, the node 1.1 m in front of the drone along its
heading (as FWF placed it); a vertical climb to 15 m; then localisation sessions as FWF's
closed loop flies them - fly to a start point 8-20 m from the node, the Eq. 4 triangle
A -> B -> C for an alpha sum of 30, 20 or 10 deg (2 s hover at each vertex), fly over the node
(3 s hover) - with one full circle of radius 12 m around the node (the trajectory of FWF Fig. 6a)
among them - until a minute is left; the return, the descent and 4 s on the ground. 3 m/s,
4 minutes (the length varies by some seconds with the seed).

Sensors (ranging attempted at 54 Hz, about 50 rows a second after losses):

* UWB slant range: truth + a bias of -0.5 m (the offset FWF's field ranges read) + 0.1 m
  Gaussian noise + 1 % NLOS outliers (+0.2 to +1.5 m); whole millimetres; 0.4 % logged as
  0 mm and 0.3 % as 65 535 mm (the driver's "no range").
* Packets: 2 % lost at random plus bursts (0.2 % chance per exchange of a burst of 5-40), so the
  mod-256 counter both wraps and skips.
* GPS at 5 Hz (rows repeat a fix): a first-order Gauss-Markov error per axis, 0.6 m horizontal
  RMSE (FWF Sec. 5.2), correlation time 60 s - it drifts - plus 2 cm white noise; 1e-7 deg
  resolution; 0/0 for the first 1.5 s (no fix yet).
* Barometer: a 0.35 m bias, a random-walk drift (1 cm/sqrt(s)) and 5 cm noise; 1 cm resolution.
* Yaw: the compass heading of the last move (clockwise from north), 0.01 rad noise.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from uwbloc._validation import FloatArray, RngLike, as_generator, check_positive_scalar
from uwbloc.io.fwf_log import fwf_log_text, write_fwf_log
from uwbloc.io.geodetic import DEFAULT_ORIGIN, EnuFrame
from uwbloc.planning.flight_policy import triangle_edge_m

__all__ = ["SyntheticFlight", "SyntheticFlightConfig", "synthetic_fwf_flight"]


@dataclass(frozen=True)
class SyntheticFlightConfig:
    """Parameters of :func:`synthetic_fwf_flight` (see the module docstring)."""

    duration_s: float = 240.0
    origin: tuple[float, float, float] = DEFAULT_ORIGIN
    node_ahead_m: float = 1.1
    ground_s: float = 8.0
    altitude_m: float = 15.0
    climb_rate_m_s: float = 1.5
    speed_m_s: float = 3.0
    ranging_rate_hz: float = 54.0
    gps_rate_hz: float = 5.0
    gps_rmse_m: float = 0.6
    gps_correlation_s: float = 60.0
    gps_white_m: float = 0.02
    gps_no_fix_s: float = 1.5
    baro_bias_m: float = 0.35
    baro_drift_m_sqrt_s: float = 0.01
    baro_noise_m: float = 0.05
    range_bias_m: float = -0.5
    range_sigma_m: float = 0.1
    nlos_probability: float = 0.01
    packet_loss: float = 0.02
    burst_probability: float = 0.002
    zero_range_probability: float = 0.004
    max_range_probability: float = 0.003
    alpha_sums_deg: tuple[float, ...] = (30.0, 20.0, 10.0)
    circle_radius_m: float = 12.0

    def __post_init__(self) -> None:
        for name in ("duration_s", "altitude_m", "speed_m_s", "ranging_rate_hz", "gps_rate_hz"):
            check_positive_scalar(getattr(self, name), name)
        if self.duration_s > 24 * 3600:
            raise ValueError(f"`duration_s` must be at most a day, got {self.duration_s:g}")
        if self.duration_s * self.ranging_rate_hz > 20_000_000:
            raise ValueError("`duration_s` * `ranging_rate_hz` must stay below 20 million rows")


@dataclass(frozen=True, eq=False)
class SyntheticFlight:
    """A generated log and the truth behind it.

    Attributes
    ----------
    text : str
        The FWF-format log.
    node_m : ndarray, shape (2,)
        The node, east/north of the true take-off point.
    node_latitude_deg, node_longitude_deg : float
    heading_rad : float
        The drone's true heading on the ground (clockwise from north).
    takeoff_s : float
        When the climb starts.
    track_m : ndarray, shape (T, 3)
        True (east, north, height) at every ranging attempt.
    n_rows : int
        Rows in the log.
    config : SyntheticFlightConfig
    """

    text: str
    node_m: FloatArray
    node_latitude_deg: float
    node_longitude_deg: float
    heading_rad: float
    takeoff_s: float
    track_m: FloatArray
    n_rows: int
    config: SyntheticFlightConfig = field(repr=False)

    def write(self, path: str | os.PathLike[str]) -> Path:
        """Write the log atomically."""
        return write_fwf_log(path, self.text)


class _Track:
    """A piecewise-linear flight: key frames of (time, east, north, height, heading)."""

    def __init__(self, heading: float) -> None:
        self.keys: list[tuple[float, float, float, float, float]] = [(0.0, 0.0, 0.0, 0.0, heading)]

    @property
    def now(self) -> tuple[float, float, float, float, float]:
        return self.keys[-1]

    def hold(self, seconds: float) -> None:
        t, x, y, h, yaw = self.now
        self.keys.append((t + seconds, x, y, h, yaw))

    def climb(self, height: float, rate: float) -> None:
        t, x, y, h, yaw = self.now
        self.keys.append((t + abs(height - h) / rate, x, y, height, yaw))

    def fly_to(self, point: np.ndarray, speed: float) -> None:
        self.fly(float(point[0]), float(point[1]), speed)

    def fly(self, east: float, north: float, speed: float) -> None:
        t, x, y, h, _ = self.now
        dx, dy = east - x, north - y
        length = math.hypot(dx, dy)
        if length < 1e-9:
            return
        self.keys.append((t + length / speed, east, north, h, math.atan2(dx, dy)))

    def sample(self, times: np.ndarray) -> np.ndarray:
        keys = np.array(self.keys)
        # Heading: the key frame's heading holds from the previous key (the leg it ends).
        leg = np.clip(np.searchsorted(keys[:, 0], times, side="left"), 0, len(keys) - 1)
        cols = [np.interp(times, keys[:, 0], keys[:, k]) for k in (1, 2, 3)]
        return np.stack([*cols, keys[leg, 4]], axis=1)


def _gauss_markov(n: int, step_s: float, tau_s: float, sigma: float, rng: np.random.Generator):
    phi = math.exp(-step_s / tau_s)
    drive = sigma * math.sqrt(1.0 - phi * phi) * rng.standard_normal((n, 2))
    out = np.empty((n, 2))
    out[0] = sigma * rng.standard_normal(2)
    for k in range(1, n):
        out[k] = phi * out[k - 1] + drive[k]
    return out


def _flight_plan(
    cfg: SyntheticFlightConfig, node: np.ndarray, heading: float, rng: np.random.Generator
) -> tuple[_Track, float]:
    track = _Track(heading)
    track.hold(cfg.ground_s)
    takeoff = track.now[0]
    track.climb(cfg.altitude_m, cfg.climb_rate_m_s)
    session = 0
    bearing = rng.uniform(0.0, 2.0 * np.pi)
    # A session lasts 20-45 s and the way home ~25 s: start sessions until 70 s are left, then
    # circle the node (radius 15 m) until the way home fits exactly.
    while track.now[0] < cfg.duration_s - 70.0:
        if session == 1:
            # One full circle around the node (FWF Fig. 6a), counterclockwise.
            radius = cfg.circle_radius_m
            start = node + radius * np.array([np.cos(bearing), np.sin(bearing)])
            track.fly_to(start, cfg.speed_m_s)
            for step in np.linspace(0.0, 2.0 * np.pi, 73)[1:]:
                p = node + radius * np.array([np.cos(bearing + step), np.sin(bearing + step)])
                track.fly_to(p, cfg.speed_m_s)
            track.hold(2.0)
        else:
            alpha = cfg.alpha_sums_deg[session % len(cfg.alpha_sums_deg)]
            r = rng.uniform(8.0, 20.0)
            a = node + r * np.array([np.cos(bearing), np.sin(bearing)])
            edge = float(triangle_edge_m(r, np.radians(alpha)))
            direction = rng.uniform(0.0, 2.0 * np.pi)
            vertices = [
                a,
                a + edge * np.array([np.cos(direction), np.sin(direction)]),
                a + edge * np.array([np.cos(direction + np.pi / 3), np.sin(direction + np.pi / 3)]),
            ]
            for v in vertices:
                track.fly_to(v, cfg.speed_m_s)
                track.hold(2.0)
            track.fly_to(node, cfg.speed_m_s)
            track.hold(3.0)
        session += 1
        bearing += rng.uniform(1.5, 2.5)  # the next start from another side of the node
    _, x, y, _, _ = track.now
    way_home_s = math.hypot(x, y) / cfg.speed_m_s + 2.0 + cfg.altitude_m / cfg.climb_rate_m_s + 4.0
    left_s = cfg.duration_s - track.now[0] - way_home_s - 15.0 / cfg.speed_m_s
    if left_s > 0:
        start = node + 15.0 * np.array([np.cos(bearing), np.sin(bearing)])
        track.fly_to(start, cfg.speed_m_s)
        sweep = left_s * cfg.speed_m_s / 15.0
        for step in np.linspace(0.0, sweep, max(int(sweep / 0.1), 1) + 1)[1:]:
            p = node + 15.0 * np.array([np.cos(bearing - step), np.sin(bearing - step)])
            track.fly_to(p, cfg.speed_m_s)
    track.fly(0.0, 0.0, cfg.speed_m_s)
    track.hold(2.0)
    track.climb(0.0, cfg.climb_rate_m_s)
    track.hold(4.0)
    return track, takeoff


def synthetic_fwf_flight(
    config: SyntheticFlightConfig | None = None, rng: RngLike = 2022
) -> SyntheticFlight:
    """Generate a synthetic FWF-format flight log over one node (see the module docstring).

    Examples
    --------
    >>> flight = synthetic_fwf_flight(rng=1)
    >>> 11_000 < flight.n_rows < 13_000
    True
    """
    if config is not None and not isinstance(config, SyntheticFlightConfig):
        raise TypeError(f"`config` must be a SyntheticFlightConfig, got {type(config).__name__}")
    cfg = config or SyntheticFlightConfig()
    gen = as_generator(rng)
    heading = float(gen.uniform(-np.pi, np.pi))
    node = cfg.node_ahead_m * np.array([np.sin(heading), np.cos(heading)])
    track, takeoff = _flight_plan(cfg, node, heading, gen)
    end = track.now[0]
    n_attempts = int(end * cfg.ranging_rate_hz)
    jitter = gen.uniform(-1e-3, 1e-3, n_attempts)
    times = np.sort(np.clip(np.arange(n_attempts) / cfg.ranging_rate_hz + jitter, 0.0, None))
    truth = track.sample(times)

    # Packet loss: random, and bursts.
    lost = gen.random(n_attempts) < cfg.packet_loss
    for start in np.flatnonzero(gen.random(n_attempts) < cfg.burst_probability):
        lost[start : start + int(gen.integers(5, 41))] = True
    kept = np.flatnonzero(~lost)

    # GPS: fixes at gps_rate_hz, each row holding the latest.
    fix_step = 1.0 / cfg.gps_rate_hz
    fix_times = np.arange(0.0, end + fix_step, fix_step)
    sigma_axis = cfg.gps_rmse_m / math.sqrt(2.0)
    gps_error = _gauss_markov(len(fix_times), fix_step, cfg.gps_correlation_s, sigma_axis, gen)
    gps_error += cfg.gps_white_m * gen.standard_normal(gps_error.shape)
    fix_truth = track.sample(fix_times)[:, :2]
    frame = EnuFrame(*cfg.origin)
    fix_lat, fix_lon = frame.to_geodetic(*(fix_truth + gps_error).T)
    fix_lat, fix_lon = np.round(fix_lat, 7), np.round(fix_lon, 7)
    fix_of_row = np.clip(np.floor(times / fix_step).astype(np.int64), 0, len(fix_times) - 1)
    lat, lon = fix_lat[fix_of_row], fix_lon[fix_of_row]
    no_fix = times < cfg.gps_no_fix_s
    lat, lon = np.where(no_fix, 0.0, lat), np.where(no_fix, 0.0, lon)

    # Barometer: bias + random-walk drift + noise, 1 cm resolution.
    step = np.diff(times, prepend=0.0)
    drift = np.cumsum(cfg.baro_drift_m_sqrt_s * np.sqrt(step) * gen.standard_normal(n_attempts))
    baro = (
        truth[:, 2] + cfg.baro_bias_m + drift + cfg.baro_noise_m * gen.standard_normal(n_attempts)
    )
    baro = np.round(baro, 2)

    # UWB: the drone's antenna at its height, the node's on the ground.
    ground = np.hypot(truth[:, 0] - node[0], truth[:, 1] - node[1])
    slant = np.hypot(ground, truth[:, 2]) + cfg.range_bias_m
    slant += cfg.range_sigma_m * gen.standard_normal(n_attempts)
    nlos = gen.random(n_attempts) < cfg.nlos_probability
    slant += np.where(nlos, gen.uniform(0.2, 1.5, n_attempts), 0.0)
    range_mm = np.maximum(np.round(slant * 1000.0), 1.0)
    failure = gen.random(n_attempts)
    range_mm = np.where(failure < cfg.zero_range_probability, 0.0, range_mm)
    range_mm = np.where(
        (failure >= cfg.zero_range_probability)
        & (failure < cfg.zero_range_probability + cfg.max_range_probability),
        65535.0,
        range_mm,
    )

    yaw = truth[:, 3] + 0.01 * gen.standard_normal(n_attempts)
    yaw = (yaw + np.pi) % (2.0 * np.pi) - np.pi
    text = fwf_log_text(
        times[kept],
        # fwf_log_text refuses the driver's 0 / 65535 codes as ranges: write them afterwards.
        np.where((range_mm[kept] == 0) | (range_mm[kept] == 65535), 1.0, range_mm[kept]) / 1e3,
        baro[kept],
        lat[kept],
        lon[kept],
        yaw[kept],
        counter=kept % 256,
        airborne=(times[kept] >= takeoff).astype(float),
        range_mm_decimals=0,
        altitude_decimals=2,
        degree_decimals=7,
    )
    lines = text.splitlines()
    for row, code in enumerate(range_mm[kept]):
        if code in (0.0, 65535.0):
            cells = lines[row].split(",")
            cells[2] = str(int(code))
            lines[row] = ",".join(cells)
    node_lat, node_lon = frame.to_geodetic(*node)
    return SyntheticFlight(
        text="\n".join(lines) + "\n",
        node_m=node,
        node_latitude_deg=float(node_lat),
        node_longitude_deg=float(node_lon),
        heading_rad=heading,
        takeoff_s=takeoff,
        track_m=truth[:, :3],
        n_rows=len(kept),
        config=cfg,
    )
