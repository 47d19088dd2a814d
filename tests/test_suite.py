"""The batch of `flightsim run` as a library: progress over the whole batch, case selection, and
what a stopped run puts back."""

from __future__ import annotations

from pathlib import Path

import pytest

from flightsim import suite
from tests.conftest import files_under


def write(folder, name, body):
    path = folder / f"{name}.yaml"
    path.write_text(f"model: glider\nname: {name}\nsimulation: {{output_step: 1.0}}\n{body}")
    return path


def test_progress_names_the_running_case_and_never_goes_back(tmp_path):
    files = [
        write(tmp_path, "first", "sweep: {h_ft: {start: 1000, stop: 2000, step: 100}}\n"),
        write(tmp_path, "second", "sweep: {h_ft: {start: 1000, stop: 3000, step: 100}}\n"),
    ]
    heard = []
    loaded = suite.load_all(files)
    results = list(suite.run_all(loaded, tmp_path / "out", plots=False, progress=lambda *a: heard.append(a)))
    assert [r.status for r in results] == ["passed", "passed"]
    assert heard, "the batch runs reported no progress"
    labels = [label for label, _ in heard]
    assert set(labels) <= {"first (case 1 of 2)", "second (case 2 of 2)"}
    assert "second (case 2 of 2)" in labels
    fractions = [f for _, f in heard]
    assert all(0 <= f <= 1 for f in fractions) and fractions == sorted(fractions)
    assert all(f >= 0.5 for label, f in heard if label.startswith("second"))


def test_select_by_substring_or_glob_ignoring_case(tmp_path):
    loaded = suite.load_all([write(tmp_path, n, "") for n in ("Glide_A", "glide_b", "other")])
    assert [i.name for i in suite.select(loaded, "glide")] == ["Glide_A", "glide_b"]
    assert [i.name for i in suite.select(loaded, "*_b")] == ["glide_b"]
    assert [i.name for i in suite.select(loaded, None)] == ["Glide_A", "glide_b", "other"]


def _fill(root: Path) -> None:
    (root / "case").mkdir(parents=True)
    (root / "case" / "summary.json").write_text("old")
    (root / "case" / "mine.txt").write_text("mine")
    (root / "index.json").write_text("old index")


def test_restoring_puts_back_what_a_stopped_run_replaced(tmp_path):
    from flightsim.output import atomic_write

    root = tmp_path / "out"
    _fill(root)
    paths = [root / "case", root / "new", root / "index.json", tmp_path / "deep" / "junit.xml"]
    with pytest.raises(KeyboardInterrupt), suite.restoring(paths):
        atomic_write(root / "case" / "summary.json", b"new")  # as the writer replaces a file
        (root / "case" / "plot.png").write_bytes(b"png")
        (root / "new").mkdir()
        (root / "new" / "summary.json").write_text("new")
        atomic_write(root / "index.json", b"new index")
        (tmp_path / "deep").mkdir()
        (tmp_path / "deep" / "junit.xml").write_text("xml")
        raise KeyboardInterrupt
    assert files_under(tmp_path) == ["out/case/mine.txt", "out/case/summary.json", "out/index.json"]
    assert (root / "case" / "summary.json").read_text() == "old"
    assert (root / "index.json").read_text() == "old index"
    assert not (tmp_path / "deep").exists()


def test_restoring_keeps_a_finished_run_and_drops_its_backups(tmp_path):
    from flightsim.output import atomic_write

    root = tmp_path / "out"
    _fill(root)
    with suite.restoring([root / "case", root / "index.json"]):
        backups = sorted(p.name for p in root.iterdir() if p.name.endswith(".flightsim-backup"))
        assert len(backups) == 2
        # Hard links, not copies: a backup of a large folder costs no disk space.
        backup = next(p for p in root.iterdir() if p.name.startswith(".case."))
        assert (backup / "summary.json").stat().st_ino == (root / "case" / "summary.json").stat().st_ino
        atomic_write(root / "case" / "summary.json", b"new")
    assert files_under(tmp_path) == ["out/case/mine.txt", "out/case/summary.json", "out/index.json"]
    assert (root / "case" / "summary.json").read_text() == "new"
