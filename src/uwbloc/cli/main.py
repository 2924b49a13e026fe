"""The ``uwbloc`` command line (also ``python -m uwbloc``).

Subcommands (each in its own module of :mod:`uwbloc.cli`)::

    uwbloc mission [--nodes N] ...            the closed-loop mission (default scenario)
    uwbloc energy --waypoints N ...           a node's energy for one session
    uwbloc localize FILE.csv [--json]         one node from a way-point file (--example: bundled)
    uwbloc reproduce NAME [--trials K] ...    the papers' experiments (NAME or "all")
    uwbloc plan PLANNER [--area 400x400] ...  a static flight plan (SHORT, DIR, OMNI, baselines)
    uwbloc replay LOG [--truth-ahead-m D] ...  localise the node of a flight log
"""

from __future__ import annotations

import argparse
import os
import re
import sys
from collections.abc import Sequence
from typing import Any, ClassVar, NoReturn

from uwbloc.cli import energy as _cli_energy
from uwbloc.cli import localize as _cli_localize
from uwbloc.cli import mission as _cli_mission
from uwbloc.cli import plan as _cli_plan
from uwbloc.cli import replay as _cli_replay
from uwbloc.cli import reproduce as _cli_reproduce
from uwbloc.cli._common import HelpFormatter, uwbloc_version
from uwbloc.io.atomic import release_output_dirs

__all__ = ["build_parser", "main"]

_SUBCOMMANDS = (
    _cli_mission,
    _cli_energy,
    _cli_localize,
    _cli_reproduce,
    _cli_plan,
    _cli_replay,
)


class _Parser(argparse.ArgumentParser):
    """Every ``uwbloc`` (sub)command's parser: help with allowed values and defaults."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("formatter_class", HelpFormatter)
        super().__init__(*args, **kwargs)

    def _get_values(self, action: argparse.Action, arg_strings: list[str]) -> Any:
        # argparse drops a value "--" (--flag=--) and hands the flag an empty list.
        if action.option_strings and action.nargs is None and arg_strings == ["--"]:
            self.error(f"argument {'/'.join(action.option_strings)}: expected one argument")
        return super()._get_values(action, arg_strings)

    #: The command line being parsed (set by :func:`main`), for the hints of :meth:`error`.
    argv: ClassVar[list[str]] = []

    def error(self, message: str) -> NoReturn:
        """One line on stderr, exit status 2 (argparse would print the usage block first)."""
        missing = re.match(r"argument ([^:]+): expected one argument", message)
        if missing:
            flags = missing.group(1).split("/")
            where = [k for k, arg in enumerate(self.argv) if arg in flags]
            after = self.argv[where[-1] + 1] if where and where[-1] + 1 < len(self.argv) else ""
            if after.startswith("-") and after != "--":
                # argparse reads a value starting with '-' (--area -5x10) as the next flag.
                message += f" (a value that starts with '-' goes after '=': {flags[-1]}={after})"
            else:
                message += " (no value given)"
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of the ``uwbloc`` command."""
    parser = _Parser(
        prog="uwbloc",
        description="Find and query wireless sensor nodes from a drone (UWB + wake-up radio).",
        epilog="Run 'uwbloc COMMAND --help' for a command's flags, their ranges and defaults.",
    )
    parser.add_argument(
        "--version", action="version", version=f"uwbloc {uwbloc_version()}", help="show the version"
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for module in _SUBCOMMANDS:
        module.register(sub)
    return parser


#: Exit status of a run that ended on a user error (bad flag value, unreadable file, ...).
EXIT_USAGE = 2
#: Exit status of a run that ended on an unexpected error (a bug: please report it).
EXIT_INTERNAL = 70
#: Exit status when the reader of stdout went away (128 + SIGPIPE, as a shell reports it).
EXIT_BROKEN_PIPE = 141
#: Exit status after Ctrl-C.
EXIT_INTERRUPTED = 130
# Errors a user can cause and fix; anything else is a bug in uwbloc.
_EXPECTED = (ValueError, TypeError, ImportError, OSError)
ISSUES_URL = "https://github.com/uwbloc/uwbloc/issues"


#: Flags whose value may start with a minus sign that argparse would take for a flag (a southern
#: latitude, a western longitude, a node below the drone's reference).
_SIGNED_VALUE_FLAGS = frozenset({"--origin", "--node-height"})
_NEGATIVE_VALUE = re.compile(r"^-\.?\d")


def _join_negative_values(tokens: list[str]) -> list[str]:
    """``--origin -33.9,151.2`` -> ``--origin=-33.9,151.2`` (argparse refuses the first)."""
    out: list[str] = []
    k = 0
    while k < len(tokens):
        token = tokens[k]
        nxt = tokens[k + 1] if k + 1 < len(tokens) else ""
        if token in _SIGNED_VALUE_FLAGS and _NEGATIVE_VALUE.match(nxt):
            out.append(f"{token}={nxt}")
            k += 2
            continue
        out.append(token)
        k += 1
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``uwbloc`` command; returns the exit status.

    A user error (:data:`_EXPECTED`) becomes one line on stderr and exit status
    :data:`EXIT_USAGE`; an unexpected error a short message with a hint to report it and
    :data:`EXIT_INTERNAL`. Set ``UWBLOC_DEBUG=1`` to see the traceback instead.
    """
    parser = build_parser()
    tokens = _join_negative_values(list(sys.argv[1:] if argv is None else argv))
    _Parser.argv = tokens
    try:
        args = parser.parse_args(tokens)
    except SystemExit as exc:  # --help, --version, or a bad flag (argparse printed why)
        return exc.code if isinstance(exc.code, int) else EXIT_USAGE
    if getattr(args, "func", None) is None:
        parser.print_usage(sys.stderr)
        commands = ", ".join(_subparser_names(parser))
        print(f"uwbloc: error: give a COMMAND: {commands} (uwbloc --help)", file=sys.stderr)
        return EXIT_USAGE
    debug = os.environ.get("UWBLOC_DEBUG", "") not in ("", "0")
    prefix = f"uwbloc {args.command}"
    try:
        try:
            code = int(args.func(args))
        except BaseException:
            release_output_dirs(remove_empty=True)  # a failed command leaves no empty --out
            raise
        release_output_dirs(remove_empty=False)
        return code
    except KeyboardInterrupt:
        print(f"{prefix}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:
        # The reader went away (``uwbloc ... | head``): not an error to report. Point stdout at
        # devnull so the interpreter's final flush does not raise again (Python docs, "Note on
        # SIGPIPE").
        _silence_stdout()
        return EXIT_BROKEN_PIPE
    except _EXPECTED as exc:
        if debug:
            raise
        if not _raised_by_uwbloc(exc):
            return _internal_error(prefix, exc)
        message = in_flag_terms(_one_line(exc), parser, args)
        print(f"{prefix}: error: {message}", file=sys.stderr)
        return EXIT_USAGE
    except Exception as exc:
        if debug:
            raise
        return _internal_error(prefix, exc)


def _internal_error(prefix: str, exc: BaseException) -> int:
    print(
        f"{prefix}: internal error ({type(exc).__name__}: {_one_line(exc)}). This is a bug "
        f"in uwbloc; please report it at {ISSUES_URL} with the command you ran "
        "(UWBLOC_DEBUG=1 shows the traceback).",
        file=sys.stderr,
    )
    return EXIT_INTERNAL


_PACKAGE_DIR = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _raised_by_uwbloc(exc: BaseException) -> bool:
    """Whether a ValueError/TypeError was raised by uwbloc's own checks (a user error), not
    deep inside numpy, json or the standard library (a bug: exit 70). OSError and ImportError
    are the user's (a missing file, a missing optional package) wherever they are raised."""
    if isinstance(exc, OSError | ImportError):
        return True
    tb = exc.__traceback__
    last = None
    while tb is not None:
        last = tb
        tb = tb.tb_next
    return last is not None and os.path.abspath(last.tb_frame.f_code.co_filename).startswith(
        _PACKAGE_DIR + os.sep
    )


#: SI suffixes the library's argument names carry and the flags leave out (`altitude_m` is
#: `--altitude`).
_UNIT_SUFFIXES = ("", "_m", "_deg", "_s", "_m_s", "_bytes", "_j", "_mj", "_w")


def flag_names(parser: argparse.ArgumentParser, args: argparse.Namespace) -> dict[str, str]:
    """Library argument name -> the flag of the running subcommand that sets it.

    Each flag maps its ``dest``, ``dest`` + an SI suffix and ``n_`` + ``dest`` (``--altitude``
    -> ``altitude``, ``altitude_m``; ``--nodes`` -> ``n_nodes``); a subcommand adds the names
    that differ with ``set_defaults(flag_names={"n_trials": "--trials"})``.
    """
    names: dict[str, str] = {}
    sub = _subparser(parser, args.command)
    if sub is not None:
        for action in sub._actions:
            if action.option_strings and action.dest not in ("help", "json", "quiet"):
                flag = max(action.option_strings, key=len)
                for suffix in _UNIT_SUFFIXES:
                    names.setdefault(action.dest + suffix, flag)
                names.setdefault("n_" + action.dest, flag)  # --nodes sets `n_nodes`
    names.update(getattr(args, "flag_names", None) or {})
    return names


def in_flag_terms(message: str, parser: argparse.ArgumentParser, args: argparse.Namespace) -> str:
    """``message`` in the command line's terms.

    Each backticked library argument name becomes its flag (:func:`flag_names`), and each
    phrase a subcommand lists in ``set_defaults(flag_phrases={...})`` its replacement (a
    library hint like "pass short_slant='clip'" becomes "add --clip-short-slant").
    """
    for phrase, replacement in (getattr(args, "flag_phrases", None) or {}).items():
        message = message.replace(phrase, replacement)
    for name, flag in flag_names(parser, args).items():
        message = message.replace(f"`{name}`", f"`{flag}`")
    return message


def _subparser(parser: argparse.ArgumentParser, command: str | None) -> Any:
    if command is None:
        return None
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return action.choices.get(command)
    return None


def _subparser_names(parser: argparse.ArgumentParser) -> list[str]:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return list(action.choices)
    return []


def _silence_stdout() -> None:
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):  # no real file descriptor (captured output)
        pass


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    if isinstance(exc, OSError) and not text:
        text = exc.strerror or type(exc).__name__
    return text or type(exc).__name__


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
