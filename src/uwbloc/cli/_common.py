"""Helpers shared by the ``uwbloc`` subcommands: flag types, the help formatter, JSON output.

Flag types
----------
Every numeric flag takes one of the types below (``type=probability``, ``type=area``, ...). A
bad value stops argparse with a message in the user's terms, naming the flag as typed::

    uwbloc mission: error: argument --loss: must be a probability in [0, 1], got '1.5'

and the flag's ``--help`` line shows the allowed range (:class:`HelpFormatter` appends it with
the default). New flags should use these types rather than ``type=float``/``type=int``, so that
no value the parser accepts reaches the library as a surprise.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import dataclass
from importlib import metadata
from typing import Any

import numpy as np

__all__ = [
    "AREA_MAX_SIDE_M",
    "Area",
    "HelpFormatter",
    "Number",
    "add_origin_flag",
    "add_output_flags",
    "area",
    "describe_type",
    "folder",
    "int_in",
    "nonnegative_float",
    "nonnegative_int",
    "number_in",
    "origin",
    "positive_float",
    "positive_int",
    "print_json",
    "probability",
    "seed",
    "show_progress",
    "to_jsonable",
    "uwbloc_version",
]

#: The largest side ``--area`` accepts: 100 km (the papers' fields are 40 m and 400 m).
AREA_MAX_SIDE_M = 100_000.0


@dataclass(frozen=True)
class Number:
    """An argparse ``type`` for a number within bounds; ``str(self)`` says which.

    Parameters
    ----------
    kind : type
        ``int`` or ``float``.
    low, high : float, optional
        Bounds (None: unbounded on that side).
    low_open, high_open : bool
        Whether the bound itself is excluded.
    what : str
        How the value is described in messages ("a probability", "an integer", ...).
    """

    kind: type
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    what: str = ""

    def describe(self) -> str:
        """The allowed values in words, e.g. ``"a number in (0, 1]"``."""
        noun = self.what or ("an integer" if self.kind is int else "a number")
        if self.low is not None and self.high is not None:
            left = "(" if self.low_open else "["
            right = ")" if self.high_open else "]"
            return f"{noun} in {left}{_fmt(self.low)}, {_fmt(self.high)}{right}"
        if self.low is not None:
            return f"{noun} {'>' if self.low_open else '>='} {_fmt(self.low)}"
        if self.high is not None:
            return f"{noun} {'<' if self.high_open else '<='} {_fmt(self.high)}"
        return noun

    def __call__(self, text: str) -> Any:
        value = _parse_int(text) if self.kind is int else _parse_float(text)
        if value is None or not self._inside(value):
            raise argparse.ArgumentTypeError(f"must be {self.describe()}, got {text!r}")
        return value

    def _inside(self, value: float) -> bool:
        if self.low is not None and (value < self.low or (self.low_open and value == self.low)):
            return False
        return not (
            self.high is not None and (value > self.high or (self.high_open and value == self.high))
        )

    @property
    def __name__(self) -> str:  # argparse names the type in some of its messages
        return self.describe()


def _fmt(value: float) -> str:
    if value == 2**63 - 1:
        return "2**63 - 1"
    return str(int(value)) if float(value).is_integer() else f"{value:g}"


def _parse_float(text: str) -> float | None:
    try:
        value = float(text)
    except (TypeError, ValueError):
        return None
    return value if math.isfinite(value) else None


def _parse_int(text: str) -> int | None:
    try:
        return int(str(text).strip().replace("_", ""), 10)
    except (TypeError, ValueError):
        return None


def number_in(
    low: float | None = None,
    high: float | None = None,
    *,
    low_open: bool = False,
    high_open: bool = False,
    what: str = "",
) -> Number:
    """A float flag type within ``[low, high]`` (open ends with ``low_open``/``high_open``)."""
    return Number(float, low, high, low_open, high_open, what)


def int_in(low: int | None = None, high: int | None = None, *, what: str = "") -> Number:
    """An integer flag type within ``[low, high]``."""
    return Number(int, low, high, what=what)


#: A probability: a number in [0, 1].
probability = number_in(0.0, 1.0, what="a probability")
#: A finite number > 0.
positive_float = number_in(0.0, low_open=True, what="a number")
#: A finite number >= 0.
nonnegative_float = number_in(0.0, what="a number")
#: An integer >= 1.
positive_int = int_in(1)
#: An integer >= 0.
nonnegative_int = int_in(0)
#: A random seed: an integer in [0, 2**63) (numpy's SeedSequence takes non-negative integers).
seed = int_in(0, 2**63 - 1, what="an integer seed")


class Area:
    """``--area`` type: ``"400x300"`` -> ``(400.0, 300.0)``, each side in (0, ``max_side_m``]
    (default 100 km; a command whose library takes less passes its own limit)."""

    __name__ = "area"

    def __init__(self, max_side_m: float = AREA_MAX_SIDE_M) -> None:
        self.max_side_m = max_side_m

    def describe(self) -> str:
        return f"WIDTHxHEIGHT in metres, each side in (0, {self.max_side_m:g}]"

    def __call__(self, text: str) -> tuple[float, float]:
        parts = str(text).lower().replace("\u00d7", "x").split("x")
        sides = [_parse_float(p) for p in parts] if len(parts) == 2 else [None]
        width, height = (s if s is not None else math.nan for s in (sides * 2)[:2])
        if any(s is None for s in sides):
            raise argparse.ArgumentTypeError(
                f"must be WIDTHxHEIGHT in metres, like 400x300, got {text!r}"
            )
        if not (0 < width <= self.max_side_m and 0 < height <= self.max_side_m):
            raise argparse.ArgumentTypeError(
                f"each side must be > 0 and <= {self.max_side_m:g} m, got {text!r}"
            )
        return width, height


#: The ``--area`` flag type (see :class:`Area`).
area = Area()


def folder(text: str) -> str:
    """``--out`` type: a folder path (not empty; created and checked when the command runs)."""
    if not str(text).strip():
        raise argparse.ArgumentTypeError(f"must be a folder path, got {text!r}")
    return str(text)


def describe_type(kind: Any) -> str | None:
    """The allowed values of a flag type in words, or None when it does not say."""
    describe = getattr(kind, "describe", None)
    return describe() if callable(describe) else None


class HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """``--help`` with each flag's allowed values and default.

    The default is left out where it says nothing (None, False, or a ``store_true`` flag).
    """

    def __init__(self, prog: str) -> None:
        super().__init__(prog, max_help_position=32, width=100)

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        allowed = describe_type(action.type)
        if allowed and "%(" not in text:
            text = f"{text}; {allowed}" if text else allowed
        default = action.default
        hide = (
            default is None
            or default is False
            or default is argparse.SUPPRESS
            or isinstance(action, argparse._StoreConstAction | argparse._HelpAction)
            or "%(default)" in text
            or "(default" in text  # the help says it in its own words
        )
        if not hide and (action.option_strings or action.nargs in ("?", "*")):
            if isinstance(default, tuple):
                shown = "x".join(f"{v:g}" for v in default)
            elif isinstance(default, list):
                shown = " ".join(map(str, default))
            else:
                shown = "%(default)s"
            text = f"{text} (default: {shown})"
        return text


def add_node_hardware_flags(parser: argparse.ArgumentParser) -> None:
    """``--hardware`` and ``--node-sleep``, shared by ``mission`` and ``energy``."""
    from uwbloc.hardware.profiles import HARDWARE_PROFILES

    parser.add_argument(
        "--hardware",
        choices=tuple(HARDWARE_PROFILES),
        default="fwf",
        help="node power and timing: the paper's powers (fitted to Table 3 and Fig. 10) "
        "or the DW1000/STM32L433 datasheets",
    )
    parser.add_argument(
        "--node-sleep",
        action="store_true",
        help="protocol variant: the node returns to wake-up-radio listening between way-points "
        "(default: the paper's WAITING state)",
    )


def add_output_flags(parser: argparse.ArgumentParser, *, json_help: str | None = None) -> None:
    """Add ``--json`` and ``-q/--quiet`` (no progress display; results and 'wrote ...' stay)."""
    parser.add_argument(
        "--json", action="store_true", help=json_help or "print the results as one JSON document"
    )
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress display on stderr")


def show_progress(args: argparse.Namespace) -> bool:
    """Whether a command should draw progress on stderr.

    Not with ``--quiet``, not when stderr is not a terminal (logs, pipes), and not with
    ``--json`` when stdout is piped (a script is reading it).
    """
    if getattr(args, "quiet", False):
        return False
    if not _isatty(sys.stderr):
        return False
    return not (getattr(args, "json", False) and not _isatty(sys.stdout))


def _isatty(stream: Any) -> bool:
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):
        return False


def uwbloc_version() -> str:
    """The installed distribution's version (``uwbloc --version``)."""
    try:
        return metadata.version("uwbloc")
    except metadata.PackageNotFoundError:  # pragma: no cover - running from a source tree
        return "unknown (not installed)"


def to_jsonable(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return [to_jsonable(v) for v in value.tolist()] if value.ndim else to_jsonable(value[()])
    if isinstance(value, dict):
        return {k: to_jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [to_jsonable(v) for v in value]
    if isinstance(value, np.generic):
        return to_jsonable(value.item())
    if isinstance(value, float) and not np.isfinite(value):
        return None if np.isnan(value) else ("inf" if value > 0 else "-inf")
    return value


def print_json(payload: Any) -> None:
    """Print ``payload`` as JSON (numpy values converted, non-finite floats made explicit)."""
    print(json.dumps(to_jsonable(payload), indent=2))


class Origin:
    """``--origin`` type: ``"LAT,LON"`` (degrees) -> an :class:`~uwbloc.io.EnuFrame`."""

    __name__ = "origin"

    def describe(self) -> str:
        return "LAT,LON in degrees (WGS-84)"

    def __call__(self, text: str) -> Any:
        from uwbloc.io.geodetic import EnuFrame

        try:
            return EnuFrame.from_text(text, name="--origin")
        except ValueError as exc:
            # argparse prefixes "argument --origin: " itself.
            raise argparse.ArgumentTypeError(str(exc).removeprefix("--origin ")) from None


#: The ``--origin`` flag type (see :class:`Origin`).
origin = Origin()


def add_origin_flag(parser: argparse.ArgumentParser) -> None:
    """``--origin LAT,LON``: where the (0, 0) metres lie, for GeoJSON, .plan and flight logs."""
    from uwbloc.io.geodetic import DEFAULT_ORIGIN, EnuFrame

    parser.add_argument(
        "--origin",
        type=origin,
        default=EnuFrame(*DEFAULT_ORIGIN),
        metavar="LAT,LON[,H]",
        help="latitude,longitude[,ellipsoidal height in m] of the field's (0, 0) corner in the "
        f"map files (default {DEFAULT_ORIGIN[0]},{DEFAULT_ORIGIN[1]}: a placeholder in Zurich, "
        "not a real field); south or west: --origin -33.9,151.2 works as typed",
    )
