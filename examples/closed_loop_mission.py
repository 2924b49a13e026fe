"""A seeded closed-loop mission with faults: each node's error against the simulated truth, the
drone's own 95 % error radius (what it would search when coming back), and its energy by state.

Run: ``python examples/closed_loop_mission.py``. The same seed prints the same mission.
"""

from uwbloc.simulation.mission import FaultConfig, MissionConfig, run_mission

# Six nodes in the field, and one more placed beyond the wake-up radio's reach of the scan (a
# fault to inject): it must be reported as not found, never dropped - so seven nodes print.
config = MissionConfig(
    area_m=(60.0, 60.0),
    n_nodes=6,
    faults=FaultConfig(uwb_frame_loss=0.1, wur_beacon_loss=0.05, out_of_range_nodes=1),
)
report = run_mission(config, rng=7)
width = max(len(node.status) for node in report.nodes)
for node in report.nodes:
    error = "-" if node.error_m is None else f"{node.error_m:.2f} m"
    radius = "-" if node.uncertainty_95_m is None else f"{node.uncertainty_95_m:.2f} m"
    states = ", ".join(f"{k} {v:.1f}" for k, v in node.energy_by_state_mj.items())
    print(
        f"node {node.id}: {node.status:<{width}} error {error:>7} (95 % radius {radius:>6})  "
        f"energy {node.energy_mj:6.1f} mJ "
        f"({states}); data {node.data_delivered_bytes}/{node.data_collected_bytes} B"
    )
print({k: round(v, 2) if isinstance(v, float) else v for k, v in report.totals().items()})
