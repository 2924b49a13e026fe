"""What a new user ran into (fresh-eyes pass): each message now says what to change, in the
command line's terms and the file's lines."""

from __future__ import annotations

import json

import pytest

from uwbloc.cli.main import main
from uwbloc.experiments.synthetic_flight import SyntheticFlightConfig, synthetic_fwf_flight


def _err(capsys):
    return capsys.readouterr().err


def test_coincident_waypoints_are_one_error_line(tmp_path, capsys):
    """Was a printed position (0, 0), infinite sigma, --robust advice and exit status 1."""
    path = tmp_path / "same.csv"
    path.write_text("x,y,r\n0,0,5\n0,0,5\n0,0,5\n")
    assert main(["localize", str(path)]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    assert "the way-points do not determine a position" in captured.err


def test_a_zero_sigma_names_the_line_and_column(tmp_path, capsys):
    """Was "`sigma_m` must be > 0 everywhere" (the library's name, no line)."""
    path = tmp_path / "s0.csv"
    path.write_text("x,y,r,sigma\n0,0,5,0.1\n10,0,5,0\n5,8,5,0.1\n")
    assert main(["localize", str(path)]) == 2
    assert "line 3, column 'sigma': 0 must be > 0" in _err(capsys)


@pytest.mark.parametrize(
    ("header", "rows", "altitude_words"),
    [
        ("x,y,r", ["0,0,5", "10,0,5", "5,8,5", "5,-8,5"], False),
        ("x,y,altitude,slant", ["0,0,15,16", "10,0,15,16", "5,8,15,16", "5,-8,15,30"], True),
    ],
)
def test_the_fit_advice_fits_the_file(tmp_path, capsys, header, rows, altitude_words):
    # "an altitude not above the node" only where the file has an altitude column.
    path = tmp_path / "f.csv"
    path.write_text("\n".join([header, *rows]) + "\n")
    assert main(["localize", str(path)]) == 0
    out = capsys.readouterr().out
    assert "fit            POOR" in out
    assert ("an altitude not above the node" in out) is altitude_words


def test_an_fwf_log_read_as_csv_says_so(tmp_path, capsys):
    """Was "line 1: column '0' appears twice in the header"."""
    flight = synthetic_fwf_flight(SyntheticFlightConfig(duration_s=30.0), rng=1)
    path = flight.write(tmp_path / "fwf.csv")
    assert main(["replay", str(path), "--format", "csv"]) == 2
    assert "an FWF log (no header)? drop --format csv" in _err(capsys)


def test_too_high_an_altitude_names_the_altitude(capsys):
    """Was only about `--spacing`, a flag the user had not given."""
    assert main(["mission", "--altitude", "34"]) == 2
    err = _err(capsys)
    assert "at `--altitude` 34 m): fly lower (below 28.7 m at this spacing)" in err


def test_an_exhausted_drone_is_not_the_nodes_battery(capsys):
    assert main(["mission", "--area", "20000x20000", "--nodes", "3", "-q"]) == 0
    out = capsys.readouterr().out
    assert "not found: battery_exhausted (drone endurance)" in out
    assert "ended early: battery_exhausted (the drone's endurance ran out; see --endurance)" in out


def test_a_3d_file_takes_anchor_sigma(tmp_path, capsys):
    # 3-D way-points with GPS error: the ellipse widens (it was "not with x,y,z,slant files").
    path = tmp_path / "d3.csv"
    path.write_text(
        "x,y,z,slant\n0,0,10,11.6\n30,0,18,33.5\n0,30,12,29.6\n25,25,25,37.1\n-20,10,5,23.7\n"
    )
    assert main(["localize", str(path), "--json"]) == 0
    plain = json.loads(capsys.readouterr().out)
    assert main(["localize", str(path), "--json", "--anchor-sigma", "0.3"]) == 0
    wide = json.loads(capsys.readouterr().out)
    assert wide["ellipse_1sigma_m"]["semi_major_m"] > 2 * plain["ellipse_1sigma_m"]["semi_major_m"]
    assert main(["localize", str(path), "--robust"]) == 2
    assert "--robust and --estimate-bias apply to ground-range fits" in capsys.readouterr().err
