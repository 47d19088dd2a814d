"""The batch of `flightsim run` as a library: progress over the whole batch, case selection."""

from __future__ import annotations

from flightsim import suite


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
