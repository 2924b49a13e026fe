"""Simulation at its boundary (second adversarial pass, issue 12)."""

from __future__ import annotations

import signal

import pytest

from uwbloc import FaultConfig, MissionConfig, fix_weights, run_mission, simulate_session
from uwbloc.simulation.energy_session import MAX_LISTEN_S

#: A hang guard, not a speed test: the case below took ~6 minutes (one event per second).
HANG_S = 60


def _hang(signum, frame):
    raise TimeoutError(f"still running after {HANG_S} s")


def test_a_year_of_duty_cycled_listening_is_not_a_year_of_events():
    """``listen_s`` up to its documented limit (a year) with a duty-cycled UWB receiver polled
    once per second in a loop: 3e7 SimPy events. The polls are now booked at once."""
    previous = signal.signal(signal.SIGALRM, _hang)
    signal.alarm(HANG_S)
    try:
        year = simulate_session(3, 100, listen_s=MAX_LISTEN_S, duty_cycle=0.5)
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
    hour, two = (simulate_session(3, 100, listen_s=t, duty_cycle=0.5) for t in (3600.0, 7200.0))
    # Listening energy grows linearly with the listening time (the session adds a constant);
    # the year runs the battery flat, and says so.
    listening = [s.meter.by_state_mj()["listening"] for s in (hour, two, year)]
    per_hour = listening[1] - listening[0]
    expected = listening[0] + per_hour * (MAX_LISTEN_S - 3600.0) / 3600.0
    assert listening[2] == pytest.approx(expected, rel=1e-9)
    assert year.battery_depleted


@pytest.mark.parametrize(
    ("rng", "error", "message"),
    [
        (-5, ValueError, "`rng` must be an int seed >= 0, got -5"),
        ("1", TypeError, "`rng` must be a numpy.random.Generator, an int seed >= 0"),
        (1.5, TypeError, "`rng` must be a numpy.random.Generator, an int seed >= 0"),
    ],
)
def test_a_bad_seed_is_named(rng, error, message):
    """Was numpy's "expected non-negative integer"."""
    with pytest.raises(error, match=message):
        run_mission(MissionConfig(n_nodes=1), rng=rng)


def test_fix_weights_names_records_and_config_of_the_wrong_type():
    with pytest.raises(TypeError, match="`records` must be a sequence of RangingRecord"):
        fix_weights(None)
    with pytest.raises(TypeError, match="`config` must be a MissionConfig"):
        fix_weights([], {"gps_rmse_m": 0.6})
    assert fix_weights([]) == {"sigma_m": []}


def test_faults_beyond_the_tested_ranges_conserve_data():
    """A harsher schedule than tests/test_mission.py's: total loss, certain battery deaths,
    bursty losses, tiny batteries, node sleep, datasheet hardware, an event budget."""
    for seed, (loss, death, battery, sleep, events) in enumerate(
        [
            (1.0, 1.0, 50.0, False, 20_000_000),
            (0.9, 0.3, 0.01, True, 5000),
            (0.5, 1.0, 5e-3, True, 1000),
        ]
    ):
        config = MissionConfig(
            n_nodes=4,
            data_bytes=50_000,
            battery_j=battery,
            node_sleep=sleep,
            hardware="datasheet",
            max_events=events,
            faults=FaultConfig(
                uwb_frame_loss=loss,
                wur_beacon_loss=loss / 2,
                bursty=True,
                battery_death_probability=death,
                out_of_range_nodes=2,
            ),
        )
        report = run_mission(config, rng=seed)
        assert len(report.nodes) == 6
        for node in report.nodes:
            assert not node.data_lost
            assert node.data_delivered_bytes + node.data_held_bytes >= node.data_collected_bytes
            assert node.data_delivered_bytes <= node.data_collected_bytes
