"""Way-points: where the drone was and how far the node was from there.

A way-point is the triple ``(x_d, y_d, r)`` of Niculescu et al. 2022, Sec. 3.1: the drone's
ground position and the *ground* range ``r`` to the node, the projection of the UWB slant range
``z`` measured at altitude ``a``: ``r = sqrt(z**2 - a**2)`` (Sec. 5).

Shapes are batch first: positions ``(..., N, d)`` and ranges ``(..., N)``; every leading axis is
an independent problem. ``d = 2``: ground positions and ground ranges (the paper's way-points).
``d = 3``: the drone's 3-D positions and the *slant* ranges themselves, either for a free 3-D
position (the node's height unknown) or, with ``node_height_m`` set, for the slant-domain fit of
a node at a known height: the ML estimate for slant-range noise, with no ground projection
(:mod:`uwbloc.localization.multilateration3d`). :meth:`Waypoints.localize` solves any of them.

Units: metres for every length, degrees for latitude/longitude.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
import pymap3d
from numpy.typing import ArrayLike

from uwbloc._validation import (
    FloatArray,
    as_float_array,
    check_choice,
    check_finite,
    check_nonnegative,
)
from uwbloc.localization.uncertainty import DEFAULT_RANGE_SIGMA_M

if TYPE_CHECKING:
    from uwbloc.localization.result import LocalizationResult

__all__ = ["Domain", "Waypoints", "ground_range_from_slant", "ground_range_sigma"]

ShortSlantPolicy = Literal["reject", "clip"]
#: ``"ground"``: project slant ranges to the ground (FWF Sec. 5); ``"slant"``: keep them, with
#: the drone's altitude as the third coordinate and the node at height 0.
Domain = Literal["ground", "slant"]


def ground_range_from_slant(
    slant_ranges_m: ArrayLike,
    altitude_m: ArrayLike,
    *,
    short_slant: ShortSlantPolicy = "reject",
) -> tuple[FloatArray, np.ndarray]:
    """Project UWB slant ranges onto the ground, ``r = sqrt(z**2 - a**2)`` (Sec. 5).

    Parameters
    ----------
    slant_ranges_m : array_like, shape (...)
        Slant ranges ``z`` drone -> node.
    altitude_m : array_like, broadcastable to ``slant_ranges_m``
        Drone altitude ``a`` above the node's ground plane.
    short_slant : {"reject", "clip"}
        What to do where ``z < a`` (possible only through noise, e.g. when the drone is almost
        above the node). ``"reject"`` (default) raises ``ValueError`` listing the offending
        entries; ``"clip"`` sets the ground range to 0 there and flags it in the returned mask.
        Never silently NaN.

    Returns
    -------
    ground_ranges_m : ndarray, shape (...)
    clipped : ndarray of bool, shape (...)
        True where ``z < a`` was clipped to ``r = 0``.
    """
    check_choice(short_slant, "short_slant", ("reject", "clip"))
    z = as_float_array(slant_ranges_m, "slant_ranges_m")
    a = as_float_array(altitude_m, "altitude_m")
    check_finite(z, "slant_ranges_m")
    check_finite(a, "altitude_m")
    check_nonnegative(z, "slant_ranges_m")
    check_nonnegative(a, "altitude_m")
    try:
        z, a = np.broadcast_arrays(z, a)
    except ValueError:
        raise ValueError(
            f"`altitude_m` with shape {a.shape} does not broadcast to `slant_ranges_m` "
            f"with shape {z.shape}"
        ) from None
    short = z < a
    if np.any(short) and short_slant == "reject":
        # Flat indices for a 1-D call (the common one), index tuples for a batch.
        found = np.argwhere(short)[:5].tolist()
        where = ", ".join(str(i[0] if short.ndim == 1 else tuple(i)) for i in found)
        raise ValueError(
            f"`slant_ranges_m` is shorter than `altitude_m` at {int(short.sum())} entr(y/ies) "
            f"(first at index {where}): is the altitude the drone's height above the node? Or "
            "pass short_slant='clip' to project them to r = 0"
        )
    # (z - a)(z + a) loses less precision than z**2 - a**2 when z is close to a.
    squared = np.where(short, 0.0, (z - a) * (z + a))
    return np.sqrt(squared), short


def ground_range_sigma(
    slant_ranges_m: ArrayLike,
    altitude_m: ArrayLike,
    slant_sigma_m: ArrayLike,
    altitude_sigma_m: ArrayLike = 0.0,
) -> FloatArray:
    """Standard deviation of the ground range ``r = sqrt(z**2 - a**2)`` (first order).

    ``dr/dz = z / r`` and ``dr/da = -a / r``, so for independent slant-range and altitude
    (barometer) errors ``sigma_r = sqrt((z sigma_z)**2 + (a sigma_a)**2) / r`` ([SURVEY] Eq. 4
    has the slant term; the altitude term is the same derivative with respect to ``a``). Near
    overhead (``r -> 0``) the linearisation breaks down: ``r`` is floored at
    ``hypot(sigma_z, sigma_a)``, which keeps the result finite and of the right size.

    Parameters
    ----------
    slant_ranges_m, altitude_m : array_like, broadcastable
        Slant ranges ``z`` and drone altitudes ``a`` above the node's ground (``z >= a``).
    slant_sigma_m, altitude_sigma_m : array_like, broadcastable
        Their standard deviations (``slant_sigma_m > 0``, ``altitude_sigma_m >= 0``).
    """
    z = as_float_array(slant_ranges_m, "slant_ranges_m")
    a = as_float_array(altitude_m, "altitude_m")
    sz = as_float_array(slant_sigma_m, "slant_sigma_m")
    sa = as_float_array(altitude_sigma_m, "altitude_sigma_m")
    for value, name in ((z, "slant_ranges_m"), (a, "altitude_m"), (sz, "slant_sigma_m")):
        check_finite(value, name)
    check_finite(sa, "altitude_sigma_m")
    check_nonnegative(sa, "altitude_sigma_m")
    if np.any(sz <= 0):
        raise ValueError(f"`slant_sigma_m` must be > 0; smallest value is {np.min(sz):g}")
    r = np.sqrt(np.maximum((z - a) * (z + a), 0.0))
    floor = np.hypot(sz, sa)
    return np.hypot(z * sz, a * sa) / np.maximum(r, floor)


@dataclass(frozen=True, eq=False)
class Waypoints:
    """Drone positions and ranges, batch first.

    Attributes
    ----------
    positions_m : ndarray, shape (..., N, d)
        Drone positions in a local Cartesian frame: (east, north) ground positions (``d = 2``)
        or (east, north, up) 3-D positions (``d = 3``).
    ranges_m : ndarray, shape (..., N)
        Ground ranges drone -> node (``d = 2``) or slant ranges (``d = 3``).
    sigma_m : ndarray, shape (..., N), or None
        Per-range standard deviation, if known (with the barometer's share, see
        :meth:`from_slant_ranges`).
    clipped : ndarray of bool, shape (..., N)
        True where a slant range shorter than the altitude was clipped to ``r = 0``.
    anchor_sigma_m : ndarray, shape (..., N) or (..., N, 2), or None
        Standard deviation of the positions themselves (GPS), per axis: the
        ``anchor_sigma_m`` of :func:`uwbloc.localize` (errors-in-variables).
    node_height_m : ndarray, shape (...), or None
        ``d = 3`` only: the node's known height (the slant-domain fit); None leaves it free.

    Build them from a flight with :meth:`from_slant_ranges` (x, y, altitude above the node and
    UWB slant ranges) or :meth:`from_geodetic` (GPS latitude/longitude instead of x, y), and
    solve with :meth:`localize`.

    Examples
    --------
    >>> import uwbloc
    >>> wp = uwbloc.Waypoints.from_slant_ranges(
    ...     [[0.0, 0.0], [10.0, 0.0], [5.0, 8.7]], [25.5, 25.5, 32.38], 15.0, sigma_m=0.1
    ... )
    >>> wp.ranges_m.round(2)  # ground ranges, sqrt(slant**2 - altitude**2)
    array([20.62, 20.62, 28.7 ])
    >>> wp.localize().position_m.round(1)
    array([  5., -20.])
    """

    positions_m: FloatArray
    ranges_m: FloatArray
    sigma_m: FloatArray | None = None
    clipped: np.ndarray | None = None
    anchor_sigma_m: FloatArray | None = None
    node_height_m: FloatArray | None = None

    def __post_init__(self) -> None:
        positions = as_float_array(self.positions_m, "positions_m")
        ranges = as_float_array(self.ranges_m, "ranges_m")
        if positions.ndim < 2 or positions.shape[-1] not in (2, 3):
            raise ValueError(
                f"`positions_m` must have shape (..., N, 2) or (..., N, 3), got {positions.shape}"
            )
        if ranges.shape != positions.shape[:-1]:
            raise ValueError(
                f"`ranges_m` must have shape {positions.shape[:-1]} to match `positions_m` "
                f"{positions.shape}, got {ranges.shape}"
            )
        check_finite(positions, "positions_m")
        check_finite(ranges, "ranges_m")
        check_nonnegative(ranges, "ranges_m")
        object.__setattr__(self, "positions_m", positions)
        object.__setattr__(self, "ranges_m", ranges)
        if self.sigma_m is not None:
            sigma = _broadcast(as_float_array(self.sigma_m, "sigma_m"), ranges.shape, "sigma_m")
            check_finite(sigma, "sigma_m")
            if np.any(sigma <= 0):
                raise ValueError("`sigma_m` must be > 0 everywhere")
            object.__setattr__(self, "sigma_m", np.array(sigma))
        clipped = (
            np.zeros(ranges.shape, dtype=bool)
            if self.clipped is None
            else _broadcast(np.asarray(self.clipped, dtype=bool), ranges.shape, "clipped").copy()
        )
        object.__setattr__(self, "clipped", clipped)
        if self.anchor_sigma_m is not None:
            object.__setattr__(
                self, "anchor_sigma_m", _anchor_sigma(self.anchor_sigma_m, ranges.shape)
            )
        if self.node_height_m is not None:
            if positions.shape[-1] != 3:
                raise ValueError(
                    "`node_height_m` needs 3-D `positions_m` (..., N, 3) carrying the drone's "
                    f"height, got {positions.shape}"
                )
            height = as_float_array(self.node_height_m, "node_height_m")
            try:
                height = np.broadcast_to(height, ranges.shape[:-1])
            except ValueError:
                raise ValueError(
                    f"`node_height_m` with shape {height.shape} does not broadcast to the batch "
                    f"shape {ranges.shape[:-1]}"
                ) from None
            check_finite(height, "node_height_m")
            object.__setattr__(self, "node_height_m", np.array(height))

    @property
    def n_waypoints(self) -> int:
        """Number of way-points ``N`` per problem."""
        return int(self.ranges_m.shape[-1])

    @property
    def dim(self) -> int:
        """Spatial dimension ``d`` of the positions (2: ground, 3: with the drone's height)."""
        return int(self.positions_m.shape[-1])

    @property
    def batch_shape(self) -> tuple[int, ...]:
        """Leading axes: one entry per independent problem."""
        return tuple(self.ranges_m.shape[:-1])

    def localize(self, **options: Any) -> LocalizationResult:
        """:func:`uwbloc.localize` on these way-points, with their ``sigma_m``,
        ``anchor_sigma_m`` and ``node_height_m`` unless ``options`` (its keyword arguments)
        say otherwise."""
        from uwbloc.localization.multilateration import localize

        known = {
            "sigma_m": self.sigma_m,
            "anchor_sigma_m": self.anchor_sigma_m,
            "node_height_m": self.node_height_m,
        }
        return localize(self.positions_m, self.ranges_m, **(known | options))

    @classmethod
    def from_slant_ranges(
        cls,
        positions_m: ArrayLike,
        slant_ranges_m: ArrayLike,
        altitude_m: ArrayLike,
        *,
        sigma_m: ArrayLike | None = None,
        altitude_sigma_m: ArrayLike | None = None,
        anchor_sigma_m: ArrayLike | None = None,
        short_slant: ShortSlantPolicy = "reject",
        domain: Domain = "ground",
    ) -> Waypoints:
        """Build way-points from drone ground positions, slant ranges and altitude (Sec. 5).

        ``altitude_m`` broadcasts against ``slant_ranges_m`` (shape ``(..., N)``); see
        :func:`ground_range_from_slant` for ``short_slant``. ``sigma_m`` is the standard
        deviation of the *slant* ranges and ``altitude_sigma_m`` that of the altitude (the
        barometer). ``anchor_sigma_m`` is the GPS error of the positions (per axis), kept for
        :func:`uwbloc.localize` (errors-in-variables).

        ``domain="ground"`` (default, the paper's Sec. 5): project each slant range ``z`` to
        the ground, ``r = sqrt(z^2 - a^2)``, and carry both sigmas to the ground range by
        :func:`ground_range_sigma` (``sqrt((z sigma_z)^2 + (a sigma_a)^2) / r``; the slant term
        is Eq. 4 of Betti Sorbelli & Pinotti 2018). With ``altitude_sigma_m`` alone the slant
        sigma is the DWM1000's ``DEFAULT_RANGE_SIGMA_M`` = 0.1 m.

        ``domain="slant"``: keep the slant ranges and their sigma, with positions
        ``(x, y, altitude)`` and ``node_height_m = 0`` (the altitude is the drone's height
        above the node): :meth:`localize` then fits the slant ranges directly, the ML estimate,
        which needs no floor and no ``short_slant``. The 3-D fit takes no ``altitude_sigma_m``
        or ``anchor_sigma_m`` yet (a clear error).
        """
        check_choice(domain, "domain", ("ground", "slant"))
        if domain == "slant":
            for given, name in (
                (altitude_sigma_m, "altitude_sigma_m"),
                (anchor_sigma_m, "anchor_sigma_m"),
            ):
                if given is not None:
                    raise ValueError(f"`{name}` is not supported with `domain='slant'` yet")
            return cls._slant(positions_m, slant_ranges_m, altitude_m, sigma_m)
        ground = as_float_array(positions_m, "positions_m")
        if ground.ndim < 2 or ground.shape[-1] != 2:
            raise ValueError(f"`positions_m` must have shape (..., N, 2), got {ground.shape}")
        ranges, clipped = ground_range_from_slant(
            slant_ranges_m, altitude_m, short_slant=short_slant
        )
        ground_sigma = None
        if sigma_m is not None or altitude_sigma_m is not None:
            slant_sigma = DEFAULT_RANGE_SIGMA_M if sigma_m is None else sigma_m
            baro = 0.0 if altitude_sigma_m is None else altitude_sigma_m
            try:
                ground_sigma = ground_range_sigma(slant_ranges_m, altitude_m, slant_sigma, baro)
            except ValueError as exc:
                raise ValueError(str(exc).replace("`slant_sigma_m`", "`sigma_m`")) from None
            ground_sigma = np.broadcast_to(ground_sigma, ranges.shape)
        return cls(
            ground,
            ranges,
            ground_sigma,
            clipped,
            anchor_sigma_m=None
            if anchor_sigma_m is None
            else as_float_array(anchor_sigma_m, "anchor_sigma_m"),
        )

    @classmethod
    def _slant(
        cls,
        positions_m: ArrayLike,
        slant_ranges_m: ArrayLike,
        altitude_m: ArrayLike,
        sigma_m: ArrayLike | None,
    ) -> Waypoints:
        ground = as_float_array(positions_m, "positions_m")
        z = as_float_array(slant_ranges_m, "slant_ranges_m")
        a = as_float_array(altitude_m, "altitude_m")
        check_finite(a, "altitude_m")
        check_nonnegative(a, "altitude_m")
        if ground.ndim < 2 or ground.shape[-1] != 2:
            raise ValueError(f"`positions_m` must have shape (..., N, 2), got {ground.shape}")
        try:
            a = np.broadcast_to(a, z.shape)
        except ValueError:
            raise ValueError(
                f"`altitude_m` with shape {a.shape} does not broadcast to `slant_ranges_m` "
                f"with shape {z.shape}"
            ) from None
        if z.shape != ground.shape[:-1]:
            raise ValueError(
                f"`slant_ranges_m` must have shape {ground.shape[:-1]} to match `positions_m` "
                f"{ground.shape}, got {z.shape}"
            )
        positions = np.concatenate([ground, a[..., None]], axis=-1)
        sigma = None if sigma_m is None else as_float_array(sigma_m, "sigma_m")
        return cls(positions, z, sigma, None, node_height_m=np.zeros(z.shape[:-1]))

    @classmethod
    def from_geodetic(
        cls,
        latitude_deg: ArrayLike,
        longitude_deg: ArrayLike,
        altitude_m: ArrayLike,
        slant_ranges_m: ArrayLike,
        *,
        origin: tuple[float, float, float] | None = None,
        sigma_m: ArrayLike | None = None,
        altitude_sigma_m: ArrayLike | None = None,
        anchor_sigma_m: ArrayLike | None = None,
        short_slant: ShortSlantPolicy = "reject",
        domain: Domain = "ground",
    ) -> Waypoints:
        """Build way-points from GPS latitude/longitude, altitude and slant ranges.

        Latitude/longitude go through :func:`pymap3d.geodetic2enu` (WGS-84) into a local
        east-north-up frame; the way-point is the (east, north) pair. ``altitude_m`` is the
        drone's height above the node's ground (the paper's barometer), used for the ground
        projection of the slant range, or as the third coordinate with ``domain="slant"`` (see
        :meth:`from_slant_ranges`).

        Parameters
        ----------
        latitude_deg, longitude_deg : array_like, shape (..., N)
        altitude_m : array_like, broadcastable to (..., N)
        slant_ranges_m : array_like, shape (..., N)
        origin : (lat_deg, lon_deg, height_m), optional
            Origin of the ENU frame. Default: the first way-point's latitude/longitude on the
            ground (the paper uses the take-off point, Sec. 5.2). Latitudes must lie in
            [-90, 90] and longitudes in [-180, 180] degrees (as in the CSV reader).
        sigma_m, altitude_sigma_m, anchor_sigma_m : array_like, optional
            Slant-range, barometer and GPS (per horizontal axis) standard deviations; see
            :meth:`from_slant_ranges`. FWF's GPS: a horizontal RMSE of 0.6 m.
        """
        lat = as_float_array(latitude_deg, "latitude_deg")
        lon = as_float_array(longitude_deg, "longitude_deg")
        if lat.shape != lon.shape or lat.ndim < 1:
            raise ValueError(
                f"`latitude_deg` {lat.shape} and `longitude_deg` {lon.shape} must have the "
                "same shape (..., N)"
            )
        check_finite(lat, "latitude_deg")
        check_finite(lon, "longitude_deg")
        _check_degrees(lat, lon, "`latitude_deg`", "`longitude_deg`")
        if origin is None:
            flat_lat, flat_lon = lat.reshape(-1), lon.reshape(-1)
            origin = (float(flat_lat[0]), float(flat_lon[0]), 0.0)
        point = as_float_array(origin, "origin")
        if point.shape != (3,):
            raise ValueError(f"`origin` must be (lat_deg, lon_deg, height_m), got {origin!r}")
        check_finite(point, "origin")
        _check_degrees(point[0], point[1], "`origin` latitude", "`origin` longitude")
        lat0, lon0, h0 = (float(v) for v in point)
        east, north, _ = pymap3d.geodetic2enu(lat, lon, np.full(lat.shape, h0), lat0, lon0, h0)
        positions = np.stack([np.asarray(east), np.asarray(north)], axis=-1)
        return cls.from_slant_ranges(
            positions,
            slant_ranges_m,
            altitude_m,
            sigma_m=sigma_m,
            altitude_sigma_m=altitude_sigma_m,
            anchor_sigma_m=anchor_sigma_m,
            short_slant=short_slant,
            domain=domain,
        )


def _check_degrees(lat: ArrayLike, lon: ArrayLike, lat_name: str, lon_name: str) -> None:
    """Latitudes in [-90, 90] and longitudes in [-180, 180] degrees, like the CSV reader's."""
    for values, name, limit in ((lat, lat_name, 90.0), (lon, lon_name, 180.0)):
        if np.any(np.abs(values) > limit):
            worst = float(np.max(np.abs(values)))
            raise ValueError(f"{name} must lie in [-{limit:g}, {limit:g}] degrees, got {worst:g}")


def _broadcast(value: np.ndarray, shape: tuple[int, ...], name: str) -> np.ndarray:
    try:
        return np.broadcast_to(value, shape)
    except ValueError:
        raise ValueError(
            f"`{name}` with shape {value.shape} does not broadcast to {shape}"
        ) from None


def _anchor_sigma(value: ArrayLike, ranges_shape: tuple[int, ...]) -> FloatArray:
    """``anchor_sigma_m`` checked and broadcast to (..., N) or, per axis, (..., N, 2)."""
    sigma = as_float_array(value, "anchor_sigma_m")
    check_finite(sigma, "anchor_sigma_m")
    check_nonnegative(sigma, "anchor_sigma_m")
    shape = (*ranges_shape, 2) if sigma.ndim >= 1 and sigma.shape[-1] == 2 else ranges_shape
    return np.array(_broadcast(sigma, shape, "anchor_sigma_m"))
