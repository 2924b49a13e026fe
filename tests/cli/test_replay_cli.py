"""``uwbloc replay`` and ``uwbloc mission --log-out``, every flag through the CLI."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from tests.io.formats import check_geojson, features_by_role
from uwbloc.cli.main import main
from uwbloc.experiments.synthetic_flight import SyntheticFlightConfig, synthetic_fwf_flight
from uwbloc.io.geodetic import EnuFrame

ROUND_TRIP_ATOL_M = 0.01


@pytest.fixture(scope="module")
def log_path(tmp_path_factory):
    flight = synthetic_fwf_flight(SyntheticFlightConfig(duration_s=150.0), rng=11)
    return str(flight.write(tmp_path_factory.mktemp("cli") / "flight.csv"))


def test_replay_json(log_path, capsys):
    assert main(["replay", log_path, "--truth-ahead-m", "1.1", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["error_m"] < 1.0 and out["files"] == []
    assert len(out["windows"]) == out["window_summary"]["n_windows"] > 0
    assert out["log"]["rows"] > 5000 and out["log"]["lost_packets"] > 0


def test_replay_text_prints_the_fig13_table(log_path, capsys):
    assert main(["replay", log_path, "--truth-ahead-m", "1.1"]) == 0
    text = capsys.readouterr().out
    for words in ("take-off", "estimate", "lat ", "95 % ellipse", "error by alpha sum", "120-180"):
        assert words in text
    # "705 of 3 way-points" read as a share; and the short slants were counted, not explained.
    assert re.search(r"windows +\d+ of 3 way-points each", text)
    assert re.search(r"; \d+ more dropped: slant shorter than the height", text)


def test_replay_out_writes_geojson_csv_png(log_path, tmp_path, capsys):
    out = tmp_path / "r"
    assert main(["replay", log_path, "--truth-ahead-m", "1.1", "--out", str(out), "--json"]) == 0
    payload = json.loads(capsys.readouterr().out)
    assert payload["files"] == [
        str(out / n) for n in ("replay.geojson", "replay_windows.csv", "replay.png")
    ]
    doc = check_geojson(out / "replay.geojson")
    (estimate,) = features_by_role(doc, "estimate")
    lon, lat = estimate["geometry"]["coordinates"]
    assert lat == pytest.approx(payload["latitude_deg"], abs=1e-7)
    assert lon == pytest.approx(payload["longitude_deg"], abs=1e-7)
    for role in ("ellipse_95", "track", "waypoints", "takeoff", "truth"):
        assert features_by_role(doc, role), role
    assert (out / "replay.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    lines = (out / "replay_windows.csv").read_text().splitlines()
    assert len(lines) == payload["window_summary"]["n_windows"] + 1


def test_a_wider_alpha_sum_spaces_the_windows_wider(log_path, capsys):
    """--min-alpha-sum beyond Eq. 4's 30 deg (the exact edge) gives wider windows."""
    medians = []
    for alpha in ("20", "45"):
        assert main(["replay", log_path, "--json", "--min-alpha-sum", alpha]) == 0
        windows = json.loads(capsys.readouterr().out)["windows"]
        medians.append(float(np.median([w["alpha_sum_deg"] for w in windows])))
    assert medians[1] > medians[0]


@pytest.mark.parametrize(
    "flags",
    [
        ["--waypoints", "5"],
        ["--min-alpha-sum", "20"],
        ["--min-alpha-sum", "45"],
        ["--gps-sigma-m", "0.3"],
        ["--range-bias", "0"],
        ["--range-bias", "-0.5"],
        ["--range-bias", "estimate"],
        ["--method", "lm"],
        ["--takeoff-altitude-m", "2"],
        ["--no-windows"],
        ["--robust"],
        ["--domain", "slant"],
    ],
)
def test_replay_flags(log_path, capsys, flags):
    assert main(["replay", log_path, "--json", "--truth-ahead-m", "1.1", *flags]) == 0
    out = json.loads(capsys.readouterr().out)
    opts = out["options"]
    if "--waypoints" in flags:
        assert opts["n_waypoints"] == 5 and out["windows"][0]["n_waypoints"] == 5
    if "--min-alpha-sum" in flags:
        assert opts["min_alpha_sum_deg"] == float(flags[1])
    if "--gps-sigma-m" in flags:
        assert opts["gps_sigma_m"] == 0.3
    if flags[:1] == ["--range-bias"] and flags[1] != "estimate":
        assert out["range_bias_m"] == float(flags[1])
    if "--no-windows" in flags:
        assert "windows" not in out and out["window_summary"]["n_windows"] > 0
    if "--method" in flags:
        assert opts["method"] == "lm"
    assert opts["robust"] is ("--robust" in flags)
    assert opts["domain"] == ("slant" if "--domain" in flags else "ground")
    assert out["fit_warning"] is None and 0 < out["residual_scale"] < 2.5


def test_replay_text_reports_the_fit(log_path, capsys):
    assert main(["replay", log_path]) == 0
    assert re.search(
        r"\nfit +ok: residuals typically \d\.\d sigma \(limit 2\.5\)", capsys.readouterr().out
    )
    assert main(["replay", log_path, "--robust", "--method", "lm"]) == 2
    assert "--robust needs --method newton, got 'lm'" in capsys.readouterr().err


def test_replay_csv_format(tmp_path, capsys):
    flight = synthetic_fwf_flight(SyntheticFlightConfig(duration_s=100.0), rng=3)
    rows = ["time_s,range_m,altitude_m,latitude_deg,longitude_deg,yaw_rad"]
    for line in flight.text.splitlines():
        c = line.split(",")
        rows.append(f"{int(c[1]) / 1e5},{float(c[2]) / 1e3},{c[4]},{c[5]},{c[6]},{c[8]}")
    path = tmp_path / "headed.csv"
    path.write_text("\n".join(rows) + "\n")
    assert main(["replay", str(path), "--format", "csv", "--truth-ahead-m", "1.1", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["log"]["format"] == "csv" and out["log"]["lost_packets"] is None
    # Range codes 0 / 65535 mm read as 0 m / 65.535 m: only 0 m is a no-range code in this format.
    assert out["log"]["dropped_rows"]["range_0_mm"] > 0


@pytest.mark.parametrize(
    "text,match",
    [
        ("", "holds no rows"),
        ("1,2,3\n", "line 1: 3 column(s)"),
        ("0,100,abc,0,15,47,8,1,0,0\n", "line 1, column 3 (range mm): 'abc' is not a number"),
        ("0,500,20000,0,15,47,8,1,0,0\n1,400,20000,0,15,47,8,1,0,0\n", "line 2, column 2"),
        ("0,100,0,0,15,47,8,1,0,0\n1,200,65535,0,15,0,0,1,0,0\n", "every one of its 2 rows"),
    ],
)
def test_malformed_log_is_one_clear_line(tmp_path, capsys, text, match):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    assert main(["replay", str(path)]) == 2
    err = capsys.readouterr().err
    assert match in err and str(path) in err
    assert err.count("\n") == 1 and "Traceback" not in err


@pytest.mark.parametrize(
    "flags,match",
    [
        (["--waypoints", "2"], "argument --waypoints: must be an integer in [3, 50]"),
        (["--min-alpha-sum", "60"], "argument --min-alpha-sum: must be a number in (0, 60)"),
        (["--gps-sigma-m", "-1"], "argument --gps-sigma-m: must be a number in [0, 100]"),
        (["--truth-ahead-m", "nan"], "argument --truth-ahead-m: must be a number in [0, 1000]"),
        (["--range-bias", "11"], "argument --range-bias: must be 'auto', 'estimate' or metres"),
        (
            ["--takeoff-altitude-m", "0"],
            "argument --takeoff-altitude-m: must be a number in (0, 100]",
        ),
        (["--range-bias", "lots"], "argument --range-bias: must be 'auto', 'estimate' or a"),
        (["--select", "all"], "argument --select: invalid choice"),
    ],
)
def test_bad_flags_name_the_flag(log_path, capsys, flags, match):
    assert main(["replay", log_path, *flags]) == 2
    err = capsys.readouterr().err
    assert match in err and "Traceback" not in err


def test_unwritable_out_fails_before_the_work(log_path, tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert main(["replay", log_path, "--out", str(blocker)]) == 2
    assert "is a file, not a folder" in capsys.readouterr().err


def test_mission_log_out_round_trip(tmp_path, capsys):
    """mission --log-out -> replay --select marked: the mission's own estimates (< 1 cm)."""
    logs = tmp_path / "logs"
    argv = ["mission", "--nodes", "3", "--seed", "5", "--origin", "46.5,6.6", "--json"]
    assert main([*argv, "--log-out", str(logs)]) == 0
    report = json.loads(capsys.readouterr().out)
    frame = EnuFrame(46.5, 6.6)
    assert [f for f in report["files"] if f.endswith(".csv")]
    for node in report["nodes"]:
        if not node["found"]:
            continue
        assert (
            main(["replay", str(logs / f"node_{node['id']}.csv"), "--select", "marked", "--json"])
            == 0
        )
        replay = json.loads(capsys.readouterr().out)
        east, north = frame.to_enu(replay["latitude_deg"], replay["longitude_deg"])
        ex, ey = node["estimated_position_m"]
        assert np.hypot(east - ex, north - ey) < ROUND_TRIP_ATOL_M


def test_mission_log_out_text(tmp_path, capsys):
    logs = tmp_path / "logs"
    assert main(["mission", "--nodes", "2", "--log-out", str(logs)]) == 0
    assert "flight logs " in capsys.readouterr().out
    assert sorted(p.name for p in logs.iterdir()) == ["node_0.csv", "node_1.csv"]


def test_log_format_hints_are_in_command_line_terms(tmp_path, capsys):
    """The library's "use format 'csv'" and "select 'new-fix'" reach the user as flags."""
    path = tmp_path / "headed.csv"
    rows = [
        f"{0.5 * k:.1f},20.0,{12.0 if k > 3 else 0.0},47.0,{8.0 + 1e-5 * k:.5f}" for k in range(20)
    ]
    path.write_text("time_s,range_m,altitude_m,latitude_deg,longitude_deg\n" + "\n".join(rows))
    assert main(["replay", str(path)]) == 2
    err = capsys.readouterr().err
    assert "a headed CSV? add --format csv" in err and "`LOG`" in err
    assert main(["replay", str(path), "--format", "csv", "--select", "marked"]) == 2
    err = capsys.readouterr().err
    assert "use --select new-fix instead" in err and "`log`" not in err


@pytest.mark.parametrize(
    "argv",
    [
        ["mission", "--nodes", "1"],
        ["plan", "dir", "--no-plot"],
        ["reproduce", "fig9a", "--trials", "5", "--no-plot"],
        ["replay", "LOG", "--no-plot"],
    ],
)
def test_quiet_hides_progress_not_where_the_files_went(argv, log_path, tmp_path, capsys):
    """`replay -q --out DIR` wrote its files without saying so; every other command says."""
    argv = [log_path if a == "LOG" else a for a in argv]
    assert main([*argv, "--out", str(tmp_path), "-q"]) in (0, 1)
    assert f"{tmp_path}" in next(ln for ln in capsys.readouterr().out.splitlines() if "wrote" in ln)


def test_robust_on_a_three_waypoint_log_names_the_flag(tmp_path, capsys):
    assert main(["mission", "--log-out", str(tmp_path), "-q", "--seed", "3"]) == 0
    capsys.readouterr()
    short = [p for p in sorted(tmp_path.glob("node_*.csv")) if len(p.read_text().splitlines()) == 3]
    assert short, "the default mission has nodes localised from three way-points"
    assert main(["replay", str(short[0]), "--robust"]) == 2
    assert "--robust needs at least 4 way-points" in capsys.readouterr().err


def test_slant_domain_needs_new_fix_without_robust(log_path, capsys):
    assert main(["replay", log_path, "--domain", "slant", "--robust"]) == 2
    assert "--domain slant applies to --select new-fix without --robust" in capsys.readouterr().err
