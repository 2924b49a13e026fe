"""The duty-cycle limiter at its boundary (found with ``HYPOTHESIS_PROFILE=explore``)."""

from __future__ import annotations

import pytest

from uwbloc.hardware.duty_cycle import DutyCycleLimiter

SUM_ATOL = 1e-12  # rounding in the airtime sums


@pytest.mark.parametrize(("limit", "window_s"), [(0.01, 1.0), (0.1, 60.0), (0.5, 1.0)])
def test_a_transmission_filling_the_whole_budget_is_legal_and_waits_for_an_empty_window(
    limit, window_s
):
    """``airtime == limit * window`` was refused ("exceeds the budget") - the rule is "at most".
    Back to back, each such transmission waits until the previous one has left the window."""
    airtime = limit * window_s
    limiter = DutyCycleLimiter(limit, window_s)
    t = 0.0
    starts = []
    for _ in range(4):
        start = limiter.earliest_start(t, airtime)
        limiter.record(start, airtime, t)
        starts.append(start)
        t = start + airtime
    assert starts == pytest.approx([k * window_s for k in range(4)], abs=1e-9 * window_s)
    assert limiter.busiest_window() <= limit + SUM_ATOL


def test_a_transmission_above_the_budget_is_still_refused():
    with pytest.raises(ValueError, match=r"exceeds the 0\.01 s budget"):
        DutyCycleLimiter(0.01, 1.0).earliest_start(0.0, 0.0100001)
