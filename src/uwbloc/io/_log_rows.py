"""Rows of a parsed flight log checked, cleaned and counted: the readers' shared core.

What is dropped and why is described in :mod:`uwbloc.io.flight_log`.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from uwbloc._validation import check_positive_scalar
from uwbloc.io.flight_log import (
    DEFAULT_TAKEOFF_ALTITUDE_M,
    MAX_GROUND_SPEED_M_S,
    FlightLog,
    detect_takeoff,
)

# GPS noise allowed on top of the speed limit (metres), and the largest share of the rows a
# glitch piece of the track may hold before the log is refused instead.
_GPS_JUMP_MARGIN_M = 10.0
_GPS_GLITCH_SHARE = 0.10
# Range noise, NLOS bias (+0.5 m, FWF Sec. 6) and multipath allowed on top of the speed limit
# between consecutive ranges (metres); how many pieces back a piece of a track may join.
_RANGE_JUMP_MARGIN_M = 2.0
_CHAIN_LOOKBACK = 64
# Largest timestamp uncertainty (s) the glitch tests allow on top of a gap.
_MAX_SLACK_S = 1.0
# How many of a piece's last (and the next piece's first) points a join may leave from (enter at).
_JOIN_POINTS = 4
# A first or last row this far (s) from its neighbour - longer than any battery flies - and 10
# times any other gap, is glitched.
_LONE_ROW_GAP_S = 3600.0
_EARTH_RADIUS_M = 6_371_008.8
# Lost packets: rows either side of a gap whose ranging period it is read with, and the longest
# gap (in exchanges) whose counter wraps are counted (its time tolerance then reaches 64).
_PERIOD_WINDOW = 100
_MAX_WRAP_EXCHANGES = 12_800


def build_log(
    *,
    source: str,
    format: str,
    time_s: np.ndarray,
    slant_range_m: np.ndarray,
    altitude_m: np.ndarray,
    latitude_deg: np.ndarray,
    longitude_deg: np.ndarray,
    yaw_rad: np.ndarray | None,
    line_number: np.ndarray,
    counter: np.ndarray | None = None,
    waypoint_mark: np.ndarray | None = None,
    fix_sigma_m: np.ndarray | None = None,
    zero_range_m: float = 0.0,
    no_range_m: float | None = None,
    minus_one_range_m: float | None = None,
    takeoff_altitude_m: float = DEFAULT_TAKEOFF_ALTITUDE_M,
    max_speed_m_s: float = MAX_GROUND_SPEED_M_S,
    column_labels: Mapping[str, str] | None = None,
    dropped_before: Mapping[str, int] | None = None,
) -> FlightLog:
    """Check the parsed columns of a log, drop the flagged rows, count losses (the readers' core).

    Every array has one entry per parsed row (shape (M,), finite). Raises ``ValueError`` naming
    the file, the line and the column for a time going backwards or a coordinate out of range;
    ``column_labels`` maps ``"time"``, ``"range"``, ``"latitude"``, ``"longitude"`` to how the
    format names those columns; ``dropped_before`` counts rows the reader dropped itself.
    """
    if max_speed_m_s != math.inf:  # inf: no GPS glitch test
        check_positive_scalar(max_speed_m_s, "max_speed_m_s")
    where = f"`path` {source!r}"
    labels = {k: k for k in ("time", "range", "latitude", "longitude")}
    labels.update(column_labels or {})
    if time_s.size == 0:
        raise ValueError(f"{where} holds no rows")
    for values, column, limit in (
        (latitude_deg, "latitude", 90.0),
        (longitude_deg, "longitude", 180.0),
    ):
        bad = np.flatnonzero(np.abs(values) > limit)
        if bad.size:
            k = int(bad[0])
            raise ValueError(
                f"{where} line {int(line_number[k])}, {labels[column]}: {values[k]:g} deg lies "
                f"outside [-{limit:g}, {limit:g}] ({bad.size} such row(s))"
            )
    # A range of exactly -1 (in the log's unit) is a driver's "no range", not a negative one.
    minus_one = (
        np.zeros(slant_range_m.shape, dtype=bool)
        if minus_one_range_m is None
        else slant_range_m == minus_one_range_m
    )
    negative = np.flatnonzero((slant_range_m < 0) & ~minus_one)
    if negative.size:
        k = int(negative[0])
        raise ValueError(
            f"{where} line {int(line_number[k])}, {labels['range']}: {slant_range_m[k]:g} m is "
            "negative"
        )
    # A single row out of time order (a stale or glitched timestamp) is dropped and counted; a
    # log whose time goes backwards for good is refused (two logs joined?).
    misplaced = _out_of_order(time_s)
    order = np.flatnonzero(~misplaced)
    back = order[1:][np.diff(time_s[order]) < 0]
    if back.size:
        k = int(back[0])
        before = order[np.searchsorted(order, k) - 1]
        raise ValueError(
            f"{where} line {int(line_number[k])}, {labels['time']}: {time_s[k]:.5f} s is before "
            f"the previous row's {time_s[before]:.5f} s (line {int(line_number[before])}); a log's "
            "time must not go backwards (two logs joined?)"
        )
    ordered = ~misplaced
    lost = None
    if counter is not None:
        # A misplaced row's packet arrived (only its timestamp is wrong): where its counter
        # fills a hole of the rows around it, that hole is no loss.
        lost = _lost_packets(counter[ordered], time_s[ordered])
        lost -= _holes_filled(counter, order, np.flatnonzero(misplaced))
    same = np.zeros(time_s.shape, dtype=bool)
    same[1:] = True
    columns = [time_s, slant_range_m, altitude_m, latitude_deg, longitude_deg]
    for values in columns if counter is None else [*columns, counter]:
        same[1:] &= values[1:] == values[:-1]
    drop_reasons = {
        "time_out_of_order": misplaced,
        "range_0_mm": slant_range_m == zero_range_m,
        "gps_0_0": (latitude_deg == 0) & (longitude_deg == 0),
    }
    if no_range_m is not None:
        drop_reasons["range_65535_mm"] = slant_range_m == no_range_m
    if minus_one_range_m is not None:
        drop_reasons["range_-1"] = minus_one
    drop_reasons["duplicate_row"] = same
    dropped = np.zeros(time_s.shape, dtype=bool)
    counts: dict[str, int] = dict(dropped_before or {})
    for reason, mask in drop_reasons.items():
        counts[reason] = int(np.count_nonzero(mask & ~dropped))
        dropped |= mask
    if not np.all(dropped) and max_speed_m_s != math.inf:
        glitch = _gps_glitches(
            time_s, latitude_deg, longitude_deg, ~dropped, max_speed_m_s, line_number, where
        )
        counts["gps_jump"] = int(np.count_nonzero(glitch))
        dropped |= glitch
    if not np.all(dropped) and max_speed_m_s != math.inf:
        jumped = _range_jumps(time_s, slant_range_m, ~dropped, max_speed_m_s)
        counts["range_jump"] = int(np.count_nonzero(jumped))
        dropped |= jumped
    keep = ~dropped
    # The barometer is good on rows without a GPS fix or a range: the ground phase is read
    # over them too (a first fix during the climb must not make the climb the ground).
    _, ground, _ = detect_takeoff(
        altitude_m[ordered & ~same], takeoff_altitude_m=takeoff_altitude_m
    )
    if not np.any(keep):
        raise ValueError(
            f"{where}: every one of its {time_s.size} rows is flagged invalid "
            f"({', '.join(f'{v} {k}' for k, v in counts.items() if v)}); nothing to replay"
        )

    def kept(values: np.ndarray | None) -> np.ndarray | None:
        return None if values is None else values[keep]

    return FlightLog(
        time_s=time_s[keep],
        slant_range_m=slant_range_m[keep],
        altitude_m=altitude_m[keep],
        latitude_deg=latitude_deg[keep],
        longitude_deg=longitude_deg[keep],
        yaw_rad=kept(yaw_rad),
        line_number=line_number[keep],
        source=source,
        format=format,
        lost_packets=lost,
        dropped_rows=counts,
        waypoint_mark=kept(waypoint_mark),
        fix_sigma_m=kept(fix_sigma_m),
        takeoff_altitude_m=takeoff_altitude_m,
        ground_reference_m=ground,
    )


def _out_of_order(time_s: np.ndarray) -> np.ndarray:
    """Single rows whose time breaks the order of their neighbours (which agree with each
    other): a timestamp above the next row's, or below the previous row's."""
    t = time_s
    odd = np.zeros(t.shape, dtype=bool)
    if t.size < 3:  # two rows out of order: no telling which one is wrong
        return odd
    prev, cur, nxt = t[:-2], t[1:-1], t[2:]
    odd[1:-1] = ((cur > nxt) & (prev <= nxt)) | ((cur < prev) & (nxt >= prev))
    odd[0] = t[0] > t[1] and t[1] <= t[2]
    odd[-1] = t[-1] < t[-2] and t[-3] <= t[-2]
    # The first or last row has one neighbour to disagree with: its time is glitched when its
    # gap to it is over an hour and 10 times any other gap in the log (a 32-bit timestamp on
    # the last row stretched a 4-minute log to 12 hours).
    gaps = np.diff(t)
    if t.size > 3:
        inner = np.max(np.abs(gaps[1:-1]))
        odd[0] |= bool(gaps[0] > max(_LONE_ROW_GAP_S, 10.0 * inner))
        odd[-1] |= bool(gaps[-1] > max(_LONE_ROW_GAP_S, 10.0 * inner))
    # Two neighbours out of order with each other: either could be the odd one. Keep the one
    # closer to where the rows around the pair put it (evenly spaced between them).
    for k in np.flatnonzero(odd[:-1] & odd[1:]):
        if 0 < k and k + 2 < t.size:
            step = (t[k + 2] - t[k - 1]) / 3.0
            first_off = abs(t[k] - (t[k - 1] + step))
            second_off = abs(t[k + 1] - (t[k - 1] + 2.0 * step))
            odd[k + (first_off >= second_off)] = False
    return odd


def _lost_packets(counter: np.ndarray, time_s: np.ndarray) -> int:
    """Exchanges missing by the mod-256 counter, with wrapped gaps restored from the time.

    A step of the counter counts ``step - 1`` lost exchanges (mod 256; a repeat is a duplicated
    packet). Where the time since the previous row says more went missing - by the ranging
    period around that row - the multiple of 256 the counter wrapped through is added, if the
    time agrees with it to a few periods. Gaps longer than :data:`_MAX_WRAP_EXCHANGES` are
    read as pauses (no time resolution is fine enough to count wraps there), as is a
    contiguous counter over a long gap.
    """
    step = np.mod(np.diff(counter.astype(np.int64)), 256)
    dt = np.diff(time_s)
    regular = np.where((step == 1) & (dt > 0), dt, np.nan)
    counted = np.where(step == 0, 0, step - 1)
    if np.all(np.isnan(regular)):
        return int(np.sum(counted))
    period = float(np.nanmedian(regular))
    extra = 0
    # Only steps whose time could hide a wrap (or 255 lost, a counter step of 0) need a look.
    for k in np.flatnonzero(dt > (counted + 128) * period):
        local = regular[max(0, k - _PERIOD_WINDOW) : k + _PERIOD_WINDOW]
        here = float(np.nanmedian(local)) if np.any(~np.isnan(local)) else period
        by_time = round(dt[k] / here) - 1
        if by_time > _MAX_WRAP_EXCHANGES:
            continue
        base = 255 if step[k] == 0 else int(counted[k])
        wraps = max(round((by_time - base) / 256), 0)
        if abs(by_time - base - 256 * wraps) <= max(3.0, 0.005 * by_time):
            extra += base - int(counted[k]) + 256 * wraps
    return int(np.sum(counted)) + extra


def _holes_filled(counter: np.ndarray, order: np.ndarray, misplaced: np.ndarray) -> int:
    """Misplaced rows whose counter is one the ordered rows near them skip (mod 256)."""
    filled = 0
    for m in misplaced:
        at = int(np.searchsorted(order, m))
        near = counter[order[max(0, at - 8) : at + 8]].astype(np.int64)
        skipped = {
            int((a + k) % 256)
            for a, b in itertools.pairwise(near)
            for k in range(1, int((b - a) % 256))
            if (b - a) % 256 <= 16
        }
        filled += int(counter[m]) in skipped
    return filled


def _distance_m(lat1: Any, lon1: Any, lat2: Any, lon2: Any) -> Any:
    """Great-circle distance (haversine, spherical Earth): plenty for metre-level jumps."""
    p1, p2 = np.radians(lat1), np.radians(lat2)
    half = (
        np.sin((p2 - p1) / 2) ** 2
        + np.cos(p1) * np.cos(p2) * np.sin(np.radians(lon2 - lon1) / 2) ** 2
    )
    return 2.0 * _EARTH_RADIUS_M * np.arcsin(np.sqrt(np.clip(half, 0.0, 1.0)))


def _consistent_chain(
    time_s: np.ndarray,
    coords: tuple[np.ndarray, ...],
    distance_m: Callable[..., np.ndarray],
    weight: np.ndarray,
    speed_m_s: float,
    margin_m: float,
    slack_s: float = 0.0,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The heaviest chain of track pieces the flight could have flown, and where it broke.

    Points in time order: ``time_s`` (P,), coordinates ``coords`` (arrays of shape (P,)),
    ``weight`` (P,) rows each; ``distance_m(a, b)`` broadcasts over two coordinate tuples. Two
    points are reachable when they lie at most ``speed_m_s`` times their time gap plus
    ``slack_s`` (the timestamps' own uncertainty), plus ``margin_m``, apart. The track breaks
    between consecutive points that are not; the unbroken runs are pieces. A piece may follow an
    earlier one (at most :data:`_CHAIN_LOOKBACK` back) when one of its first
    :data:`_JOIN_POINTS` points is reachable from one of that piece's last ones in the time
    between the two pieces, the points skipped at the join dropped with it: an outlier within
    reach on one side but not the other ends a piece without cutting the flight in two. The
    chain with the most weight is kept: a glitch that lasts (a GPS offset for 10 s, a run of
    sentinel ranges) is skipped whole, not rejoined as soon as enough time has passed to explain
    its jump.

    Returns the kept mask (P,), the breaks (index of the point before each) and their jumps (m).
    """
    n = time_s.size

    def at(index: Any) -> tuple[np.ndarray, ...]:
        return tuple(c[index] for c in coords)

    def reach(a: np.ndarray, b: np.ndarray, gap_s: np.ndarray | None = None) -> np.ndarray:
        gap = (time_s[b] - time_s[a] if gap_s is None else gap_s) + slack_s
        return (gap >= 0) & (distance_m(at(a), at(b)) <= speed_m_s * gap + margin_m)

    step_m = distance_m(at(slice(None, -1)), at(slice(1, None)))
    breaks = np.flatnonzero(~reach(np.arange(n - 1), np.arange(1, n)))
    if breaks.size == 0:
        return np.ones(n, dtype=bool), breaks, step_m[breaks]
    starts, ends = np.r_[0, breaks + 1], np.r_[breaks, n - 1]
    total = np.r_[0.0, np.cumsum(weight, dtype=float)]  # weight of points a..b: total[b+1]-total[a]
    head = starts.copy()  # where each piece's best chain enters it
    best = total[ends + 1] - total[starts]  # best chain ending at each piece's last point
    previous = np.full(starts.size, -1)
    cut = np.full(starts.size, -1)  # the point of the previous piece the chain leaves it at
    back = np.arange(_JOIN_POINTS)
    for j in range(1, starts.size):
        earlier = np.arange(max(0, j - _CHAIN_LOOKBACK), j)
        tails = ends[earlier][:, None] - back[None, :]  # (K, L) last points of earlier pieces
        valid = tails >= head[earlier][:, None]
        pieces, tails = np.broadcast_to(earlier[:, None], tails.shape)[valid], tails[valid]
        heads = starts[j] + back[starts[j] + back <= ends[j]]
        # Judged over the time between the two pieces, as if the points skipped were not
        # there: a wider gap would let an offset that lasts rejoin through its own first points.
        between_s = (time_s[starts[j]] - time_s[ends[pieces]])[:, None]
        ok = reach(
            tails[:, None], heads[None, :], np.broadcast_to(between_s, (len(tails), len(heads)))
        )
        if not np.any(ok):
            continue
        left = best[pieces] - (total[ends[pieces] + 1] - total[tails + 1])
        value = np.where(ok, left[:, None] + (total[ends[j] + 1] - total[heads])[None, :], -1.0)
        k, q = np.unravel_index(int(np.argmax(value)), value.shape)
        if value[k, q] > best[j]:
            best[j], head[j] = value[k, q], heads[q]
            previous[j], cut[j] = pieces[k], tails[k]
    kept = np.zeros(n, dtype=bool)
    j, last = int(np.argmax(best)), ends[int(np.argmax(best))]
    while j >= 0:
        kept[head[j] : last + 1] = True
        j, last = int(previous[j]), int(cut[j])
    return kept, breaks, step_m[breaks]


def _time_resolution_s(time_s: np.ndarray) -> float:
    """The timestamps' resolution: the smallest step between rows (a whole second in a log
    written in seconds), at most :data:`_MAX_SLACK_S`. The glitch tests allow it on top of
    every gap: rows stamped alike were not taken at once."""
    steps = np.diff(time_s)
    return min(float(np.min(steps[steps > 0])), _MAX_SLACK_S) if np.any(steps > 0) else 0.0


def _gps_glitches(
    time_s: np.ndarray,
    lat_deg: np.ndarray,
    lon_deg: np.ndarray,
    valid: np.ndarray,
    max_speed_m_s: float,
    line_number: np.ndarray,
    where: str,
) -> np.ndarray:
    """Rows (of ``valid`` ones) off the longest GPS track the flight could have flown."""
    rows = np.flatnonzero(valid)
    lat, lon, t = lat_deg[rows], lon_deg[rows], time_s[rows]
    new = np.ones(rows.size, dtype=bool)
    new[1:] = (lat[1:] != lat[:-1]) | (lon[1:] != lon[:-1])
    first = np.flatnonzero(new)  # first row of each segment (one fix repeated)
    segment_rows = np.diff(np.r_[first, rows.size])
    # Times are the epochs the fixes first appear at: a GPS reports a position once per update,
    # so a fix covers the flight since the previous one (1 s at 1 Hz), not the one ranging
    # period between the last row of one fix and the first of the next.
    t_first = t[first]
    kept, breaks, jumps = _consistent_chain(
        t_first,
        (lat[first], lon[first]),
        lambda a, b: _distance_m(a[0], a[1], b[0], b[1]),
        segment_rows,
        max_speed_m_s,
        _GPS_JUMP_MARGIN_M,
        slack_s=_time_resolution_s(t),
    )
    glitch = np.zeros(time_s.shape, dtype=bool)
    if breaks.size == 0:
        return glitch
    off = int(np.sum(segment_rows[~kept]))
    if off > _GPS_GLITCH_SHARE * rows.size:
        k = int(breaks[0])
        raise ValueError(
            f"{where} line {int(line_number[rows[first[k + 1]]])}: the GPS fix jumps "
            f"{jumps[0]:.0f} m in {t_first[k + 1] - t_first[k]:.2f} s (faster than "
            f"max_speed_m_s = {max_speed_m_s:g} m/s), and {off} of {rows.size} rows lie off the "
            "longest consistent track: two flights joined, or a GPS that cannot be trusted "
            "(max_speed_m_s=math.inf turns the test off)"
        )
    glitch[rows[np.repeat(~kept, segment_rows)]] = True
    return glitch


def _range_jumps(
    time_s: np.ndarray, slant_range_m: np.ndarray, valid: np.ndarray, max_speed_m_s: float
) -> np.ndarray:
    """Rows (of ``valid`` ones) whose range the flight could not have changed to in time.

    A range to a node on the ground changes no faster than the drone flies; a jump of more is a
    corrupt value (a 32-bit "no range", a range logged in another unit, a multipath outlier).
    """
    rows = np.flatnonzero(valid)
    slack_s = _time_resolution_s(time_s[rows])
    jumped = np.zeros(time_s.shape, dtype=bool)
    # Isolated spikes first, all at once (a row out of reach of both neighbours, which reach
    # each other): what the chain would drop, without a chain step each (30 % spikes on two
    # million rows took 40 s that way).
    for _ in range(3):
        if rows.size < 3:
            break
        t, z = time_s[rows], slant_range_m[rows]
        limit = max_speed_m_s * (np.diff(t) + slack_s) + _RANGE_JUMP_MARGIN_M
        out = np.abs(np.diff(z)) > limit  # consecutive rows out of each other's reach
        across_s = t[2:] - t[:-2] + slack_s
        across = np.abs(z[2:] - z[:-2]) <= max_speed_m_s * across_s + _RANGE_JUMP_MARGIN_M
        spike = np.zeros(rows.size, dtype=bool)
        spike[1:-1] = out[:-1] & out[1:] & across
        if not np.any(spike):
            break
        jumped[rows[spike]] = True
        rows = rows[~spike]
    kept, _, _ = _consistent_chain(
        time_s[rows],
        (slant_range_m[rows],),
        lambda a, b: np.abs(a[0] - b[0]),
        np.ones(rows.size),
        max_speed_m_s,
        _RANGE_JUMP_MARGIN_M,
        slack_s=slack_s,
    )
    jumped[rows[~kept]] = True
    return jumped
