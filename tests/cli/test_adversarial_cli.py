"""CLI cases of the second adversarial pass (issue 12) beyond the flag fuzzer: odd files,
limits the help text states, messages in the user's terms."""

from __future__ import annotations

import pytest

from uwbloc.cli.main import EXIT_USAGE, main
from uwbloc.simulation.config import MAX_AREA_SIDE_M


@pytest.mark.parametrize(
    ("data", "words"),
    [
        (b"x,y,r\n0,0,5,5\n10,0,5,5\n5,8,5,5\n", "decimal commas"),
        ("x,y,r\n0,0,5\n".encode("utf-16"), "not UTF-8 text"),
    ],
    ids=["decimal-commas", "utf-16"],
)
def test_the_cli_says_why_a_waypoint_file_is_unreadable(tmp_path, capsys, data, words):
    """Decimal commas were read as extra cells and solved; UTF-16 gave the codec's message."""
    path = tmp_path / "w.csv"
    path.write_bytes(data)
    assert main(["localize", str(path)]) == EXIT_USAGE
    err = capsys.readouterr().err
    assert words in err and "codec" not in err and "Traceback" not in err


def test_mission_area_help_states_the_mission_limit(capsys):
    """The help said each side in (0, 100000] while the mission refused sides above 20000 m."""
    side = int(MAX_AREA_SIDE_M)
    assert main(["mission", "--area", f"{side + 1}x10", "-q"]) == EXIT_USAGE
    assert f"<= {side} m" in capsys.readouterr().err
    assert main(["mission", "--help"]) == 0
    assert f"each side in (0, {side}]" in " ".join(capsys.readouterr().out.split())


def test_replay_names_the_log_argument_as_the_user_wrote_it(tmp_path, capsys):
    from uwbloc.experiments.synthetic_flight import SyntheticFlightConfig, synthetic_fwf_flight

    flight = synthetic_fwf_flight(SyntheticFlightConfig(duration_s=30.0), rng=3)
    path = flight.write(tmp_path / "flight.csv")
    assert main(["replay", str(path), "--select", "marked"]) == EXIT_USAGE
    err = capsys.readouterr().err
    assert "`LOG`" in err and "`log`" not in err
