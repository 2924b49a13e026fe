"""Localise one node from three UWB slant ranges taken at 15 m altitude (FWF Sec. 5).

Run: ``python examples/localize_single_node.py``. Seeded: prints the same numbers every run.
"""

import numpy as np

import uwbloc

rng = np.random.default_rng(7)
node = np.array([5.0, -20.0])  # FWF Sec. 6's altitude experiment
waypoints_xy = np.array([[0.0, 0.0], [10.0, 0.0], [5.0, 8.7]])
altitude_m = 15.0
slant = np.sqrt(np.sum((waypoints_xy - node) ** 2, axis=1) + altitude_m**2)
slant += rng.normal(0.0, 0.1, size=slant.shape)  # DWM1000 precision

wp = uwbloc.Waypoints.from_slant_ranges(waypoints_xy, slant, altitude_m, sigma_m=0.1)
for method in ("newton", "paper", "rbmml"):
    res = uwbloc.localize(wp.positions_m, wp.ranges_m, method=method, sigma_m=wp.sigma_m)
    error = np.linalg.norm(res.position_m - node)
    print(
        f"{method:7s} estimate {np.round(res.position_m, 3)}  error {error:.3f} m  "
        f"CRLB {float(res.crlb_m):.3f} m  {res.message}"
    )
