"""Input and output (layer 5): way-point files, flight logs, maps (GeoJSON, QGroundControl).

Imports :mod:`uwbloc.simulation` and below.
"""

from uwbloc.io.flight_log import (
    DEFAULT_TAKEOFF_ALTITUDE_M,
    MAX_GROUND_BIAS_M,
    MAX_GROUND_SPEED_M_S,
    MAX_LOG_ROWS,
    FlightLog,
    detect_takeoff,
    read_flight_log,
)
from uwbloc.io.flight_log_csv import read_flight_log_csv
from uwbloc.io.flight_waypoints import LogWaypoints, log_track_m, log_waypoints
from uwbloc.io.fwf_log import (
    FWF_COLUMNS,
    fwf_log_text,
    mission_fwf_logs,
    read_fwf_log,
    write_fwf_log,
)
from uwbloc.io.geodetic import DEFAULT_ORIGIN, EnuFrame
from uwbloc.io.geojson import (
    ellipse_ring_m,
    feature,
    feature_collection,
    mission_features,
    plan_features,
    write_geojson,
)
from uwbloc.io.qgc_plan import qgc_plan, write_qgc_plan
from uwbloc.io.waypoint_csv import LAYOUTS, read_waypoints_csv

__all__ = [
    "DEFAULT_ORIGIN",
    "DEFAULT_TAKEOFF_ALTITUDE_M",
    "FWF_COLUMNS",
    "LAYOUTS",
    "MAX_GROUND_BIAS_M",
    "MAX_GROUND_SPEED_M_S",
    "MAX_LOG_ROWS",
    "EnuFrame",
    "FlightLog",
    "LogWaypoints",
    "detect_takeoff",
    "ellipse_ring_m",
    "feature",
    "feature_collection",
    "fwf_log_text",
    "log_track_m",
    "log_waypoints",
    "mission_features",
    "mission_fwf_logs",
    "plan_features",
    "qgc_plan",
    "read_flight_log",
    "read_flight_log_csv",
    "read_fwf_log",
    "read_waypoints_csv",
    "write_fwf_log",
    "write_geojson",
    "write_qgc_plan",
]
