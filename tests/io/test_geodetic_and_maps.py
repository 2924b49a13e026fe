"""ENU frames, GeoJSON (RFC 7946) and QGroundControl plans."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from tests.io.formats import check_geojson, check_qgc_plan, features_by_role
from uwbloc.io.geodetic import DEFAULT_ORIGIN, EnuFrame
from uwbloc.io.geojson import (
    ellipse_ring_m,
    feature,
    feature_collection,
    mission_features,
    plan_features,
    write_geojson,
)
from uwbloc.io.qgc_plan import MAV_CMD_NAV_TAKEOFF, MAV_CMD_NAV_WAYPOINT, qgc_plan, write_qgc_plan
from uwbloc.planning.deployment import SurveyScenario
from uwbloc.planning.mission_evaluation import plan_for
from uwbloc.simulation.mission import MissionConfig, run_mission

# Round trip metres -> degrees -> metres through pymap3d: float64 rounding only.
ROUND_TRIP_ATOL_M = 1e-6
# GeoJSON writes 1e-7 deg: at most 1.1 cm of latitude, less of longitude.
GEOJSON_RESOLUTION_M = 0.012
METRES_PER_DEG_LAT = 111_132.0


@given(
    lat=st.floats(-85, 85),
    lon=st.floats(-180, 180),
    east=st.floats(-2000, 2000),
    north=st.floats(-2000, 2000),
)
def test_enu_round_trip(lat, lon, east, north):
    frame = EnuFrame(lat, lon)
    back = frame.to_enu(*frame.to_geodetic(east, north))
    np.testing.assert_allclose(back, [east, north], atol=ROUND_TRIP_ATOL_M)


def test_enu_east_is_longitude_north_is_latitude():
    frame = EnuFrame(*DEFAULT_ORIGIN)
    lat_e, lon_e = frame.to_geodetic(100.0, 0.0)
    lat_n, lon_n = frame.to_geodetic(0.0, 100.0)
    assert lon_e > frame.longitude_deg and abs(lat_e - frame.latitude_deg) < 1e-5
    assert lat_n > frame.latitude_deg and abs(lon_n - frame.longitude_deg) < 1e-12
    assert (lat_n - frame.latitude_deg) * METRES_PER_DEG_LAT == pytest.approx(100.0, rel=0.01)


@pytest.mark.parametrize(
    "text,match",
    [
        ("47.3", "must look like"),
        ("a,b", "must look like"),
        ("nan,8", "must look like"),
        ("91,8", "latitude must lie in"),
        ("47,181", "longitude must lie in"),
    ],
)
def test_origin_text_errors(text, match):
    with pytest.raises(ValueError, match=match):
        EnuFrame.from_text(text)


def test_origin_text_parses_height():
    assert EnuFrame.from_text(" 46.5, 6.6 ,450").origin == (46.5, 6.6, 450.0)


def test_frame_validates():
    with pytest.raises(ValueError, match="`latitude_deg`"):
        EnuFrame(95.0, 0.0)
    with pytest.raises(TypeError, match="`longitude_deg`"):
        EnuFrame(0.0, "8")  # type: ignore[arg-type]


def test_ellipse_ring_is_the_95_percent_contour():
    cov = np.array([[4.0, 1.0], [1.0, 2.0]])
    ring = ellipse_ring_m([10.0, -3.0], cov)
    assert ring is not None and np.array_equal(ring[0], ring[-1])
    d = ring[:-1] - [10.0, -3.0]
    mahalanobis2 = np.einsum("ni,ij,nj->n", d, np.linalg.inv(cov), d)
    # chi-square with 2 degrees of freedom: P(X <= q) = 1 - exp(-q/2) = 0.95.
    np.testing.assert_allclose(mahalanobis2, -2 * math.log(0.05), rtol=1e-12)
    assert ellipse_ring_m([0, 0], np.full((2, 2), np.inf)) is None


def test_polygon_is_closed_and_counterclockwise_even_from_a_clockwise_ring(tmp_path):
    frame = EnuFrame(*DEFAULT_ORIGIN)
    clockwise = [[0, 0], [0, 10], [10, 10], [10, 0]]
    fc = feature_collection([feature("Polygon", frame, clockwise, role="area")])
    path = write_geojson(tmp_path / "a.geojson", fc)
    doc = check_geojson(path)
    ring = doc["features"][0]["geometry"]["coordinates"][0]
    assert len(ring) == 5 and ring[0] == ring[-1]


def test_non_finite_properties_become_null(tmp_path):
    frame = EnuFrame(*DEFAULT_ORIGIN)
    fc = feature_collection(
        [feature("Point", frame, [1, 2], error_m=float("nan"), cov=np.array([np.inf, 1.0]))]
    )
    doc = check_geojson(write_geojson(tmp_path / "p.geojson", fc))
    assert doc["features"][0]["properties"] == {"error_m": None, "cov": [None, 1.0]}


def test_feature_rejects_bad_geometry():
    frame = EnuFrame(*DEFAULT_ORIGIN)
    with pytest.raises(ValueError, match="LineString needs at least 2"):
        feature("LineString", frame, [[0, 0]])
    with pytest.raises(ValueError, match="`kind`"):
        feature("Circle", frame, [0, 0])


def test_mission_geojson_has_every_node_in_lon_lat_order(tmp_path):
    report = run_mission(MissionConfig(n_nodes=3), rng=3)
    frame = EnuFrame(46.5, 6.6)
    doc = check_geojson(
        write_geojson(tmp_path / "m.geojson", feature_collection(mission_features(report, frame)))
    )
    nodes = features_by_role(doc, "node")
    assert [f["properties"]["id"] for f in nodes] == [n.id for n in report.nodes]
    for f, n in zip(nodes, report.nodes, strict=True):
        lon, lat = f["geometry"]["coordinates"]
        east, north = frame.to_enu(lat, lon)
        assert math.hypot(east - n.true_position_m[0], north - n.true_position_m[1]) < (
            GEOJSON_RESOLUTION_M
        )
        assert 6.5 < lon < 6.7 and 46.4 < lat < 46.6  # longitude first
    estimates = features_by_role(doc, "estimate")
    assert len(estimates) == report.nodes_found
    found = {n.id: n for n in report.nodes if n.found}
    for f in estimates:
        assert f["properties"]["uncertainty_95_m"] == found[f["properties"]["id"]].uncertainty_95_m
    assert len(features_by_role(doc, "path")) == 1


def test_plan_geojson_and_qgc_plan(tmp_path):
    scenario = SurveyScenario(area_m=(200.0, 200.0), altitude_m=20.0)
    plan = plan_for("dir", scenario)
    frame = EnuFrame(46.5, 6.6)
    doc = check_geojson(
        write_geojson(
            tmp_path / "p.geojson",
            feature_collection(plan_features(plan, frame, scenario.area_m)),
        )
    )
    (wps,) = features_by_role(doc, "waypoints")
    assert len(wps["geometry"]["coordinates"]) == plan.n_waypoints
    qgc = check_qgc_plan(write_qgc_plan(tmp_path / "p.plan", qgc_plan(plan.path_m, 20.0, frame)))
    items = qgc["mission"]["items"]
    assert items[0]["command"] == MAV_CMD_NAV_TAKEOFF
    assert {i["command"] for i in items[1:]} == {MAV_CMD_NAV_WAYPOINT}
    assert all(i["Altitude"] == 20.0 and i["frame"] == 3 for i in items)
    # One waypoint per distinct path vertex, in flight order, at the vertex's position.
    vertices = plan.path_m[np.r_[True, np.any(np.diff(plan.path_m, axis=0) != 0, axis=1)]]
    assert len(items) == len(vertices) + 1
    lat, lon = np.array([i["params"][4:6] for i in items[1:]]).T
    east, north = frame.to_enu(lat, lon)
    np.testing.assert_allclose(np.stack([east, north], 1), vertices, atol=GEOJSON_RESOLUTION_M)
    assert qgc["mission"]["plannedHomePosition"][:2] == [46.5, 6.6]


def test_qgc_plan_errors():
    frame = EnuFrame(*DEFAULT_ORIGIN)
    with pytest.raises(ValueError, match="`path_m`"):
        qgc_plan(np.zeros((0, 2)), 20.0, frame)
    with pytest.raises(ValueError, match="`altitude_m`"):
        qgc_plan(np.zeros((2, 2)), -1.0, frame)
    with pytest.raises(ValueError, match="at most 65535"):
        qgc_plan(np.arange(140000.0).reshape(-1, 2), 20.0, frame)
    plan = qgc_plan([[0, 0], [10, 0]], 15.0, frame, takeoff=False)
    assert [i["command"] for i in plan["mission"]["items"]] == [16, 16]
    json.dumps(plan, allow_nan=False)
