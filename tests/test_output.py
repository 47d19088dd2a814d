"""The one writer: atomic files, all-or-nothing runs, CSV and JSON formatting."""

from __future__ import annotations

import io
import json
import math

import numpy as np
import pytest

from flightsim.output import Outputs, atomic_write, check_writable, csv_text, json_text
from tests.conftest import files_under


def test_csv_cells():
    text = csv_text({"t_s": [0.0, 0.1], "ok": [True, False], "x": [None, math.nan], "n": [np.int64(3), 4]})
    assert text == "t_s,ok,x,n\n0,true,,3\n0.1,false,,4\n"


def test_csv_streams_numpy_columns_in_chunks_cell_for_cell(monkeypatch, tmp_path):
    from flightsim import output

    rng = np.random.default_rng(1)
    floats = rng.normal(size=11) * 10.0 ** rng.integers(-300, 300, size=11)
    floats[[2, 7]] = np.nan
    columns = {
        "f": floats,
        "b": np.arange(11) % 3 == 0,
        "i": np.arange(11, dtype=np.int32) - 5,
        "o": [None if k % 4 == 0 else k / 3 for k in range(11)],
    }
    by_cell = "f,b,i,o\n" + "".join(
        ",".join(output._cell(columns[name][k]) for name in columns) + "\n" for k in range(11)
    )
    monkeypatch.setattr(output, "CSV_CHUNK_ROWS", 4)  # 11 rows: chunks of 4, 4 and 3
    assert csv_text(columns) == by_cell
    with Outputs(tmp_path) as out:
        out.write_csv("t.csv", columns)
    assert (tmp_path / "t.csv").read_text() == by_cell


def test_csv_keeps_full_precision():
    value = 514.4446394137712
    assert float(csv_text({"a": [value]}).splitlines()[1]) == pytest.approx(value, rel=1e-14)


def test_csv_refuses_ragged_columns():
    with pytest.raises(ValueError, match="differ in length"):
        csv_text({"a": [1, 2], "b": [1]})


def test_json_numpy_and_non_finite():
    data = json.loads(json_text({"a": np.float64(1.5), "b": np.bool_(True), "c": math.inf, "d": (1, 2)}))
    assert data == {"a": 1.5, "b": True, "c": None, "d": [1, 2]}


def test_atomic_write_replaces_and_leaves_no_temporary(tmp_path):
    target = tmp_path / "f.txt"
    atomic_write(target, b"one")
    atomic_write(target, b"two")
    assert target.read_bytes() == b"two"
    assert files_under(tmp_path) == ["f.txt"]


def test_a_file_that_cannot_be_made_is_named_as_asked_not_by_its_temporary(tmp_path, monkeypatch):
    import tempfile

    def refuse(dir, prefix, suffix):
        raise PermissionError(13, "Permission denied", f"{dir}/{prefix}x1y2z3{suffix}")

    monkeypatch.setattr(tempfile, "mkstemp", refuse)
    with pytest.raises(PermissionError) as caught:
        atomic_write(tmp_path / "index.json", b"{}")
    assert caught.value.filename == str(tmp_path / "index.json")
    with pytest.raises(PermissionError) as caught, Outputs(tmp_path / "run") as out:
        out.write_text("summary.json", "{}")
    assert caught.value.filename == str(tmp_path / "run" / "summary.json")
    assert caught.value.strerror == "Permission denied"


def test_a_file_that_cannot_be_written_or_renamed_is_named_as_asked(tmp_path, monkeypatch):
    import os

    real_fdopen = os.fdopen

    class Full(io.RawIOBase):  # a disk that is full: the write's error has no file name
        def __init__(self, fd, mode):
            self.fd = fd

        def write(self, data):
            raise OSError(28, "No space left on device")

        def close(self):
            os.close(self.fd)

    monkeypatch.setattr(os, "fdopen", Full)
    with pytest.raises(OSError) as caught:
        atomic_write(tmp_path / "index.json", b"{}")
    monkeypatch.setattr(os, "fdopen", real_fdopen)
    assert caught.value.filename == str(tmp_path / "index.json") and files_under(tmp_path) == []

    def refuse(source, target):
        raise IsADirectoryError(21, "Is a directory", source, None, target)

    monkeypatch.setattr(os, "replace", refuse)
    with pytest.raises(IsADirectoryError) as caught, Outputs(tmp_path / "run") as out:
        out.write_text("summary.json", "{}")
    assert caught.value.filename == str(tmp_path / "run" / "summary.json")
    assert not (tmp_path / "run").exists()  # no temporary left, the folder it made removed


def test_outputs_commit_all_files_together(tmp_path):
    folder = tmp_path / "a" / "b"
    with Outputs(folder) as out:
        out.write_csv("x.csv", {"t_s": [0, 1]})
        out.write_json("summary.json", {"k": 1})
        assert not (folder / "x.csv").exists()  # staged, not yet visible
    assert files_under(folder) == ["summary.json", "x.csv"]
    assert [p.name for p in out.written] == ["x.csv", "summary.json"]


def test_outputs_failure_leaves_nothing_and_removes_created_folders(tmp_path):
    folder = tmp_path / "new" / "case"
    with pytest.raises(RuntimeError), Outputs(folder) as out:
        out.write_csv("x.csv", {"t_s": [0]})
        raise RuntimeError("the figure failed")
    assert files_under(tmp_path) == []
    assert not (tmp_path / "new").exists()


def test_outputs_failure_keeps_an_existing_folder_and_its_files(tmp_path):
    (tmp_path / "old.csv").write_text("keep")
    with pytest.raises(RuntimeError), Outputs(tmp_path) as out:
        out.write_text("old.csv", "new")
        raise RuntimeError
    assert (tmp_path / "old.csv").read_text() == "keep"
    assert files_under(tmp_path) == ["old.csv"]


def test_result_files_get_the_permissions_of_a_plain_open(tmp_path):
    (tmp_path / "plain.txt").write_text("x")
    with Outputs(tmp_path) as out:
        out.write_text("a.txt", "x")
    mode = (tmp_path / "a.txt").stat().st_mode & 0o777
    assert mode == (tmp_path / "plain.txt").stat().st_mode & 0o777  # not mkstemp's 0600


def test_a_long_table_is_written_block_by_block_as_the_same_text(tmp_path, monkeypatch):
    from flightsim import output

    columns = {"i": np.arange(1000), "x": np.linspace(0, 1, 1000), "ok": np.arange(1000) % 3 == 0}
    whole = csv_text(columns)
    monkeypatch.setattr(output, "CSV_CHUNK_ROWS", 64)
    handle = io.StringIO()
    output.write_csv_to(handle, columns)
    assert handle.getvalue() == whole
    monkeypatch.setattr(output, "CSV_CHUNK_ROWS", 7)
    with Outputs(tmp_path / "o") as out:
        out.write_csv("t.csv", columns)
    assert (tmp_path / "o" / "t.csv").read_text() == whole
    assert whole.splitlines()[1] == "0,0,true" and len(whole.splitlines()) == 1001


def test_a_long_per_case_table_is_parquet_when_pyarrow_is_installed(tmp_path, monkeypatch):
    pq = pytest.importorskip("pyarrow.parquet")
    import flightsim
    from flightsim import output

    monkeypatch.setattr(output, "PARQUET_MIN_ROWS", 300)
    monkeypatch.setattr(output, "PARQUET_GROUP_ROWS", 128)  # several row groups
    case = {
        "model": "glider",
        "initial": {"h_ft": 40.0},
        "dispersion": {"n": 300, "seed": 3, "cl": {"dist": "normal", "mean": 0.9, "std": 0.05}},
    }
    result = flightsim.run(case)
    written = {p.name for p in result.save(tmp_path / "long", plots=False)}
    assert {
        "dispersion.parquet",
        "timeseries.csv",
        "summary.json",
    } <= written and "dispersion.csv" not in written
    table = pq.read_table(tmp_path / "long" / "dispersion.parquet")
    assert pq.ParquetFile(tmp_path / "long" / "dispersion.parquet").num_row_groups == 3
    columns = result.tables["dispersion.csv"]
    assert table.column_names == list(columns)
    for name, values in columns.items():
        np.testing.assert_array_equal(table.column(name).to_numpy(), np.asarray(values))
    summary = json.loads((tmp_path / "long" / "summary.json").read_text())
    assert "dispersion.parquet" in summary["files"]
    monkeypatch.setattr(output, "_pyarrow", lambda: None)  # without pyarrow: CSV, whatever the size
    assert {p.name for p in result.save(tmp_path / "csv", plots=False)} >= {"dispersion.csv"}


def test_a_signal_waits_while_a_run_is_committed():
    import os
    import signal

    from flightsim.output import signals_held

    done = []
    with pytest.raises(KeyboardInterrupt), signals_held():
        os.kill(os.getpid(), signal.SIGINT)
        done.append("the renames")  # not cut short: the signal arrives when the block ends
    assert done == ["the renames"]


def test_a_rerun_stopped_while_committing_leaves_one_run_or_the_other(tmp_path, monkeypatch):
    import os
    import signal

    from flightsim import output

    out = tmp_path / "out"
    with output.Outputs(out) as first:
        first.write_text("a.txt", "first")
        first.write_text("b.txt", "first")
    renamed = []

    def replace_then_interrupt(source, target):
        renamed.append(target)
        os.kill(os.getpid(), signal.SIGINT)  # Ctrl-C after the first rename
        real_replace(source, target)

    real_replace = os.replace
    monkeypatch.setattr(output.os, "replace", replace_then_interrupt)
    with pytest.raises(KeyboardInterrupt), output.Outputs(out) as second:
        second.write_text("a.txt", "second")
        second.write_text("b.txt", "second")
        with output.signals_held():
            second.commit()
    assert len(renamed) == 2
    assert {p.name: p.read_text() for p in out.iterdir()} == {"a.txt": "second", "b.txt": "second"}


def test_a_spooled_table_gives_back_every_value_and_dtype_it_was_given_in_any_block_size():
    from flightsim.output import SpooledTable, TableRows

    rng = np.random.default_rng(1)
    blocks = [
        {"draw": np.arange(a, b), "x": rng.normal(size=b - a), "ok": rng.random(b - a) > 0.5}
        for a, b in ((0, 7), (7, 8), (8, 30))
    ]
    whole = {key: np.concatenate([b[key] for b in blocks]) for key in blocks[0]}
    table = SpooledTable()
    for block in blocks:
        table.append(block)
    assert table.rows == 30 and list(table) == ["draw", "x", "ok"]
    for key, values in whole.items():
        np.testing.assert_array_equal(table[key], values)
        assert table[key].dtype == values.dtype
    again = list(table.blocks(rows=4))
    assert [len(b["x"]) for b in again] == [4] * 7 + [2]
    for key, values in whole.items():
        np.testing.assert_array_equal(np.concatenate([b[key] for b in again]), values)
    with pytest.raises(ValueError, match="columns"):
        table.append({"x": np.zeros(1)})
    folder = table.folder
    assert folder.is_dir()
    del table
    assert not folder.exists()  # the temporary files go with the table
    short = TableRows(rows=30)  # below PARQUET_MIN_ROWS: held
    for block in blocks:
        short.append(block)
    held = short.done()
    assert isinstance(held, dict) and all(np.array_equal(held[k], v) for k, v in whole.items())


def test_a_spooled_table_is_written_as_the_table_it_holds(tmp_path, monkeypatch):
    from flightsim import output

    table = output.SpooledTable()
    columns = {"a": np.linspace(0, 1, 45), "b": np.arange(45) % 3 == 0}
    for start in range(0, 45, 10):
        table.append({k: v[start : start + 10] for k, v in columns.items()})
    monkeypatch.setattr(output, "PARQUET_GROUP_ROWS", 16)  # blocks of 16 rows
    with Outputs(tmp_path / "spooled") as out:
        assert out.write_table("t.csv", table) == "t.csv"  # 45 rows: CSV
    with Outputs(tmp_path / "held") as out:
        out.write_table("t.csv", columns)
    assert (tmp_path / "spooled" / "t.csv").read_bytes() == (tmp_path / "held" / "t.csv").read_bytes()


def test_a_long_timeseries_stays_csv_with_pyarrow_installed(tmp_path, monkeypatch):
    # Only the per-case tables (sweep.csv, dispersion.csv) may become Parquet; a long
    # timeseries.csv keeps the SPEC's format (it became timeseries.parquet before).
    pytest.importorskip("pyarrow.parquet")
    import flightsim
    from flightsim import output

    monkeypatch.setattr(output, "PARQUET_MIN_ROWS", 100)
    result = flightsim.glider(cl=0.9)
    assert len(result.timeseries["t_s"]) > 100
    written = {p.name for p in result.save(tmp_path / "flight", plots=False)}
    assert "timeseries.csv" in written and "timeseries.parquet" not in written


def test_a_new_spool_removes_the_old_ones_of_processes_that_are_gone(tmp_path, monkeypatch):
    # SIGKILL gives a run no chance to delete its spool: the next run does, once it is an hour
    # old, and only for this machine's processes that are gone.
    import os
    import subprocess
    import sys
    import time

    from flightsim import output

    monkeypatch.setenv("TMPDIR", str(tmp_path))
    monkeypatch.setattr(output.tempfile, "tempdir", None)  # read TMPDIR again
    gone = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True)
    dead_pid = int(gone.stdout)
    mine = output.spool_folder()  # this process's: the name's pattern
    host = mine.name[len(output.SPOOL_PREFIX) :].rsplit("-", 2)[0]
    assert mine.name.startswith(f"{output.SPOOL_PREFIX}{host}-{os.getpid()}-")
    hour_ago = time.time() - output.STALE_SPOOL_S - 60

    def spool(name: str, old: bool = True):
        folder = tmp_path / name
        folder.mkdir()
        (folder / "0").write_bytes(b"\0" * 8)
        if old:
            for path in (folder / "0", folder):
                os.utime(path, (hour_ago, hour_ago))
        return folder

    stale = spool(f"{output.SPOOL_PREFIX}{host}-{dead_pid}-abc")
    recent = spool(f"{output.SPOOL_PREFIX}{host}-{dead_pid}-def", old=False)  # maybe a run elsewhere
    live = spool(f"{output.SPOOL_PREFIX}{host}-{os.getpid()}-ghi")
    other_host = spool(f"{output.SPOOL_PREFIX}{host}_2-{dead_pid}-jkl")  # a host named like this one
    table = output.SpooledTable()
    assert table.folder.parent == tmp_path
    assert not stale.exists()
    assert recent.exists() and live.exists() and other_host.exists() and mine.exists()


@pytest.mark.parametrize(
    ("path", "folder", "why"),
    [
        ("new/deeper", True, None),  # made by the writer
        ("new/file.xml", False, None),
        ("", True, None),  # the current folder
        ("afile", False, None),  # replaced
        ("afile", True, "Not a directory"),
        ("afile/below", True, "Not a directory"),
        ("afile/below.xml", False, "Not a directory"),
        ("folder", False, "Is a directory"),
        ("folder", True, None),
        ("dangling", False, None),  # a link to nothing, replaced by the file
        ("dangling", True, "dangling is a symbolic link to nothing"),
        ("dangling/below.xml", False, "dangling is a symbolic link to nothing"),
        ("loop/below", True, "loop is a symbolic link to nothing"),
        ("fifo", False, "not a regular file"),
        ("/dev/null", False, "not a regular file"),
    ],
)
def test_a_destination_is_judged_as_the_writer_would_find_it(tmp_path, monkeypatch, path, folder, why):
    import os

    monkeypatch.chdir(tmp_path)
    (tmp_path / "afile").write_text("")
    (tmp_path / "folder").mkdir()
    (tmp_path / "dangling").symlink_to("nowhere")
    (tmp_path / "loop").symlink_to("loop")
    os.mkfifo(tmp_path / "fifo")
    made = sorted(p.name for p in tmp_path.iterdir())
    if why is None:
        check_writable(path, folder=folder)
        assert sorted(p.name for p in tmp_path.iterdir()) == made  # made nothing
    else:
        with pytest.raises(OSError, match=why) as raised:
            check_writable(path, folder=folder)
        assert raised.value.filename == path


def test_a_destination_in_a_folder_without_write_permission_is_refused(tmp_path, monkeypatch):
    import os

    monkeypatch.setattr(os, "access", lambda path, mode: False)  # the suite may run as root
    with pytest.raises(PermissionError) as raised:
        check_writable(tmp_path / "out", folder=True)
    assert raised.value.filename == str(tmp_path / "out")
    assert raised.value.strerror == "Permission denied"
    read_only = os.statvfs_result((0,) * 8 + (os.ST_RDONLY, 255))  # f_flag, f_namemax
    monkeypatch.setattr(os, "statvfs", lambda path: read_only)
    with pytest.raises(OSError) as raised:
        check_writable(tmp_path / "out", folder=True)
    assert raised.value.strerror == "Read-only file system"


def test_a_file_that_is_a_link_is_replaced_not_written_through(tmp_path):
    (tmp_path / "real").mkdir()
    (tmp_path / "real" / "junit.xml").write_text("old")
    (tmp_path / "junit.xml").symlink_to(tmp_path / "real" / "junit.xml")
    check_writable(tmp_path / "junit.xml", folder=False)
    atomic_write(tmp_path / "junit.xml", b"new")
    assert not (tmp_path / "junit.xml").is_symlink() and (tmp_path / "junit.xml").read_text() == "new"
    assert (tmp_path / "real" / "junit.xml").read_text() == "old"  # what suite.restoring can put back


@pytest.mark.parametrize("target", ["/proc/self/fd/1", "/proc/self/fd"])
def test_a_link_to_a_process_file_is_refused_as_dev_stdout_would_be(tmp_path, target):
    (tmp_path / "link").symlink_to(target)
    path = tmp_path / "link" if target.endswith("1") else tmp_path / "link" / "1"
    with pytest.raises(OSError, match="a link to a process's file"):
        check_writable(path, folder=False)
