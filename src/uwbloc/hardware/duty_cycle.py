"""A transmitter duty-cycle limit, as the 868 MHz short-range-device rules impose.

ETSI EN 300 220-2 limits the share of time a device may transmit in each sub-band: 0.1 %, 1 % or
10 %. The drone's CC1200 sends its wake-up beacons in sub-band g3 (869.40-869.65 MHz), 10 % -
the default. EN 300 220 measures the duty cycle over one hour; :class:`DutyCycleLimiter` enforces
it over every sliding window of ``window_s`` (default 60 s), which is stricter (a limit met in
every minute is met in every hour).

The limiter delays a transmission until the airtime inside the window that ends with it is within
the limit. Checking that one window per transmission suffices: any window's airtime is at most
that of the window ending with the last transmission that starts inside it. The waiting this
causes is accounted (:attr:`DutyCycleLimiter.waited_s`, :attr:`DutyCycleLimiter.delayed`).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

import numpy as np

from uwbloc._validation import check_positive_scalar

__all__ = ["ETSI_G3_DUTY_CYCLE", "DutyCycleLimiter", "busiest_window_duty_cycle"]

#: ETSI EN 300 220-2 sub-band g3 (869.40-869.65 MHz): 10 % duty cycle.
ETSI_G3_DUTY_CYCLE = 0.10


@dataclass
class DutyCycleLimiter:
    """Sliding-window transmit-time budget.

    Parameters
    ----------
    limit : float in (0, 1]
        Largest share of any ``window_s`` spent transmitting (1 disables the limit).
    window_s : float
        Length of the sliding window.
    """

    limit: float = ETSI_G3_DUTY_CYCLE
    window_s: float = 60.0
    waited_s: float = 0.0
    delayed: int = 0
    transmissions: int = 0
    airtime_s: float = 0.0
    _log: deque[tuple[float, float]] = field(default_factory=deque, repr=False)
    _starts: list[float] = field(default_factory=list, repr=False)
    _ends: list[float] = field(default_factory=list, repr=False)

    def __post_init__(self) -> None:
        check_positive_scalar(self.limit, "duty_cycle_limit")
        if self.limit > 1:
            raise ValueError(f"`duty_cycle_limit` must lie in (0, 1], got {self.limit:g}")
        check_positive_scalar(self.window_s, "duty_cycle_window_s")

    def earliest_start(self, now_s: float, airtime_s: float) -> float:
        """Earliest time >= ``now_s`` a transmission of ``airtime_s`` may start."""
        if airtime_s > self.limit * self.window_s:
            raise ValueError(
                f"a {airtime_s:g} s transmission exceeds the {self.limit * self.window_s:g} s "
                f"budget of a {self.window_s:g} s window at duty cycle {self.limit:g}"
            )
        # Scheduled against a budget a hair below the limit, so that rounding in the sums never
        # puts a window above it. A transmission that fills the whole budget (legal: the rule
        # is "at most") then waits until the window holds nothing else.
        budget = self.limit * self.window_s * (1.0 - 1e-9)
        if self.limit >= 1:
            return now_s
        window_start = now_s + airtime_s - self.window_s
        used = sum(e - max(s, window_start) for s, e in self._log if e > window_start)
        excess = used + airtime_s - budget
        if excess <= 1e-12:
            return now_s
        # Slide the window until `excess` of the old airtime has left it.
        for s, e in self._log:
            if e <= window_start:
                continue
            inside = e - max(s, window_start)
            if inside >= excess:
                return max(s, window_start) + excess - airtime_s + self.window_s
            excess -= inside
            window_start = e
        # Only a transmission filling the whole budget gets here: it waits until the old
        # airtime has left the window entirely (window_start is the last one's end).
        return max(now_s, window_start - airtime_s + self.window_s)

    def record(self, start_s: float, airtime_s: float, requested_s: float) -> None:
        """Account a transmission that started at ``start_s`` (asked for at ``requested_s``)."""
        self._log.append((start_s, start_s + airtime_s))
        while self._log and self._log[0][1] <= start_s - self.window_s:
            self._log.popleft()
        self._starts.append(start_s)
        self._ends.append(start_s + airtime_s)
        self.transmissions += 1
        self.airtime_s += airtime_s
        if start_s > requested_s + 1e-12:
            self.delayed += 1
            self.waited_s += start_s - requested_s

    def busiest_window(self) -> float:
        """Largest duty cycle over every sliding window of ``window_s`` seen so far."""
        return busiest_window_duty_cycle(self._starts, self._ends, self.window_s)


def busiest_window_duty_cycle(starts_s: list[float], ends_s: list[float], window_s: float) -> float:
    """Largest airtime share of any window of ``window_s`` over transmissions [start, end).

    The maximum is attained by a window ending where a transmission ends, so those windows are
    checked (each in O(log n)).
    """
    if not starts_s:
        return 0.0
    starts = np.asarray(starts_s, dtype=float)
    ends = np.asarray(ends_s, dtype=float)
    order = np.argsort(starts)
    starts, ends = starts[order], ends[order]
    cumulative = np.concatenate([[0.0], np.cumsum(ends - starts)])
    lo = ends - window_s
    # Transmissions ending after lo (and starting before each window's end): first..k.
    first = np.searchsorted(ends, lo, side="right")
    index = np.arange(len(ends))
    total = cumulative[index + 1] - cumulative[first]
    # The first one may be cut by the window's start.
    total -= np.clip(lo - starts[np.minimum(first, index)], 0.0, None)
    return float(np.max(total) / window_s)
