"""Damage a second messy-log review found (issue 15 session): each gave a wrong fix with exit 0.

A corrupt range, a GPS offset that lasts, a unit mistake the range-bias fit absorbed, a glitched
last timestamp, a swapped pair of rows counted as a loss, separators the hints did not name, and
a headed CSV's sentinel and cut-off last line. Each is now dropped and counted (the estimate is
then the clean log's) or refused with a line saying what to check.
"""

from __future__ import annotations

import numpy as np
import pytest

import uwbloc
from uwbloc.experiments.flight_replay import MAX_ESTIMATED_BIAS_M
from uwbloc.io import read_flight_log

# One or a few hundred of ~12,000 rows dropped moves the whole-flight estimate by their share
# of the fit: centimetres at most.
SAME_ESTIMATE_ATOL_M = 0.05


@pytest.fixture(scope="module")
def flight_lines():
    return uwbloc.synthetic_fwf_flight(rng=2022).text.splitlines()


@pytest.fixture(scope="module")
def clean_estimate_m(flight_lines, tmp_path_factory):
    path = _write(tmp_path_factory.mktemp("clean"), flight_lines)
    return uwbloc.replay_flight(read_flight_log(path)).estimate.position_m


def _write(folder, lines, name="log.csv", end="\n"):
    path = folder / name
    path.write_text("\n".join(lines) + end)
    return path


def _edit(lines, rows, column, value):
    out = list(lines)
    for k in rows:
        cells = out[k].split(",")
        cells[column] = value(cells[column])
        out[k] = ",".join(cells)
    return out


def _mid(lines, fraction=0.4):
    return int(len(lines) * fraction)


@pytest.mark.parametrize(
    "rows,value",
    [
        # A uint32 "no range" on one way-point row moved the fix 4.8 km.
        (lambda k: [k], "4294967295"),
        # 100 rows of a 16-bit value one below the sentinel moved it 1.4-2.3 m.
        (lambda k: range(k, k + 100), "65534"),
        # One spike of 200 m: 0.5 m off with a fit reading "ok".
        (lambda k: [k], "200000"),
    ],
)
def test_a_range_the_flight_cannot_reach_is_dropped_as_a_jump(
    tmp_path, flight_lines, clean_estimate_m, rows, value
):
    picked = list(rows(_mid(flight_lines)))
    log = read_flight_log(_write(tmp_path, _edit(flight_lines, picked, 2, lambda _: value)))
    assert log.dropped_rows["range_jump"] == len(picked)
    assert not set(np.array(picked) + 1) & set(log.line_number.tolist())
    estimate = uwbloc.replay_flight(log).estimate.position_m
    np.testing.assert_allclose(estimate, clean_estimate_m, atol=SAME_ESTIMATE_ATOL_M)


@pytest.mark.parametrize("offset_deg,seconds", [(0.0009, 10.0), (0.00036, 20.0)])
def test_a_gps_offset_that_lasts_is_dropped_whole(
    tmp_path, flight_lines, clean_estimate_m, offset_deg, seconds
):
    """100 m for 10 s and 40 m for 20 s: the filter rejoined the offset track after 1-3 s (the
    jump was 'reachable' by then) and dropped good rows instead: 5.1 and 7.4 m off."""
    start = _mid(flight_lines)
    t0 = float(flight_lines[start].split(",")[1])
    rows = [
        k
        for k in range(start, len(flight_lines))
        if float(flight_lines[k].split(",")[1]) - t0 < seconds * 1e5
    ]
    damaged = _edit(flight_lines, rows, 5, lambda c: f"{float(c) + offset_deg:.7f}")
    log = read_flight_log(_write(tmp_path, damaged))
    # Every row dropped is one of the offset ones (the first few may share the fix before).
    kept = set(log.line_number.tolist())
    assert log.dropped_rows["gps_jump"] >= 0.95 * len(rows)
    assert all(k + 1 not in kept for k in rows[len(rows) // 20 :])
    estimate = uwbloc.replay_flight(log).estimate.position_m
    np.testing.assert_allclose(estimate, clean_estimate_m, atol=SAME_ESTIMATE_ATOL_M)


def test_a_gps_step_that_never_ends_is_refused(tmp_path, flight_lines):
    """40 m from row 8000 to the end: accepted, 25.8 m off (the bias fit took -10.96 m)."""
    rows = range(8000, len(flight_lines))
    damaged = _edit(flight_lines, rows, 5, lambda c: f"{float(c) + 0.00036:.7f}")
    with pytest.raises(ValueError, match=r"line 8001: the GPS fix jumps 40 m"):
        read_flight_log(_write(tmp_path, damaged))


@pytest.mark.parametrize(
    "column,change,why",
    [
        (2, lambda c: f"{float(c) / 1000:.3f}", "ranges in metres in the mm column"),
        (4, lambda c: f"{float(c) + 120:.3f}", "a barometer reading height above the sea"),
        (4, lambda c: f"{float(c) + 6:.3f}", "a barometer not zeroed on the ground"),
        (2, lambda c: f"{float(c) + 4500:.0f}", "a 4.5 m range offset (no DW1000 has it)"),
    ],
)
def test_a_fitted_range_bias_of_metres_is_refused(tmp_path, flight_lines, column, change, why):
    """The bias fit turned each into a plausible fix (11.9 m, 45 m, 1.1 m off, exit 0)."""
    damaged = _edit(flight_lines, range(len(flight_lines)), column, change)
    log = read_flight_log(_write(tmp_path, damaged))
    with pytest.raises(ValueError, match=r"fitted range bias is .* beyond \+-3 m.*another unit"):
        uwbloc.replay_flight(log)
    # The clean log's own bias is well inside the limit.
    clean = uwbloc.replay_flight(read_flight_log(_write(tmp_path, flight_lines, "clean.csv")))
    assert abs(clean.range_bias_m) < MAX_ESTIMATED_BIAS_M / 2


def test_a_glitched_last_timestamp_is_dropped(tmp_path, flight_lines):
    """A 32-bit time on the last row stretched 242.8 s to 42,948 s, nothing dropped."""
    clean = read_flight_log(_write(tmp_path, flight_lines, "clean.csv"))
    last = len(flight_lines) - 1
    log = read_flight_log(_write(tmp_path, _edit(flight_lines, [last], 1, lambda _: "4294967295")))
    assert log.dropped_rows["time_out_of_order"] == 1
    assert log.duration_s == pytest.approx(clean.duration_s, abs=0.1)
    first = read_flight_log(_write(tmp_path, _edit(flight_lines, [0], 1, lambda _: "0")))
    assert first.duration_s <= clean.duration_s + 1e-9  # row 0 at t = 0 is no glitch to drop


def test_a_swapped_pair_of_rows_loses_no_packet(tmp_path, flight_lines):
    """Swapping two rows counted 958 lost packets instead of 957."""
    clean = read_flight_log(_write(tmp_path, flight_lines, "clean.csv"))
    k = _mid(flight_lines)
    swapped = list(flight_lines)
    swapped[k], swapped[k + 1] = swapped[k + 1], swapped[k]
    log = read_flight_log(_write(tmp_path, swapped))
    assert log.dropped_rows["time_out_of_order"] == 1
    assert log.lost_packets == clean.lost_packets


@pytest.mark.parametrize(
    "change,hint",
    [
        (lambda line: line.replace(",", ";"), "separated by semicolons"),
        (lambda line: line.replace(",", "\t"), "separated by tabs"),
        (lambda line: line + ",", "a trailing comma"),
        (lambda line: line.replace(".", ",", 1), "a decimal comma"),
    ],
)
def test_a_wrong_separator_is_named(tmp_path, flight_lines, change, hint):
    """Each said 'a headed CSV? use format csv', and the CSV reader then said the opposite."""
    path = _write(tmp_path, [change(line) for line in flight_lines[:20]])
    with pytest.raises(ValueError, match=hint):
        read_flight_log(path)


def test_a_semicolon_csv_header_is_named(tmp_path):
    path = _write(tmp_path, ["time_s;range_m;altitude_m;latitude_deg;longitude_deg", "0;20;0;47;8"])
    with pytest.raises(ValueError, match="separated by semicolons; a flight-log CSV uses commas"):
        read_flight_log(path, "csv")


def _csv_lines(n=40):
    rows = ["time_s,range_m,altitude_m,latitude_deg,longitude_deg"]
    for k in range(n):
        rows.append(f"{0.02 * k:.2f},{20 + 0.01 * k:.3f},15,{47 + 1e-7 * k:.7f},8")
    return rows


def test_a_headed_csv_drops_the_no_range_value_and_a_cut_last_line(tmp_path):
    """65.535 m was kept (README lists 65 535 mm as dropped); a cut last line was an error."""
    lines = _csv_lines()
    lines[10] = "0.20,65.535,15,47.000001,8"
    log = read_flight_log(_write(tmp_path, [*lines, "0.80,20.4"], end=""), "csv")
    assert log.dropped_rows["range_65535_mm"] == 1
    assert log.dropped_rows["truncated_last_line"] == 1
    assert log.n_rows == 39
    # A short row with its line end is no cut-off line: still an error.
    with pytest.raises(ValueError, match=r"line 42: 2 cell\(s\)"):
        read_flight_log(_write(tmp_path, [*lines, "0.80,20.4"]), "csv")


def test_an_ambiguous_whole_flight_estimate_is_a_fit_warning(tmp_path, flight_lines):
    """Only the take-off and landing kept: 'status ... ambiguous' but the fit line read 'ok'
    and the truth lay outside the one-branch ellipse."""
    log = read_flight_log(_write(tmp_path, flight_lines[:1470]))
    replay = uwbloc.replay_flight(log)
    assert replay.estimate.status & uwbloc.Status.AMBIGUOUS
    assert replay.fit_warning.startswith("AMBIGUOUS: a second position fits")
    clean = uwbloc.replay_flight(read_flight_log(_write(tmp_path, flight_lines, "clean.csv")))
    assert not clean.fit_warning


# -- What the filters must leave alone (a review of false positives) ---------------------------


@pytest.fixture(scope="module")
def other_flight_lines():
    return uwbloc.synthetic_fwf_flight(rng=1).text.splitlines()


def test_one_nlos_range_does_not_cut_the_flight_in_two(tmp_path, other_flight_lines):
    """+2.5 m on one range at line 6095: within reach of the row before, not of the row after;
    the piece it ended could not be rejoined, and 5972 rows (the ground phase too) went."""
    clean = read_flight_log(_write(tmp_path, other_flight_lines, "clean.csv"))
    damaged = _edit(other_flight_lines, [6094], 2, lambda c: str(int(c) + 2500))
    log = read_flight_log(_write(tmp_path, damaged))
    assert log.dropped_rows["range_jump"] <= 1
    assert log.line_number[0] == clean.line_number[0]


def test_one_gps_fix_14_m_off_is_dropped_not_a_refusal(tmp_path, other_flight_lines):
    """Refused before ('5981 of 12015 rows lie off'): a glitch out of reach on one side only."""
    damaged = _edit(other_flight_lines, [6151], 5, lambda c: f"{float(c) + 0.000126:.7f}")
    log = read_flight_log(_write(tmp_path, damaged))
    assert log.dropped_rows["gps_jump"] <= 5


def test_heavy_nlos_ranges_are_not_range_jumps(tmp_path, other_flight_lines):
    """30 % of the ranges +0.5..3 m: a quarter of the rows, good ones mostly, were dropped."""
    rng = np.random.default_rng(1)
    rows = [
        k
        for k, line in enumerate(other_flight_lines)
        if line.split(",")[2] not in ("0", "65535") and rng.random() < 0.3
    ]
    damaged = _edit(
        other_flight_lines, rows, 2, lambda c: str(int(c) + int(rng.uniform(500, 3000)))
    )
    log = read_flight_log(_write(tmp_path, damaged))
    assert log.dropped_rows["range_jump"] < 0.02 * len(other_flight_lines)


def test_whole_second_timestamps_are_no_jumps(tmp_path, other_flight_lines):
    """A headed CSV with time in whole seconds: rows stamped alike were read as simultaneous, and
    the first 39 s (3030 rows) went as range jumps."""
    rows = ["time_s,range_m,altitude_m,latitude_deg,longitude_deg,yaw_rad"]
    for line in other_flight_lines:
        c = line.split(",")
        t = np.floor(float(c[1]) / 1e5)
        rows.append(f"{t:.0f},{float(c[2]) / 1000:.3f},{c[4]},{c[5]},{c[6]},{c[8]}")
    log = read_flight_log(_write(tmp_path, rows, "seconds.csv"), "csv")
    assert log.dropped_rows["range_jump"] == 0 and log.dropped_rows["gps_jump"] == 0


def test_a_last_range_seconds_after_landing_is_kept(tmp_path, other_flight_lines):
    last = other_flight_lines[-1].split(",")
    late = ",".join([last[0], str(int(last[1]) + 1_200_000), *last[2:]])  # 12 s later
    log = read_flight_log(_write(tmp_path, [*other_flight_lines, late]))
    assert log.dropped_rows["time_out_of_order"] == 0
