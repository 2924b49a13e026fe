"""Faults a real flight log has (messy-log pass, issue 10): GPS glitches, a barometer not zeroed
on the ground, gaps longer than the packet counter, duplicated rows, a logger cut off mid-line.

Each is dropped and counted (and the estimate is then the clean log's) or is a clear error."""

from __future__ import annotations

import math

import numpy as np
import pytest

import uwbloc
from uwbloc.experiments.synthetic_flight import SyntheticFlightConfig
from uwbloc.io import read_flight_log
from uwbloc.io._log_rows import build_log

# The estimate with one glitch row dropped differs from the clean log's by that row's share of
# the fit (1 of ~1000 way-points): millimetres.
SAME_ESTIMATE_ATOL_M = 0.01


@pytest.fixture(scope="module")
def flight_lines():
    return uwbloc.synthetic_fwf_flight(rng=3).text.splitlines()


def _write(tmp_path, lines, name="log.csv", end="\n"):
    path = tmp_path / name
    path.write_text("\n".join(lines) + end)
    return path


def _cells(line):
    return line.split(",")


def _airborne_row(lines, fraction=0.4):
    return int(len(lines) * fraction)


def _estimate(path):
    return uwbloc.replay_flight(read_flight_log(path), truth_ahead_m=1.1)


def _glitch_lat0(cells):
    cells[5] = "0.0000000"


def _glitch_swap(cells):
    cells[5], cells[6] = cells[6], cells[5]


def _glitch_1km(cells):
    cells[5] = f"{float(cells[5]) + 0.009:.7f}"


@pytest.mark.parametrize("glitch", [_glitch_lat0, _glitch_swap, _glitch_1km])
def test_a_single_corrupt_gps_fix_is_dropped_and_counted(tmp_path, flight_lines, glitch):
    """Was 2,300 km (latitude 0) and 2,500 km (lat/lon swapped) off with exit 0, 'converged'."""
    clean = _estimate(_write(tmp_path, flight_lines, "clean.csv"))
    lines = list(flight_lines)
    k = _airborne_row(lines)
    cells = _cells(lines[k])
    glitch(cells)
    lines[k] = ",".join(cells)
    path = _write(tmp_path, lines)
    log = read_flight_log(path)
    assert log.dropped_rows["gps_jump"] == 1
    assert k + 1 not in log.line_number
    glitched = _estimate(path)
    np.testing.assert_allclose(
        glitched.estimate.position_m, clean.estimate.position_m, atol=SAME_ESTIMATE_ATOL_M
    )
    assert glitched.error_m < 1.0


def test_a_plausible_gps_jump_is_kept(tmp_path, flight_lines):
    # 5 m for 3 s is GPS multipath a drone can show, not a glitch: no row is dropped for it.
    lines = list(flight_lines)
    start = _airborne_row(lines)
    t0 = float(_cells(lines[start])[1])
    for k in range(start, len(lines)):
        cells = _cells(lines[k])
        if float(cells[1]) - t0 > 300_000:  # 3 s in 10 us units
            break
        cells[5] = f"{float(cells[5]) + 4.5e-5:.7f}"
        lines[k] = ",".join(cells)
    assert read_flight_log(_write(tmp_path, lines)).dropped_rows["gps_jump"] == 0


def test_a_track_that_breaks_for_good_is_refused_with_the_line(tmp_path, flight_lines):
    # Two flights joined (the second 2 km away from 40 % on): no track to trust.
    lines = list(flight_lines)
    k = _airborne_row(lines)
    for j in range(k, len(lines)):
        cells = _cells(lines[j])
        cells[5] = f"{float(cells[5]) + 0.018:.7f}"
        lines[j] = ",".join(cells)
    path = _write(tmp_path, lines)
    with pytest.raises(ValueError, match=rf"line {k + 1}: the GPS fix jumps .* m in .* s"):
        read_flight_log(path)
    # The test can be switched off (a vehicle faster than 30 m/s, or a known-good track).
    log = read_flight_log(path, max_speed_m_s=math.inf)
    assert "gps_jump" not in log.dropped_rows


def test_max_speed_is_checked(tmp_path, flight_lines):
    path = _write(tmp_path, flight_lines[:50])
    with pytest.raises(ValueError, match="`max_speed_m_s` must be finite and > 0"):
        read_flight_log(path, max_speed_m_s=-1.0)


@pytest.mark.parametrize("offset_m", [1.1, 2.0, 4.0])
def test_a_barometer_not_zeroed_on_the_ground_still_finds_the_takeoff(
    tmp_path, flight_lines, offset_m
):
    """Was: a ground reading >= 1 m made the whole log airborne ('no ground phase')."""
    clean = read_flight_log(_write(tmp_path, flight_lines, "clean.csv"))
    lines = []
    for line in flight_lines:
        cells = _cells(line)
        cells[4] = f"{float(cells[4]) + offset_m:.3f}"
        lines.append(",".join(cells))
    log = read_flight_log(_write(tmp_path, lines))
    assert log.takeoff_index == clean.takeoff_index
    assert log.ground_altitude_m == pytest.approx(clean.ground_altitude_m + offset_m, abs=1e-9)
    np.testing.assert_allclose(log.height_m, clean.height_m, atol=1e-9)


def test_a_log_that_starts_in_the_air_has_no_ground_phase(tmp_path):
    # A simulated session at 15 m (above MAX_GROUND_BIAS_M): all airborne, no bias removed.
    text = uwbloc.io.fwf_log_text(
        np.arange(5.0), np.full(5, 20.0), np.full(5, 15.0), np.full(5, 47.0), np.full(5, 8.0),
        np.zeros(5),
    )  # fmt: skip
    log = read_flight_log(_write(tmp_path, text.splitlines()))
    assert log.takeoff_index == 0 and log.ground_altitude_m == 0.0


def test_a_gap_longer_than_the_counter_counts_its_lost_exchanges(tmp_path, flight_lines):
    """Was: 20 s of missing rows (~1,000 exchanges) counted as a few (the mod-256 wrap)."""
    clean = read_flight_log(_write(tmp_path, flight_lines, "clean.csv"))
    stamps = np.array([int(_cells(line)[1]) for line in flight_lines])
    period_s = float(np.median(np.diff(stamps))) / 1e5
    t_mid = stamps[len(stamps) // 2]
    kept = [line for line, s in zip(flight_lines, stamps, strict=True) if not 0 <= s - t_mid < 2e6]
    gap = read_flight_log(_write(tmp_path, kept))
    missing = len(flight_lines) - len(kept)
    # Every missing row is an exchange the counter says nothing of, within a few of the jitter.
    assert gap.lost_packets - clean.lost_packets == pytest.approx(
        missing, abs=max(5, 0.01 * missing)
    )
    assert missing > 20.0 / period_s / 2  # the gap really spans several counter wraps


def test_exact_duplicate_rows_are_dropped_and_counted(tmp_path, flight_lines):
    lines = []
    for k, line in enumerate(flight_lines):
        lines.append(line)
        if k % 50 == 0:
            lines.append(line)
    log = read_flight_log(_write(tmp_path, lines))
    clean = read_flight_log(_write(tmp_path, flight_lines, "clean.csv"))
    # Copies of rows dropped for another reason (a 0 mm range) count under that reason.
    extra = sum(log.dropped_rows.values()) - sum(clean.dropped_rows.values())
    assert extra == len(lines) - len(flight_lines) and log.dropped_rows["duplicate_row"] > 0
    assert log.n_rows == clean.n_rows and log.lost_packets == clean.lost_packets


def test_a_truncated_last_line_is_dropped_and_counted(tmp_path, flight_lines):
    lines = list(flight_lines)
    lines[-1] = lines[-1][: len(lines[-1]) // 2]
    log = read_flight_log(_write(tmp_path, lines, end=""))
    assert log.dropped_rows["truncated_last_line"] == 1
    assert log.n_rows == read_flight_log(_write(tmp_path, flight_lines[:-1], "c.csv")).n_rows


@pytest.mark.parametrize("where", ["middle", "last with a line end"])
def test_a_short_row_elsewhere_is_an_error(tmp_path, flight_lines, where):
    lines = list(flight_lines[:100])
    k = 50 if where == "middle" else len(lines) - 1
    lines[k] = lines[k][: len(lines[k]) // 2]
    with pytest.raises(ValueError, match=rf"line {k + 1}: \d column\(s\); an FWF log has 10"):
        read_flight_log(_write(tmp_path, lines))


def test_a_comment_line_in_an_fwf_log_is_named(tmp_path, flight_lines):
    """Was the hint 'a headed CSV? use format csv'."""
    path = _write(tmp_path, ["# flight 3, field B", *flight_lines[:20]])
    with pytest.raises(ValueError, match=r"line 1: a '#' comment"):
        read_flight_log(path)


@pytest.mark.parametrize("shift_s", [-0.005, +0.5])
def test_a_single_row_out_of_time_order_is_dropped_and_counted(tmp_path, flight_lines, shift_s):
    """Was: one row 5 ms back refused the whole log. A stale (earlier) or glitched (later)
    timestamp on one row drops that row - the one its neighbours place wrongly."""
    lines = list(flight_lines)
    k = _airborne_row(lines)
    cells = _cells(lines[k])
    reference = int(_cells(lines[k - 1 if shift_s < 0 else k + 1])[1])
    cells[1] = str(reference + round(shift_s * 1e5))
    lines[k] = ",".join(cells)
    log = read_flight_log(_write(tmp_path, lines))
    assert log.dropped_rows["time_out_of_order"] == 1
    assert k + 1 not in log.line_number  # the changed row, not its neighbour
    assert k in log.line_number and k + 2 in log.line_number


def test_time_going_back_for_good_is_still_refused(tmp_path, flight_lines):
    # A block of 100 rows logged again (two logs joined): no single row to drop.
    lines = list(flight_lines)
    k = _airborne_row(lines)
    lines = lines[: k + 100] + lines[k : k + 100] + lines[k + 100 :]
    with pytest.raises(ValueError, match=rf"line {k + 101}, .* a log's time must not go back"):
        read_flight_log(_write(tmp_path, lines))


def test_too_few_waypoints_says_how_many_rows_were_dropped(tmp_path, flight_lines):
    """Was "has 2 new GPS fixes while airborne" with no word of the ~12,000 ranges dropped."""
    lines = []
    for k, line in enumerate(flight_lines):
        cells = _cells(line)
        if k not in (6000, 7000):
            cells[2] = "65535"
        lines.append(",".join(cells))
    log = read_flight_log(_write(tmp_path, lines))
    with pytest.raises(ValueError, match=r"rows kept of \d+ \(.*\d+ range_65535_mm dropped\)"):
        uwbloc.replay_flight(log)


# --- second pass (adversarial review of the cleaning) -------------------------------------


@pytest.mark.parametrize(("speed_m_s", "gps_rate_hz"), [(12.0, 1.0), (25.0, 1.0), (25.0, 5.0)])
def test_a_fast_drone_with_slow_gps_is_no_glitch(tmp_path, speed_m_s, gps_rate_hz):
    """Was refused ("jumps 11 m in 0.02 s"): the speed test timed one ranging period instead of
    the time between GPS updates."""
    config = SyntheticFlightConfig(speed_m_s=speed_m_s, gps_rate_hz=gps_rate_hz, duration_s=90.0)
    path = uwbloc.synthetic_fwf_flight(config, rng=0).write(tmp_path / "fast.csv")
    assert read_flight_log(path).dropped_rows["gps_jump"] == 0


def test_noisy_slow_gps_drops_no_good_rows(tmp_path):
    config = SyntheticFlightConfig(
        speed_m_s=9.0, gps_rate_hz=1.0, gps_rmse_m=2.0, gps_correlation_s=5.0, duration_s=120.0
    )
    for seed in range(3):
        path = uwbloc.synthetic_fwf_flight(config, rng=seed).write(tmp_path / f"n{seed}.csv")
        assert read_flight_log(path).dropped_rows["gps_jump"] == 0


@pytest.mark.parametrize("no_fix_s", [9.0, 11.0])
def test_a_first_gps_fix_during_the_climb_leaves_the_ground_reading_alone(tmp_path, no_fix_s):
    """Was: rows without a fix were dropped before the take-off detection, so the climb became
    the 'ground' (2.3-5.3 m of bias instead of 0.35 m, estimates 1-2 m off)."""
    config = SyntheticFlightConfig(gps_no_fix_s=no_fix_s)
    path = uwbloc.synthetic_fwf_flight(config, rng=1).write(tmp_path / "late.csv")
    log = read_flight_log(path)
    assert log.ground_altitude_m == pytest.approx(config.baro_bias_m, abs=0.1)
    # No fix on the ground: the take-off point (the truth's reference) is unknown, and it says so.
    with pytest.raises(ValueError, match="has no GPS fix before take-off"):
        uwbloc.replay_flight(log, truth_ahead_m=1.1)


def _rows(t, counter):
    n = len(t)
    return build_log(
        source="x", format="fwf", time_s=np.asarray(t, float),
        slant_range_m=20.0 + np.arange(n) * 1e-3, altitude_m=np.full(n, 15.0),
        latitude_deg=np.full(n, 47.0), longitude_deg=np.full(n, 8.0), yaw_rad=None,
        line_number=np.arange(1, n + 1), counter=np.asarray(counter, float),
    )  # fmt: skip


def test_lost_packets_pause_255_and_a_change_of_rate():
    # A pause of 60 s with a contiguous counter is no loss (was 3072).
    k = np.arange(2000)
    t = k * 0.02
    t[1000:] += 60.0
    assert _rows(t, k % 256).lost_packets == 0
    # Exactly 255 lost reads as a counter step of 0 (was 256 or 0).
    k = np.r_[np.arange(500), np.arange(755, 1500)]
    assert _rows(k * 0.02, k % 256).lost_packets == 255
    # 300 lost at 25 Hz after 3000 rows at 50 Hz: read with the local period (was 556).
    k = np.r_[np.arange(3000), 3000 + np.arange(1000), 4300 + np.arange(1000)]
    t = np.where(k < 3000, k * 0.02, 60.0 + (k - 3000) * 0.04)
    assert _rows(t, k % 256).lost_packets == 300
    # A last row glitched 10^4 s ahead is no 495,104 lost packets.
    k = np.arange(5000)
    t = k * 0.02
    t[-1] = 1e4
    assert _rows(t, k % 256).lost_packets == 0


def test_a_last_line_cut_after_a_comma_is_truncated_not_an_error(tmp_path, flight_lines):
    lines = list(flight_lines)
    lines[-1] = lines[-1][: lines[-1].rindex(",") + 1]  # ten cells, the last one empty
    log = read_flight_log(_write(tmp_path, lines, end=""))
    assert log.dropped_rows["truncated_last_line"] == 1
