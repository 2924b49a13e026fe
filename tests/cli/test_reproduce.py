"""`uwbloc reproduce`: parallel by default with the serial numbers, limits, files, JSON."""

import csv
import json

import pytest

from uwbloc.cli import reproduce as reproduce_command
from uwbloc.cli.main import main

SMALL = ["--trials", "20", "--missions", "2"]


def _csv(path):
    with open(path, newline="") as handle:
        return list(csv.DictReader(handle))


def test_parallel_experiments_match_the_serial_run(tmp_path, capsys):
    names = ["fig9a", "global-min", "survey-fig9"]
    serial, parallel = tmp_path / "serial", tmp_path / "parallel"
    argv = ["reproduce", *names, *SMALL, "--no-plot", "--quiet"]
    assert main([*argv, "--workers", "1", "--out", str(serial)]) == 0
    serial_text = capsys.readouterr().out
    assert main([*argv, "--workers", "2", "--out", str(parallel)]) == 0
    parallel_text = capsys.readouterr().out
    for name in names:
        assert _csv(serial / f"{name}.csv") == _csv(parallel / f"{name}.csv")
    # Printed in the order asked, whatever finished first; each says where it wrote.
    positions = [parallel_text.index(f"== {name}:") for name in names]
    assert positions == sorted(positions)
    assert f"wrote {parallel / 'fig9a.csv'}" in parallel_text
    assert "3 experiments," in serial_text and "3 experiments," in parallel_text


def test_results_are_printed_before_the_files_are_written(tmp_path, capsys, monkeypatch):
    """A failed write (disk full, ...) must not lose the results: they are on stdout first."""

    def failing_write(self, out_dir, *, plot=True, png=None):
        raise OSError("disk full")

    monkeypatch.setattr(reproduce_command.ExperimentResult, "write", failing_write)
    argv = ["reproduce", "fig9a", "--trials", "20", "--out", str(tmp_path), "--workers", "1"]
    assert main(argv) == 2
    captured = capsys.readouterr()
    assert "paper vs ours" in captured.out and "disk full" in captured.err


def test_unwritable_out_fails_before_any_work(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert main(["reproduce", "all", "--out", str(blocker)]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and "--out" in captured.err and "is a file" in captured.err


@pytest.mark.parametrize(
    "argv,words",
    [
        (["--trials", "1000000000"], "`--trials` 1000000000 is above 10000"),
        (["--missions", "100000"], "`--missions` 100000 is above 200"),
        (["survey-fig9", "--trials", "5"], "survey experiments take `--missions`"),
        (["fig7a", "--missions", "5"], "FWF experiments take `--trials`"),
        (["fig99"], "`NAME` must be one of all, fig7a"),
    ],
)
def test_refusals_are_clear_and_immediate(tmp_path, capsys, argv, words):
    assert main(["reproduce", *argv, "--out", str(tmp_path)]) == 2
    captured = capsys.readouterr()
    assert words in captured.err and captured.out == ""
    assert not any(tmp_path.iterdir())


def test_force_lifts_the_limit(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(reproduce_command, "MAX_TRIALS", 10)
    argv = ["reproduce", "fig9a", "--trials", "11", "--out", str(tmp_path), "--no-plot"]
    assert main(argv) == 2
    assert "add `--force`" in capsys.readouterr().err
    assert main([*argv, "--force", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["rows"][0]["n_trials"] == 11


def test_json_for_several_experiments_is_a_list_with_verdicts(tmp_path, capsys):
    argv = ["reproduce", "fig9a", "fig14", "--trials", "10", "--out", str(tmp_path), "--json"]
    assert main([*argv, "--no-plot"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert [e["experiment"] for e in out] == ["fig9a", "fig14"]
    for entry in out:
        assert entry["comparisons"] and "all_reproduced" in entry
        assert entry["files"] == [str(tmp_path / f"{entry['experiment']}.csv")]


def test_survey_missions_flag(tmp_path, capsys):
    argv = ["reproduce", "survey-fig9", "--missions", "2", "--out", str(tmp_path), "--json"]
    assert main([*argv, "--no-plot", "--workers", "1"]) == 0
    rows = json.loads(capsys.readouterr().out)["rows"]
    assert {r["planner"] for r in rows} == {"short", "dir", "omni"}


def test_text_table_shows_missing_values_as_a_dash_and_verdicts_with_their_tolerance(
    tmp_path, capsys
):
    """SHORT has no d_min or a-priori bound: the table printed Python's `None`; and
    'NOT reproduced (within 25%)' read as if ours were within 25 % of the paper."""
    argv = ["reproduce", "survey-fig9", "--missions", "1", "--no-plot", "--workers", "1"]
    assert main([*argv, "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "None" not in out
    short_row = next(line for line in out.splitlines() if line.split()[:1] == ["short"])
    assert short_row.split()[-2:] == ["-", "-"]
    verdicts = [line for line in out.splitlines() if "->" in line and "paper 2" in line]
    assert verdicts and all("(tolerance 25%)" in line for line in verdicts)
    assert "(within" not in out
