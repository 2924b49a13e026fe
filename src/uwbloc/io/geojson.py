"""GeoJSON (RFC 7946) output: estimates with their error ellipses, paths, way-points, nodes.

Every position leaves as WGS-84 ``[longitude, latitude]`` (RFC 7946 Sec. 3.1.1: longitude
first), rounded to :data:`COORDINATE_DECIMALS` decimals (1e-7 deg, about 1 cm, the resolution of
a u-blox GPS fix; RFC 7946 Sec. 11.2 asks for no more precision than the data has). A
:class:`~uwbloc.io.geodetic.EnuFrame` converts uwbloc's east/north metres. Polygons (error
ellipses, areas) are closed rings wound counterclockwise (the right-hand rule of Sec. 3.1.6).
No ``crs`` member is written (removed by RFC 7946); non-finite property values become ``null``.

The builders return plain ``dict`` features; :func:`feature_collection` wraps them and
:func:`write_geojson` writes the collection atomically.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from uwbloc._validation import as_float_array
from uwbloc.io.atomic import atomic_write_text
from uwbloc.io.geodetic import EnuFrame
from uwbloc.planning.flight_plan import FlightPlan
from uwbloc.simulation.report import MissionReport

__all__ = [
    "COORDINATE_DECIMALS",
    "ellipse_ring_m",
    "feature",
    "feature_collection",
    "geojson_text",
    "mission_features",
    "plan_features",
    "write_geojson",
]

#: Decimals of degrees written (1e-7 deg = 1.1 cm of latitude).
COORDINATE_DECIMALS = 7
#: Vertices of an ellipse polygon (before closing the ring).
ELLIPSE_VERTICES = 72


def _positions(frame: EnuFrame, points_m: ArrayLike) -> list[list[float]]:
    pts = as_float_array(points_m, "points_m").reshape(-1, 2)
    lat, lon = frame.to_geodetic(pts[:, 0], pts[:, 1])
    lon_r = np.round(np.atleast_1d(lon), COORDINATE_DECIMALS)
    lat_r = np.round(np.atleast_1d(lat), COORDINATE_DECIMALS)
    return [[float(x), float(y)] for x, y in zip(lon_r, lat_r, strict=True)]


def _clean(value: Any) -> Any:
    """JSON-ready property values: numpy to Python, NaN/inf to None."""
    if isinstance(value, Mapping):
        return {str(k): _clean(v) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        return _clean(value.tolist())
    if isinstance(value, list | tuple):
        return [_clean(v) for v in value]
    if isinstance(value, np.generic):
        return _clean(value.item())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def feature(kind: str, frame: EnuFrame, points_m: ArrayLike, **properties: Any) -> dict[str, Any]:
    """One GeoJSON Feature from ENU metres.

    Parameters
    ----------
    kind : {"Point", "MultiPoint", "LineString", "Polygon"}
        Geometry type. A Point takes shape (2,); MultiPoint and LineString (K, 2); a Polygon one
        exterior ring (K, 2), closed here if it is not already and wound counterclockwise.
    frame : EnuFrame
        Origin of the metres.
    points_m : array_like
        East, north in metres.
    **properties
        The feature's properties (numpy values converted, non-finite values written as null).
    """
    if kind == "Point":
        geometry: dict[str, Any] = {"type": "Point", "coordinates": _positions(frame, points_m)[0]}
    elif kind in ("MultiPoint", "LineString"):
        coords = _positions(frame, points_m)
        if kind == "LineString" and len(coords) < 2:
            raise ValueError("a LineString needs at least 2 positions (RFC 7946 Sec. 3.1.4)")
        geometry = {"type": kind, "coordinates": coords}
    elif kind == "Polygon":
        ring = as_float_array(points_m, "points_m").reshape(-1, 2)
        if not np.array_equal(ring[0], ring[-1]):
            ring = np.vstack([ring, ring[:1]])
        if len(ring) < 4:
            raise ValueError("a Polygon ring needs at least 4 positions (RFC 7946 Sec. 3.1.6)")
        # Shoelace: a negative signed area is a clockwise ring; reverse it (right-hand rule).
        x, y = ring[:, 0], ring[:, 1]
        if float(np.dot(x[:-1], y[1:]) - np.dot(x[1:], y[:-1])) < 0:
            ring = ring[::-1]
        coords = _positions(frame, ring)
        coords[-1] = list(coords[0])  # identical first and last positions (Sec. 3.1.6)
        geometry = {"type": "Polygon", "coordinates": [coords]}
    else:
        raise ValueError(
            f"`kind` must be 'Point', 'MultiPoint', 'LineString' or 'Polygon'; got {kind!r}"
        )
    return {"type": "Feature", "geometry": geometry, "properties": _clean(properties)}


def ellipse_ring_m(
    centre_m: ArrayLike, covariance_m2: ArrayLike, *, probability: float = 0.95
) -> np.ndarray | None:
    """The ``probability`` contour of a 2-D Gaussian, shape (ELLIPSE_VERTICES + 1, 2), closed.

    For two degrees of freedom the chi-square quantile is ``-2 ln(1 - p)`` (5.991 for 95 %), so
    the ring is ``centre + sqrt(-2 ln(1 - p)) L u`` for unit vectors ``u`` and ``L L^T`` the
    covariance. Returns None when the covariance is not finite and positive semi-definite (the
    geometry gave no information in some direction: there is no ellipse to draw).
    """
    if not 0 < probability < 1:
        raise ValueError(f"`probability` must lie in (0, 1), got {probability}")
    centre = as_float_array(centre_m, "centre_m").reshape(2)
    cov = as_float_array(covariance_m2, "covariance_m2").reshape(2, 2)
    if not (np.all(np.isfinite(cov)) and np.all(np.isfinite(centre))):
        return None
    values, vectors = np.linalg.eigh(0.5 * (cov + cov.T))
    if values[0] < -1e-12 * max(abs(values[1]), 1e-300):
        return None
    scale = math.sqrt(-2.0 * math.log1p(-probability))
    t = np.linspace(0.0, 2.0 * np.pi, ELLIPSE_VERTICES, endpoint=False)
    unit = np.stack([np.cos(t), np.sin(t)], axis=1)
    axes = vectors * (scale * np.sqrt(np.maximum(values, 0.0)))
    ring = centre + unit @ axes.T
    return np.vstack([ring, ring[:1]])


def feature_collection(features: Iterable[Mapping[str, Any]], **members: Any) -> dict[str, Any]:
    """A FeatureCollection; ``members`` are extra top-level (foreign) members, e.g. a title."""
    return {"type": "FeatureCollection", **_clean(members), "features": list(features)}


def geojson_text(collection: Mapping[str, Any]) -> str:
    """The collection as JSON text (strict: a NaN anywhere is a bug, not an extension)."""
    return json.dumps(collection, allow_nan=False) + "\n"


def write_geojson(path: str | os.PathLike[str], collection: Mapping[str, Any]) -> Path:
    """Write ``collection`` to ``path`` atomically (UTF-8 JSON text, RFC 7946)."""
    return atomic_write_text(path, geojson_text(collection))


def _area_ring(area_m: Sequence[float]) -> np.ndarray:
    qx, qy = (float(v) for v in area_m)
    return np.array([[0.0, 0.0], [qx, 0.0], [qx, qy], [0.0, qy], [0.0, 0.0]])


def mission_features(report: MissionReport, frame: EnuFrame) -> list[dict[str, Any]]:
    """Features of a simulated mission: area, flown path, each node's truth and estimate.

    Every node is written, found or not (``found`` and ``status`` say which); an estimate
    carries its error against the simulated truth.
    """
    features = [
        feature("Polygon", frame, _area_ring(report.config.area_m), role="area"),
    ]
    if len(report.path_m) >= 2:
        features.append(
            feature(
                "LineString",
                frame,
                report.path_m,
                role="path",
                flight_distance_m=report.flight_distance_m,
            )
        )
    for node in report.nodes:
        features.append(
            feature(
                "Point",
                frame,
                node.true_position_m,
                role="node",
                id=node.id,
                found=node.found,
                status=node.status,
            )
        )
        if node.estimated_position_m is not None:
            features.append(
                feature(
                    "Point",
                    frame,
                    node.estimated_position_m,
                    role="estimate",
                    id=node.id,
                    error_m=node.error_m,
                    uncertainty_95_m=node.uncertainty_95_m,
                    alpha_sum_deg=node.alpha_sum_deg,
                )
            )
    return features


def plan_features(
    plan: FlightPlan, frame: EnuFrame, area_m: Sequence[float]
) -> list[dict[str, Any]]:
    """Features of a static flight plan: the area, the path and the beacon way-points."""
    features = [feature("Polygon", frame, _area_ring(area_m), role="area")]
    if len(plan.path_m) >= 2:
        features.append(
            feature("LineString", frame, plan.path_m, role="path", length_m=plan.length_m)
        )
    features.append(
        feature(
            "MultiPoint",
            frame,
            plan.waypoints_m,
            role="waypoints",
            planner=plan.planner,
            n_waypoints=plan.n_waypoints,
        )
    )
    return features
