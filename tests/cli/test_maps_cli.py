"""Map outputs of the CLI: --origin, GeoJSON from mission/plan, a .plan, lat/lon from localize."""

from __future__ import annotations

import json
import warnings

import pytest

from tests.io.formats import check_geojson, check_qgc_plan, features_by_role
from uwbloc.cli.main import main
from uwbloc.io.geodetic import DEFAULT_ORIGIN, EnuFrame

GEOJSON_RESOLUTION_M = 0.012


def test_plan_writes_geojson_and_qgc_plan_at_the_origin(tmp_path, capsys):
    out = tmp_path / "o"
    argv = ["plan", "dir", "--area", "200x200", "--out", str(out), "--no-plot", "--json"]
    assert main([*argv, "--origin", "46.5,6.6"]) == 0
    files = json.loads(capsys.readouterr().out)["files"]
    assert str(out / "plan_dir.geojson") in files and str(out / "plan_dir.plan") in files
    doc = check_geojson(out / "plan_dir.geojson")
    (area,) = features_by_role(doc, "area")
    assert area["geometry"]["coordinates"][0][0] == [6.6, 46.5]  # (0, 0) corner, lon first
    plan = check_qgc_plan(out / "plan_dir.plan")
    assert {i["command"] for i in plan["mission"]["items"][1:]} == {16}
    assert plan["mission"]["items"][0]["Altitude"] == 20.0


def test_plan_default_origin_is_documented(tmp_path, capsys):
    out = tmp_path / "o"
    assert main(["plan", "dir", "--area", "100x100", "--out", str(out), "--no-plot"]) == 0
    capsys.readouterr()
    home = check_qgc_plan(out / "plan_dir.plan")["mission"]["plannedHomePosition"]
    assert home[:2] == list(DEFAULT_ORIGIN[:2])
    assert main(["plan", "--help"]) == 0
    assert f"{DEFAULT_ORIGIN[0]},{DEFAULT_ORIGIN[1]}" in " ".join(capsys.readouterr().out.split())


@pytest.mark.parametrize("command", [["plan", "dir"], ["mission"]])
def test_bad_origin_names_the_flag(capsys, command):
    assert main([*command, "--origin", "47.3"]) == 2
    assert "argument --origin: must look like" in capsys.readouterr().err
    assert main([*command, "--origin", "91,8"]) == 2
    assert "argument --origin: latitude must lie in [-90, 90]" in capsys.readouterr().err


def test_mission_writes_geojson(tmp_path, capsys):
    out = tmp_path / "m"
    assert main(["mission", "--nodes", "2", "--out", str(out), "--no-plot", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert str(out / "mission.geojson") in report["files"]
    doc = check_geojson(out / "mission.geojson")
    frame = EnuFrame(*DEFAULT_ORIGIN)
    for feat, node in zip(features_by_role(doc, "node"), report["nodes"], strict=True):
        lon, lat = feat["geometry"]["coordinates"]
        east, north = frame.to_enu(lat, lon)
        tx, ty = node["true_position_m"]
        assert abs(east - tx) < GEOJSON_RESOLUTION_M and abs(north - ty) < GEOJSON_RESOLUTION_M


def test_localize_prints_lat_lon_for_lat_lon_input(tmp_path, capsys):
    path = tmp_path / "ll.csv"
    path.write_text(
        "lat,lon,altitude,slant\n47.0,8.0,15,25\n47.0,8.0002,15,25\n47.0001,8.0001,15,25\n"
    )
    assert main(["localize", str(path), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    lat, lon = EnuFrame(47.0, 8.0).to_geodetic(*out["position_m"])
    assert out["latitude_deg"] == pytest.approx(float(lat), abs=1e-12)
    assert out["longitude_deg"] == pytest.approx(float(lon), abs=1e-12)
    assert main(["localize", str(path)]) == 0
    assert f"lat {out['latitude_deg']:.7f} deg" in capsys.readouterr().out


def test_localize_without_lat_lon_prints_none(capsys):
    assert main(["localize", "--example", "--json"]) == 0
    assert "latitude_deg" not in json.loads(capsys.readouterr().out)


def test_localize_leaks_no_numpy_warnings(tmp_path, capsys):
    # Issue 12: sigma = 1e-200 overflowed inside the solver and numpy's RuntimeWarnings reached
    # stderr. The command now prints one line (a result or a clear error) and no warning.
    path = tmp_path / "tiny.csv"
    path.write_text("x,y,r,sigma\n0,0,5,1e-200\n10,0,5,1e-200\n5,8,5,1e-200\n")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        code = main(["localize", str(path)])
    captured = capsys.readouterr()
    assert "RuntimeWarning" not in captured.err
    # The position is the equal-sigma answer (a common sigma cancels); the chi-square is beyond
    # float64 (inf), which the fit line reports rather than "no position was found".
    assert code == 0, captured.err
    assert "x = 5.000 m, y = 2.482 m" in captured.out
    assert "POOR: chi-square inf" in captured.out
    plain = tmp_path / "plain.csv"
    plain.write_text("x,y,r\n0,0,5\n10,0,5\n5,8,5\n")
    assert main(["localize", str(plain)]) == 0
    assert "x = 5.000 m, y = 2.482 m" in capsys.readouterr().out


def test_localize_reports_a_file_at_huge_coordinates(tmp_path, capsys):
    # Was "the solver overflowed ...; no position was found" although the library solves it:
    # only the cost in m^2 is beyond float64. Coordinates that large print in exponent form.
    path = tmp_path / "huge.csv"
    path.write_text("x,y,r\n0,0,5e200\n10e200,0,5e200\n5e200,8e200,5e200\n")
    assert main(["localize", str(path)]) == 0
    out = capsys.readouterr().out
    assert "x = 5.000000e+200 m, y = 2.482205e+200 m" in out
