"""The `uwbloc` command line."""

import csv
import json
import subprocess
import sys

import numpy as np
import pytest

from uwbloc.cli.main import main


def test_localize_example_json(capsys):
    assert main(["localize", "--example", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("position_m", "covariance_m2", "crlb_m", "success", "status"):
        assert key in out
    # The bundled file was simulated with the node at (12.0, -7.5) m.
    assert np.hypot(out["position_m"][0] - 12.0, out["position_m"][1] + 7.5) < 0.5
    assert out["success"] is True


@pytest.mark.parametrize(
    "header,rows",
    [
        ("x,y,r", ["0,0,5", "10,0,5", "5,8.66,5.0"]),
        ("x,y,altitude,slant", ["0,0,15,25", "10,0,15,25", "5,8.66,15,25"]),
        ("lat,lon,altitude,slant", ["47.0,8.0,15,25", "47.0,8.0002,15,25", "47.0001,8.0001,15,25"]),
    ],
)
def test_localize_all_layouts(tmp_path, capsys, header, rows):
    path = tmp_path / "w.csv"
    path.write_text("\n".join([header, *rows]) + "\n")
    assert main(["localize", str(path), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert len(out["position_m"]) == 2


def test_localize_text_output(capsys):
    assert main(["localize", "--example"]) == 0
    text = capsys.readouterr().out
    assert "position" in text and "CRLB" in text and "1-sigma" in text


def test_localize_errors_are_clear(tmp_path, capsys):
    path = tmp_path / "bad.csv"
    path.write_text("a,b\n1,2\n")
    assert main(["localize", str(path)]) == 2
    assert "expected x,y,r" in capsys.readouterr().err
    short = tmp_path / "short.csv"
    short.write_text("x,y,altitude,slant\n0,0,15,10\n1,0,15,20\n0,1,15,20\n")
    assert main(["localize", str(short)]) == 2
    err = capsys.readouterr().err
    assert "line 2: slant 10 m is shorter than altitude 15 m" in err
    assert "height above the node" in err and "add --clip-short-slant" in err
    assert main(["localize", str(short), "--clip-short-slant"]) in (0, 1)


def test_python_dash_m_entry_point():
    proc = subprocess.run(
        [sys.executable, "-m", "uwbloc", "localize", "--example", "--json"],
        capture_output=True,
        text=True,
        check=True,
    )
    assert json.loads(proc.stdout)["success"] is True


def test_reproduce_json_rows_and_files(tmp_path, capsys):
    assert main(["reproduce", "fig14", "--trials", "20", "--out", str(tmp_path), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    rows = out["rows"]
    assert out["experiment"] == "fig14"
    assert {"radius_m", "method", "mean_error_m", "std_error_m"} <= set(rows[0])
    # The paper-vs-ours verdicts are part of the JSON (issue 13).
    assert {c["quantity"] for c in out["comparisons"]} >= {"newton mean error over radii"}
    assert all(isinstance(c["reproduced"], bool) for c in out["comparisons"])
    assert out["files"] == [str(tmp_path / "fig14.csv"), str(tmp_path / "fig14.png")]
    assert {r["method"] for r in rows} == {"newton", "rbmml"}
    assert (tmp_path / "fig14.csv").is_file() and (tmp_path / "fig14.png").stat().st_size > 1000


def test_reproduce_prints_paper_beside_ours(tmp_path, capsys):
    assert main(["reproduce", "fig7a", "--trials", "30", "--out", str(tmp_path), "--no-plot"]) == 0
    text = capsys.readouterr().out
    assert "paper vs ours" in text and "paper 0.12" in text
    assert not (tmp_path / "fig7a.png").exists()


def test_reproduce_unknown_name(capsys):
    assert main(["reproduce", "fig99"]) == 2
    assert "`NAME` must be one of" in capsys.readouterr().err


@pytest.mark.parametrize("planner", ["short", "dir", "omni", "scan", "hilbert", "lmat"])
def test_plan_json_and_files(tmp_path, capsys, planner):
    args = [
        "plan",
        planner,
        "--area",
        "400x400",
        "--altitude",
        "20",
        "--range",
        "100",
        "--eps-s",
        "0.1",
        "--iw",
        "10",
        "--target-error",
        "1",
        "--out",
        str(tmp_path),
        "--json",
    ]
    assert main(args) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("planner", "path_length_m", "n_waypoints", "d_min_m", "bound_m"):
        assert key in out
    assert (tmp_path / f"plan_{planner}.csv").is_file()
    assert (tmp_path / f"plan_{planner}.png").is_file()


def test_plan_errors(capsys):
    assert main(["plan", "dir", "--target-error", "0.15", "--no-plot"]) == 2
    assert "unreachable" in capsys.readouterr().err
    assert main(["plan", "dir", "--area", "400by400"]) == 2
    assert "argument --area: must be WIDTHxHEIGHT" in capsys.readouterr().err


def test_mission_default_json(capsys):
    assert main(["mission", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("duration_s", "flight_distance_m", "nodes_found"):
        assert key in out
    node = out["nodes"][0]
    for key in (
        "id",
        "found",
        "true_position_m",
        "estimated_position_m",
        "error_m",
        "alpha_sum_deg",
        "energy_mj",
        "data_collected_bytes",
        "data_delivered_bytes",
        "data_lost",
    ):
        assert key in node
    assert out["nodes_found"] == len(out["nodes"]) == 5


def test_mission_text_and_files(tmp_path, capsys):
    assert main(["mission", "--nodes", "3", "--out", str(tmp_path), "--loss", "0.05"]) == 0
    text = capsys.readouterr().out
    assert "found" in text and "energy mJ" in text
    for name in ("mission_nodes.csv", "mission_path.csv", "mission_map.png"):
        assert (tmp_path / name).is_file()
    rows = list(csv.DictReader((tmp_path / "mission_nodes.csv").open()))
    assert len(rows) == 3
    for row in rows:
        if row["found"] == "True":
            assert float(row["uncertainty_95_m"]) > 0
        else:
            assert row["uncertainty_95_m"] == ""


def test_energy_json(capsys):
    assert main(["energy", "--waypoints", "3", "--packet-bytes", "100", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["session_energy_mj"] == pytest.approx(30.8, abs=0.5)
    assert set(out["by_module_mj"]) == {"mcu", "uwb", "wur"}
    assert "ranging" in out["by_state_mj"]
    assert main(["energy", "--waypoints", "3", "--listen-s", "3600", "--duty-cycle", "0.01"]) == 0
    assert "UWB + WUR" in capsys.readouterr().out


def _localize_text(tmp_path, capsys, header, rows, *flags):
    path = tmp_path / "w.csv"
    path.write_text("\n".join([header, *rows]) + "\n")
    code = main(["localize", str(path), *flags])
    return code, capsys.readouterr()


# Three way-points around a node at (5, -20): ground ranges 20.62, 20.62, 28.70 m.
CONSISTENT = ["0,0,20.62", "10,0,20.62", "5,8.7,28.70"]


def test_localize_text_says_where_the_sigma_came_from(tmp_path, capsys):
    _, out = _localize_text(tmp_path, capsys, "x,y,r", CONSISTENT)
    assert "range sigma 0.1 m, assumed: no sigma column" in out.out
    assert "m^2 (sum of squared residuals)" in out.out
    rows = [f"{row},0.05" for row in CONSISTENT]
    _, out = _localize_text(tmp_path, capsys, "x,y,r,sigma", rows)
    assert "range sigma the file's sigma column" in out.out
    assert "(sum of (residual/sigma)^2)" in out.out and "squared residual/sigma" not in out.out


def test_localize_warns_when_the_ranges_do_not_fit(tmp_path, capsys):
    """A 'converged' fit whose chi-square is far beyond its degrees of freedom said nothing
    (the README's own lat/lon numbers: chi-square 213 on 1 degree of freedom)."""
    code, out = _localize_text(tmp_path, capsys, "x,y,r", CONSISTENT)
    assert code == 0 and "POOR" not in out.out
    rows = [*CONSISTENT, "20,-5,25.0"]  # the fourth is 4 m too long (the truth: 21.2 m)
    code, out = _localize_text(tmp_path, capsys, "x,y,r", rows)
    assert "fit            POOR: chi-square" in out.out and "2 degree(s) of freedom" in out.out
    assert "try --robust" in out.out
    code, out = _localize_text(tmp_path, capsys, "x,y,r", rows, "--json")
    assert json.loads(out.out)["fit_warning"].startswith("POOR: chi-square")
    code, out = _localize_text(tmp_path, capsys, "x,y,r", CONSISTENT, "--json")
    assert json.loads(out.out)["fit_warning"] is None
    # --robust drops the long range; the three left fit, and the test runs over those.
    code, out = _localize_text(tmp_path, capsys, "x,y,r", rows, "--robust")
    assert "rejected       range(s) of way-point(s) 4" in out.out and "POOR" not in out.out


def test_localize_errors_name_the_file_not_a_parameter(tmp_path, capsys):
    code, out = _localize_text(tmp_path, capsys, "x,y", ["0,0", "1,1", "2,0"])
    assert code == 2 and "`path`" not in out.err and "w.csv' has columns" in out.err
