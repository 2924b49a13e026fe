"""Issue 12 for the simulation: every config field checked at construction, named in the error;
documented size limits refuse absurd missions and sessions instead of running for minutes."""

import math

import pytest

from uwbloc.simulation.config import (
    MAX_AREA_SIDE_M,
    MAX_DATA_BYTES,
    MAX_NODES,
    FaultConfig,
    MissionConfig,
)
from uwbloc.simulation.energy_session import MAX_SESSION_WAYPOINTS, simulate_session

NAN = float("nan")


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (dict(poll_window_s=-1.0), "`poll_window_s` must be finite and > 0"),  # looped forever
        (dict(speed_m_s=1e-6), r"`speed_m_s` must lie in \[0.1, 20\]"),  # ran > 60 s
        (dict(battery_j=NAN), "`battery_j` must be finite"),
        (dict(node_positions_m=((1.0, NAN),)), "`node_positions_m` must be finite"),
        (dict(node_positions_m=((1.0, 2.0, 3.0),)), r"`node_positions_m` must have shape"),
        (dict(area_m=(1e9, 1e9)), "`area_m` sides must be <="),  # MemoryError before
        (dict(area_m=(NAN, NAN)), "`area_m` must be finite"),
        (dict(area_m=(0.0, 10.0)), "`area_m` must be finite and > 0"),
        (dict(area_m=(-5.0, 10.0)), "`area_m` must be finite and > 0"),
        (dict(area_m=5.0), "`area_m` must be a pair"),
        (dict(n_nodes=MAX_NODES + 1), f"`n_nodes` must be <= {MAX_NODES}"),
        (dict(n_nodes=-1), "`n_nodes` must be >= 0"),
        (dict(n_nodes=True), "`n_nodes` must be an integer"),
        (dict(data_bytes=MAX_DATA_BYTES + 1), "`data_bytes` must be <="),
        (dict(alpha_sum_deg=60.0), r"`alpha_sum_deg` must lie in \(0, 60\)"),
        (dict(alpha_sum_deg=0.0), "`alpha_sum_deg` must be finite and > 0"),
        (dict(altitude_m=40.0), "`altitude_m`"),
        (dict(scan_spacing_m=40.0), "`scan_spacing_m`"),
        (dict(area_m=(MAX_AREA_SIDE_M, 10.0), scan_spacing_m=1.0), "lawnmower lines"),
        (dict(max_attempts=0), "`max_attempts` must be >= 1"),
        (dict(retry_backoff_s=-0.1), "`retry_backoff_s`"),
        (dict(duty_cycle_limit=0.0), "`duty_cycle_limit` must be > 0"),
        (dict(duty_cycle_limit=1.5), "`duty_cycle_limit` must be a probability"),
        (dict(endurance_s=math.inf), r"`endurance_s` must be finite"),
        (dict(endurance_s=1e9), r"`endurance_s` must lie in"),
        (dict(method="magic"), "`method` must be one of"),
        (dict(hardware="lab"), "`hardware` must be one of"),
        (dict(node_sleep="yes"), "`node_sleep` must be True or False"),
        (dict(gps_tau_s=-1.0), "`gps_tau_s`"),
        (dict(ranging_attempts=0), "`ranging_attempts` must be >= 1"),
        (dict(faults="none"), "`faults` must be a FaultConfig"),
    ],
)
def test_mission_config_rejects_bad_fields(kwargs, message):
    with pytest.raises((ValueError, TypeError), match=message):
        MissionConfig(**kwargs)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (dict(uwb_frame_loss=1.5), "`uwb_frame_loss` must be a probability"),
        (dict(wur_beacon_loss=NAN), "`wur_beacon_loss` must be finite"),
        (dict(bursty=1), "`bursty` must be True or False"),
        (dict(out_of_range_nodes=-1), "`out_of_range_nodes` must be >= 0"),
    ],
)
def test_fault_config_rejects_bad_fields(kwargs, message):
    with pytest.raises((ValueError, TypeError), match=message):
        FaultConfig(**kwargs)


def test_valid_configs_are_normalised():
    config = MissionConfig(area_m=[30, 20], node_positions_m=[[1, 2], [3, 4]], hardware="datasheet")
    assert config.area_m == (30.0, 20.0)
    assert config.node_positions_m == ((1.0, 2.0), (3.0, 4.0))
    assert config.profile.name == "datasheet"


def test_session_limits():
    with pytest.raises(ValueError, match=f"`n_waypoints` must be <= {MAX_SESSION_WAYPOINTS}"):
        simulate_session(MAX_SESSION_WAYPOINTS + 1, 100)
    with pytest.raises(ValueError, match="`packet_bytes` must be <="):
        simulate_session(3, MAX_DATA_BYTES + 1)
    with pytest.raises(ValueError, match="`listen_s` must be <="):
        simulate_session(3, 100, listen_s=1e12)


def test_large_packets_are_downloaded_to_the_end():
    """Issue 12: packets of 3 MB and more all gave 1707.55 mJ - a fixed 5 s wait ended the
    simulation mid-transfer. Every byte is now delivered and the energy grows with the size."""
    three = simulate_session(3, 3_000_000)
    four = simulate_session(3, 4_000_000)
    assert three.data_delivered_bytes == 3_000_000 and four.data_delivered_bytes == 4_000_000
    per_byte = (four.node_energy_mj - three.node_energy_mj) / 1_000_000
    one = simulate_session(3, 1_000_000)
    assert per_byte == pytest.approx((three.node_energy_mj - one.node_energy_mj) / 2e6, rel=1e-3)


def test_a_flat_battery_is_reported():
    """Issue 12: ``--waypoints 20000`` ran the battery flat and said nothing."""
    session = simulate_session(1000, 100, battery_j=2.0)
    assert session.battery_depleted
    assert session.ranges_received < 1000 and session.data_delivered_bytes == 0
    assert session.node_energy_mj < 2000.0
    assert not simulate_session(3, 100).battery_depleted


def test_an_empty_node_list_is_zero_nodes():
    assert MissionConfig(node_positions_m=[]).node_count() == 0


def test_a_spacing_no_altitude_can_serve_says_to_space_the_lines_closer():
    """`--spacing 35` advised "fly lower (below 0.0 m at this spacing)"."""
    with pytest.raises(ValueError, match="space the scan lines closer: below 35 m") as err:
        MissionConfig(scan_spacing_m=35.0)
    assert "below 0.0 m" not in str(err.value)
