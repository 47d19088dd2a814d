"""Under GitHub Actions: an `::error` annotation on the YAML line of each failed check, a step summary."""

from __future__ import annotations

from flightsim.reports import github


def write_failing(folder):
    path = folder / "seed.yaml"
    path.write_text(
        "model: glider\n"
        "simulation: {output_step: 1.0}\n"
        "expect:\n"
        "  reaches_land: true\n"
        "  # the touchdown is at 514.4 s\n"
        "  t_touchdown_s: {value: 515.549, tol: 0.1}\n"
    )
    return path


def test_a_failed_check_is_annotated_on_its_line(cli, tmp_path, monkeypatch):
    write_failing(tmp_path)
    summary = tmp_path / "summary.md"
    summary.write_text("earlier step\n")
    monkeypatch.setenv("GITHUB_ACTIONS", "true")
    monkeypatch.setenv("GITHUB_STEP_SUMMARY", str(summary))
    result = cli("run", "seed.yaml", "--no-plots")
    assert result.exit_code == 1
    annotations = [line for line in result.stdout.splitlines() if line.startswith("::")]
    assert annotations == [
        "::error file=seed.yaml,line=6,title=FAIL seed%3A t_touchdown_s::"
        "t_touchdown_s: got 514.4446394, expected 515.549 ± 0.1 (missed by 1.004)"
    ]
    text = summary.read_text()
    assert text.startswith("earlier step\n## flightsim run\n")  # appended, not overwritten
    assert "| seed | glider | FAIL | 1/2 |" in text
    assert "| seed | `seed.yaml:6` | t_touchdown_s: got 514.4446394, expected 515.549 ± 0.1" in text


def test_nothing_of_it_outside_github_actions(cli, tmp_path, monkeypatch):
    write_failing(tmp_path)
    monkeypatch.delenv("GITHUB_ACTIONS", raising=False)
    monkeypatch.setenv("GITHUB_STEP_SUMMARY", str(tmp_path / "summary.md"))
    result = cli("run", "seed.yaml", "--no-plots")
    assert result.exit_code == 1
    assert "::" not in result.output and not (tmp_path / "summary.md").exists()


def test_an_invalid_file_is_annotated_too(cli, tmp_path, monkeypatch):
    (tmp_path / "bad.yaml").write_text("model: glider\nsimulation: {t_final: -1}\n")
    monkeypatch.setenv("GITHUB_ACTIONS", "true")
    monkeypatch.delenv("GITHUB_STEP_SUMMARY", raising=False)
    result = cli("run", "bad.yaml", "--no-plots")
    assert result.exit_code == 2
    (line,) = [x for x in result.stdout.splitlines() if x.startswith("::")]
    assert line.startswith("::error file=bad.yaml,line=1,title=INVALID bad::") and "t_final" in line


def test_workflow_command_escaping():
    """GitHub's rules: %, CR and LF in the message; also : and , in properties."""
    line = github.annotation("a,b:c.yaml", 3, "T: x, y", "50% off\nnext")
    assert line == "::error file=a%2Cb%3Ac.yaml,line=3,title=T%3A x%2C y::50%25 off%0Anext"
