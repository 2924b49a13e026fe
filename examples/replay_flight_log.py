"""Flight logs: simulate a mission, write its FWF-format logs, replay them, write the maps.

Run: ``python examples/replay_flight_log.py [DIR]`` (default: a new temporary folder). It

1. flies a seeded simulated mission and writes one FWF-format flight log per node, as a real
   localisation unit would have logged it (lat/lon from an origin, barometric altitude, ranges);
2. replays each log with the way-points the simulated drone used (``select="marked"``): the
   replay reproduces the drone's own fix (to a fraction of a millimetre);
3. generates the synthetic 4-minute FWF-format flight over one node (1.1 m ahead of the drone
   at take-off, GPS drift, barometer bias, a -0.5 m range bias, packet losses) and replays it
   the way FWF analysed its field flight: the whole-flight estimate and the policy's windows;
4. writes the mission and replay maps (GeoJSON for any GIS, a PNG) into DIR.

The same seeds print the same numbers. The synthetic flight is *not* FWF's field data.
"""

import sys
import tempfile

import numpy as np

from uwbloc.experiments import replay_features, replay_flight, synthetic_fwf_flight
from uwbloc.io import (
    EnuFrame,
    feature_collection,
    mission_features,
    mission_fwf_logs,
    read_flight_log,
    write_fwf_log,
    write_geojson,
)
from uwbloc.io.atomic import atomic_write_bytes, prepare_output_dir
from uwbloc.plot import figure_png, replay_figure
from uwbloc.simulation import MissionConfig, run_mission

out = prepare_output_dir(sys.argv[1] if len(sys.argv) > 1 else tempfile.mkdtemp())
origin = EnuFrame(47.3769, 8.5417)  # where the field's (0, 0) corner is: pick your own

# 1-2. A simulated mission, its logs, and their replay.
report = run_mission(MissionConfig(n_nodes=4), rng=11)
write_geojson(out / "mission.geojson", feature_collection(mission_features(report, origin)))
for node_id, text in mission_fwf_logs(report, origin).items():
    node = report.nodes[node_id]
    log = read_flight_log(write_fwf_log(out / f"node_{node_id}.csv", text))
    if not node.found:
        print(f"node {node_id}: {log.n_rows} ranges logged, not localised by the drone")
        continue
    replay = replay_flight(log, select="marked")
    east, north = origin.to_enu(replay.latitude_deg, replay.longitude_deg)
    gap_mm = 1e3 * np.hypot(
        east - node.estimated_position_m[0], north - node.estimated_position_m[1]
    )
    print(
        f"node {node_id}: {log.n_rows} ranges logged; replay of its {replay.waypoints.n_waypoints} "
        f"way-points at lat {replay.latitude_deg:.7f}, lon {replay.longitude_deg:.7f} "
        f"({gap_mm:.3f} mm from the drone's fix, {node.error_m:.2f} m from the truth)"
    )

# 3. The synthetic field flight, replayed as FWF analysed theirs.
flight = synthetic_fwf_flight(rng=2022)
log = read_flight_log(flight.write(out / "synthetic_flight.csv"))
replay = replay_flight(log, truth_ahead_m=1.1)
summary = replay.as_dict(windows=False)
print(
    f"synthetic flight: {log.n_rows} rows, {sum(log.dropped_rows.values())} dropped, "
    f"{log.lost_packets} packets lost, {replay.waypoints.n_waypoints} way-points, "
    f"range bias {replay.range_bias_m:+.2f} m"
)
print(
    f"whole flight: error {replay.error_m:.2f} m (truth inside the 95 % ellipse: "
    f"{replay.inside_95}); {replay.n_windows} windows, median error "
    f"{summary['window_summary']['median_error_m']:.2f} m, truth inside the 95 % ellipse in "
    f"{100 * summary['window_summary']['inside_95']:.0f} %"
)
for row in replay.error_table():
    if row["n_windows"]:
        print(
            f"  alpha sum {row['alpha_sum_deg']:>7} deg: {row['n_windows']:4d} windows, "
            f"median error {row['median_error_m']:.2f} m"
        )

# 4. The replay's maps.
write_geojson(out / "replay.geojson", feature_collection(replay_features(replay)))
atomic_write_bytes(out / "replay.png", figure_png(replay_figure(replay)))
print("wrote " + ", ".join(sorted(p.name for p in out.iterdir())))
print(f"in {out}", file=sys.stderr)  # stderr: a temporary folder's name changes every run
