"""Flight-log readers: FWF's ten columns, the headed CSV, malformed files, take-off detection."""

from __future__ import annotations

import builtins

import numpy as np
import pytest

from uwbloc.io.flight_log import FlightLog, detect_takeoff, read_flight_log
from uwbloc.io.fwf_log import fwf_log_text

# Quantisation of what fwf_log_text writes with its defaults: 1 mm range, 1e-9 deg, 1 mm
# altitude, 1e-6 rad yaw, 10 us time.
RANGE_ATOL_M = 5e-4
DEGREE_ATOL = 5e-10
ALTITUDE_ATOL_M = 5e-4
TIME_ATOL_S = 5e-6


def _row(counter=0, stamp=100, range_mm=20000, alt=15.0, lat=47.0, lon=8.0, flag=1, yaw=0.5):
    return f"{counter},{stamp},{range_mm},0,{alt},{lat},{lon},{flag},{yaw},0"


def _log(tmp_path, rows, name="log.csv"):
    path = tmp_path / name
    path.write_text("\n".join(rows) + "\n")
    return path


def _good_rows(n=6):
    return [_row(counter=k, stamp=100 * (k + 1), lat=47.0 + 1e-5 * k) for k in range(n)]


def test_fwf_round_trip(tmp_path):
    rng = np.random.default_rng(0)
    n = 50
    t = np.sort(rng.uniform(0, 100, n))
    z = 30.0 + 20.0 * np.sin(t / 20.0)  # a range a flight can change (no jumps)
    alt = rng.uniform(0, 20, n)
    # A track a drone can fly (random fixes 100 m apart every 2 s would be GPS glitches).
    lat, lon = 47 + np.sort(rng.uniform(0, 1e-4, n)), 8 + np.sort(rng.uniform(0, 1e-4, n))
    yaw = rng.uniform(-np.pi, np.pi, n)
    path = tmp_path / "rt.csv"
    path.write_text(fwf_log_text(t, z, alt, lat, lon, yaw))
    log = read_flight_log(path)
    assert log.n_rows == n and log.lost_packets == 0 and log.format == "fwf"
    np.testing.assert_allclose(log.time_s, t, atol=TIME_ATOL_S)
    np.testing.assert_allclose(log.slant_range_m, z, atol=RANGE_ATOL_M)
    np.testing.assert_allclose(log.altitude_m, alt, atol=ALTITUDE_ATOL_M)
    np.testing.assert_allclose(log.latitude_deg, lat, atol=DEGREE_ATOL)
    np.testing.assert_allclose(log.longitude_deg, lon, atol=DEGREE_ATOL)
    np.testing.assert_allclose(log.yaw_rad, yaw, atol=1e-6)
    assert log.line_number.tolist() == list(range(1, n + 1))


@pytest.mark.parametrize(
    "rows,match",
    [
        ([], r"holds no rows"),
        (["", "  "], r"holds no rows"),
        (["1,2,3"], r"line 1: 3 column\(s\); an FWF log has 10 .*headed CSV\? use format 'csv'"),
        ([_row(), "1,200,20000,0,15,47,8,1,0.5"], r"line 2: 9 column\(s\)"),
        (
            [_row(), _row(counter=1, stamp=200, range_mm="abc")],
            r"line 2, column 3 \(range mm\): 'abc'",
        ),
        ([_row(alt="nan")], r"line 1, column 5 \(altitude m\): 'nan' is not finite"),
        ([_row(counter=300)], r"line 1, column 1 \(packet counter\): 300 is not an integer"),
        ([_row(counter=1.5)], r"packet counter"),
        ([_row(stamp=500), _row(counter=1, stamp=400)], r"line 2, column 2 \(timestamp\).*before"),
        ([_row(lat=95)], r"line 1, column 6 \(latitude\): 95 deg lies outside"),
        ([_row(lon=-400)], r"line 1, column 7 \(longitude\): -400 deg"),
        ([_row(range_mm=-5)], r"line 1, column 3 \(range mm\).*negative"),
        ([_row(range_mm=-1)], r"every one of its 1 rows.*1 range_-1"),
        (
            [_row(range_mm=0), _row(counter=1, stamp=200, range_mm=65535)],
            r"every one of its 2 rows",
        ),
    ],
)
def test_malformed_fwf_logs_name_file_line_and_column(tmp_path, rows, match):
    path = _log(tmp_path, rows)
    with pytest.raises(ValueError, match=match) as exc:
        read_flight_log(path)
    message = str(exc.value)
    assert str(path) in message and "\n" not in message


def test_sentinel_rows_are_dropped_and_counted(tmp_path):
    rows = _good_rows(6)
    rows.insert(2, _row(counter=2, stamp=250, range_mm=0))
    rows.insert(4, _row(counter=3, stamp=350, range_mm=65535))
    rows.insert(0, _row(counter=255, stamp=50, lat=0, lon=0))
    # Re-number the counters so no packet is lost: 255, 0, 1, ...
    rows = [",".join([str((k - 1) % 256), *r.split(",")[1:]]) for k, r in enumerate(rows)]
    log = read_flight_log(_log(tmp_path, rows))
    assert log.n_rows == 6
    assert log.dropped_rows == {
        "time_out_of_order": 0,
        "range_0_mm": 1,
        "gps_0_0": 1,
        "range_65535_mm": 1,
        "range_-1": 0,
        "duplicate_row": 0,
        "gps_jump": 0,
        "range_jump": 0,
    }
    assert log.lost_packets == 0
    assert log.line_number.tolist() == [2, 3, 5, 7, 8, 9]


def test_lost_packets_from_the_mod_256_counter(tmp_path):
    counters = [250, 252, 255, 3, 3, 4]  # lost: 1 + 2 + 3 (wrap) + 0 (repeat) + 0
    rows = [_row(counter=c, stamp=100 * (k + 1)) for k, c in enumerate(counters)]
    assert read_flight_log(_log(tmp_path, rows)).lost_packets == 6


def test_binary_file_is_a_clear_error(tmp_path):
    path = tmp_path / "bin.csv"
    path.write_bytes(b"\x00\xff\xfe\x81garbage\n")
    with pytest.raises(ValueError, match="line 1: not UTF-8"):
        read_flight_log(path)


def test_size_guards(tmp_path):
    path = _log(tmp_path, _good_rows(6))
    with pytest.raises(ValueError, match="more than 5 rows"):
        read_flight_log(path, max_rows=5)
    with pytest.raises(ValueError, match=r"bytes: more than 1 rows \(the limit\)"):
        read_flight_log(_log(tmp_path, _good_rows(20), "big.csv"), max_rows=1)
    with pytest.raises(ValueError, match="is not a file"):
        read_flight_log(tmp_path / "missing.csv")
    with pytest.raises(ValueError, match="`format`"):
        read_flight_log(path, "gpx")  # type: ignore[arg-type]


def test_takeoff_detection_and_barometer_bias():
    alt = np.r_[np.full(10, 0.3), np.linspace(0.3, 15.3, 11), np.full(10, 15.3), 1.0, 0.3]
    airborne, ground, takeoff = detect_takeoff(alt)
    assert ground == pytest.approx(0.3)
    # Height = altitude - 0.3 >= 1 m from the first climb row reaching 1.3 m.
    assert takeoff == 11 and airborne[11:31].all() and not airborne[:11].any()
    assert not airborne[-2:].any()
    in_air, ground, takeoff = detect_takeoff(np.full(5, 15.0))
    assert ground == 0.0 and takeoff == 0 and in_air.all()
    never, _, takeoff = detect_takeoff(np.zeros(5))
    assert takeoff is None and not never.any()
    with pytest.raises(ValueError, match="`takeoff_altitude_m`"):
        detect_takeoff(alt, takeoff_altitude_m=0.0)


CSV_HEADER = "time_s,range_m,altitude_m,latitude_deg,longitude_deg,yaw_rad"


def test_headed_csv_reads_case_and_bom_insensitively(tmp_path):
    path = tmp_path / "h.csv"
    text = "# a comment\n Time_S ,RANGE_M,altitude_m,latitude_deg,longitude_deg,note\n"
    text += (
        "0.0,20.0,15,47.0,8.0,a\n0.1,0,15,47.0,8.0,b\n0.2,21.0,15,0,0,c\n"
        "0.3,22.0,15,47.00001,8.00001,d\n"
    )
    path.write_text(text, encoding="utf-8-sig")
    log = read_flight_log(path, "csv")
    assert log.format == "csv" and log.yaw_rad is None and log.lost_packets is None
    assert log.n_rows == 2
    assert log.dropped_rows == {
        "time_out_of_order": 0,
        "range_0_mm": 1,
        "gps_0_0": 1,
        "range_65535_mm": 0,
        "range_-1": 0,
        "duplicate_row": 0,
        "gps_jump": 0,
        "range_jump": 0,
    }
    assert log.line_number.tolist() == [3, 6]
    np.testing.assert_array_equal(log.slant_range_m, [20.0, 22.0])


@pytest.mark.parametrize(
    "text,match",
    [
        ("time_s,range_m\n0,1\n", r"line 1: the header lacks altitude_m, latitude_deg"),
        (CSV_HEADER + ",range_m\n", r"column 'range_m' appears twice"),
        (CSV_HEADER + "\n", r"a header but no rows"),
        (CSV_HEADER + "\n0,20,15,47,8,x\n", r"line 2, column 'yaw_rad': 'x' is not a number"),
        (CSV_HEADER + "\n0,20,15,47,8\n", r"line 2: 5 cell\(s\); the header has 6"),
        (CSV_HEADER + "\n1,20,15,47,8,0\n0.5,20,15,47,8,0\n", r"line 3, column 'time_s'"),
        ("", r"no rows \(not even a header\)"),
    ],
)
def test_malformed_headed_csv(tmp_path, text, match):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(ValueError, match=match):
        read_flight_log(path, "csv")


def test_to_dataframe(tmp_path):
    pd = pytest.importorskip("pandas")
    log = read_flight_log(_log(tmp_path, _good_rows(6)))
    frame = log.to_dataframe()
    assert isinstance(frame, pd.DataFrame) and len(frame) == 6
    assert list(frame.columns) == [
        "time_s",
        "slant_range_m",
        "altitude_m",
        "height_m",
        "latitude_deg",
        "longitude_deg",
        "yaw_rad",
        "airborne",
        "line",
    ]
    np.testing.assert_array_equal(frame["slant_range_m"], log.slant_range_m)


def test_to_dataframe_without_pandas_says_how_to_get_it(tmp_path, monkeypatch):
    log = read_flight_log(_log(tmp_path, _good_rows(6)))
    real_import = builtins.__import__

    def no_pandas(name, *args, **kwargs):
        if name == "pandas":
            raise ImportError("no pandas here")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_pandas)
    with pytest.raises(ImportError, match="pip install pandas"):
        log.to_dataframe()


def test_flight_log_checks_its_arrays():
    with pytest.raises(ValueError, match="at least one row"):
        FlightLog(*(np.zeros(0),) * 5, yaw_rad=None, line_number=np.zeros(0))
    with pytest.raises(ValueError, match="`altitude_m` must have 2 rows"):
        FlightLog(
            np.zeros(2), np.zeros(2), np.zeros(3), np.zeros(2), np.zeros(2), None, np.zeros(2)
        )
