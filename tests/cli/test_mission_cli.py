"""``uwbloc mission`` options of issue 15, run through the CLI."""

import json

import numpy as np
import pytest

from uwbloc import localize
from uwbloc.cli.main import main

REPLAY_ATOL_M = 1e-9


def test_mission_json_carries_replayable_ranging_records(capsys):
    assert main(["mission", "--json", "--nodes", "3", "--seed", "4"]) == 0
    out = json.loads(capsys.readouterr().out)
    records = out["ranging_records"]
    assert records
    for key in (
        "time_s",
        "node_id",
        "seq",
        "slant_range_m",
        "baro_altitude_m",
        "gps_enu_m",
        "yaw_rad",
        "ground_range_m",
        "waypoint_index",
    ):
        assert key in records[0]
    for node in out["nodes"]:
        used = sorted(
            (r for r in records if r["node_id"] == node["id"] and r["waypoint_index"] is not None),
            key=lambda r: r["waypoint_index"],
        )
        anchors = np.array([r["gps_enu_m"][:2] for r in used])
        ranges = np.array([r["ground_range_m"] for r in used])
        replay = localize(anchors, ranges, **node["localize_kwargs"]).position_m
        np.testing.assert_allclose(replay, node["estimated_position_m"], atol=REPLAY_ATOL_M)


def _json(capsys, *argv):
    assert main([*argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_mission_issue15_flags(capsys):
    out = _json(
        capsys,
        "mission",
        "--nodes",
        "3",
        "--alpha-sum",
        "45",
        "--max-attempts",
        "2",
        "--hardware",
        "datasheet",
        "--node-sleep",
        "--duty-cycle-limit",
        "0.05",
        "--endurance",
        "900",
        "--gps-tau",
        "0",
        "--shadowing-db",
        "2",
        "--antenna",
        "dipole",
        "--altitude",
        "5",
        "--spacing",
        "10",
        "--nlos",
        "0.1",
        "--loss",
        "0.1",
        "--bursty",
        "--assume-nlos",
        "0.1",
    )
    assert out["hardware"] == "datasheet" and out["node_sleep"] is True
    assert out["config"]["assumed_nlos_share"] == 0.1
    assert out["beacon_duty_cycle_limit"] == 0.05
    assert out["beacon_duty_cycle_busiest"] <= 0.05
    assert out["duration_s"] <= out["config"]["endurance_s"] == 900
    assert out["config"]["wur"]["antenna_pattern"] == "dipole" and out["config"]["gps_tau_s"] == 0
    for node in out["nodes"]:
        assert node["attempts"] <= 2
        if node["found"]:
            assert node["alpha_sum_deg"] >= node["guaranteed_alpha_sum_deg"] >= 45


def test_mission_text_reports_attempts_and_duty_cycle(capsys):
    assert main(["mission", "--nodes", "2", "--endurance", "60"]) == 0
    text = capsys.readouterr().out
    assert "tries" in text and "busiest 60 s" in text and "battery_exhausted" in text


@pytest.mark.parametrize(
    ("argv", "flag"),
    [
        (["mission", "--alpha-sum", "60"], "--alpha-sum"),
        (["mission", "--gps-rmse", "-0.1"], "--gps-rmse"),
        (["mission", "--antenna", "dipole"], "fly at most 11.3 m high"),
        (["mission", "--shadowing-db", "31"], "--shadowing-db"),
        (["mission", "--assume-nlos", "0.6"], "--assume-nlos"),
        (["mission", "--duty-cycle-limit", "0.0001"], "--duty-cycle-limit` 0.0001 leaves 0.006 s"),
        (["mission", "--gps-rmse", "51"], "--gps-rmse"),
        (["mission", "--max-attempts", "0"], "--max-attempts"),
        (["mission", "--endurance", "0"], "--endurance"),
        (["mission", "--duty-cycle-limit", "0"], "--duty-cycle-limit"),
        (["mission", "--hardware", "lab"], "--hardware"),
        (["mission", "--area", "20000x20000", "--spacing", "1"], "lawnmower"),
        (["energy", "--battery-j", "-1"], "--battery-j"),
    ],
)
def test_bad_issue15_flags_are_one_line_errors(capsys, argv, flag):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert flag in err and "Traceback" not in err


def test_energy_issue15_flags(capsys):
    paper = _json(capsys, "energy")
    sheet = _json(capsys, "energy", "--hardware", "datasheet")
    sleepy = _json(capsys, "energy", "--node-sleep")
    assert sheet["hardware"] == "datasheet" and sheet["node_energy_mj"] < paper["node_energy_mj"]
    assert sleepy["node_sleep"] and "waiting" not in sleepy["by_state_mj"]
    assert main(["energy", "--waypoints", "1000", "--battery-j", "2"]) == 0
    assert "battery ran too low" in capsys.readouterr().out


def test_mission_table_header_says_what_and_in_which_unit(capsys):
    """The columns read 'alpha' and 'rng' (a seed? a range in metres?): now the alpha sum in
    degrees and the count of UWB ranging exchanges, each right-aligned under its header."""
    assert main(["mission", "--nodes", "2"]) == 0
    lines = capsys.readouterr().out.splitlines()
    header = lines[1]
    assert "error m  95% m alpha deg ranges ok/tried tries  energy mJ  data got/all B" in header
    for row in lines[2:4]:
        for word in ("error m", "95% m", "alpha deg", "ranges ok/tried", "data got/all B"):
            end = header.index(word) + len(word)
            assert row[end - 1] != " " and row[end : end + 1] in (" ", "")


def test_gps_rmse_sets_the_drones_gps_and_its_reported_radius(capsys):
    """`--gps-rmse 0.02` (RTK GNSS) against the paper's 0.6 m: the shared GPS offset dominates
    the error (benchmarks/bench_mission_gps.py), so both the error and the drone's own 95 %
    radius shrink; every found node carries the radius and its covariance."""
    runs = {}
    for rmse in ("0.6", "0.02"):
        out = _json(capsys, "mission", "--gps-rmse", rmse, "--seed", "7")
        found = [n for n in out["nodes"] if n["found"]]
        assert found and all(n["uncertainty_95_m"] > 0 for n in found)
        assert all(np.shape(n["covariance_m2"]) == (2, 2) for n in found)
        runs[rmse] = (
            np.mean([n["error_m"] for n in found]),
            np.mean([n["uncertainty_95_m"] for n in found]),
        )
    assert runs["0.02"][0] < runs["0.6"][0]
    assert runs["0.02"][1] < runs["0.6"][1] - 0.3


def test_a_southern_western_origin_works_as_typed(tmp_path, capsys):
    """`--origin -33.9,151.2` read as an unknown flag ("expected one argument")."""
    assert main(["mission", "--nodes", "1", "--origin", "-33.9,-70.6", "--out", str(tmp_path)]) == 0
    doc = json.loads((tmp_path / "mission.geojson").read_text())
    lon, lat = doc["features"][0]["geometry"]["coordinates"][0][0]
    assert lat == pytest.approx(-33.9) and lon == pytest.approx(-70.6)


def test_text_summary_counts_deliveries_and_shows_small_duty_cycles(capsys):
    assert main(["mission", "--nodes", "2", "--duty-cycle-limit", "0.002"]) == 0
    text = capsys.readouterr().out
    assert "2 delivered; mean energy per node" in text
    assert "(limit 0.2 %)" in text and "busiest 60 s 0 %" not in text


def test_max_fix_radius_tightens_the_precision_gate(capsys):
    """A 0.9 m limit (below the ~1 m median fix radius) rejects most first fixes: the drone
    flies more way-points and spends more energy for them."""
    loose = _json(capsys, "mission", "--seed", "5")
    tight = _json(capsys, "mission", "--seed", "5", "--max-fix-radius", "0.9")
    energy = {
        k: np.mean([n["energy_mj"] for n in o["nodes"]])
        for k, o in (("loose", loose), ("tight", tight))
    }
    assert energy["tight"] > energy["loose"]
    exchanges = {
        k: sum(n["n_ranging_exchanges"] for n in o["nodes"])
        for k, o in (("loose", loose), ("tight", tight))
    }
    assert exchanges["tight"] > exchanges["loose"]


def test_a_precision_gate_nothing_passes_says_what_to_change(capsys):
    assert main(["mission", "--nodes", "2", "--max-fix-radius", "0.1"]) == 0
    text = capsys.readouterr().out
    assert "fix rejected: precision" in text
    assert "hint: 2 node(s) given up" in text and "--max-fix-radius 0.1 m; raise it" in text


def test_the_header_names_a_non_default_error_model(capsys):
    assert main(["mission", "--nodes", "1", "--gps-rmse", "0.02", "--assume-nlos", "0.2"]) == 0
    header = capsys.readouterr().out.splitlines()[0]
    assert header.endswith("seed 2022, GPS 0.02 m RMSE, tau 60 s, assumed NLOS 0.2")
    assert main(["mission", "--nodes", "1"]) == 0
    assert capsys.readouterr().out.splitlines()[0].endswith("seed 2022")


def test_the_nodes_csv_carries_attempts_reason_and_battery(tmp_path, capsys):
    import csv

    argv = ["mission", "--nodes", "2", "--max-fix-radius", "0.1", "--out", str(tmp_path)]
    assert main([*argv, "--no-plot"]) == 0
    rows = list(csv.DictReader((tmp_path / "mission_nodes.csv").open()))
    assert {"attempts", "battery_died", "reason", "data_unconfirmed_bytes"} <= set(rows[0])
    assert all(r["reason"] == "fix rejected: precision" and int(r["attempts"]) == 3 for r in rows)
