"""The closed-loop mission of FWF Sec. 5.2, simulated on SimPy.

The drone scans the area in a lawnmower pattern (line spacing below the wake-up radio's range),
sending addressed RANGE beacons round-robin to the nodes it has not served, within the beacon
duty-cycle limit. A node whose WUR hears its beacon wakes its DW1000 and ranges (DS-TWR). The
drone keeps ranging it along the line, plans the fewest new way-points that reach the required
alpha sum for every position consistent with those ranges (or flies the paper's equilateral
triangle, Eq. 4 and its wide-angle form), localises the node from all of them (each range weighted
by its sigma), accepts the fix only through the sanity gates, flies above it, downloads its data
over UWB (6.8 Mbps, cumulative ACKs, retransmissions) and sends DONE; then it resumes the scan.
Nodes not served are retried with back-off and revisited after the scan, up to ``max_attempts``;
the drone flies home before its endurance runs out. The steps are in
:mod:`uwbloc.simulation._scan` (passes), :mod:`uwbloc.simulation._service` (one node),
:mod:`uwbloc.simulation._gates` and :mod:`uwbloc.simulation._waypoint_planner`.

Every exchange, beacon and frame is a SimPy event with its DW1000/CC1200 timing; losses, range
errors, GPS drift and barometer noise, clock offsets and battery faults are drawn from the
mission's seeded generator. The node's energy is its simulated time per state and activity times
the power of its hardware profile. Nothing a node collected is dropped: bytes are either stored by
the drone (de-duplicated by sequence number) or still held by the node, and every node is
reported, found or not, with its attempts and the reason it was not served.
"""

from __future__ import annotations

import time as wallclock
from collections.abc import Callable

import simpy

from uwbloc._validation import RngLike, as_generator
from uwbloc.hardware.node_protocol import ProtocolError
from uwbloc.simulation._drone_process import DroneProcess
from uwbloc.simulation._scan import run_passes
from uwbloc.simulation.config import FaultConfig, MissionConfig
from uwbloc.simulation.report import MissionReport, NodeReport, build_report

__all__ = ["FaultConfig", "MissionConfig", "MissionReport", "NodeReport", "run_mission"]


class _CountingEnvironment(simpy.Environment):
    """A SimPy environment that counts the events it processes."""

    def __init__(self) -> None:
        super().__init__()
        self.processed = 0

    def step(self) -> None:
        self.processed += 1
        super().step()


def run_mission(
    config: MissionConfig | None = None,
    rng: RngLike = None,
    *,
    progress: Callable[[int, int], None] | None = None,
) -> MissionReport:
    """Simulate one closed-loop mission; every random draw comes from ``rng``.

    Parameters
    ----------
    config : MissionConfig, optional
        The mission (default: the paper's 40 x 40 m field, five nodes).
    rng : numpy.random.Generator, int or None
    progress : callable(done, total), optional
        Called as nodes are served (or given up on): ``done`` of ``total`` nodes, for a progress
        display (the library's progress convention). The simulation never prints.

    Returns
    -------
    MissionReport
        ``nodes``: one :class:`NodeReport` per node (``status``, ``error_m``, ``alpha_sum_deg``,
        ``energy_mj``, data collected/delivered/held, ``attempts``, ``reason``); ``path_m``,
        ``duration_s``, ``flight_distance_m``, the beacon duty cycle, ``ranging_records``;
        ``totals()`` and ``as_dict()`` (what ``uwbloc mission --json`` prints).

    Examples
    --------
    >>> import uwbloc
    >>> report = uwbloc.run_mission(rng=2022)  # the paper's scenario, as `uwbloc mission`
    >>> [node.status for node in report.nodes].count("delivered"), len(report.nodes)
    (5, 5)
    """
    cfg = config or MissionConfig()
    if not isinstance(cfg, MissionConfig):
        raise TypeError(f"`config` must be a MissionConfig, got {type(cfg).__name__}")
    if progress is not None and not callable(progress):
        raise TypeError("`progress` must be callable")
    start = wallclock.perf_counter()
    env = _CountingEnvironment()
    mission = DroneProcess(cfg, as_generator(rng), env, progress)
    done = mission.env.process(run_passes(mission))
    try:
        mission.env.run(until=done)
    except ProtocolError:  # pragma: no cover - a bug, surfaced loudly
        raise
    if progress is not None:
        progress(len(mission.nodes), len(mission.nodes))
    return build_report(mission, env.processed, wallclock.perf_counter() - start)
