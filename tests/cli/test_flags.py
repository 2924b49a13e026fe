"""Flag types, --help and --version: errors in the user's terms, naming the flag as typed."""

import argparse
import json

import pytest

from uwbloc.cli._common import area, int_in, number_in, positive_int, probability, seed
from uwbloc.cli.main import build_parser, main


@pytest.mark.parametrize(
    "kind,text,expected",
    [
        (probability, "0.25", 0.25),
        (probability, "1", 1.0),
        (positive_int, "7", 7),
        (positive_int, "1_000", 1000),
        (seed, "0", 0),
        (area, "400x300", (400.0, 300.0)),
        (area, "40X40", (40.0, 40.0)),
        (number_in(0.0, 1.0, low_open=True), "1e-3", 1e-3),
    ],
)
def test_flag_types_accept(kind, text, expected):
    assert kind(text) == expected


@pytest.mark.parametrize(
    "kind,text,words",
    [
        (probability, "1.5", "a probability in [0, 1]"),
        (probability, "nan", "a probability in [0, 1]"),
        (probability, "-0.1", "a probability in [0, 1]"),
        (positive_int, "0", "an integer >= 1"),
        (positive_int, "2.5", "an integer >= 1"),
        (seed, "-1", "an integer seed in [0, 2**63 - 1]"),
        (int_in(1, 256), "-3", "an integer in [1, 256]"),
        (number_in(0.0, 1.0, low_open=True), "0", "a number in (0, 1]"),
        (area, "nanxnan", "WIDTHxHEIGHT"),
        (area, "infx10", "WIDTHxHEIGHT"),
        (area, "0x0", "each side must be > 0"),
        (area, "-5x10", "each side must be > 0"),
        (area, "400by400", "WIDTHxHEIGHT"),
        (area, "1e9x1e9", "<= 100000 m"),
    ],
)
def test_flag_types_reject_in_user_terms(kind, text, words):
    with pytest.raises(argparse.ArgumentTypeError, match=None) as info:
        kind(text)
    assert words in str(info.value) and repr(text) in str(info.value)


@pytest.mark.parametrize(
    "argv,flag,words",
    [
        (["mission", "--loss", "1.5"], "--loss", "must be a probability in [0, 1]"),
        (["mission", "--seed", "-1"], "--seed", "must be an integer seed"),
        (["mission", "--area", "nanxnan"], "--area", "must be WIDTHxHEIGHT"),
        (["mission", "--area", "0x0"], "--area", "each side must be > 0"),
        (["mission", "--area=-5x10"], "--area", "each side must be > 0"),
        (["mission", "--area", "-5x10"], "--area", "goes after '=': --area=-5x10"),
        (["mission", "--loss"], "--loss", "expected one argument (no value given)"),
        (["localize", "f.csv", "--method"], "--method", "expected one argument (no value given)"),
        (["reproduce", "global-min", "--trials", "0"], "--trials", "must be an integer >= 1"),
        (["reproduce", "--workers", "0"], "--workers", "must be an integer in [1, 256]"),
        (["reproduce", "--workers", "-3"], "--workers", "must be an integer in [1, 256]"),
        (["plan", "dir", "--d-min", "-1"], "--d-min", "must be a number >= 0"),
        (["energy", "--duty-cycle", "2"], "--duty-cycle", "must be a number in (0, 1]"),
    ],
)
def test_cli_flag_errors_name_the_flag(capsys, argv, flag, words):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert f"argument {flag}: {words}" in err or (f"argument {flag}:" in err and words in err)
    assert "Traceback" not in err


def test_plan_d_min_through_the_cli(tmp_path, capsys):
    """Issue 13: `--d-min` used to always clash with the default `--target-error`."""
    assert main(["plan", "dir", "--d-min", "30", "--json", "--out", str(tmp_path)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["d_min_m"] == 30.0 and out["bound_m"] is not None
    assert main(["plan", "omni", "--d-min", "30", "--out", str(tmp_path), "--no-plot"]) == 0
    assert "d_min          30.00 m" in capsys.readouterr().out
    # Without either flag, DIR uses the documented default precision (1 m -> its d_min).
    assert main(["plan", "dir", "--json", "--out", str(tmp_path), "--no-plot"]) == 0
    assert json.loads(capsys.readouterr().out)["bound_m"] == pytest.approx(1.0, abs=0.01)
    # Both at once is a usage error naming both flags.
    assert main(["plan", "dir", "--d-min", "30", "--target-error", "1"]) == 2
    err = capsys.readouterr().err
    assert "--target-error" in err and "--d-min" in err and "not allowed" in err


def test_version(capsys):
    assert main(["--version"]) == 0
    assert capsys.readouterr().out.startswith("uwbloc 0.")


def _subparsers():
    parser = build_parser()
    (action,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    return action.choices


@pytest.mark.parametrize("command", sorted(_subparsers()))
def test_help_documents_every_flag(command, capsys):
    """Every flag has help text; a flag with a default shows it, a numeric one its range."""
    sub = _subparsers()[command]
    for action in sub._actions:
        assert action.help, f"uwbloc {command} {action.option_strings or action.dest}: no help"
        numeric = getattr(action.type, "describe", None) is not None
        if action.type in (int, float):
            pytest.fail(f"uwbloc {command} {action.option_strings}: use a _common flag type")
        if numeric:
            assert action.type.describe() in sub.formatter_class("x")._get_help_string(action)
    assert main([command, "--help"]) == 0
    text = capsys.readouterr().out
    assert "(default:" in text


@pytest.mark.parametrize("command", sorted(_subparsers()))
def test_help_states_each_default_once_in_words(command, capsys):
    """No object reprs (``EnuFrame(...)``, ``['all']``) and no default stated twice."""
    assert main([command, "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "EnuFrame(" not in text and "['" not in text
    for entry in text.split(" --")[1:]:
        assert entry.count("(default") <= 1, f"uwbloc {command} --{entry}"


def test_help_shows_ranges_and_defaults(capsys):
    assert main(["mission", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "--loss LOSS beacon and UWB frame loss; a probability in [0, 1] (default: 0.0)" in text
    assert "(default: 40x40)" in text
    assert "(default: False)" not in text and "(default: None)" not in text


def test_library_errors_are_translated_to_flags(capsys):
    """A library message naming `altitude_m` reaches the user as `--altitude`."""
    assert main(["mission", "--altitude", "500"]) == 2
    err = capsys.readouterr().err
    assert "`--altitude`" in err and "altitude_m" not in err


def test_localize_needs_a_file_or_example(capsys):
    """Issue 13: `uwbloc localize` alone used to solve the bundled example silently."""
    assert main(["localize"]) == 2
    assert "one of the arguments file --example is required" in capsys.readouterr().err


@pytest.mark.parametrize(
    "argv,words,internal",
    [
        (["plan", "dir", "--target-error", "0.01", "--no-plot"], "`--target-error`", "eps_l"),
        (["plan", "dir", "--altitude", "200", "--no-plot"], "`--altitude` (200 m)", "_m`"),
        (["mission", "--altitude", "40"], "`--altitude` (40 m)", "altitude_m"),
    ],
)
def test_library_messages_reach_the_user_with_flag_names(tmp_path, capsys, argv, words, internal):
    assert main([*argv, "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert words in err and internal not in err
