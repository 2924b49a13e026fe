"""Adversarial pass over the public API (issue 12): a few hundred scripted cases, counted.

Every case calls one public function with valid, odd or malformed input and states what it
expects: a clear error (``ValueError``/``TypeError`` raised by uwbloc's own checks), a result
that passes a check (position within a tolerance, data conserved, ...), or either. Outcomes are
counted as clear errors, correct results, tracebacks/wrong exception types (anything else, or a
ValueError/TypeError raised inside numpy/scipy/matplotlib), hangs (> 60 s, SIGALRM), silent
garbage (accepted where an error was due, or a result failing its check) and valid inputs
wrongly rejected; RuntimeWarnings and stderr output are listed. Areas: ``localize`` 2-D and 3-D
(every method and option, batches, dtypes, bad rows), ``Waypoints``, ``read_waypoints_csv``,
``read_flight_log``/``replay_flight``, planning, simulation, experiments, ``uwbloc.plot``.

Run: ``python benchmarks/adversarial_pass.py [AREA ...] [-v]`` (areas: localize, localize-3d,
waypoints, csv, flight-log, planning, simulation, experiments, plot; default all, ~2 min).
Solver-internal failures known at the time of writing are listed in the adversarial report and
kept as strict xfail tests in ``tests/localization/test_adversarial_boundaries.py``.
"""

from __future__ import annotations

import atexit
import contextlib
import io
import os
import shutil
import signal
import sys
import tempfile
import time
import traceback
import warnings
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from decimal import Decimal
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np
import pymap3d

import uwbloc
from uwbloc import (
    Deployment,
    FaultConfig,
    FlightPlan,
    MissionConfig,
    Status,
    SurveyScenario,
    Waypoints,
    calibrate_range_bias,
    evaluate_mission,
    localize,
    plan_for,
    read_flight_log,
    read_waypoints_csv,
    run_mission,
    run_sweep,
    simulate_session,
)
from uwbloc.experiments.synthetic_flight import SyntheticFlightConfig, synthetic_fwf_flight
from uwbloc.localization.synthetic import random_problems

HANG_S = 60
CLEAR, CORRECT, CRASH, HANG, GARBAGE, REJECTED = (
    "clear error",
    "correct result",
    "traceback/wrong type",
    "hang",
    "silent garbage",
    "valid input rejected",
)


@dataclass
class Case:
    area: str
    name: str
    call: Callable[[], Any]
    expect: str  # "error" | "ok" | "any"
    check: Callable[[Any], bool | str] | None = None  # for results: True/"" = fine


@dataclass
class Outcome:
    case: Case
    kind: str
    detail: str
    seconds: float
    warnings: list[str] = field(default_factory=list)
    stderr: str = ""


class _Timeout(Exception):
    pass


def _alarm(signum, frame):
    raise _Timeout()


def run_case(case: Case) -> Outcome:
    previous = signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(HANG_S)
    err = io.StringIO()
    start = time.perf_counter()
    caught: list[warnings.WarningMessage] = []
    try:
        with warnings.catch_warnings(record=True) as caught, contextlib.redirect_stderr(err):
            warnings.simplefilter("always")
            try:
                result = case.call()
            except _Timeout:
                return Outcome(case, HANG, f"> {HANG_S} s", time.perf_counter() - start)
            except (ValueError, TypeError) as exc:
                kind = REJECTED if case.expect == "ok" else CLEAR
                detail = f"{type(exc).__name__}: {exc}"
                # A ValueError/TypeError raised by numpy/python internals, not by uwbloc's
                # checks, is still a crash deep inside: look at where it was raised.
                tb = traceback.extract_tb(exc.__traceback__)
                origin = tb[-1].filename if tb else ""
                if kind == CLEAR and "uwbloc" not in origin and "adversarial_pass" not in origin:
                    kind = CRASH
                    detail += f"  [raised in {origin.split('site-packages/')[-1]}:{tb[-1].lineno}]"
                return _finish(case, kind, detail, start, caught, err)
            except Exception as exc:
                tb = traceback.extract_tb(exc.__traceback__)
                where = f"{tb[-1].filename.split('src/')[-1]}:{tb[-1].lineno}" if tb else ""
                return _finish(
                    case, CRASH, f"{type(exc).__name__}: {exc} [{where}]", start, caught, err
                )
            if case.expect == "error":
                return _finish(case, GARBAGE, f"accepted: {_short(result)}", start, caught, err)
            try:
                verdict: bool | str = True if case.check is None else case.check(result)
            except Exception as exc:
                verdict = f"HARNESS CHECK FAILED {type(exc).__name__}: {exc}"
            if not isinstance(verdict, str):
                verdict = bool(verdict) or "check returned False"
            if verdict is True or verdict == "":
                return _finish(case, CORRECT, _short(result), start, caught, err)
            return _finish(case, GARBAGE, f"{verdict} | {_short(result)}", start, caught, err)
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)


def _finish(case, kind, detail, start, caught, err) -> Outcome:
    notes = [f"{w.category.__name__}: {w.message}" for w in caught]
    return Outcome(case, kind, detail, time.perf_counter() - start, notes, err.getvalue())


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) < 200 else text[:200] + "..."


def report(outcomes: list[Outcome], verbose: bool = False) -> Counter:
    counts: Counter = Counter(o.kind for o in outcomes)
    bad = [o for o in outcomes if o.kind not in (CLEAR, CORRECT)]
    for o in bad:
        print(
            f"  [{o.kind}] {o.case.area}: {o.case.name} ({o.seconds:.1f} s)\n      {o.detail[:400]}"
        )
    noisy = [o for o in outcomes if o.warnings or o.stderr.strip()]
    for o in noisy:
        print(
            f"  [warning/stderr] {o.case.area}: {o.case.name}: {o.warnings[:2]} {o.stderr[:200]!r}"
        )
    if verbose:
        for o in outcomes:
            print(f"  {o.kind:22s} {o.case.area}: {o.case.name}: {o.detail[:160]}")
    for o in outcomes:
        if o.kind == CLEAR and not any(mark in o.detail for mark in ("`", "=", "path")):
            print(f"  [names no argument?] {o.case.area}: {o.case.name}: {o.detail[:200]}")
    slow = [o for o in outcomes if o.seconds > 10]
    for o in slow:
        print(f"  [slow {o.seconds:.0f} s] {o.case.area}: {o.case.name}")
    return counts


P = random_problems(8, n_waypoints=5, sigma_m=0.1, rng=0)
A, R, NODES = P.anchors_m, P.ranges_m, P.nodes_m
A0, R0, N0 = A[0], R[0], NODES[0]
EXACT = np.linalg.norm(A - NODES[:, None], axis=-1)  # noise-free ranges
TOL = 1.0  # metres: noise 0.1 m on ranges 10-50 m, N = 5
METHODS = uwbloc.METHODS


def close(nodes, tol=TOL, rows=None):
    def check(res):
        pos = np.asarray(res.position_m)
        want = np.asarray(nodes)
        if pos.shape != want.shape:
            return f"shape {pos.shape} != {want.shape}"
        ok = np.asarray(res.success)
        err = np.linalg.norm((pos - want) / tol, axis=-1) * tol
        sel = np.ones(ok.shape, bool) if rows is None else rows
        if not np.all(ok[sel]):
            return f"success False: {np.asarray(res.message)[sel][~ok[sel]][:2]}"
        if not np.all(err[sel] < tol):
            return f"error {np.max(err[sel]):.3g} m"
        return True

    return check


def one_bad_row(row, nodes, method, tol=None):
    tol = (3.0 if method == "two-circle" else TOL) if tol is None else tol

    def check(res):
        ok = np.asarray(res.success)
        if ok[row]:
            return "bad row success=True"
        if not np.all(np.isnan(res.position_m[row])):
            return f"bad row position {res.position_m[row]} not NaN"
        if not (int(res.status[row]) & Status.INVALID_INPUT):
            return f"bad row status {Status(int(res.status[row]))!r}"
        others = np.ones(len(ok), bool)
        others[row] = False
        return close(nodes, tol=tol, rows=others)(res)

    return check


def cases() -> list[Case]:
    out: list[Case] = []
    add = lambda name, call, expect, check=None: out.append(  # noqa: E731
        Case("localize", name, call, expect, check)
    )
    # Every method: single, batch, 2-D batch shape, N = 3.
    for m in METHODS:
        tol = 3.0 if m == "two-circle" else TOL  # the initialiser alone uses three way-points
        add(f"{m} single", lambda m=m: localize(A0, R0, method=m), "ok", close(N0, tol))
        add(f"{m} batch", lambda m=m: localize(A, R, method=m), "ok", close(NODES, tol))
        add(
            f"{m} batch (2,4)",
            lambda m=m: localize(A.reshape(2, 4, 5, 2), R.reshape(2, 4, 5), method=m),
            "ok",
            close(NODES.reshape(2, 4, 2), tol),
        )
        p3 = random_problems(6, n_waypoints=3, sigma_m=0.0, rng=3)
        # N = 3 noise-free: every method exact (up to ambiguity of the 3-circle problem).
        add(
            f"{m} N=3 exact",
            lambda m=m, p3=p3: localize(p3.anchors_m, p3.ranges_m, method=m),
            "ok",
            close(p3.nodes_m, tol=1e-6),
        )
        add(
            f"{m} empty batch",
            lambda m=m: localize(np.zeros((0, 5, 2)), np.zeros((0, 5)), method=m),
            "ok",
            lambda res: res.position_m.shape == (0, 2) or f"shape {res.position_m.shape}",
        )
        add(
            f"{m} empty batch (3,0)",
            lambda m=m: localize(np.zeros((3, 0, 5, 2)), np.zeros((3, 0, 5)), method=m),
            "ok",
            lambda res: res.position_m.shape == (3, 0, 2) or f"shape {res.position_m.shape}",
        )
        for n in (0, 1, 2):
            add(
                f"{m} N={n}",
                lambda m=m, n=n: localize(A[:, :n], R[:, :n], method=m),
                "error",
            )
        # One bad problem must not sink the batch.
        for label, where, value in [
            ("NaN range", "r", np.nan),
            ("inf range", "r", np.inf),
            ("negative range", "r", -1.0),
            ("NaN anchor", "a", np.nan),
            ("-inf anchor", "a", -np.inf),
        ]:

            def bad(m=m, where=where, value=value):
                a, r = A.copy(), R.copy()
                if where == "r":
                    r[3, 2] = value
                else:
                    a[3, 2, 1] = value
                return localize(a, r, method=m)

            add(f"{m} batch with {label}", bad, "ok", one_bad_row(3, NODES, m))

        def bad_sigma(m=m):
            s = np.full(R.shape, 0.1)
            s[3, 1] = -0.1
            return localize(A, R, method=m, sigma_m=s)

        add(f"{m} batch with negative sigma", bad_sigma, "ok", one_bad_row(3, NODES, m))

        def bad_sigma_nan(m=m):
            s = np.full(R.shape, 0.1)
            s[3, 1] = np.nan
            return localize(A, R, method=m, sigma_m=s)

        add(f"{m} batch with NaN sigma", bad_sigma_nan, "ok", one_bad_row(3, NODES, m))
        add(
            f"{m} single NaN range",
            lambda m=m: localize(A0, np.r_[np.nan, R0[1:]], method=m),
            "error",
        )
        add(
            f"{m} single flag NaN",
            lambda m=m: localize(A0, np.r_[np.nan, R0[1:]], method=m, invalid="flag"),
            "ok",
            lambda res: (
                (not res.success and bool(res.status & Status.INVALID_INPUT)) or "not flagged"
            ),
        )
        # Degenerate geometry: all way-points in one point.
        add(
            f"{m} coincident way-points",
            lambda m=m: localize(np.zeros((4, 2)) + 3.0, [5.0, 5.0, 5.0, 5.0], method=m),
            "any",
            lambda res: (not res.success) or "success=True on coincident way-points",
        )
        add(
            f"{m} coincident way-points in batch",
            lambda m=m: localize(
                np.r_[A[:2], np.full((1, 5, 2), 3.0)], np.r_[R[:2], np.full((1, 5), 5.0)], method=m
            ),
            "ok",
            lambda res: (
                (not res.success[2] and bool(res.success[0])) or f"{res.success} {res.message[2]}"
            ),
        )
        # Extreme scales without sigma (the reproducer had no sigma).
        for s in (1e200, 1e-200, 1e-30, 1e50, 1e100):
            add(
                f"{m} scale {s:g} no sigma",
                lambda m=m, s=s: localize(A * s, R * s, method=m),
                "ok",
                lambda res, s=s, tol=tol: close(NODES * s, tol=tol * s)(res),
            )
        # Mixed dtypes / containers.
        add(
            f"{m} int anchors",
            lambda m=m: localize(np.round(A0).astype(int), R0, method=m),
            "ok",
            close(N0, tol=3),
        )
        add(
            f"{m} float32",
            lambda m=m: localize(A0.astype(np.float32), R0.astype(np.float32), method=m),
            "ok",
            close(N0, tol),
        )
        add(
            f"{m} lists",
            lambda m=m: localize(A0.tolist(), R0.tolist(), method=m),
            "ok",
            close(N0, tol),
        )
        add(
            f"{m} 3-D anchors 1 way-point NaN z",
            lambda m=m: localize(np.c_[A0, [np.nan, 1, 2, 3, 4]], R0, method=m),
            "error",
        )

    add("x0 for newton", lambda: localize(A, R, x0_m=NODES + 1.0), "ok", close(NODES))
    add("x0 shape (2,) broadcast", lambda: localize(A, R, x0_m=NODES[0]), "any", close(NODES))
    add("x0 NaN", lambda: localize(A0, R0, x0_m=[np.nan, 0.0]), "error")
    add(
        "x0 inf in batch",
        lambda: localize(A, R, x0_m=np.r_[[[np.inf, 0]], NODES[1:]]),
        "any",
        lambda res: (not res.success[0] and bool(np.all(res.success[1:]))) or f"{res.success}",
    )
    add("x0 wrong shape", lambda: localize(A, R, x0_m=np.zeros((3, 2))), "error")
    add("x0 (3,) values", lambda: localize(A0, R0, x0_m=[1.0, 2.0, 3.0]), "error")
    add("x0 string", lambda: localize(A0, R0, x0_m="0,0"), "error")
    add("x0 with rbmml", lambda: localize(A0, R0, method="rbmml", x0_m=N0), "any", close(N0))
    add(
        "x0 far away 1e6",
        lambda: localize(A0, R0, x0_m=[1e6, 1e6]),
        "any",
        lambda res: (not res.success) or close(N0)(res),
    )
    add("x0 with lm", lambda: localize(A, R, method="lm", x0_m=NODES + 2.0), "ok", close(NODES))
    for v in (0, -1, 1.5, True, "20", 2**63, None, np.int64(5), np.int32(30)):
        expect = "ok" if v is None or isinstance(v, np.integer) else "error"
        add(
            f"max_iterations={v!r}",
            lambda v=v: localize(A, R, max_iterations=v),
            expect,
            close(NODES),
        )
    for v in (-1.0, np.nan, np.inf, "1e-6", True, 1e300, 1e-300, 0.0, 0, np.float32(1e-6), 1e-6):
        expect = (
            "error"
            if (
                isinstance(v, str)
                or isinstance(v, bool)
                or (isinstance(v, float) and (not np.isfinite(v) or v < 0))
            )
            else "any"
        )
        add(
            f"tol_m={v!r}",
            lambda v=v: localize(A, R, tol_m=v),
            expect,
            None if type(v) is float and v == 1e300 else close(NODES),
        )
    for v in ("bogus", "", None, 3, "NEWTON", "Newton "):
        add(f"method={v!r}", lambda v=v: localize(A0, R0, method=v), "error")
    for v in ("bogus", None, "FLAG", 1):
        add(f"invalid={v!r}", lambda v=v: localize(A, R, invalid=v), "error")
    add(
        "invalid=raise with bad row",
        lambda: localize(A, np.r_[R[:1] * np.nan, R[1:]], invalid="raise"),
        "error",
    )

    # sigma_m
    s_cases = {
        "scalar": (0.1, "ok"),
        "(N,)": (np.full(5, 0.1), "ok"),
        "(B,N)": (np.full((8, 5), 0.1), "ok"),
        "(B,1)": (np.full((8, 1), 0.1), "ok"),
        "(B,) wrong": (np.full(8, 0.1), "error"),
        "(3,) wrong": (np.full(3, 0.1), "error"),
        "0": (0.0, "error"),
        "-0.1": (-0.1, "error"),
        "NaN": (np.nan, "error"),
        "inf": (np.inf, "error"),
        "1e-300": (1e-300, "ok"),
        "1e300": (1e300, "ok"),
        "list": ([0.1] * 5, "ok"),
        "bool": (True, "error"),
        "string": ("0.1", "error"),
        "complex": (0.1 + 0j, "error"),
        "unequal": (np.r_[0.05, 0.1, 0.2, 0.1, 1.0], "ok"),
    }
    for label, (value, expect) in s_cases.items():
        for m in ("newton", "lm", "srls", "paper"):
            add(
                f"{m} sigma_m {label}",
                lambda v=value, m=m: localize(A, R, sigma_m=v, method=m),
                expect,
                close(NODES),
            )
    add("single sigma 0", lambda: localize(A0, R0, sigma_m=0.0), "error")
    # anchor_sigma_m
    as_cases = {
        "scalar": (0.3, "ok"),
        "(N,)": (np.full(5, 0.3), "ok"),
        "(B,N,2)": (np.full((8, 5, 2), 0.3), "ok"),
        "(2,) per axis": (np.array([0.3, 0.1]), "ok"),
        "zero": (0.0, "ok"),
        "negative": (-0.3, "error"),
        "NaN": (np.nan, "error"),
        "huge 1e6": (1e6, "any"),
        "(3,) wrong": (np.full(3, 0.3), "error"),
        "string": ("0.3", "error"),
    }
    for label, (value, expect) in as_cases.items():
        add(
            f"anchor_sigma_m {label}",
            lambda v=value: localize(A, R, anchor_sigma_m=v),
            expect,
            close(NODES, tol=2.0) if label != "huge 1e6" else None,
        )
    add(
        "anchor_sigma_m with lm",
        lambda: localize(A, R, anchor_sigma_m=0.3, method="lm"),
        "any",
        close(NODES),
    )
    add(
        "anchor_sigma_m with 3-D",  # supported since issue 10's pass: the node at height 0
        lambda: localize(np.c_[A0, np.full(5, 15.0)], np.hypot(R0, 15.0), anchor_sigma_m=0.3),
        "any",
        close(np.r_[N0, 0.0]),
    )

    # robust options
    nlos = R.copy()
    nlos[:, 0] += 8.0
    P6 = random_problems(8, n_waypoints=7, sigma_m=0.1, rng=4)
    r6 = P6.ranges_m.copy()
    r6[:, 2] += 10.0
    for loss in ("huber", "soft_l1", "cauchy"):
        add(f"loss={loss}", lambda loss=loss: localize(A, R, loss=loss), "ok", close(NODES))
        add(
            f"loss={loss} NLOS N=7",
            lambda loss=loss: localize(P6.anchors_m, r6, loss=loss),
            "ok",
            close(P6.nodes_m, tol=2.0),
        )
        for m in ("paper", "rbmml", "two-circle", "srls", "lm"):
            add(
                f"loss={loss} method={m}",
                lambda loss=loss, m=m: localize(A, R, loss=loss, method=m),
                "error",
            )
    for v in ("bogus", None, "Huber", "arctan", "linear "):
        add(f"loss={v!r}", lambda v=v: localize(A, R, loss=v), "error")
    for v in (0.0, -1.0, np.nan, np.inf, "1", True, 1e-300, 1e300, [1.0, 2.0]):
        expect = "error" if not (isinstance(v, float) and np.isfinite(v) and v > 0) else "any"
        add(
            f"f_scale_m={v!r}",
            lambda v=v: localize(A, R, loss="huber", f_scale_m=v),
            expect,
            close(NODES) if expect == "any" else None,
        )
    add("f_scale_m without loss", lambda: localize(A, R, f_scale_m=1.0), "any", close(NODES))
    add(
        "outliers=reject N=7 NLOS",
        lambda: localize(P6.anchors_m, r6, outliers="reject"),
        "ok",
        lambda res: (
            close(P6.nodes_m, tol=0.7)(res)
            if np.all(~res.inliers[:, 2])
            else f"range 2 kept: {res.inliers[:, 2]}"
        ),
    )
    add("outliers=reject N=3", lambda: localize(A[:, :3], R[:, :3], outliers="reject"), "error")
    add(
        "outliers=reject N=4",
        lambda: localize(A[:, :4], R[:, :4], outliers="reject"),
        "ok",
        close(NODES),
    )
    for v in ("bogus", None, True, "REJECT"):
        add(f"outliers={v!r}", lambda v=v: localize(A, R, outliers=v), "error")
    add(
        "outliers=reject method=lm",
        lambda: localize(A, R, outliers="reject", method="lm"),
        "any",
        close(NODES),
    )
    add(
        "outliers=reject batch NaN row",
        lambda: localize(A, np.r_[R[:1] * np.nan, R[1:]], outliers="reject"),
        "ok",
        one_bad_row(0, NODES, "newton"),
    )
    add(
        "outliers=reject + loss",
        lambda: localize(P6.anchors_m, r6, outliers="reject", loss="huber"),
        "any",
        close(P6.nodes_m, tol=2.0),
    )
    biased = P6.ranges_m + 0.7
    add(
        "estimate_bias N=7",
        lambda: localize(P6.anchors_m, biased, estimate_bias=True),
        "ok",
        lambda res: (
            close(P6.nodes_m)(res)
            if np.allclose(res.bias_m, 0.7, atol=0.5)
            else f"bias {res.bias_m}"
        ),
    )
    add("estimate_bias N=3", lambda: localize(A[:, :3], R[:, :3], estimate_bias=True), "error")
    add(
        "estimate_bias N=4 batch",
        lambda: localize(A[:, :4], R[:, :4], estimate_bias=True),
        "any",
        None,
    )
    for v in ("yes", 1, None, np.bool_(True)):
        add(
            f"estimate_bias={v!r}",
            lambda v=v: localize(P6.anchors_m, biased, estimate_bias=v),
            "any" if isinstance(v, np.bool_) else "error",
            close(P6.nodes_m),
        )
    add(
        "estimate_bias method=rbmml",
        lambda: localize(P6.anchors_m, biased, estimate_bias=True, method="rbmml"),
        "error",
    )
    add(
        "estimate_bias + reject",
        lambda: localize(P6.anchors_m, biased, estimate_bias=True, outliers="reject"),
        "any",
        close(P6.nodes_m),
    )
    add(
        "estimate_bias batch NaN row",
        lambda: localize(P6.anchors_m, np.r_[biased[:1] * np.nan, biased[1:]], estimate_bias=True),
        "ok",
        one_bad_row(0, P6.nodes_m, "newton"),
    )
    add("side in 2-D", lambda: localize(A0, R0, side="below"), "error")
    add("node_height_m in 2-D", lambda: localize(A0, R0, node_height_m=0.0), "error")

    # shapes
    add("anchors (5,)", lambda: localize(A0[:, 0], R0), "error")
    add("anchors (5,4)", lambda: localize(np.c_[A0, A0], R0), "error")
    add("anchors (5,1)", lambda: localize(A0[:, :1], R0), "error")
    add("ranges (4,)", lambda: localize(A0, R0[:4]), "error")
    add("ranges (8,) for (8,5,2)", lambda: localize(A, R[:, 0]), "error")
    add("ranges scalar", lambda: localize(A0, 5.0), "error")
    add("anchors scalar", lambda: localize(3.0, R0), "error")
    add("anchors None", lambda: localize(None, R0), "error")
    add("ranges None", lambda: localize(A0, None), "error")
    add("anchors ragged", lambda: localize([[0, 0], [1], [2, 2]], [1, 1, 1]), "error")
    add("anchors dict", lambda: localize({"a": 1}, R0), "error")
    add(
        "anchors object Decimal",
        lambda: localize(
            np.array([[Decimal(str(v)) for v in row] for row in A0], dtype=object), R0
        ),
        "any",
        close(N0),
    )
    add(
        "anchors Fractions",
        lambda: localize([[Fraction(int(v)) for v in row] for row in np.round(A0)], R0),
        "any",
        close(N0, tol=3),
    )
    add("anchors float16", lambda: localize(A0.astype(np.float16), R0), "any", close(N0, tol=3))
    add("anchors longdouble", lambda: localize(A0.astype(np.longdouble), R0), "any", close(N0))
    add(
        "anchors uint8",
        lambda: localize(np.abs(np.round(A0 / 10)).astype(np.uint8), R0),
        "any",
        None,
    )
    add("anchors datetime", lambda: localize(np.zeros((5, 2), dtype="datetime64[s]"), R0), "error")
    add(
        "anchors timedelta", lambda: localize(np.zeros((5, 2), dtype="timedelta64[s]"), R0), "error"
    )
    add(
        "anchors masked",
        lambda: localize(np.ma.masked_array(A0, mask=np.zeros_like(A0, bool)), R0),
        "any",
        close(N0),
    )
    add(
        "anchors structured",
        lambda: localize(np.zeros(5, dtype=[("x", float), ("y", float)]), R0),
        "error",
    )
    add("ranges bool mixed list", lambda: localize(A0, [1.0, True, 2.0, 3.0, 4.0]), "error")
    add("ranges np.bool_ array", lambda: localize(A0, np.ones(5, bool)), "error")
    add(
        "anchors non-contiguous",
        lambda: localize(np.asfortranarray(A)[:, ::1], R),
        "ok",
        close(NODES),
    )
    add("anchors reversed stride", lambda: localize(A[::-1], R[::-1]), "ok", close(NODES[::-1]))
    add(
        "anchors transposed view",
        lambda: localize(np.ascontiguousarray(A.transpose(1, 0, 2)).transpose(1, 0, 2), R),
        "ok",
        close(NODES),
    )

    def readonly():
        a, r = A.copy(), R.copy()
        a.flags.writeable = False
        r.flags.writeable = False
        return localize(a, r)

    add("read-only inputs", readonly, "ok", close(NODES))

    def unchanged():
        a, r = A.copy(), R.copy()
        for m in METHODS:
            localize(a, r, method=m)
            localize(a[0], r[0], method=m)
            localize(a, r, method=m, sigma_m=0.1)
        localize(a, r, outliers="reject")
        localize(a, r, estimate_bias=True)
        localize(a, r, anchor_sigma_m=np.full((8, 5, 2), 0.3))
        return bool(np.array_equal(a, A) and np.array_equal(r, R))

    add("inputs never modified", unchanged, "ok", lambda ok: ok or "input modified")
    add(
        "huge coordinates 1e307",
        lambda: localize(A0 * 1e306, R0 * 1e306),
        "ok",
        close(N0 * 1e306, tol=1e306),
    )
    add("huge offset 1e15 m", lambda: localize(A0 + 1e15, R0), "any", None)
    add(
        "GPS-sized offset 1e7 m",
        lambda: localize(A + 1e7, R),
        "ok",
        lambda res: close(NODES + 1e7, tol=TOL)(res),
    )
    add(
        "subnormal coordinates",
        lambda: localize(A0 * 1e-310, R0 * 1e-310),
        "any",
        lambda res: (not res.success) or close(N0 * 1e-310, tol=1e-310)(res),
    )
    add("all ranges zero", lambda: localize(A0, np.zeros(5)), "any", None)
    add(
        "one range zero exact",
        lambda: localize(A0, np.r_[0.0, np.linalg.norm(A0[1:] - A0[0], axis=1)]),
        "ok",
        close(A0[0], tol=1e-6),
    )
    add(
        "collinear way-points",
        lambda: localize(
            np.c_[np.arange(5.0) * 10, np.zeros(5)], np.hypot(np.arange(5.0) * 10 - 17, 9)
        ),
        "ok",
        lambda res: (
            (bool(res.status & Status.COLLINEAR) and abs(abs(res.position_m[1]) - 9) < 1e-6)
            or f"{res}"
        ),
    )
    add("big N=2000", lambda: localize(np.tile(A0, (400, 1)), np.tile(R0, 400)), "ok", close(N0))
    BIG = random_problems(1_000_000, rng=1)
    add(
        "batch 10^6",
        lambda: localize(BIG.anchors_m, BIG.ranges_m),
        "ok",
        lambda res: bool(np.mean(res.success) > 0.99) or f"success rate {np.mean(res.success)}",
    )
    return out


def cases_3d() -> list[Case]:
    out: list[Case] = []
    add = lambda name, call, expect, check=None: out.append(  # noqa: E731
        Case("localize 3-D", name, call, expect, check)
    )
    gen = np.random.default_rng(7)
    B, N = 6, 6
    a3 = np.concatenate([gen.uniform(-20, 20, (B, N, 2)), gen.uniform(10, 30, (B, N, 1))], axis=-1)
    node3 = np.c_[gen.uniform(-10, 10, (B, 2)), np.zeros(B)]
    r3 = np.linalg.norm(a3 - node3[:, None], axis=-1) + gen.normal(0, 0.05, (B, N))
    for m in ("newton", "srls", "lm"):
        add(f"{m} 3-D batch", lambda m=m: localize(a3, r3, method=m), "ok", close(node3, tol=2.5))
        add(
            f"{m} 3-D single",
            lambda m=m: localize(a3[0], r3[0], method=m),
            "ok",
            close(node3[0], tol=2.5),
        )
        add(
            f"{m} slant domain",
            lambda m=m: localize(a3, r3, method=m, node_height_m=0.0),
            "ok",
            close(node3, tol=1.0),
        )
        add(
            f"{m} slant node_height (B,)",
            lambda m=m: localize(a3, r3, method=m, node_height_m=np.zeros(B)),
            "ok",
            close(node3, tol=1.0),
        )
        add(
            f"{m} slant node_height wrong shape",
            lambda m=m: localize(a3, r3, method=m, node_height_m=np.zeros(B + 1)),
            "error",
        )
        add(
            f"{m} slant node_height NaN",
            lambda m=m: localize(a3[0], r3[0], method=m, node_height_m=np.nan),
            "error",
        )
        add(
            f"{m} slant node_height NaN in batch",
            lambda m=m: localize(a3, r3, method=m, node_height_m=np.r_[np.nan, np.zeros(B - 1)]),
            "ok",
            one_bad_row(0, node3, m),
        )
        add(
            f"{m} 3-D NaN row",
            lambda m=m: localize(a3, np.r_[r3[:1] * np.nan, r3[1:]], method=m),
            "ok",
            one_bad_row(0, node3, m),
        )
        add(
            f"{m} 3-D empty batch",
            lambda m=m: localize(np.zeros((0, 4, 3)), np.zeros((0, 4)), method=m),
            "ok",
            lambda res: res.position_m.shape == (0, 3) or f"{res.position_m.shape}",
        )
        add(f"{m} 3-D N=2", lambda m=m: localize(a3[:, :2], r3[:, :2], method=m), "error")
        add(
            f"{m} 3-D scale 1e200",
            lambda m=m: localize(a3 * 1e200, r3 * 1e200, method=m),
            "ok",
            close(node3 * 1e200, tol=2.5e200),
        )
        add(
            f"{m} 3-D scale 1e-200",
            lambda m=m: localize(a3 * 1e-200, r3 * 1e-200, method=m),
            "ok",
            close(node3 * 1e-200, tol=2.5e-200),
        )
        add(
            f"{m} 3-D sigma scalar",
            lambda m=m: localize(a3, r3, method=m, sigma_m=0.05),
            "ok",
            close(node3, tol=2.5),
        )
        add(
            f"{m} 3-D sigma negative",
            lambda m=m: localize(a3[0], r3[0], method=m, sigma_m=-1.0),
            "error",
        )
    for m in ("paper", "rbmml", "two-circle"):
        add(f"{m} 3-D", lambda m=m: localize(a3, r3, method=m), "error")
    flat = a3.copy()
    flat[..., 2] = 15.0
    rf = np.linalg.norm(flat - node3[:, None], axis=-1)
    add(
        "coplanar side=below",
        lambda: localize(flat, rf, side="below"),
        "ok",
        close(node3, tol=1e-3),
    )
    add(
        "coplanar side=above",
        lambda: localize(flat, rf, side="above"),
        "ok",
        lambda res: bool(np.allclose(res.position_m[:, 2], 30.0, atol=1e-3)) or f"{res.position_m}",
    )
    add("coplanar no side", lambda: localize(flat, rf), "any", None)
    add("side=sideways", lambda: localize(flat, rf, side="sideways"), "error")
    add("side=None explicit", lambda: localize(flat, rf, side=None), "any", None)
    add("3-D N=3 without side", lambda: localize(a3[:, :3], r3[:, :3]), "error")
    add(
        "3-D N=3 with side",
        lambda: localize(flat[:, :3], rf[:, :3], side="below"),
        "ok",
        close(node3, tol=1e-3),
    )
    add("side with lm", lambda: localize(flat, rf, side="below", method="lm"), "error")
    add("3-D loss", lambda: localize(a3, r3, loss="huber"), "error")
    add("3-D outliers", lambda: localize(a3, r3, outliers="reject"), "error")
    add("3-D x0", lambda: localize(a3, r3, x0_m=node3 + 1), "ok", close(node3, tol=2.5))
    add(
        "3-D x0 2-D shape",
        lambda: localize(a3, r3, x0_m=node3[:, :2]),
        "any",
        close(node3, tol=2.5),
    )
    add(
        "slant x0",
        lambda: localize(a3, r3, x0_m=node3[:, :2], node_height_m=0.0),
        "any",
        close(node3, tol=1.0),
    )
    add("3-D max_iterations 1", lambda: localize(a3, r3, max_iterations=1), "any", lambda res: True)
    return out


TMP = Path(tempfile.mkdtemp(prefix="uwbloc-adversarial-"))
atexit.register(shutil.rmtree, TMP, ignore_errors=True)
GEN = np.random.default_rng(3)
POS = GEN.uniform(0, 40, (5, 2)).round(6)
NODE = np.array([20.0, 25.0])
GROUND = np.linalg.norm(POS - NODE, axis=1)
POS_L = POS.tolist()
GROUND_L = GROUND.tolist()
SLANT_L = np.hypot(GROUND, 15.0).tolist()
ROWS_L = list(zip(POS_L, GROUND_L, strict=True))
SLANT_ROWS_L = list(zip(POS_L, SLANT_L, strict=True))
ALT = 15.0
SLANT = np.hypot(GROUND, ALT)


def near(node, tol=0.5):
    def check(res):
        if not np.all(res.success):
            return f"success False: {res.message}"
        err = float(np.max(np.linalg.norm(np.asarray(res.position_m)[..., :2] - node, axis=-1)))
        return err < tol or f"error {err:.3g} m"

    return check


def write(name: str, text: str | bytes) -> Path:
    path = TMP / name
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text, encoding="utf-8")
    return path


def csv_xyr(rows=None) -> str:
    rows = rows if rows is not None else [(x, y, r) for (x, y), r in ROWS_L]
    return "x,y,r\n" + "".join(f"{x!r},{y!r},{r!r}\n" for x, y, r in rows)


def csv_case(add, name, text, expect, check=None, **kw):
    path = write(f"wp_{len(os.listdir(TMP))}.csv", text)
    add(name, lambda: read_waypoints_csv(path, **kw), expect, check)


def wp_near(node=NODE, tol=0.5):
    def check(out):
        wp, _ = out
        return near(node, tol)(wp.localize())

    return check


def cases_waypoints() -> list[Case]:
    out: list[Case] = []
    add = lambda n, c, e, k=None: out.append(Case("Waypoints", n, c, e, k))  # noqa: E731
    add("ground", lambda: Waypoints(POS, GROUND).localize(), "ok", near(NODE, 1e-6))
    add("ground shape mismatch", lambda: Waypoints(POS, GROUND[:4]), "error")
    add("positions 1-D", lambda: Waypoints(POS[:, 0], GROUND), "error")
    add("NaN position", lambda: Waypoints(np.r_[[[np.nan, 0]], POS[1:]], GROUND), "error")
    add("negative range", lambda: Waypoints(POS, -GROUND), "error")
    add("sigma 0", lambda: Waypoints(POS, GROUND, sigma_m=0.0), "error")
    add("sigma wrong shape", lambda: Waypoints(POS, GROUND, sigma_m=np.ones(3)), "error")
    add("sigma string", lambda: Waypoints(POS, GROUND, sigma_m="0.1"), "error")
    add("clipped wrong shape", lambda: Waypoints(POS, GROUND, clipped=np.ones(3, bool)), "error")
    add(
        "anchor_sigma",
        lambda: Waypoints(POS, GROUND, anchor_sigma_m=0.4).localize(),
        "ok",
        near(NODE, 1e-6),
    )
    add("anchor_sigma negative", lambda: Waypoints(POS, GROUND, anchor_sigma_m=-0.4), "error")
    add("node_height in 2-D", lambda: Waypoints(POS, GROUND, node_height_m=0.0), "error")
    add("complex positions", lambda: Waypoints(POS.astype(complex), GROUND), "error")
    add("bool ranges", lambda: Waypoints(POS, np.ones(5, bool)), "error")
    add(
        "localize(method=srls)",
        lambda: Waypoints(POS, GROUND).localize(method="srls"),
        "ok",
        near(NODE, 1e-6),
    )
    add("localize(bogus=1)", lambda: Waypoints(POS, GROUND).localize(bogus=1), "error")
    add(
        "slant",
        lambda: Waypoints.from_slant_ranges(POS, SLANT, ALT).localize(),
        "ok",
        near(NODE, 1e-5),
    )
    add(
        "slant domain",
        lambda: Waypoints.from_slant_ranges(POS, SLANT, ALT, domain="slant").localize(),
        "ok",
        near(NODE, 1e-5),
    )
    add(
        "slant domain sigma",
        lambda: Waypoints.from_slant_ranges(
            POS, SLANT, ALT, domain="slant", sigma_m=0.1
        ).localize(),
        "ok",
        near(NODE, 1e-5),
    )
    add(
        "slant domain bad sigma",
        lambda: Waypoints.from_slant_ranges(POS, SLANT, ALT, domain="slant", sigma_m=-1.0),
        "error",
    )
    add(
        "slant domain NaN slant",
        lambda: Waypoints.from_slant_ranges(POS, np.r_[np.nan, SLANT[1:]], ALT, domain="slant"),
        "error",
    )
    add(
        "slant domain=bogus",
        lambda: Waypoints.from_slant_ranges(POS, SLANT, ALT, domain="bogus"),
        "error",
    )
    add(
        "slant altitude (N,)",
        lambda: Waypoints.from_slant_ranges(POS, SLANT, np.full(5, ALT)).localize(),
        "ok",
        near(NODE, 1e-5),
    )
    add(
        "slant altitude wrong shape",
        lambda: Waypoints.from_slant_ranges(POS, SLANT, np.full(3, ALT)),
        "error",
    )
    add("slant altitude negative", lambda: Waypoints.from_slant_ranges(POS, SLANT, -ALT), "error")
    add("slant altitude NaN", lambda: Waypoints.from_slant_ranges(POS, SLANT, np.nan), "error")
    add(
        "slant short reject",
        lambda: Waypoints.from_slant_ranges(POS, np.r_[10.0, SLANT[1:]], ALT),
        "error",
    )
    add(
        "slant short clip",
        lambda: Waypoints.from_slant_ranges(POS, np.r_[10.0, SLANT[1:]], ALT, short_slant="clip"),
        "ok",
        lambda wp: bool(wp.clipped[0]) or "not clipped",
    )
    add(
        "slant short_slant=bogus",
        lambda: Waypoints.from_slant_ranges(POS, SLANT, ALT, short_slant="nan"),
        "error",
    )
    add(
        "slant sigma + baro",
        lambda: Waypoints.from_slant_ranges(
            POS, SLANT, ALT, sigma_m=0.1, altitude_sigma_m=0.2
        ).localize(),
        "ok",
        near(NODE, 1e-4),
    )
    add(
        "slant baro negative",
        lambda: Waypoints.from_slant_ranges(POS, SLANT, ALT, altitude_sigma_m=-0.2),
        "error",
    )
    add("slant sigma 0", lambda: Waypoints.from_slant_ranges(POS, SLANT, ALT, sigma_m=0.0), "error")
    add(
        "slant domain altitude_sigma",
        lambda: Waypoints.from_slant_ranges(POS, SLANT, ALT, domain="slant", altitude_sigma_m=0.1),
        "error",
    )
    add(
        "slant positions 3-D",
        lambda: Waypoints.from_slant_ranges(np.c_[POS, np.zeros(5)], SLANT, ALT),
        "error",
    )
    add(
        "slant exactly at altitude",
        lambda: Waypoints.from_slant_ranges(POS, np.r_[ALT, SLANT[1:]], ALT),
        "ok",
        lambda wp: wp.ranges_m[0] == 0 or f"{wp.ranges_m[0]}",
    )
    lat0, lon0 = 47.3769, 8.5417
    lat, lon, _ = pymap3d.enu2geodetic(POS[:, 0], POS[:, 1], 0.0, lat0, lon0, 0.0)
    origin = (lat0, lon0, 0.0)

    def geo(**kw):
        args = dict(
            latitude_deg=lat, longitude_deg=lon, altitude_m=ALT, slant_ranges_m=SLANT, origin=origin
        )
        args.update(kw)
        return Waypoints.from_geodetic(**args)

    add("geodetic", lambda: geo().localize(), "ok", near(NODE, 1e-3))
    add(
        "geodetic default origin",
        lambda: geo(origin=None).localize(),
        "ok",
        near(NODE - POS[0], 1e-3),
    )
    add(
        "geodetic lon + 360",
        lambda: geo(longitude_deg=lon + 360).localize(),
        "any",
        near(NODE, 1e-3),
    )
    add("geodetic lon 400", lambda: geo(longitude_deg=np.r_[400.0, lon[1:]]), "error")
    add("geodetic lon -200", lambda: geo(longitude_deg=np.r_[-200.0, lon[1:]]), "error")
    add("geodetic lat 91", lambda: geo(latitude_deg=np.r_[91.0, lat[1:]]), "error")
    add("geodetic lat NaN", lambda: geo(latitude_deg=np.r_[np.nan, lat[1:]]), "error")
    add("geodetic shapes differ", lambda: geo(latitude_deg=lat[:4]), "error")
    add("geodetic scalar lat", lambda: geo(latitude_deg=lat0, longitude_deg=lon0), "error")
    add("geodetic origin lat 100", lambda: geo(origin=(100.0, lon0, 0.0)), "error")
    add("geodetic origin lon 500", lambda: geo(origin=(lat0, 500.0, 0.0)), "error")
    add("geodetic origin NaN", lambda: geo(origin=(np.nan, lon0, 0.0)), "error")
    add("geodetic origin 2-tuple", lambda: geo(origin=(lat0, lon0)), "error")
    add("geodetic origin int", lambda: geo(origin=5), "error")
    add("geodetic origin strings", lambda: geo(origin=("a", "b", "c")), "error")
    add("geodetic origin height inf", lambda: geo(origin=(lat0, lon0, np.inf)), "error")
    add(
        "geodetic origin far away",
        lambda: geo(origin=(lat0 + 5, lon0, 0.0)),
        "any",
        lambda wp: True,
    )
    add("geodetic slant domain", lambda: geo(domain="slant").localize(), "ok", near(NODE, 1e-3))
    add(
        "geodetic batch (2,5)",
        lambda: Waypoints.from_geodetic(
            np.stack([lat, lat]), np.stack([lon, lon]), ALT, np.stack([SLANT, SLANT]), origin=origin
        ).localize(),
        "ok",
        near(NODE, 1e-3),
    )
    add("geodetic anchor_sigma", lambda: geo(anchor_sigma_m=0.4).localize(), "ok", near(NODE, 1e-3))
    return out


def cases_csv() -> list[Case]:
    out: list[Case] = []
    add = lambda n, c, e, k=None: out.append(Case("read_waypoints_csv", n, c, e, k))  # noqa: E731
    csv_case(add, "x,y,r", csv_xyr(), "ok", wp_near(NODE, 1e-6))
    csv_case(add, "empty file", "", "error")
    csv_case(add, "only header", "x,y,r\n", "error")
    csv_case(add, "two rows", "x,y,r\n0,0,1\n1,1,1\n", "error")
    csv_case(add, "whitespace only", "   \n\n  \n", "error")
    csv_case(add, "BOM header", "\ufeff" + csv_xyr(), "ok", wp_near(NODE, 1e-6))
    csv_case(add, "CRLF", csv_xyr().replace("\n", "\r\n"), "ok", wp_near(NODE, 1e-6))
    csv_case(add, "CR only (old Mac)", csv_xyr().replace("\n", "\r"), "any", wp_near(NODE, 1e-6))
    csv_case(add, "UTF-16 file", csv_xyr().encode("utf-16"), "error")
    csv_case(add, "latin-1 comment", ("# caf\xe9\n" + csv_xyr()).encode("latin-1"), "error")
    csv_case(add, "binary", bytes(range(256)) * 4, "error")
    csv_case(add, "NUL bytes", b"x,y,r\n0,0\x00,1\n" * 3, "error")
    csv_case(
        add,
        "extra cells (decimal comma)",
        "x,y,r\n" + "".join(f"{x:.1f},{y:.1f},{r:.1f}\n".replace(".", ",") for (x, y), r in ROWS_L),
        "error",
    )
    csv_case(
        add,
        "extra cells beyond header",
        "x,y,r\n" + "".join(f"{x!r},{y!r},{r!r},99\n" for (x, y), r in ROWS_L),
        "any",
        wp_near(NODE, 1e-6),
    )
    csv_case(add, "short row", "x,y,r\n0,0,1\n1,1\n2,2,2\n3,3,3\n", "error")
    csv_case(add, "text cell", "x,y,r\n0,0,a\n1,1,1\n2,2,2\n", "error")
    csv_case(add, "NaN cell", "x,y,r\n0,0,nan\n1,1,1\n2,2,2\n", "error")
    csv_case(add, "inf cell", "x,y,r\n0,0,inf\n1,1,1\n2,2,2\n", "error")
    csv_case(add, "negative range", "x,y,r\n0,0,-1\n1,1,1\n2,2,2\n", "error")
    csv_case(add, "empty cell", "x,y,r\n0,,1\n1,1,1\n2,2,2\n", "error")
    csv_case(add, "underscore number 1_000", "x,y,r\n0,0,1_000\n1,1,1\n2,2,2\n", "any")
    csv_case(add, "hex 0x10", "x,y,r\n0,0,0x10\n1,1,1\n2,2,2\n", "error")
    csv_case(add, "huge 1e308", "x,y,r\n0,0,1e308\n1,1,1\n2,2,2\n", "any")
    csv_case(add, "overflow 1e400", "x,y,r\n0,0,1e400\n1,1,1\n2,2,2\n", "error")
    csv_case(add, "quoted numbers", 'x,y,r\n"0","0","5"\n"10","0","5"\n"5","5","5"\n', "ok")
    csv_case(add, "quoted newline", 'x,y,r\n"0\n1",0,5\n10,0,5\n5,5,5\n', "error")
    csv_case(add, "duplicate column", "x,y,r,r\n0,0,1,2\n1,1,1,2\n2,2,2,2\n", "error")
    csv_case(add, "duplicate by case", "x,y,r,R\n0,0,1,2\n1,1,1,2\n2,2,2,2\n", "error")
    csv_case(
        add, "upper-case header", csv_xyr().replace("x,y,r", "X, Y , R"), "ok", wp_near(NODE, 1e-6)
    )
    csv_case(add, "no known layout", "a,b,c\n0,0,1\n1,1,1\n2,2,2\n", "error")
    csv_case(add, "semicolon separated", csv_xyr().replace(",", ";"), "error")
    csv_case(add, "tab separated", csv_xyr().replace(",", "\t"), "error")
    csv_case(add, "comment lines", "# hello\n" + csv_xyr() + "# bye\n", "ok", wp_near(NODE, 1e-6))
    csv_case(
        add,
        "sigma column",
        "x,y,r,sigma\n" + "".join(f"{x!r},{y!r},{r!r},0.1\n" for (x, y), r in ROWS_L),
        "ok",
        wp_near(NODE, 1e-6),
    )
    csv_case(
        add,
        "sigma 0",
        "x,y,r,sigma\n" + "".join(f"{x!r},{y!r},{r!r},0\n" for (x, y), r in ROWS_L),
        "error",
    )
    csv_case(
        add,
        "sigma negative",
        "x,y,r,sigma\n" + "".join(f"{x!r},{y!r},{r!r},-1\n" for (x, y), r in ROWS_L),
        "error",
    )
    csv_case(
        add,
        "sigma 1e-200",
        "x,y,r,sigma\n" + "".join(f"{x!r},{y!r},{r!r},1e-200\n" for (x, y), r in ROWS_L),
        "ok",
        wp_near(NODE, 1e-6),
    )
    slant_rows = "".join(f"{x!r},{y!r},{ALT},{z!r}\n" for (x, y), z in SLANT_ROWS_L)
    csv_case(
        add, "x,y,altitude,slant", "x,y,altitude,slant\n" + slant_rows, "ok", wp_near(NODE, 1e-5)
    )
    csv_case(
        add,
        "altitude slant domain",
        "x,y,altitude,slant\n" + slant_rows,
        "ok",
        wp_near(NODE, 1e-5),
        domain="slant",
    )
    csv_case(add, "domain=bogus", "x,y,altitude,slant\n" + slant_rows, "error", domain="bogus")
    csv_case(
        add, "short_slant=bogus", "x,y,altitude,slant\n" + slant_rows, "error", short_slant="bogus"
    )
    csv_case(add, "slant < altitude", "x,y,altitude,slant\n0,0,15,10\n" + slant_rows, "error")
    csv_case(
        add,
        "slant < altitude clip",
        "x,y,altitude,slant\n0,0,15,10\n" + slant_rows,
        "ok",
        short_slant="clip",
    )
    csv_case(
        add,
        "negative altitude",
        "x,y,altitude,slant\n" + slant_rows.replace(f",{ALT},", ",-15.0,"),
        "error",
    )
    xyz = "".join(f"{x!r},{y!r},{ALT},{z!r}\n" for (x, y), z in SLANT_ROWS_L)
    csv_case(add, "x,y,z,slant", "x,y,z,slant\n" + xyz, "any")
    lat, lon, _ = pymap3d.enu2geodetic(POS[:, 0], POS[:, 1], 0.0, 47.0, 8.0, 0.0)
    geo = zip(lat.tolist(), lon.tolist(), SLANT_L, strict=True)
    geo_rows = "".join(f"{a!r},{o!r},{ALT},{z!r}\n" for a, o, z in geo)
    csv_case(
        add,
        "lat,lon,altitude,slant",
        "lat,lon,altitude,slant\n" + geo_rows,
        "ok",
        lambda out: near(NODE - POS[0], 1e-3)(out[0].localize()),
    )
    csv_case(
        add,
        "lon 400",
        "lat,lon,altitude,slant\n" + geo_rows.replace(f"{float(lon[1])!r}", "400.0"),
        "error",
    )
    csv_case(
        add,
        "lat -91",
        "lat,lon,altitude,slant\n" + geo_rows.replace(f"{float(lat[2])!r}", "-91.0"),
        "error",
    )
    add("path is a folder", lambda: read_waypoints_csv(TMP), "error")
    add("path missing", lambda: read_waypoints_csv(TMP / "missing.csv"), "error")
    add("path None", lambda: read_waypoints_csv(None), "error")
    add("path int", lambda: read_waypoints_csv(3), "error")
    add("path /dev/null", lambda: read_waypoints_csv("/dev/null"), "error")
    big = write("big.csv", "x,y,r\n" + "1,2,3\n" * 200_000)
    add("200k rows", lambda: read_waypoints_csv(big), "ok")
    return out


def fwf_line(counter, t, mm, alt, lat, lon, yaw=0.0, flag=1, mark=0, sigma=0):
    return f"{counter},{t},{mm},{sigma},{alt},{lat},{lon},{flag},{yaw},{mark}\n"


def cases_flight_log() -> list[Case]:
    out: list[Case] = []
    add = lambda n, c, e, k=None: out.append(Case("read_flight_log", n, c, e, k))  # noqa: E731
    flight = synthetic_fwf_flight(SyntheticFlightConfig(duration_s=60.0), rng=5)
    good = flight.write(TMP / "flight.csv")
    text = good.read_text()
    lines = text.splitlines(keepends=True)
    add(
        "synthetic fwf",
        lambda: read_flight_log(good),
        "ok",
        lambda log: log.n_rows > 100 or f"{log.n_rows}",
    )
    add("replay synthetic", lambda: uwbloc.replay_flight(read_flight_log(good)), "ok")

    def variant(name, txt, expect, fmt="fwf", check=None, **kw):
        path = write(f"log_{len(os.listdir(TMP))}.csv", txt)
        add(name, lambda: read_flight_log(path, fmt, **kw), expect, check)

    variant("empty", "", "error")
    variant("blank lines", "\n\n\n", "error")
    variant("BOM + fwf", "\ufeff" + text, "ok")
    variant("CRLF", text.replace("\n", "\r\n"), "ok")
    variant("9 columns", "".join(",".join(line.split(",")[:9]) + "\n" for line in lines), "error")
    variant("11 columns", "".join(line.rstrip("\n") + ",0\n" for line in lines), "error")
    variant(
        "text cell",
        lines[0] + lines[1].replace(lines[1].split(",")[2], "abc", 1) + "".join(lines[2:]),
        "error",
    )
    variant("NaN cell", lines[0] + "1,100,nan,0,1,47,8,1,0,0\n", "error")
    variant("counter 256", "256,100,5000,0,1,47,8,1,0,0\n" * 3, "error")
    variant("counter 1.5", "1.5,100,5000,0,1,47,8,1,0,0\n" * 3, "error")
    variant("negative time", "1,-100,5000,0,1,47,8,1,0,0\n" * 3, "error")
    variant("time backwards", "1,200,5000,0,1,47,8,1,0,0\n2,100,5000,0,1,47,8,1,0,0\n", "error")
    variant("lat 91", "1,100,5000,0,1,91,8,1,0,0\n" * 3, "error")
    variant("lon 181", "1,100,5000,0,1,47,181,1,0,0\n" * 3, "error")
    variant("negative range", "1,100,-5000,0,1,47,8,1,0,0\n" * 3, "error")
    variant("all ranges 0", "1,100,0,0,1,47,8,1,0,0\n" * 3, "error")
    variant("all GPS 0/0", "1,100,5000,0,1,0,0,1,0,0\n" * 3, "error")
    variant(
        "never airborne",
        "".join(fwf_line(i % 256, 100 * i, 5000, 0.0, 47.0 + i * 1e-6, 8.0) for i in range(50)),
        "ok",
    )
    variant("replay never airborne", "", "error")
    variant("binary", bytes(range(256)) * 8, "error")
    variant("huge 1e308 time", "1,1e308,5000,0,1,47,8,1,0,0\n" * 3, "any")
    variant("format bogus", text, "error", fmt="bogus")
    variant("format None", text, "error", fmt=None)
    variant("fwf given as csv", text, "error", fmt="csv")
    variant("takeoff_altitude 0", text, "error", takeoff_altitude_m=0.0)
    variant("takeoff_altitude NaN", text, "error", takeoff_altitude_m=float("nan"))
    variant("takeoff_altitude str", text, "error", takeoff_altitude_m="1")
    variant("max_rows 0", text, "error", max_rows=0)
    variant("max_rows -1", text, "error", max_rows=-1)
    variant("max_rows str", text, "error", max_rows="10")
    variant("max_rows 1.5", text, "error", max_rows=1.5)
    variant("max_rows 10", text, "error", max_rows=10)
    head = "time_s,range_m,altitude_m,latitude_deg,longitude_deg,yaw_rad\n"
    rows = "".join(
        f"{0.1 * i},{20 + i * 0.01},{15.0},{47.0 + i * 1e-6},{8.0 + i * 1e-6},0.5\n"
        for i in range(60)
    )
    variant("csv", head + rows, "ok", fmt="csv")
    variant("csv BOM + spaces", "\ufeff" + head.replace(",", " , ") + rows, "ok", fmt="csv")
    variant("csv dup column", head.replace("yaw_rad", "time_s") + rows, "error", fmt="csv")
    variant("csv missing column", "time_s,range_m\n1,2\n", "error", fmt="csv")
    variant("csv header only", head, "error", fmt="csv")
    variant(
        "csv extra cells",
        head + "".join(r.rstrip() + ",9\n" for r in rows.splitlines()),
        "error",
        fmt="csv",
    )
    variant("csv quoted newline", head + '"0\n1",20,15,47,8,0\n' + rows, "error", fmt="csv")
    variant("csv inf", head + "inf,20,15,47,8,0\n" + rows, "error", fmt="csv")
    variant("csv binary", bytes(range(256)), "error", fmt="csv")
    variant("csv lon 200", head + rows.replace("8.0000", "200.0000"), "error", fmt="csv")
    add("folder", lambda: read_flight_log(TMP), "error")
    add("missing", lambda: read_flight_log(TMP / "nope.csv"), "error")
    add("path None", lambda: read_flight_log(None), "error")

    log = read_flight_log(good)
    rf = uwbloc.replay_flight
    add("replay n_waypoints 2", lambda: rf(log, n_waypoints=2), "error")
    add("replay n_waypoints 10**9", lambda: rf(log, n_waypoints=10**9), "error")
    add("replay min_alpha 0", lambda: rf(log, min_alpha_sum_deg=0.0), "error")
    add("replay min_alpha NaN", lambda: rf(log, min_alpha_sum_deg=float("nan")), "error")
    add("replay min_alpha str", lambda: rf(log, min_alpha_sum_deg="30"), "error")
    add("replay gps_sigma -1", lambda: rf(log, gps_sigma_m=-1.0), "error")
    add("replay slant_sigma 0", lambda: rf(log, slant_sigma_m=0.0), "error")
    add("replay range_bias bogus", lambda: rf(log, range_bias_m="bogus"), "error")
    add("replay range_bias NaN", lambda: rf(log, range_bias_m=float("nan")), "error")
    add("replay range_bias True", lambda: rf(log, range_bias_m=True), "error")
    add("replay range_bias 0.3", lambda: rf(log, range_bias_m=0.3), "ok")
    add("replay range_bias 1e9", lambda: rf(log, range_bias_m=1e9), "any")
    add("replay select bogus", lambda: rf(log, select="bogus"), "error")
    add("replay select marked (none marked)", lambda: rf(log, select="marked"), "any")
    add("replay method bogus", lambda: rf(log, method="bogus"), "error")
    for m in uwbloc.METHODS:
        add(f"replay method {m}", lambda m=m: rf(log, method=m), "ok")
    add("replay window_max 0", lambda: rf(log, window_max_s=0.0), "error")
    add("replay truth_ahead -1", lambda: rf(log, truth_ahead_m=-1.0), "error")
    add("replay log None", lambda: rf(None), "error")
    return out


def cases_planning() -> list[Case]:
    out: list[Case] = []
    add = lambda n, c, e, k=None: out.append(Case("planning", n, c, e, k))  # noqa: E731
    sc = SurveyScenario(area_m=(200.0, 200.0))
    for planner in uwbloc.planning.PLANNERS:
        add(
            f"plan_for {planner}",
            lambda p=planner: plan_for(p, sc),
            "ok",
            lambda plan: plan.n_waypoints >= 3 or "few",
        )
        add(
            f"plan_for {planner} tiny area",
            lambda p=planner: plan_for(p, SurveyScenario(area_m=(1.0, 1.0))),
            "ok",
        )
        add(
            f"plan_for {planner} thin area",
            lambda p=planner: plan_for(p, SurveyScenario(area_m=(1000.0, 0.5))),
            "ok",
        )
        add(
            f"plan_for {planner} huge area",
            lambda p=planner: plan_for(p, SurveyScenario(area_m=(1e12, 1e12))),
            "error",
        )
        add(
            f"plan_for {planner} iw tiny",
            lambda p=planner: plan_for(p, SurveyScenario(iw_m=1e-9)),
            "any",
        )
        add(
            f"plan_for {planner} iw huge",
            lambda p=planner: plan_for(p, SurveyScenario(iw_m=1e9)),
            "any",
        )
        dep = Deployment.uniform(sc, 50, rng=1)
        add(
            f"evaluate {planner}",
            lambda p=planner, dep=dep: evaluate_mission(p, dep, rng=2),
            "ok",
            lambda res: res.n_localized > 0 or "nobody localised",
        )
        for variant in ("6", "6opt", "bogus"):
            add(
                f"evaluate {planner} variant {variant}",
                lambda p=planner, v=variant, dep=dep: evaluate_mission(p, dep, variant=v, rng=2),
                "error" if variant == "bogus" else "any",
            )
    add("plan_for bogus", lambda: plan_for("bogus", sc), "error")
    add("plan_for scenario None", lambda: plan_for("scan", None), "error")
    add("plan_for scenario dict", lambda: plan_for("scan", {"area_m": (1, 1)}), "error")
    add("plan_for hilbert_level 0", lambda: plan_for("hilbert", sc, hilbert_level=0), "error")
    add("plan_for hilbert_level 1.5", lambda: plan_for("hilbert", sc, hilbert_level=1.5), "error")
    add("plan_for hilbert_level 30", lambda: plan_for("hilbert", sc, hilbert_level=30), "error")
    add("plan_for tsp bogus", lambda: plan_for("short", sc, tsp_solver="bogus"), "error")
    add("plan_for max_waypoints 0", lambda: plan_for("scan", sc, max_waypoints=0), "error")
    add("plan_for max_waypoints -1", lambda: plan_for("scan", sc, max_waypoints=-1), "error")
    for kw in [
        dict(area_m=(0.0, 10.0)),
        dict(area_m=(np.nan, 10.0)),
        dict(area_m=5.0),
        dict(area_m=(1, 2, 3)),
        dict(area_m="400x400"),
        dict(altitude_m=-1.0),
        dict(range_m=10.0, altitude_m=20.0),
        dict(range_m=np.inf),
        dict(eps_s_m=-0.1),
        dict(iw_m=0.0),
        dict(target_eps_l_m=0.0),
        dict(d_min_m=-1.0),
        dict(noise="pink"),
        dict(altitude_m=True),
        dict(area_m=(True, 10.0)),
    ]:
        add(f"SurveyScenario {kw}", lambda kw=kw: SurveyScenario(**kw), "error")
    add("Deployment.uniform 0", lambda: Deployment.uniform(sc, 0), "error")
    add("Deployment.uniform 1.5", lambda: Deployment.uniform(sc, 1.5), "error")
    add("Deployment.uniform 10**12", lambda: Deployment.uniform(sc, 10**12), "error")
    add("Deployment.uniform rng -1", lambda: Deployment.uniform(sc, 5, rng=-1), "error")
    add("Deployment.uniform rng 1.5", lambda: Deployment.uniform(sc, 5, rng=1.5), "error")
    add("Deployment outside area", lambda: Deployment(sc, np.array([[300.0, 10.0]])), "error")
    add("Deployment NaN", lambda: Deployment(sc, np.array([[np.nan, 10.0]])), "error")
    add("Deployment shape", lambda: Deployment(sc, np.zeros((3, 3))), "error")
    add("Deployment empty", lambda: Deployment(sc, np.zeros((0, 2))), "any")
    dep = Deployment.uniform(sc, 20, rng=1)
    add(
        "evaluate empty deployment",
        lambda: evaluate_mission("scan", Deployment(sc, np.zeros((0, 2))), rng=1),
        "any",
    )
    add("evaluate bogus planner", lambda: evaluate_mission("bogus", dep), "error")
    add("evaluate deployment None", lambda: evaluate_mission("scan", None), "error")
    add("evaluate rng str", lambda: evaluate_mission("scan", dep, rng="a"), "error")
    pts = np.array([[0.0, 0.0], [10.0, 0.0], [np.nan, 5.0]])
    add(
        "FlightPlan NaN",
        lambda: evaluate_mission("scan", dep, plan=FlightPlan("scan", pts, pts)),
        "error",
    )
    add(
        "FlightPlan wrong shape",
        lambda: FlightPlan("scan", np.zeros((3, 3)), np.zeros((3, 3))),
        "error",
    )
    add("plan_triangle", lambda: uwbloc.plan_triangle([0.0, 0.0], 20.0, np.radians(30)), "ok")
    add("plan_triangle alpha 0", lambda: uwbloc.plan_triangle([0.0, 0.0], 20.0, 0.0), "error")
    add(
        "plan_triangle alpha > 60 deg",
        lambda: uwbloc.plan_triangle([0.0, 0.0], 20.0, np.radians(70)),
        "error",
    )
    add(
        "plan_triangle range NaN",
        lambda: uwbloc.plan_triangle([0.0, 0.0], np.nan, np.radians(30)),
        "error",
    )
    add(
        "plan_triangle range -1",
        lambda: uwbloc.plan_triangle([0.0, 0.0], -1.0, np.radians(30)),
        "error",
    )
    add(
        "plan_triangle range 0",
        lambda: uwbloc.plan_triangle([0.0, 0.0], 0.0, np.radians(30)),
        "any",
    )
    add(
        "plan_triangle batch",
        lambda: uwbloc.plan_triangle(np.zeros((4, 2)), np.full(4, 20.0), np.radians(30)),
        "ok",
    )
    add(
        "plan_triangle shape",
        lambda: uwbloc.plan_triangle(np.zeros(3), 20.0, np.radians(30)),
        "error",
    )
    add(
        "plan_triangle max_edge 0",
        lambda: uwbloc.plan_triangle([0.0, 0.0], 20.0, np.radians(30), max_edge_m=0.0),
        "error",
    )
    add("triangle_edge_m alpha 1 deg", lambda: uwbloc.triangle_edge_m(20.0, np.radians(1)), "ok")
    add("triangle_edge_m alpha NaN", lambda: uwbloc.triangle_edge_m(20.0, np.nan), "error")
    add("solve_tsp 0 points", lambda: uwbloc.solve_tsp(np.zeros((0, 2))), "any")
    add("solve_tsp 1 point", lambda: uwbloc.solve_tsp(np.zeros((1, 2))), "ok")
    add("solve_tsp 2 points", lambda: uwbloc.solve_tsp(np.array([[0.0, 0], [1, 1]])), "ok")
    add(
        "solve_tsp NaN",
        lambda: uwbloc.solve_tsp(np.array([[0.0, 0], [1, np.nan], [2, 2]])),
        "error",
    )
    add("solve_tsp duplicates", lambda: uwbloc.solve_tsp(np.zeros((10, 2))), "ok")
    add("solve_tsp 3-D points", lambda: uwbloc.solve_tsp(np.zeros((5, 3))), "error")
    add(
        "solve_tsp bogus solver",
        lambda: uwbloc.solve_tsp(np.zeros((5, 2)), solver="bogus"),
        "error",
    )
    add(
        "solve_tsp start 99", lambda: uwbloc.solve_tsp(GEN.uniform(0, 1, (5, 2)), start=99), "error"
    )
    add(
        "solve_tsp start -1", lambda: uwbloc.solve_tsp(GEN.uniform(0, 1, (5, 2)), start=-1), "error"
    )
    add(
        "solve_tsp duration 0",
        lambda: uwbloc.solve_tsp(GEN.uniform(0, 1, (5, 2)), duration_s=0.0),
        "error",
    )
    add(
        "solve_tsp duration 1e9",
        lambda: uwbloc.solve_tsp(GEN.uniform(0, 1, (5, 2)), duration_s=1e9),
        "any",
    )
    add(
        "dmin_for_target bogus",
        lambda: uwbloc.dmin_for_target("scan", 1.0, eps_s_m=0.1, altitude_m=20.0, iw_m=10.0),
        "error",
    )
    add(
        "dmin_for_target eps 0",
        lambda: uwbloc.dmin_for_target("dir", 0.0, eps_s_m=0.1, altitude_m=20.0, iw_m=10.0),
        "error",
    )
    add(
        "dmin_for_target unreachable",
        lambda: uwbloc.dmin_for_target("dir", 1e-9, eps_s_m=0.1, altitude_m=20.0, iw_m=10.0),
        "any",
    )
    add(
        "max_ground_error d_min 0",
        lambda: uwbloc.max_ground_error(0.1, 20.0, 0.0),
        "any",
        lambda v: (not np.isfinite(v)) or f"{v}",
    )
    add("omni_error_bound NaN", lambda: uwbloc.omni_error_bound(np.nan, 20.0, 10.0, 10.0), "error")
    add(
        "alpha_angles node on way-point",
        lambda: uwbloc.alpha_angles(np.array([[0.0, 0], [1, 0], [0, 1]]), np.array([0.0, 0])),
        "any",
    )
    add("policy_case bad shape", lambda: uwbloc.policy_case(np.zeros((3, 3)), np.zeros(2)), "error")
    add("localization_precision beta 0", lambda: uwbloc.localization_precision(0.1, 0.0), "any")
    return out


def cases_simulation() -> list[Case]:
    out: list[Case] = []
    add = lambda n, c, e, k=None: out.append(Case("simulation", n, c, e, k))  # noqa: E731

    def conserved(report):
        for n in report.nodes:
            if n.data_collected_bytes != n.data_delivered_bytes + n.data_held_bytes:
                held = (n.data_delivered_bytes, n.data_held_bytes)
                return f"node {n.id}: collected {n.data_collected_bytes}, delivered/held {held}"
            if n.data_lost:
                return f"node {n.id} lost data"
        return True

    add("run_mission default", lambda: run_mission(rng=1), "ok", conserved)
    add("run_mission 0 nodes", lambda: run_mission(MissionConfig(n_nodes=0), rng=1), "ok")
    add("run_mission config None", lambda: run_mission(None, rng=1), "ok", conserved)
    add("run_mission config dict", lambda: run_mission({"n_nodes": 2}), "error")
    add("run_mission rng str", lambda: run_mission(MissionConfig(n_nodes=1), rng="1"), "error")
    add("run_mission rng -5", lambda: run_mission(MissionConfig(n_nodes=1), rng=-5), "error")
    add(
        "run_mission progress not callable",
        lambda: run_mission(MissionConfig(n_nodes=1), rng=1, progress=5),
        "error",
    )
    add(
        "run_mission node outside area",
        lambda: run_mission(MissionConfig(node_positions_m=((100.0, 100.0),)), rng=1),
        "any",
        conserved,
    )
    add(
        "run_mission node at corner",
        lambda: run_mission(MissionConfig(node_positions_m=((0.0, 0.0),)), rng=1),
        "ok",
        conserved,
    )
    add(
        "run_mission two nodes same place",
        lambda: run_mission(MissionConfig(node_positions_m=((10.0, 10.0), (10.0, 10.0))), rng=1),
        "ok",
        conserved,
    )
    add(
        "run_mission all faults",
        lambda: run_mission(
            MissionConfig(n_nodes=3, faults=FaultConfig(0.5, 0.5, True, 0.5, 0.5, 1)), rng=2
        ),
        "ok",
        conserved,
    )
    add(
        "run_mission loss 1",
        lambda: run_mission(MissionConfig(n_nodes=2, faults=FaultConfig(1.0, 1.0)), rng=2),
        "ok",
        conserved,
    )
    add(
        "run_mission out_of_range > nodes",
        lambda: run_mission(
            MissionConfig(n_nodes=2, faults=FaultConfig(out_of_range_nodes=5)), rng=2
        ),
        "any",
        conserved,
    )
    add(
        "run_mission battery tiny",
        lambda: run_mission(MissionConfig(n_nodes=2, battery_j=1e-9), rng=2),
        "ok",
        conserved,
    )
    add(
        "run_mission data 0",
        lambda: run_mission(MissionConfig(n_nodes=2, data_bytes=0), rng=2),
        "ok",
        conserved,
    )
    add(
        "run_mission data 10 MB",
        lambda: run_mission(MissionConfig(n_nodes=1, data_bytes=10_000_000), rng=2),
        "ok",
        conserved,
    )
    add(
        "run_mission endurance 1 s",
        lambda: run_mission(MissionConfig(n_nodes=2, endurance_s=1.0), rng=2),
        "ok",
        conserved,
    )
    add(
        "run_mission max_events 10",
        lambda: run_mission(MissionConfig(n_nodes=2, max_events=10), rng=2),
        "any",
        conserved,
    )
    add(
        "run_mission big area few nodes",
        lambda: run_mission(
            MissionConfig(n_nodes=2, area_m=(300.0, 300.0), scan_spacing_m=15.0, altitude_m=30.0),
            rng=2,
        ),
        "ok",
        conserved,
    )
    add(
        "run_mission methods srls",
        lambda: run_mission(MissionConfig(n_nodes=2, method="srls"), rng=2),
        "ok",
        conserved,
    )
    add(
        "run_mission datasheet node_sleep",
        lambda: run_mission(MissionConfig(n_nodes=2, hardware="datasheet", node_sleep=True), rng=2),
        "ok",
        conserved,
    )
    for kw in [
        dict(speed_m_s=np.nan),
        dict(speed_m_s=100.0),
        dict(poll_window_s=0.0),
        dict(ranging_attempts=10**9),
        dict(beacon_attempts=0),
        dict(range_timeout_s=-1.0),
        dict(wait_timer_s=np.inf),
        dict(max_retransmissions=-1),
        dict(acquire_attempts=0),
        dict(approach_step_m=0.0),
        dict(max_extra_waypoints=-1),
        dict(duty_cycle_window_s=0.0),
        dict(max_events=0),
        dict(range_sigma_m=-0.1),
        dict(gps_rmse_m=np.nan),
        dict(clock_offset_ppm=np.inf),
        dict(antenna_residual_m=-1.0),
        dict(baro_sigma_m=-1.0),
        dict(baro_bias_sigma_m=np.nan),
        dict(n_nodes=2.5),
        dict(data_bytes=-1),
        dict(data_bytes=1.5),
        dict(altitude_m=-1.0),
        dict(hardware=None),
        dict(method="rbmml "),
        dict(wur="x"),
        dict(max_attempts=10**9),
        dict(battery_j=0.0),
        dict(battery_j=-1.0),
        dict(scan_spacing_m=0.0),
        dict(node_positions_m=((1.0,),)),
        dict(node_positions_m="a"),
        dict(area_m=(10.0, np.inf)),
    ]:
        add(f"MissionConfig {kw}", lambda kw=kw: MissionConfig(**kw), "error")
    for kw in [
        dict(nlos_probability=-0.1),
        dict(battery_death_probability=2.0),
        dict(out_of_range_nodes=1.5),
        dict(wur_beacon_loss="0.1"),
        dict(uwb_frame_loss=True),
    ]:
        add(f"FaultConfig {kw}", lambda kw=kw: FaultConfig(**kw), "error")

    def session_ok(s):
        if s.data_delivered_bytes + getattr(s, "data_held_bytes", 0) < 0:
            return "negative"
        return True

    add("simulate_session", lambda: simulate_session(3, 100), "ok", session_ok)
    for args, kw in [
        ((0, 100), {}),
        ((3, -1), {}),
        ((3.0, 100), {}),
        ((3, 100.0), {}),
        ((True, 100), {}),
        ((3, 100), dict(listen_s=-1.0)),
        ((3, 100), dict(listen_s=np.nan)),
        ((3, 100), dict(duty_cycle=0.0)),
        ((3, 100), dict(duty_cycle=1.5)),
        ((3, 100), dict(trajectory_m=-1.0)),
        ((3, 100), dict(speed_m_s=0.0)),
        ((3, 100), dict(speed_m_s=np.inf)),
        ((3, 100), dict(hardware="lab")),
        ((3, 100), dict(battery_j=0.0)),
        ((3, 100), dict(faults="none")),
        ((3, 100), dict(node_sleep="no")),
        ((3, 100), dict(rng="a")),
        ((10**6, 100), {}),
        ((3, 10**9), {}),
    ]:
        add(
            f"simulate_session {args} {kw}", lambda a=args, k=kw: simulate_session(*a, **k), "error"
        )
    add(
        "simulate_session duty_cycle without listen",
        lambda: simulate_session(3, 100, duty_cycle=0.01),
        "any",
    )
    add(
        "simulate_session trajectory 1e9 m",
        lambda: simulate_session(3, 100, trajectory_m=1e9),
        "any",
    )
    add("simulate_session speed 1e-6", lambda: simulate_session(3, 100, speed_m_s=1e-6), "any")
    add(
        "simulate_session listen 1 year duty",
        lambda: simulate_session(3, 100, listen_s=365 * 86400.0, duty_cycle=1.0),
        "any",
    )
    add(
        "simulate_session all loss",
        lambda: simulate_session(3, 100, faults=FaultConfig(uwb_frame_loss=1.0)),
        "any",
    )
    add("simulate_session 20000 wp", lambda: simulate_session(20000, 100), "any")
    add(
        "simulate_session 10 MB",
        lambda: simulate_session(3, 10_000_000),
        "ok",
        lambda s: s.data_delivered_bytes == 10_000_000 or f"{s.data_delivered_bytes}",
    )
    add("fix_weights empty", lambda: uwbloc.fix_weights([]), "any")
    add("fix_weights None", lambda: uwbloc.fix_weights(None), "error")
    return out


def _task(task):
    return task.index, task.n_trials, float(task.standard_normal(())[0])


def cases_experiments() -> list[Case]:
    out: list[Case] = []
    add = lambda n, c, e, k=None: out.append(Case("experiments", n, c, e, k))  # noqa: E731
    add("run_sweep", lambda: run_sweep(_task, [{"a": 1}, {"a": 2}], n_trials=3), "ok")
    add(
        "run_sweep empty params",
        lambda: run_sweep(_task, [], n_trials=3),
        "ok",
        lambda r: r == [] or f"{r}",
    )
    add("run_sweep n_trials 0", lambda: run_sweep(_task, [{}], n_trials=0), "error")
    add("run_sweep n_trials 1.5", lambda: run_sweep(_task, [{}], n_trials=1.5), "error")
    add("run_sweep seed -1", lambda: run_sweep(_task, [{}], n_trials=1, seed=-1), "error")
    add("run_sweep seed 1.5", lambda: run_sweep(_task, [{}], n_trials=1, seed=1.5), "error")
    add("run_sweep seed str", lambda: run_sweep(_task, [{}], n_trials=1, seed="a"), "error")
    add("run_sweep params dict", lambda: run_sweep(_task, {"a": 1}, n_trials=1), "error")
    add("run_sweep params ints", lambda: run_sweep(_task, [1, 2], n_trials=1), "error")
    add("run_sweep params None", lambda: run_sweep(_task, None, n_trials=1), "error")
    add("run_sweep task not callable", lambda: run_sweep(5, [{}], n_trials=1), "error")
    add(
        "run_sweep executor str",
        lambda: run_sweep(_task, [{}], n_trials=1, executor="pool"),
        "error",
    )
    add(
        "run_sweep progress callable",
        lambda: run_sweep(_task, [{}, {}], n_trials=1, progress=lambda d, t: None),
        "ok",
    )
    add("run_sweep progress 5", lambda: run_sweep(_task, [{}], n_trials=1, progress=5), "any")
    sc = SurveyScenario(area_m=(200.0, 200.0))
    ev = uwbloc.evaluate_missions
    add("evaluate_missions", lambda: ev("scan", sc, n_sensors=20, missions=2), "ok")
    add("evaluate_missions missions 0", lambda: ev("scan", sc, n_sensors=20, missions=0), "error")
    add("evaluate_missions n_sensors 0", lambda: ev("scan", sc, n_sensors=0, missions=1), "error")
    add(
        "evaluate_missions n_sensors 1e12",
        lambda: ev("scan", sc, n_sensors=10**12, missions=1),
        "error",
    )
    add("evaluate_missions bogus", lambda: ev("bogus", sc, n_sensors=5, missions=1), "error")
    add(
        "evaluate_missions scenario None",
        lambda: ev("scan", None, n_sensors=5, missions=1),
        "error",
    )
    add(
        "synthetic flight",
        lambda: uwbloc.synthetic_fwf_flight(SyntheticFlightConfig(duration_s=30.0), rng=1),
        "ok",
    )
    for kw in [
        dict(duration_s=0.0),
        dict(duration_s=-1.0),
        dict(duration_s=np.nan),
        dict(duration_s=1e12),
    ]:
        add(
            f"SyntheticFlightConfig {kw}",
            lambda kw=kw: uwbloc.synthetic_fwf_flight(SyntheticFlightConfig(**kw), rng=1),
            "error",
        )
    add(
        "synthetic flight config dict",
        lambda: uwbloc.synthetic_fwf_flight({"duration_s": 1.0}),
        "error",
    )
    add(
        "calibrate offset",
        lambda: calibrate_range_bias([10.3, 20.3, 30.3], [10.0, 20.0, 30.0]),
        "ok",
        lambda c: abs(c.bias_m - 0.3) < 1e-9 or f"{c}",
    )
    add(
        "calibrate affine",
        lambda: calibrate_range_bias([10.3, 20.5, 30.7], [10.0, 20.0, 30.0], model="affine"),
        "ok",
    )
    add("calibrate 1 sample", lambda: calibrate_range_bias([10.3], [10.0]), "error")
    add("calibrate shapes", lambda: calibrate_range_bias([10.3, 1.0], [10.0]), "error")
    add("calibrate NaN", lambda: calibrate_range_bias([np.nan, 1.0], [10.0, 1.0]), "error")
    add("calibrate negative true", lambda: calibrate_range_bias([1.0, 1.0], [-10.0, 1.0]), "error")
    add(
        "calibrate affine same distance",
        lambda: calibrate_range_bias([1.0, 1.1, 1.2], [1.0, 1.0, 1.0], model="affine"),
        "error",
    )
    add(
        "calibrate model bogus",
        lambda: calibrate_range_bias([1.0, 1.1], [1.0, 1.0], model="poly"),
        "error",
    )
    add(
        "calibrate sigma 0",
        lambda: calibrate_range_bias([1.0, 1.1], [1.0, 1.0], sigma_m=0.0),
        "error",
    )
    add(
        "calibrate sigma shape",
        lambda: calibrate_range_bias([1.0, 1.1], [1.0, 1.0], sigma_m=[1.0, 1.0, 1.0]),
        "error",
    )
    add(
        "calibrate 2-D input", lambda: calibrate_range_bias(np.ones((2, 3)), np.ones((2, 3))), "any"
    )
    add("calibrate empty", lambda: calibrate_range_bias([], []), "error")
    add("calibrate strings", lambda: calibrate_range_bias(["1", "2"], [1.0, 2.0]), "error")
    add(
        "calibrate scale 1e200",
        lambda: calibrate_range_bias(
            np.array([10.3, 20.3, 30.3]) * 1e200, np.array([10.0, 20.0, 30.0]) * 1e200
        ),
        "ok",
        lambda c: abs(c.bias_m / 1e200 - 0.3) < 1e-9 or f"{c}",
    )
    return out


def cases_plot() -> list[Case]:
    out: list[Case] = []
    add = lambda n, c, e, k=None: out.append(Case("plot", n, c, e, k))  # noqa: E731
    import uwbloc.plot as up

    res = uwbloc.localize(POS, GROUND)
    add("plot_localization", lambda: up.plot_localization(POS, GROUND, res), "ok")
    add("plot_localization no result", lambda: up.plot_localization(POS, GROUND), "ok")
    add(
        "plot_localization truth",
        lambda: up.plot_localization(POS, GROUND, res, true_position_m=NODE),
        "ok",
    )
    add("plot_localization batch", lambda: up.plot_localization(POS[None], GROUND[None]), "error")
    add(
        "plot_localization NaN",
        lambda: up.plot_localization(np.r_[[[np.nan, 0]], POS[1:]], GROUND),
        "error",
    )
    add("plot_localization shapes", lambda: up.plot_localization(POS, GROUND[:3]), "error")
    add(
        "plot_localization confidence 0",
        lambda: up.plot_localization(POS, GROUND, res, confidence=0.0),
        "error",
    )
    add(
        "plot_localization confidence 1",
        lambda: up.plot_localization(POS, GROUND, res, confidence=1.0),
        "error",
    )
    add(
        "plot_localization confidence NaN",
        lambda: up.plot_localization(POS, GROUND, res, confidence=np.nan),
        "error",
    )
    add(
        "plot_localization result wrong type",
        lambda: up.plot_localization(POS, GROUND, "res"),
        "error",
    )
    add(
        "plot_localization failed result",
        lambda: up.plot_localization(
            POS, GROUND, uwbloc.localize(np.zeros((3, 2)), [1.0, 1, 1], invalid="flag")
        ),
        "ok",
    )
    add(
        "plot_localization batch result",
        lambda: up.plot_localization(POS, GROUND, uwbloc.localize(POS[None], GROUND[None])),
        "any",
    )
    add(
        "plot_localization truth shape",
        lambda: up.plot_localization(POS, GROUND, res, true_position_m=[1.0, 2.0, 3.0]),
        "error",
    )
    add(
        "plot_localization ax str", lambda: up.plot_localization(POS, GROUND, res, ax="ax"), "error"
    )
    add(
        "plot_localization 3-D",
        lambda: up.plot_localization(np.c_[POS, np.full(5, 15.0)], SLANT),
        "any",
    )
    add(
        "plot_localization huge coords",
        lambda: up.plot_localization(
            POS * 1e200, GROUND * 1e200, uwbloc.localize(POS * 1e200, GROUND * 1e200)
        ),
        "any",
    )
    add(
        "plot_localization 1e7 offset",
        lambda: up.plot_localization(POS + 1e7, GROUND, uwbloc.localize(POS + 1e7, GROUND)),
        "ok",
    )
    sc = SurveyScenario(area_m=(200.0, 200.0))
    plan = plan_for("scan", sc)
    add("plot_plan", lambda: up.plot_plan(plan, (200.0, 200.0)), "ok")
    add("plot_plan area None", lambda: up.plot_plan(plan), "ok")
    add("plot_plan area bad", lambda: up.plot_plan(plan, (0.0, -1.0)), "error")
    add("plot_plan plan str", lambda: up.plot_plan("scan"), "error")
    add("plot_plan sensors bad shape", lambda: up.plot_plan(plan, sensors_m=np.zeros(3)), "error")
    add(
        "plot_plan errors without sensors",
        lambda: up.plot_plan(plan, errors_m=np.zeros(3)),
        "error",
    )
    add(
        "plot_plan errors shape mismatch",
        lambda: up.plot_plan(plan, sensors_m=np.zeros((4, 2)), errors_m=np.zeros(3)),
        "error",
    )
    add(
        "plot_plan errors NaN",
        lambda: up.plot_plan(
            plan, sensors_m=np.zeros((3, 2)), errors_m=np.array([np.nan, 1.0, 2.0])
        ),
        "ok",
    )
    report = run_mission(MissionConfig(n_nodes=2), rng=1)
    add("plot_mission", lambda: up.plot_mission(report), "ok")
    add(
        "plot_mission none found",
        lambda: up.plot_mission(
            run_mission(MissionConfig(n_nodes=2, faults=FaultConfig(1.0, 1.0)), rng=1)
        ),
        "ok",
    )
    add(
        "plot_mission 0 nodes",
        lambda: up.plot_mission(run_mission(MissionConfig(n_nodes=0), rng=1)),
        "ok",
    )
    add("plot_mission wrong type", lambda: up.plot_mission("report"), "error")
    add("figure_png dpi 0", lambda: up.figure_png(up.plot_mission(report).figure, dpi=0), "error")
    add(
        "figure_png dpi 10**6",
        lambda: up.figure_png(up.plot_mission(report).figure, dpi=10**6),
        "error",
    )
    add("figure_png not a figure", lambda: up.figure_png("fig"), "error")
    add("new_figure negative size", lambda: up.new_figure((-1.0, 3.0)), "error")
    add("new_figure huge", lambda: up.new_figure((1e6, 1e6)), "any")
    add("new_figure ncols 0", lambda: up.new_figure((4.0, 3.0), ncols=0), "error")
    flight = uwbloc.synthetic_fwf_flight(SyntheticFlightConfig(duration_s=60.0), rng=5)
    replay = uwbloc.replay_flight(read_flight_log(flight.write(TMP / "plotflight.csv")))
    add("replay_figure", lambda: up.replay_figure(replay), "ok")
    add("replay_figure wrong type", lambda: up.replay_figure("replay"), "error")
    add(
        "plot_replay_zoom half_width 0",
        lambda: up.plot_replay_zoom(replay, half_width_m=0.0),
        "error",
    )
    add(
        "plot_replay_zoom half_width NaN",
        lambda: up.plot_replay_zoom(replay, half_width_m=np.nan),
        "error",
    )
    add("plot_experiment wrong type", lambda: up.plot_experiment("table"), "error")
    add("experiment_figure wrong type", lambda: up.experiment_figure(None), "error")
    return out


AREAS = {
    "localize": cases,
    "localize-3d": cases_3d,
    "waypoints": cases_waypoints,
    "csv": cases_csv,
    "flight-log": cases_flight_log,
    "planning": cases_planning,
    "simulation": cases_simulation,
    "experiments": cases_experiments,
    "plot": cases_plot,
}


def main() -> None:
    import matplotlib

    matplotlib.use("Agg")  # a script, not the library: no windows
    chosen = [a for a in sys.argv[1:] if not a.startswith("-")] or list(AREAS)
    verbose = "-v" in sys.argv
    outcomes: list[Outcome] = []
    for area in chosen:
        batch = AREAS[area]()
        start = time.perf_counter()
        done = [run_case(c) for c in batch]
        outcomes += done
        print(f"== {area}: {len(done)} cases, {time.perf_counter() - start:.0f} s")
        print("  ", dict(report(done, verbose)))
    print(f"TOTAL {len(outcomes)} cases:", dict(Counter(o.kind for o in outcomes)))
    noisy = sum(1 for o in outcomes if o.warnings or o.stderr.strip())
    print(f"with warnings or stderr output: {noisy}")


if __name__ == "__main__":
    main()
