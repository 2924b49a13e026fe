"""`uwbloc energy`: Table 3 as the paper states it, and flags that never do nothing silently."""

import json

import pytest

from uwbloc.cli.main import main

# FWF Table 3 (mJ), 1 h of listening then a session; the tolerance is the hardware tests' 1 mJ.
TABLE3_ATOL_MJ = 1.0


def test_table3_command_prints_the_paper_beside_the_simulation(capsys):
    assert main(["energy", "--table3", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert len(rows) == 12
    for row in rows:
        assert row["uwb_and_wur_mj"] == pytest.approx(row["paper_mj"], abs=TABLE3_ATOL_MJ)
    wur8 = [r for r in rows if r["duty_cycle"] is None and r["n_waypoints"] == 8]
    assert wur8[0]["paper_mj"] == 31.0
    assert main(["energy", "--table3"]) == 0
    text = capsys.readouterr().out
    assert "FWF Table 3" in text and "31.5 (     31)" in text


def test_table3_line_says_how_to_get_table3(capsys):
    assert main(["energy", "--waypoints", "8"]) == 0
    text = capsys.readouterr().out
    assert "(Table 3)" not in text  # the old label claimed Table 3 for a 0 s listening run
    assert "add --listen-s 3600" in text
    assert main(["energy", "--waypoints", "8", "--listen-s", "3600"]) == 0
    line = next(ln for ln in capsys.readouterr().out.splitlines() if ln.startswith("UWB + WUR"))
    assert "31.5" in line and "Table 3's quantity)" in line


def test_duty_cycle_without_listening_is_an_error(capsys):
    assert main(["energy", "--duty-cycle", "0.01"]) == 2
    err = capsys.readouterr().err
    assert "`--duty-cycle`" in err and "`--listen-s`" in err
    assert main(["energy", "--duty-cycle", "0.01", "--listen-s", "3600", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["uwb_and_wur_mj"] == pytest.approx(8649, abs=1)


def test_mission_without_localised_nodes_prints_no_nan(capsys):
    """Issue 13: "mean error nan m" when no node is found."""
    assert main(["mission", "--nodes", "0"]) == 0
    text = capsys.readouterr().out
    assert "nan" not in text and "found 0/0 nodes, none localised" in text


def test_table3_follows_hardware_and_refuses_the_flags_it_sets(capsys):
    """`--table3 --hardware datasheet` printed the fwf table: the flag was silently ignored."""
    assert main(["energy", "--table3", "--hardware", "datasheet", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    wur3 = next(r for r in rows if r["duty_cycle"] is None and r["n_waypoints"] == 3)
    assert wur3["hardware"] == "datasheet"
    # The same quantity as the single-session command with the same hardware and listening.
    assert main(["energy", "--hardware", "datasheet", "--listen-s", "3600", "--json"]) == 0
    single = json.loads(capsys.readouterr().out)
    assert wur3["uwb_and_wur_mj"] == pytest.approx(single["uwb_and_wur_mj"], rel=1e-12)
    assert abs(wur3["uwb_and_wur_mj"] - wur3["paper_mj"]) > 1.0  # not the fitted fwf profile
    assert main(["energy", "--table3"]) == 0
    assert "simulated with hardware fwf" in capsys.readouterr().out
    for flags in (["--waypoints", "8"], ["--listen-s", "60"], ["--duty-cycle", "0.01"]):
        assert main(["energy", "--table3", *flags]) == 2
        assert f"`--table3` sets `{flags[0]}` itself" in capsys.readouterr().err
