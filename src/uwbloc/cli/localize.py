"""``uwbloc localize``: one node from a way-point CSV file."""

from __future__ import annotations

import argparse
import csv
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
from scipy.special import chdtri

from uwbloc.cli._common import add_output_flags, number_in, print_json
from uwbloc.io.geodetic import EnuFrame
from uwbloc.io.waypoint_csv import read_waypoints_csv
from uwbloc.localization.multilateration import METHODS, ROBUST_UWB, localize
from uwbloc.localization.result import Status
from uwbloc.localization.uncertainty import DEFAULT_RANGE_SIGMA_M, error_ellipse

#: False-alarm rate of the goodness-of-fit warning (the mission's fix acceptance test, 99.9 %).
MISFIT_ALPHA = 1e-3


def example_csv_path() -> Path:
    """Path of the bundled example way-point file (x, y, altitude, slant)."""
    return Path(str(resources.files("uwbloc.io") / "data" / "example_waypoints.csv"))


def run(args: argparse.Namespace) -> int:
    path = example_csv_path() if args.example else Path(args.file)
    waypoints, origin = read_waypoints_csv(
        path,
        short_slant="clip" if args.clip_short_slant else "reject",
        domain="ground" if args.node_height is None else "slant",
    )
    if args.side is not None and args.node_height is not None:
        raise ValueError("`--side` does not apply with `--node-height`: the height is known")
    if waypoints.dim == 2 and args.node_height is not None:
        raise ValueError(
            f"`--node-height` needs the drone's height (x,y,altitude,slant, lat,lon,altitude,"
            f"slant or x,y,z,slant columns); {path} has ground ranges (x,y,r)"
        )
    if waypoints.dim == 2 and args.side is not None:
        raise ValueError(
            f"`--side` applies to x,y,z,slant files (a free 3-D position); {path} gives "
            "ground positions"
        )
    # Ranges or sigmas near the limits of floating point (1e-200 m) may overflow inside the
    # solver: its result is checked below instead of numpy's RuntimeWarnings reaching the terminal.
    real_errors = _real_error_options(args, waypoints.dim)
    with np.errstate(all="ignore"):
        result = localize(
            waypoints.positions_m,
            waypoints.ranges_m,
            method=args.method,
            sigma_m=waypoints.sigma_m,
            node_height_m=args.node_height,
            side=args.side,
            **real_errors,
        )
        # The ground (east, north) block: the ellipse a map shows.
        major, minor, angle = error_ellipse(result.covariance_m2[:2, :2])
    if np.all(np.asarray(result.status) & int(Status.DEGENERATE)):
        raise ValueError(
            f"{path}: the way-points do not determine a position (they coincide, or lie too "
            "close together for the ranges); fly them further apart"
        )
    if not np.all(np.isfinite(result.position_m)):
        raise ValueError(
            f"{path}: the solver overflowed (ranges or sigma values beyond floating-point "
            "range?); no position was found"
        )
    # A finite position with an infinite cost is a valid answer: residuals far above a tiny
    # sigma (1e-200 m) give a chi-square beyond float64; the misfit warning below says so.
    geodetic: dict[str, float] = {}
    if origin is not None:
        lat, lon = EnuFrame(*origin).to_geodetic(*result.position_m[:2])
        geodetic = {"latitude_deg": float(lat), "longitude_deg": float(lon)}
    payload = {
        "file": str(path),
        "method": result.method,
        "n_waypoints": waypoints.n_waypoints,
        "position_m": result.position_m,
        **geodetic,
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
    solid = result.position_m.shape == (3,)
    payload["alternative_position_m"] = result.alternative_position_m
    payload["ambiguity_chi2"] = result.ambiguity_chi2
    payload["inliers"] = result.inliers
    if args.estimate_bias:
        payload["bias_m"] = result.bias_m
        payload["bias_std_m"] = result.bias_std_m
    if solid:
        payload["node_height_m"] = args.node_height
    weighted = waypoints.sigma_m is not None or args.anchor_sigma is not None
    # Only a file with an altitude column can have the altitude-reference mistake.
    misfit = _misfit_warning(result, weighted, args, altitude=_has_altitude_column(path))
    payload["fit_warning"] = misfit or None
    if args.json:
        print_json(payload)
        return 0 if result.success else 1
    x, y = result.position_m[:2]
    print(f"way-points     {waypoints.n_waypoints} from {path}")
    if origin is not None:
        print(f"ENU origin     lat {origin[0]:.7f} deg, lon {origin[1]:.7f} deg")
    print(f"method         {result.method}")
    if not solid:
        print(f"position       x = {_m(x)} m, y = {_m(y)} m")
    else:
        z = float(result.position_m[2])
        how = "free" if args.node_height is None else "given (--node-height), slant-domain fit"
        print(f"position       x = {_m(x)} m, y = {_m(y)} m, z = {_m(z)} m ({how})")
    if geodetic:
        print(
            f"               lat {geodetic['latitude_deg']:.7f} deg, "
            f"lon {geodetic['longitude_deg']:.7f} deg"
        )
    print(
        f"1-sigma        {float(major):.3f} m x {float(minor):.3f} m, major axis at "
        f"{float(np.degrees(angle)):.1f} deg from east"
    )
    if solid and args.node_height is None:
        print(f"z 1-sigma      {float(np.sqrt(result.covariance_m2[2, 2])):.3f} m")
    sigma = (
        "the file's sigma column" if _has_sigma_column(path) else "0.1 m, assumed: no sigma column"
    )
    print(f"CRLB           {float(result.crlb_m):.3f} m (RMS; range sigma {sigma})")
    if solid and np.isfinite(result.ambiguity_chi2):
        ax, ay, az = (float(v) for v in result.alternative_position_m)
        print(
            f"mirror image   x = {_m(ax)} m, y = {_m(ay)} m, z = {_m(az)} m, cost higher by "
            f"{float(result.ambiguity_chi2):.3g} sigma^2"
        )
    if not solid and result.status & Status.AMBIGUOUS:
        ax, ay = (float(v) for v in result.alternative_position_m)
        print(
            f"AMBIGUOUS      x = {_m(ax)} m, y = {_m(ay)} m fits almost as well (cost higher by "
            f"{float(result.ambiguity_chi2):.3g} sigma^2)"
        )
    if not np.all(result.inliers):
        dropped = ", ".join(str(k + 1) for k in np.flatnonzero(~result.inliers))
        print(f"rejected       range(s) of way-point(s) {dropped} (outliers)")
    if args.estimate_bias:
        print(f"range bias     {float(result.bias_m):.3f} +- {float(result.bias_std_m):.3f} m")
    unit = "(sum of (residual/sigma)^2)" if weighted else "m^2 (sum of squared residuals)"
    print(f"cost           {float(result.cost):.4g} {unit} after {int(result.nit)} iteration(s)")
    print(f"status         {result.message}")
    if misfit:
        print(f"fit            {misfit}")
    return 0 if result.success else 1


def _has_sigma_column(path: Path) -> bool:
    """Whether the file's header (its first line neither blank nor a comment) names ``sigma``."""
    with path.open(newline="", encoding="utf-8-sig") as handle:
        for text in handle:
            if text.strip() and not text.lstrip().startswith("#"):
                return "sigma" in {name.strip().lower() for name in next(csv.reader([text]))}
    return False


def _m(value: float) -> str:
    """A coordinate in metres: millimetres, or 7 significant digits beyond a million km."""
    return f"{value:.3f}" if abs(value) < 1e9 else f"{value:.6e}"


def _has_altitude_column(path: Path) -> bool:
    """Whether the way-point file's header (its first line that is not a comment) names an
    ``altitude`` column (the file was read already, so it is readable UTF-8)."""
    with path.open(encoding="utf-8-sig") as handle:
        for line in handle:
            if line.strip() and not line.lstrip().startswith("#"):
                return "altitude" in (name.strip().lower() for name in line.split(","))
    return False


def _misfit_warning(
    result: Any, weighted: bool, args: argparse.Namespace, *, altitude: bool
) -> str:
    """A warning when the ranges do not fit the estimate within their sigma (chi-square test).

    A converged fit can still be a bad one: ranges from the wrong node, NLOS, or an altitude
    measured from the ground instead of the node (see the README's "Altitude"). The test is the
    same 99.9 % one the mission uses to accept a fix, over the ranges the fit kept.
    """
    unknowns = result.position_m.shape[-1] - (args.node_height is not None) + args.estimate_bias
    dof = int(np.count_nonzero(result.inliers)) - unknowns
    if dof < 1:
        return ""
    chi2 = float(result.cost) / (1.0 if weighted else DEFAULT_RANGE_SIGMA_M**2)
    limit = float(chdtri(dof, MISFIT_ALPHA))  # chi2.isf
    if chi2 <= limit:
        return ""
    return (
        f"POOR: chi-square {chi2:.4g} > {limit:.3g} ({100 * (1 - MISFIT_ALPHA):g} %, {dof} "
        "degree(s) of freedom): the ranges disagree beyond their sigma. "
        + ("Outliers" if result.position_m.shape[-1] == 3 else "Outliers (try --robust)")
        + (
            ", an altitude not above the node, or a sigma too small?"
            if altitude
            else ", or a sigma too small?"
        )
    )


def _real_error_options(args: argparse.Namespace, dim: int) -> dict[str, Any]:
    """``localize`` keywords for --anchor-sigma, --robust and --estimate-bias."""
    options: dict[str, Any] = {}
    if args.anchor_sigma is not None:
        options["anchor_sigma_m"] = args.anchor_sigma
    if args.robust:
        options.update(ROBUST_UWB)
    if args.estimate_bias:
        options["estimate_bias"] = True
    if dim == 3 and (args.robust or args.estimate_bias):
        raise ValueError(
            "--robust and --estimate-bias apply to ground-range fits; not with --node-height "
            "or x,y,z,slant files yet"
        )
    if options and args.method != "newton" and set(options) != {"anchor_sigma_m"}:
        raise ValueError("--robust and --estimate-bias need --method newton")
    return options


def register(sub: Any) -> None:
    """Add the ``localize`` subcommand to the subparsers ``sub``."""
    loc = sub.add_parser(
        "localize",
        help="localise a node from a way-point CSV file",
        description="Localise one node from the drone's way-points and UWB ranges in a CSV file "
        "with the columns x,y,r (ground ranges), x,y,altitude,slant or lat,lon,altitude,slant "
        "(altitude: the drone's height above the node, in metres), or x,y,z,slant (the drone's "
        "3-D positions: the node's 3-D position is solved). An optional sigma column gives each "
        "range's standard deviation in metres (default 0.1 m, the DWM1000's). --example solves "
        "the bundled example file.",
    )
    source = loc.add_mutually_exclusive_group(required=True)
    source.add_argument(
        "file",
        nargs="?",
        default=None,
        help="CSV file: x,y,r | x,y,altitude,slant | lat,lon,altitude,slant | x,y,z,slant",
    )
    source.add_argument("--example", action="store_true", help="use the bundled example file")
    loc.add_argument("--method", default="newton", choices=METHODS, help="solver")
    loc.add_argument(
        "--clip-short-slant",
        action="store_true",
        help="project slant ranges shorter than the altitude to r = 0 instead of failing",
    )
    loc.add_argument(
        "--node-height",
        type=number_in(-1e5, 1e5, what="a height in metres"),
        default=None,
        metavar="M",
        help="the node's known height in the file's vertical frame (0 for a node on the ground "
        "the altitudes are measured from): fit the slant ranges directly (ML) instead of "
        "projecting them to the ground",
    )
    loc.add_argument(
        "--side",
        choices=("below", "above"),
        default=None,
        help="x,y,z,slant files: which of two mirror-image solutions to report when the "
        "way-points are (nearly) coplanar; required with 3 way-points",
    )
    loc.add_argument(
        "--anchor-sigma",
        type=number_in(0.0, 1e3, what="a standard deviation in metres"),
        default=None,
        metavar="M",
        help="standard deviation of the way-point positions per axis (GPS; a horizontal RMSE "
        "of R is R/1.41): it enters the fit's weights and the uncertainty",
    )
    loc.add_argument(
        "--robust",
        action="store_true",
        help="robust to non-line-of-sight ranges (uwbloc.ROBUST_UWB: test the residuals, drop "
        "the worst range, refit; needs 4 way-points)",
    )
    loc.add_argument(
        "--estimate-bias",
        action="store_true",
        help="estimate a common range offset (antenna delay) too; needs 4 way-points",
    )
    add_output_flags(loc, json_help="print one JSON object")
    loc.set_defaults(
        func=run,
        flag_names={
            "short_slant": "--clip-short-slant",
            "anchor_sigma_m": "--anchor-sigma",
            "estimate_bias": "--estimate-bias",
        },
        flag_phrases={
            "pass short_slant='clip'": "add --clip-short-slant",
            "estimate_bias=True and outliers='reject' needs": "--estimate-bias with --robust needs",
            "outliers='reject' needs": "--robust needs",
            "estimate_bias=True needs": "--estimate-bias needs",
            "`slant_ranges_m`": "the `slant` column",
            "`altitude_m`": "the `altitude` column",
            "`path` ": "",  # the file name follows
        },
    )
