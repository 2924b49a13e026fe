"""The ``uwbloc`` error boundary: user errors are one line and exit 2; bugs say how to report."""

import pytest

from uwbloc._validation import check_positive_scalar
from uwbloc.cli import energy as energy_command
from uwbloc.cli.main import EXIT_BROKEN_PIPE, EXIT_INTERNAL, EXIT_USAGE, main


def _fail_with(monkeypatch, exc):
    """Make ``uwbloc energy`` raise ``exc`` (register() binds the module's ``run`` at call)."""

    def broken(args):
        raise exc

    monkeypatch.setattr(energy_command, "run", broken)


def test_user_error_is_one_line_and_exit_2(monkeypatch, capsys):
    """A check of uwbloc's own (here `check_positive_scalar`) raising: the user's error."""

    def broken(args):
        check_positive_scalar(-1.5, "battery_j")

    monkeypatch.setattr(energy_command, "run", broken)
    assert main(["energy", "--waypoints", "3", "--packet-bytes", "10"]) == EXIT_USAGE
    err = capsys.readouterr().err
    assert err.startswith("uwbloc energy: error: `--battery-j` must be") and err.count("\n") == 1


def test_a_value_error_from_deep_inside_numpy_or_json_is_a_bug(monkeypatch, capsys):
    """A TypeError raised by json (a report holding a non-JSON value) printed as a user error
    with exit 2; raised outside uwbloc's own code it is a bug: exit 70 with the report hint."""
    import json

    monkeypatch.delenv("UWBLOC_DEBUG", raising=False)

    def broken(args):
        json.dumps({object(): 1})

    monkeypatch.setattr(energy_command, "run", broken)
    assert main(["energy", "--waypoints", "3", "--packet-bytes", "10"]) == EXIT_INTERNAL
    assert "internal error (TypeError" in capsys.readouterr().err


def test_unexpected_error_asks_for_a_report_without_a_traceback(monkeypatch, capsys):
    monkeypatch.delenv("UWBLOC_DEBUG", raising=False)
    _fail_with(monkeypatch, ZeroDivisionError("division by zero"))
    assert main(["energy", "--waypoints", "3", "--packet-bytes", "10"]) == EXIT_INTERNAL
    err = capsys.readouterr().err
    assert "internal error (ZeroDivisionError: division by zero)" in err
    assert "please report it" in err and "UWBLOC_DEBUG=1" in err
    assert "Traceback" not in err


def test_debug_shows_the_traceback(monkeypatch):
    monkeypatch.setenv("UWBLOC_DEBUG", "1")
    _fail_with(monkeypatch, ZeroDivisionError("boom"))
    with pytest.raises(ZeroDivisionError):
        main(["energy", "--waypoints", "3", "--packet-bytes", "10"])


def test_unwritable_out_fails_before_the_work(capsys, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert main(["plan", "scan", "--out", str(blocker / "sub")]) == EXIT_USAGE
    captured = capsys.readouterr()
    assert captured.out == ""  # nothing computed, nothing printed
    assert "--out" in captured.err and "cannot be created" in captured.err


def test_a_closed_pipe_is_not_an_error(tmp_path):
    """``uwbloc ... | head``: no "error: Broken pipe", exit 141 (128 + SIGPIPE)."""
    import subprocess
    import sys

    command = [sys.executable, "-m", "uwbloc", "plan", "scan", "--no-plot", "--json"]
    proc = subprocess.Popen(
        [*command, "--out", str(tmp_path)], stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )
    assert proc.stdout is not None and proc.stderr is not None
    proc.stdout.close()  # the reader is gone before the command prints anything
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == EXIT_BROKEN_PIPE
    assert err == ""


def test_broken_pipe_inside_a_command_exits_quietly(monkeypatch, capsys):
    _fail_with(monkeypatch, BrokenPipeError(32, "Broken pipe"))
    assert main(["energy"]) == EXIT_BROKEN_PIPE
    assert capsys.readouterr().err == ""


def test_a_command_that_fails_leaves_no_empty_out_folder(tmp_path, capsys):
    """Was: a refused `plan` left an empty uwbloc-out/ (or --out DIR) behind."""
    out = tmp_path / "a" / "b"
    assert main(["plan", "short", "--area", "5000x5000", "--out", str(out)]) == 2
    assert "use a smaller --area or change --range/--altitude" in capsys.readouterr().err
    assert not (tmp_path / "a").exists()
    # A folder that was there before is kept, and so is one the command wrote into.
    out.mkdir(parents=True)
    assert main(["plan", "short", "--area", "5000x5000", "--out", str(out)]) == 2
    assert out.is_dir()
    assert main(["plan", "scan", "--area", "100x100", "--out", str(tmp_path / "c"), "-q"]) == 0
    assert any((tmp_path / "c").iterdir())


def test_python_dash_m_uwbloc_cli_runs_the_command():
    import subprocess
    import sys

    done = subprocess.run(
        [sys.executable, "-m", "uwbloc.cli", "--version"], capture_output=True, text=True
    )
    assert done.returncode == 0 and done.stdout.startswith("uwbloc ")
