"""Issue 15: the mission finishes under faults, never reports a wrong fix, keeps its alpha-sum
guarantee, ends gracefully at the drone's limits, respects the beacon duty cycle."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from uwbloc.hardware.dw1000 import TIMESTAMP_TICK_M
from uwbloc.hardware.node_energy import NodeState
from uwbloc.hardware.node_protocol import TRANSITIONS, TRANSITIONS_NODE_SLEEP
from uwbloc.hardware.wakeup_radio import WakeUpLink
from uwbloc.simulation.mission import FaultConfig, MissionConfig, run_mission

#: A found node farther off than this is a wrong fix (issue 15).
MAX_ERROR_M = 3.0


def _conserved(report):
    for node in report.nodes:
        assert not node.data_lost
        # Delivered (on the drone) and held (only on the node) add up, nothing counted twice.
        assert node.data_delivered_bytes + node.data_held_bytes == node.data_collected_bytes
        assert 0 <= node.data_unconfirmed_bytes <= node.data_delivered_bytes


def _guarantees_hold(report, requested_deg):
    for node in report.nodes:
        if node.found:
            assert node.error_m <= MAX_ERROR_M
            assert node.alpha_sum_deg >= node.guaranteed_alpha_sum_deg >= requested_deg


@settings(max_examples=8, deadline=None)
@given(
    loss=st.sampled_from([0.1, 0.2, 0.3]),
    bursty=st.booleans(),
    seed=st.integers(0, 10_000),
)
def test_faulted_missions_deliver_every_node_and_report_no_wrong_fix(loss, bursty, seed):
    config = MissionConfig(
        n_nodes=3, faults=FaultConfig(uwb_frame_loss=loss, wur_beacon_loss=loss, bursty=bursty)
    )
    report = run_mission(config, rng=seed)
    _conserved(report)
    _guarantees_hold(report, config.alpha_sum_deg)
    assert all(n.status == "delivered" for n in report.nodes), [n.status for n in report.nodes]


def test_a_failed_node_is_revisited_after_the_scan():
    """Bursty 30 % loss, seed 5: two nodes need a second attempt and are delivered on it."""
    config = MissionConfig(faults=FaultConfig(uwb_frame_loss=0.3, wur_beacon_loss=0.3, bursty=True))
    report = run_mission(config, rng=5)
    retried = [n for n in report.nodes if n.attempts > 1]
    assert retried and all(n.status == "delivered" for n in report.nodes)
    for node in retried:
        # A revisit for the download alone takes no new range.
        assert max(r.attempt for r in report.records_for(node.id)) <= node.attempts
    _conserved(report)


def test_given_up_nodes_carry_reason_and_attempts():
    config = MissionConfig(
        n_nodes=4, max_attempts=1, faults=FaultConfig(uwb_frame_loss=0.6, wur_beacon_loss=0.6)
    )
    report = run_mission(config, rng=1)
    for node in report.nodes:
        assert node.attempts <= 1
        if node.status != "delivered":
            assert node.reason and node.status.endswith(node.reason)
    _conserved(report)
    _guarantees_hold(report, config.alpha_sum_deg)


def test_endurance_ends_the_mission_gracefully_at_home():
    config = MissionConfig(n_nodes=8, endurance_s=150.0)
    report = run_mission(config, rng=2)
    assert report.ended_reason == "battery_exhausted"
    assert report.duration_s <= config.endurance_s
    assert tuple(report.path_m[-1]) == tuple(report.path_m[0])  # back at the take-off point
    unserved = [n for n in report.nodes if n.status != "delivered"]
    assert unserved and all(n.reason == "battery_exhausted" for n in unserved)
    assert any(n.status == "delivered" for n in report.nodes)
    _conserved(report)


def test_event_budget_ends_the_mission_gracefully():
    report = run_mission(MissionConfig(n_nodes=30, max_events=1000), rng=3)
    assert report.events <= 1000 + 50  # stops at the next check
    assert report.ended_reason == "event_limit"
    assert all(n.reason == "event_limit" for n in report.nodes if n.status != "delivered")


def test_progress_reports_nodes_done():
    calls = []
    run_mission(
        MissionConfig(n_nodes=3), rng=4, progress=lambda done, total: calls.append((done, total))
    )
    assert calls[-1] == (3, 3)
    assert [d for d, _ in calls] == sorted(d for d, _ in calls)
    with pytest.raises(TypeError, match="`progress`"):
        run_mission(MissionConfig(n_nodes=1), rng=4, progress=3)


def test_beacons_respect_the_duty_cycle_limit_and_report_the_wait():
    # 0.1 %: six 10 ms beacons a minute, fewer than one node's service needs - the drone waits.
    config = MissionConfig(n_nodes=3, duty_cycle_limit=0.001)
    report = run_mission(config, rng=6)
    assert 0 < report.beacon_duty_cycle_busiest <= config.duty_cycle_limit
    assert report.beacons_delayed > 0 and report.beacon_wait_s > 0
    assert all(n.status == "delivered" for n in report.nodes)
    assert report.totals()["beacon_duty_cycle_limit"] == config.duty_cycle_limit


@pytest.mark.parametrize("alpha_deg", [45.0, 55.0])
def test_wide_alpha_sums_are_guaranteed(alpha_deg):
    config = MissionConfig(alpha_sum_deg=alpha_deg)
    report = run_mission(config, rng=7)
    assert report.nodes_found == 5
    _guarantees_hold(report, alpha_deg)


def test_node_sleep_variant_and_datasheet_profile():
    paper = run_mission(MissionConfig(), rng=8)
    sleepy = run_mission(MissionConfig(node_sleep=True), rng=8)
    for history in sleepy.transitions.values():
        for t in history:
            assert TRANSITIONS_NODE_SLEEP[(t.state, t.event)] == (t.next_state, t.action)
            assert NodeState.WAITING not in (t.state, t.next_state)
    for history in paper.transitions.values():
        for t in history:
            assert TRANSITIONS[(t.state, t.event)] == (t.next_state, t.action)
    # Without WAITING's 1.2 mW between way-points the node spends far less.
    assert np.mean([n.energy_mj for n in sleepy.nodes]) < 0.6 * np.mean(
        [n.energy_mj for n in paper.nodes]
    )
    sheet = run_mission(MissionConfig(hardware="datasheet"), rng=8)
    assert sheet.hardware == "datasheet" and sheet.nodes_found == 5
    assert all("waiting" in n.energy_by_state_mj for n in sheet.nodes)
    _conserved(sleepy)
    _conserved(sheet)


@pytest.mark.parametrize(
    "config",
    [
        # The triangle's edge for a 1 deg alpha sum is ~0.3 m: the way-points bunch together and a
        # fix 25 m off passed every gate (adversarial review, seed 3); the precision gate now
        # rejects it and the drone flies the way-points the consistency cloud asks for.
        MissionConfig(alpha_sum_deg=1.0),
        MissionConfig(alpha_sum_deg=0.001),
        # Closed-form methods: the gates checked a Newton fix, the report gave the method's own
        # answer (13 m off with two-circle, 12 m with RB-MML); now that answer must agree.
        MissionConfig(
            method="two-circle", faults=FaultConfig(uwb_frame_loss=0.2, wur_beacon_loss=0.2)
        ),
        MissionConfig(method="rbmml"),
        MissionConfig(method="paper"),
    ],
    ids=["alpha-1", "alpha-0.001", "two-circle-loss", "rbmml", "paper"],
)
def test_no_wrong_fix_with_tiny_alpha_sums_or_closed_form_methods(config):
    for seed in range(16):
        report = run_mission(config, rng=seed)
        _guarantees_hold(report, config.alpha_sum_deg)
        _conserved(report)
        for node in report.nodes:
            if node.found:
                assert node.uncertainty_95_m is not None
            else:
                assert node.reason and node.reason.startswith("fix rejected")


def test_duty_cycle_waits_count_against_the_endurance():
    """A tight duty-cycle limit made the drone hover for its budget past its endurance (1697 s
    of 1500, no ended_reason); waiting now burns flight time like flying."""
    config = MissionConfig(n_nodes=3, duty_cycle_limit=0.0002)
    report = run_mission(config, rng=4)
    assert report.beacon_wait_s > 1000
    assert report.duration_s <= config.endurance_s
    assert report.ended_reason == "battery_exhausted"
    assert all(n.found or n.reason for n in report.nodes)


def test_a_download_that_lost_only_its_acks_reads_received_not_confirmed():
    config = MissionConfig(
        max_attempts=1, faults=FaultConfig(uwb_frame_loss=0.7, wur_beacon_loss=0.7)
    )
    report = run_mission(config, rng=3)
    _conserved(report)
    (node,) = [n for n in report.nodes if n.id == 1]
    assert node.status == "localised, data received, not confirmed to the node: download failed"
    assert node.data_delivered_bytes == node.data_unconfirmed_bytes == node.data_collected_bytes
    assert node.data_held_bytes == 0


def test_battery_death_is_a_flag_not_a_status_suffix():
    config = MissionConfig(n_nodes=4, faults=FaultConfig(battery_death_probability=1.0))
    report = run_mission(config, rng=2)
    assert all(n.battery_died for n in report.nodes)
    assert all("battery died" not in n.status for n in report.nodes)
    _conserved(report)


def test_dipoles_download_from_outside_their_null():
    """With vertical dipoles the drone cannot wake a node from overhead: it used to localise every
    node and then fail every download above the estimate; now it hovers just outside the null."""
    config = MissionConfig(
        altitude_m=5.0, scan_spacing_m=10.0, wur=WakeUpLink(antenna_pattern="dipole")
    )
    assert config.wur_inner_ground_m > 0
    for seed in range(4):
        report = run_mission(config, rng=seed)
        _conserved(report)
        _guarantees_hold(report, config.alpha_sum_deg)
        assert all(n.status == "delivered" for n in report.nodes), [n.status for n in report.nodes]


def test_dipoles_at_11_m_approach_outside_the_null():
    """At 11 m the ring is 13.5-24.7 m: the approach used to stop at half the reach (12 m),
    inside the null, and half the nodes were lost (103 of 205 over 41 seeds; now 187)."""
    config = MissionConfig(
        altitude_m=11.0, scan_spacing_m=10.0, wur=WakeUpLink(antenna_pattern="dipole")
    )
    served = [n.status == "delivered" for s in range(8) for n in run_mission(config, rng=s).nodes]
    assert np.mean(served) >= 0.75


def test_an_altitude_the_dipoles_cannot_serve_is_refused():
    with pytest.raises(
        ValueError, match=r"`antenna_pattern` 'dipole' cannot serve nodes.*fly at most 11.3 m high"
    ):
        MissionConfig(wur=WakeUpLink(antenna_pattern="dipole"))
    # A ring 16-22 m wide at 11.5 m: the triangle had no room (5 of 205 nodes served).
    with pytest.raises(ValueError, match=r"16\.2-22\.1 m at 11\.5 m"):
        MissionConfig(
            altitude_m=11.5, scan_spacing_m=10.0, wur=WakeUpLink(antenna_pattern="dipole")
        )


def test_an_assumed_nlos_share_widens_the_slant_sigma():
    from uwbloc.simulation.records import NLOS_BIAS_M, slant_sigma_m

    los = MissionConfig()
    terms = (los.range_sigma_m, los.antenna_residual_m, TIMESTAMP_TICK_M)
    assert slant_sigma_m(los) == pytest.approx(np.sqrt(np.sum(np.square(terms))))
    nlos = MissionConfig(assumed_nlos_share=0.3)
    expected = np.sqrt(slant_sigma_m(los) ** 2 + 0.3 * 0.7 * NLOS_BIAS_M**2)
    assert slant_sigma_m(nlos) == pytest.approx(expected)
    with pytest.raises(ValueError, match="`assumed_nlos_share`"):
        MissionConfig(assumed_nlos_share=0.6)


_NOISELESS = {
    "range_sigma_m": 0.0,
    "clock_offset_ppm": 0.0,
    "antenna_residual_m": 0.0,
    "baro_sigma_m": 0.0,
    "baro_bias_sigma_m": 0.0,
    "gps_rmse_m": 0.0,
}


def test_a_model_without_noise_keeps_a_finite_sigma_for_the_clock_bias():
    """Every noise at zero but the 20 ppm clocks: their DS-TWR bias (below 1 mm) failed the
    chi-square gate of a zero sigma, and nodes cost 26-88 mJ in 1-3 attempts (seed 3). One
    timestamp tick in the slant sigma absorbs it: one attempt each, the noiseless cost."""
    from uwbloc.simulation.records import slant_sigma_m

    noiseless = MissionConfig(**_NOISELESS)
    assert slant_sigma_m(noiseless) == pytest.approx(TIMESTAMP_TICK_M)
    clocks = run_mission(MissionConfig(**{**_NOISELESS, "clock_offset_ppm": 20.0}), rng=3)
    baseline = run_mission(noiseless, rng=3)
    assert [n.attempts for n in clocks.nodes] == [1] * len(clocks.nodes)
    assert all(n.status == "delivered" and n.error_m < 0.01 for n in clocks.nodes)
    energy = [n.energy_mj for n in clocks.nodes]
    assert np.mean(energy) == pytest.approx(np.mean([n.energy_mj for n in baseline.nodes]), rel=0.1)


def test_assuming_the_nlos_share_keeps_biased_near_overhead_fixes_out():
    """30 % NLOS, seed 26: a node 3.73 m off was reported with a 1.7 m radius (its first range
    taken almost overhead, biased). (10 % NLOS, seed 96 - 5.38 m off - is now caught without
    the assumption: the altitude term follows the projection's bend near overhead.) Assuming
    the share, the drone widens its sigmas, plans and gates with them, and every node is found
    within its own 95 % radius."""
    faults = FaultConfig(nlos_probability=0.3)
    blind = run_mission(MissionConfig(faults=faults), rng=26)
    aware = run_mission(MissionConfig(faults=faults, assumed_nlos_share=0.3), rng=26)
    blind_worst = max((n for n in blind.nodes if n.found), key=lambda n: n.error_m)
    assert blind_worst.error_m > max(blind_worst.uncertainty_95_m, MAX_ERROR_M)
    found = [n for n in aware.nodes if n.found]
    assert len(found) == len(aware.nodes)
    assert all(n.error_m <= min(n.uncertainty_95_m, MAX_ERROR_M) for n in found)
