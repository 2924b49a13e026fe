"""Output files are written atomically, and bad folders fail before any work is done."""

import os

import pytest

from uwbloc.io.atomic import (
    OutputError,
    atomic_write_text,
    prepare_output_dir,
    rows_to_csv_text,
    write_csv_rows,
)


def test_prepare_output_dir_creates_nested_folders(tmp_path):
    folder = prepare_output_dir(tmp_path / "a" / "b")
    assert folder.is_dir()
    assert list(folder.iterdir()) == []  # the write probe leaves nothing behind


def test_prepare_output_dir_refuses_a_file(tmp_path):
    file = tmp_path / "f"
    file.write_text("x")
    with pytest.raises(OutputError, match=r"--out .* is a file"):
        prepare_output_dir(file)


def test_prepare_output_dir_names_the_argument_when_it_cannot_create(tmp_path):
    file = tmp_path / "f"
    file.write_text("x")
    with pytest.raises(OutputError, match=r"`out_dir` .* cannot be created"):
        prepare_output_dir(file / "sub", name="`out_dir`")


@pytest.mark.skipif(os.geteuid() == 0, reason="root can write into read-only folders")
def test_prepare_output_dir_refuses_a_read_only_folder(tmp_path):
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o500)
    try:
        with pytest.raises(OutputError, match="not writable"):
            prepare_output_dir(folder)
    finally:
        folder.chmod(0o700)


def test_atomic_write_replaces_and_leaves_no_temporary_file(tmp_path):
    target = tmp_path / "out.txt"
    atomic_write_text(target, "first")
    atomic_write_text(target, "second")
    assert target.read_text() == "second"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.txt"]


def test_failed_write_keeps_the_old_file(tmp_path):
    target = tmp_path / "out.txt"
    atomic_write_text(target, "kept")
    with pytest.raises(OutputError, match="cannot write"):
        atomic_write_text(tmp_path / "missing-folder" / "out.txt", "lost")
    assert target.read_text() == "kept"


def test_csv_rows_keep_column_order_and_leave_missing_cells_empty(tmp_path):
    text = rows_to_csv_text([{"b": 2, "a": 1}, {"a": 3}], ["a", "b"])
    assert text.splitlines() == ["a,b", "1,2", "3,"]
    path = write_csv_rows(tmp_path / "t.csv", [{"a": 1, "b": 2}], ["a", "b"])
    assert path.read_text().splitlines() == ["a,b", "1,2"]


def test_written_files_get_the_umask_mode_not_a_private_one(tmp_path):
    # tempfile.mkstemp creates 0600 files; a CSV or PNG a user asked for must be as readable as
    # any file the user writes (0666 less the umask), and a replaced file keeps its mode.
    umask = os.umask(0o022)
    try:
        fresh = atomic_write_text(tmp_path / "fresh.csv", "a\n")
        assert fresh.stat().st_mode & 0o777 == 0o644
        kept = tmp_path / "kept.csv"
        kept.write_text("old")
        kept.chmod(0o640)
        atomic_write_text(kept, "new")
        assert kept.stat().st_mode & 0o777 == 0o640
    finally:
        os.umask(umask)
