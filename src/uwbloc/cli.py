"""The ``uwbloc`` command line (also ``python -m uwbloc``).

Subcommands (each in its own ``_cli_*`` module)::

    uwbloc mission [--nodes N] ...            the closed-loop mission (default scenario)
    uwbloc energy --waypoints N ...           a node's energy for one session
    uwbloc localize FILE.csv [--json]         one node from a way-point file (--example: bundled)
    uwbloc reproduce NAME [--trials K] ...    the papers' experiments (NAME or "all")
    uwbloc plan PLANNER [--area 400x400] ...  a static flight plan (SHORT, DIR, OMNI, baselines)
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from uwbloc import _cli_energy, _cli_localize, _cli_mission, _cli_plan, _cli_reproduce

__all__ = ["build_parser", "main"]

_SUBCOMMANDS = (_cli_mission, _cli_energy, _cli_localize, _cli_reproduce, _cli_plan)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``uwbloc`` command."""
    parser = argparse.ArgumentParser(
        prog="uwbloc",
        description="Find and query wireless sensor nodes from a drone (UWB + wake-up radio).",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for module in _SUBCOMMANDS:
        module.register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``uwbloc`` command; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "func", None) is None:
        parser.print_help()
        return 2
    try:
        return int(args.func(args))
    except (ValueError, TypeError, ImportError) as exc:
        print(f"uwbloc {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
