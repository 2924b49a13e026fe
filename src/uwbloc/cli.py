"""The ``uwbloc`` command line (also ``python -m uwbloc``).

Subcommands::

    uwbloc localize FILE.csv [--json]     localise one node from a way-point file
    uwbloc localize --example             ... from the bundled example file

Each subcommand lives in its own ``_cli_*.py`` module; this one only wires them up.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from uwbloc.localize import METHODS, localize
from uwbloc.uncertainty import error_ellipse
from uwbloc.waypoint_io import read_waypoints_csv

__all__ = ["main"]


def example_csv_path() -> Path:
    """Path of the bundled example way-point file (x, y, altitude, slant)."""
    return Path(str(resources.files("uwbloc") / "data" / "example_waypoints.csv"))


def _to_jsonable(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return [_to_jsonable(v) for v in value.tolist()] if value.ndim else _to_jsonable(value[()])
    if isinstance(value, dict):
        return {k: _to_jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_to_jsonable(v) for v in value]
    if isinstance(value, np.generic):
        return _to_jsonable(value.item())
    if isinstance(value, float) and not np.isfinite(value):
        return None if np.isnan(value) else ("inf" if value > 0 else "-inf")
    return value


def print_json(payload: Any) -> None:
    """Print ``payload`` as JSON (numpy values converted, non-finite floats made explicit)."""
    print(json.dumps(_to_jsonable(payload), indent=2))


def _cmd_localize(args: argparse.Namespace) -> int:
    path = example_csv_path() if args.example or args.file is None else Path(args.file)
    waypoints, origin = read_waypoints_csv(
        path, short_slant="clip" if args.clip_short_slant else "reject"
    )
    result = localize(
        waypoints.positions_m, waypoints.ranges_m, method=args.method, sigma_m=waypoints.sigma_m
    )
    major, minor, angle = error_ellipse(result.covariance_m2)
    payload = {
        "file": str(path),
        "method": result.method,
        "n_waypoints": waypoints.n_waypoints,
        "position_m": result.position_m,
        "covariance_m2": result.covariance_m2,
        "ellipse_1sigma_m": {
            "semi_major_m": major,
            "semi_minor_m": minor,
            "orientation_deg": np.degrees(angle),
        },
        "crlb_m": result.crlb_m,
        "cost": result.cost,
        "nit": result.nit,
        "success": result.success,
        "status": result.status,
        "message": result.message,
        "clipped_ranges": 0 if waypoints.clipped is None else int(waypoints.clipped.sum()),
        "enu_origin": origin,
    }
    if args.json:
        print_json(payload)
        return 0 if result.success else 1
    x, y = result.position_m
    print(f"way-points     {waypoints.n_waypoints} from {path}")
    if origin is not None:
        print(f"ENU origin     lat {origin[0]:.7f} deg, lon {origin[1]:.7f} deg")
    print(f"method         {result.method}")
    print(f"position       x = {x:.3f} m, y = {y:.3f} m")
    print(
        f"1-sigma        {float(major):.3f} m x {float(minor):.3f} m, major axis at "
        f"{float(np.degrees(angle)):.1f} deg from east"
    )
    print(f"CRLB           {float(result.crlb_m):.3f} m (RMS, sigma_r per range)")
    unit = "m^2" if waypoints.sigma_m is None else "(sum of squared residual/sigma)"
    print(f"cost           {float(result.cost):.4g} {unit} after {int(result.nit)} iteration(s)")
    print(f"status         {result.message}")
    return 0 if result.success else 1


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``uwbloc`` command."""
    parser = argparse.ArgumentParser(
        prog="uwbloc",
        description="Find and query wireless sensor nodes from a drone (UWB + wake-up radio).",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    loc = sub.add_parser("localize", help="localise a node from a way-point CSV file")
    loc.add_argument("file", nargs="?", help="CSV with x,y,r | x,y,altitude,slant | lat,lon,...")
    loc.add_argument("--example", action="store_true", help="use the bundled example file")
    loc.add_argument("--method", default="newton", choices=METHODS)
    loc.add_argument(
        "--clip-short-slant",
        action="store_true",
        help="project slant ranges shorter than the altitude to r = 0 instead of failing",
    )
    loc.add_argument("--json", action="store_true", help="print one JSON object")
    loc.set_defaults(func=_cmd_localize)
    for register in _EXTRA_COMMANDS:
        register(sub)
    return parser


_EXTRA_COMMANDS: list[Any] = []


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``uwbloc`` command; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "func", None) is None:
        parser.print_help()
        return 2
    try:
        return int(args.func(args))
    except (ValueError, TypeError) as exc:
        print(f"uwbloc {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
