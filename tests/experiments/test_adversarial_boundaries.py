"""Experiments at their boundary (second adversarial pass, issue 12): seeds, sweep arguments,
objects of the wrong type. numpy's and Python's own messages named neither the argument nor
what it takes."""

from __future__ import annotations

import pytest

from uwbloc import SurveyScenario, evaluate_missions, replay_flight, run_sweep, synthetic_fwf_flight


def _task(task):
    return task.index


@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        (dict(seed=-1), ValueError, "`seed` must be an int seed >= 0, got -1"),
        (dict(seed=1.5), TypeError, "`seed` must be an int seed >= 0"),
        (dict(seed="a"), TypeError, "`seed` must be an int seed >= 0"),
        (dict(params={"a": 1}), TypeError, "`params` must be a sequence of dicts"),
        (dict(params=None), TypeError, "`params` must be a sequence of dicts"),
        (dict(params=[1, 2]), TypeError, "`params` must be a sequence of dicts"),
        (dict(task_fn=5), TypeError, "`task_fn` must be callable"),
    ],
)
def test_run_sweep_names_a_bad_argument(kwargs, error, message):
    args = dict(task_fn=_task, params=[{"a": 1}], n_trials=2) | kwargs
    with pytest.raises(error, match=message):
        run_sweep(**args)


def test_run_sweep_still_takes_any_mapping_and_no_params():
    assert run_sweep(_task, [{"a": 1}, {"a": 2}], n_trials=1) == [0, 1]
    assert run_sweep(_task, [], n_trials=1) == []


def test_objects_of_the_wrong_type_are_named():
    """Were ``AttributeError: 'NoneType' object has no attribute ...``."""
    with pytest.raises(TypeError, match="`scenario` must be a SurveyScenario"):
        evaluate_missions("scan", None, n_sensors=5, missions=1)
    with pytest.raises(TypeError, match="`log` must be a FlightLog"):
        replay_flight(None)
    with pytest.raises(TypeError, match="`config` must be a SyntheticFlightConfig"):
        synthetic_fwf_flight({"duration_s": 1.0})
    with pytest.raises(ValueError, match="`n_sensors` must be <="):
        evaluate_missions("scan", SurveyScenario(), n_sensors=10**12, missions=1)


def test_replay_min_alpha_sum_of_the_wrong_type_is_named(tmp_path):
    from uwbloc import read_flight_log
    from uwbloc.experiments.synthetic_flight import SyntheticFlightConfig

    flight = synthetic_fwf_flight(SyntheticFlightConfig(duration_s=30.0), rng=3)
    log = read_flight_log(flight.write(tmp_path / "f.csv"))
    with pytest.raises(TypeError, match="`min_alpha_sum_deg` must be a number"):
        replay_flight(log, min_alpha_sum_deg="30")
