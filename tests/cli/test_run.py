"""`flightsim run` over case files and folders: exit codes, the index, `--jobs`, the shipped configs."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import CONFIGS, files_under
from tests.references import ref


def write_case(folder, name, expect):
    (folder / f"{name}.yaml").write_text(
        f"model: glider\nname: {name}\nsimulation: {{output_step: 1.0}}\nexpect:\n{expect}"
    )


def _out(name):
    return str(Path("out") / name)


def test_run_exit_0_when_every_check_passes(cli, tmp_path):
    cases = tmp_path / "cases"
    cases.mkdir()
    write_case(cases, "a", "  reaches_land: true\n")
    write_case(cases, "b", "  t_touchdown_s: {min: 500, max: 520}\n")
    result = cli("run", cases, "--no-plots")
    assert result.exit_code == 0, result.output
    *lines, tally = result.stdout.strip().splitlines()
    assert len(lines) == 2 and lines[0].startswith("PASS a:") and lines[1].startswith("PASS b:")
    assert tally == f"2/2 cases passed; index in {_out('index.json')}, report in {_out('report.html')}"
    index = json.loads((tmp_path / "out" / "index.json").read_text())
    assert [c["name"] for c in index["cases"]] == ["a", "b"]
    assert all(c["status"] == "passed" and c["exit_code"] == 0 for c in index["cases"])
    assert files_under(tmp_path / "out" / "a") == ["summary.json", "timeseries.csv"]
    summary = json.loads((tmp_path / "out" / "a" / "summary.json").read_text())
    assert summary["expect"] == [
        {"path": "reaches_land", "passed": True, "detail": "expected true, got true"}
    ]


def test_run_exit_1_says_which_check_failed_and_by_how_much(cli, tmp_path):
    write_case(tmp_path, "seed", "  t_touchdown_s: {value: 515.549, tol: 0.1}\n")
    write_case(tmp_path, "fine", "  reaches_land: true\n")
    result = cli("run", tmp_path / "seed.yaml", tmp_path / "fine.yaml", "--no-plots")
    assert result.exit_code == 1
    first, second, tally = result.stdout.strip().splitlines()
    assert tally.startswith("1/2 cases passed, 1 failed; index in")
    assert first.startswith("FAIL seed:") and "`t_touchdown_s`" in first and "1.1 from 515.549" in first
    assert second.startswith("PASS fine:")
    index = json.loads((tmp_path / "out" / "index.json").read_text())
    assert [c["status"] for c in index["cases"]] == ["failed", "passed"]


def test_run_exit_2_runs_nothing_when_one_file_is_bad(cli, tmp_path):
    write_case(tmp_path, "good", "  reaches_land: true\n")
    (tmp_path / "zbad.yaml").write_text("model: glider\nsimulation: {t_final: -1}\n")
    result = cli("run", tmp_path, "--no-plots")
    assert result.exit_code == 2
    assert "zbad.yaml" in result.stderr and "`simulation.t_final`" in result.stderr
    # nothing ran: no case folder; the index (for CI) lists the bad file and the case not run
    assert files_under(tmp_path / "out") == ["index.json", "report.html"]
    index = json.loads((tmp_path / "out" / "index.json").read_text())
    assert [(c["name"], c["status"]) for c in index["cases"]] == [("good", "skipped"), ("zbad", "invalid")]
    assert "`simulation.t_final`" in index["cases"][1]["error"] and index["exit_code"] == 2


def test_run_refuses_two_cases_with_one_name(cli, tmp_path):
    write_case(tmp_path, "same", "  reaches_land: true\n")
    (tmp_path / "other.yaml").write_text("model: glider\nname: same\n")
    result = cli("run", tmp_path, "--no-plots")
    assert result.exit_code == 2 and "'same' is also the name of" in result.stderr


@pytest.mark.parametrize("name", ["index.json", "report.html"])
def test_run_refuses_a_case_named_as_a_file_the_batch_writes(cli, tmp_path, name):
    (tmp_path / "case.yaml").write_text(f"model: glider\nname: {name}\n")
    result = cli("run", tmp_path / "case.yaml", "--no-plots")
    assert result.exit_code == 2
    assert f"case.yaml: `name` {name!r} is the file a batch writes beside its cases' folders" in result.stderr
    assert files_under(tmp_path / "out") == ["index.json", "report.html"]  # nothing ran


@pytest.mark.parametrize(
    ("junit", "out", "words"),
    [
        ("out/index.json", "out", "is among what the batch writes in out (index.json, report.html"),
        ("out/report.html", "out", "is among what the batch writes in out"),
        ("out/glider/summary.json", "out", "is among what the batch writes in out"),
        ("out/glider", "out", "is among what the batch writes in out"),
        ("{tmp}/out/index.json", "out", "is among what the batch writes in out"),  # absolute, relative
        ("out", "out", "is the batch's folder out, or above it; give a file"),  # not made yet
        ("out", "out/sub", "is the batch's folder out/sub, or above it"),
    ],
)
def test_run_refuses_a_junit_file_among_what_the_batch_writes(cli, tmp_path, junit, out, words):
    junit = junit.format(tmp=tmp_path)
    result = cli("run", CONFIGS / "glider.yaml", "--no-plots", "--out", out, "--junit", junit)
    assert result.exit_code == 2
    assert f"Invalid value for '--junit': {junit} {words}" in result.stderr
    assert not (tmp_path / "out").exists()


def test_a_junit_path_that_is_a_symlink_loop_is_replaced_by_the_file(cli, tmp_path):
    (tmp_path / "loop").symlink_to("loop")  # Path.resolve() raises on it; the check must not
    result = cli("run", CONFIGS / "glider.yaml", "--no-plots", "--junit", "loop")
    assert result.exit_code == 0, result.output
    assert not (tmp_path / "loop").is_symlink() and "<testsuites" in (tmp_path / "loop").read_text()


def test_set_model_gives_a_case_file_without_one_its_model(cli, tmp_path):
    (tmp_path / "bare.yaml").write_text("parameters: {cl: 0.8}\n")
    assert cli("run", tmp_path / "bare.yaml", "--no-plots").exit_code == 2  # `model` is missing
    result = cli("run", tmp_path / "bare.yaml", "--no-plots", "--set", "model=glider")
    assert result.exit_code == 0, result.output
    assert cli("glider", "--config", tmp_path / "bare.yaml", "--set", "model=glider").exit_code == 0


@pytest.mark.parametrize("command", [("glider",), ("b727",), ("tune-pid", "--no-tune")])
def test_a_model_command_refuses_set_model_of_another_naming_the_option(cli, tmp_path, command):
    result = cli(*command, "--set", "model=banana")
    assert result.exit_code == 2
    assert result.stderr.startswith("Error: option --set model: `model` is this command's own (")
    assert not (tmp_path / "out").exists()


def test_run_exit_3_on_numerical_failure(cli, tmp_path, broken_rhs):

    write_case(tmp_path, "nan", "  reaches_land: true\n")
    broken_rhs("glider", lambda t, y, p: np.full(4, np.nan))
    result = cli("run", tmp_path / "nan.yaml", "--no-plots")
    assert result.exit_code == 3
    assert result.stdout.startswith("ERROR nan:") and "non-finite" in result.stdout
    assert files_under(tmp_path / "out") == ["index.json", "report.html"]


def test_run_jobs_gives_the_same_lines_in_the_same_order(cli, tmp_path):
    for name in ("c1", "c2", "c3"):
        write_case(tmp_path, name, "  reaches_land: true\n")
    serial = cli("run", tmp_path, "--no-plots", "--out", "serial")
    parallel = cli("run", tmp_path, "--no-plots", "--out", "parallel", "--jobs", "2")
    assert parallel.exit_code == serial.exit_code == 0

    def strip(text):
        return [line.split(";")[0] for line in text.splitlines()]

    assert strip(parallel.stdout) == strip(serial.stdout.replace("serial/", "parallel/"))


@pytest.mark.parametrize(
    "config",
    [*sorted(CONFIGS.glob("glider*.yaml")), CONFIGS / "b727_beta_dispersion.yaml"],
    ids=lambda p: p.name,
)
def test_shipped_glider_configs_pass_their_checks(cli, config):
    result = cli("run", config, "--no-plots")
    assert result.exit_code == 0, result.output


@pytest.mark.parametrize("config", sorted(CONFIGS.glob("b727*.yaml")), ids=lambda p: p.name)
def test_shipped_b727_configs_pass_their_checks(cli, config):
    result = cli("run", config, "--no-plots")
    assert result.exit_code == 0, result.output


def test_shipped_autopilot_case_passes_its_checks(cli, tmp_path, reuse_default_tune):
    result = cli("run", CONFIGS / "autopilot.yaml", "--no-plots")
    assert result.exit_code == 0, result.output
    assert reuse_default_tune == [True]  # the file's case is the default case: tuned once a session
    kp, ki, kd = (ref(f"autopilot.tuned.gains.{k}").value for k in ("kp", "ki", "kd"))
    assert result.stdout.startswith(f"PASS autopilot: tuned Kp {kp:.6g}, Ki {ki:.6g}, Kd {kd:.6g}")


def test_index_gives_each_check_as_numbers_and_the_real_failures(cli, tmp_path):
    write_case(tmp_path, "seed", "  reaches_land: true\n  t_touchdown_s: {value: 515.549, tol: 0.1}\n")
    assert cli("run", tmp_path, "--no-plots").exit_code == 1
    index = json.loads((tmp_path / "out" / "index.json").read_text())
    assert (index["n_cases"], index["n_passed"], index["n_failed"], index["exit_code"]) == (1, 0, 1, 1)
    (case,) = index["cases"]
    ok, near = case["checks"]
    assert ok == {
        "key": "reaches_land",
        "got": True,
        "expected": True,
        "passed": True,
        "excess": 0.0,
        "detail": "expected true, got true",
        "line": 5,
    }
    t = ref("glider.flight.t_touchdown_s").value
    assert near["got"] == pytest.approx(t, abs=1e-3) and (near["expected"], near["tol"]) == (515.549, 0.1)
    assert near["excess"] == pytest.approx(515.549 - near["got"] - 0.1) and near["line"] == 6
    assert case["failures"] == [f"`t_touchdown_s` {near['detail']}"] and case["study_failures"] == []


def test_every_file_is_validated_and_each_bad_one_reported(cli, tmp_path):
    (tmp_path / "a.yaml").write_text("model: glider\nsimulation: {t_final: -1}\n")
    (tmp_path / "b.yml").write_text("model: glidr\n")
    result = cli("run", tmp_path, "--no-plots")
    assert result.exit_code == 2
    assert "a.yaml" in result.stderr and "b.yml" in result.stderr and "did you mean `glider`" in result.stderr
    assert [line.split(":")[0] for line in result.stdout.splitlines()[:2]] == ["INVALID a", "INVALID b"]


def test_yml_files_are_read_and_other_files_named_as_skipped(cli, tmp_path):
    write_case(tmp_path, "a", "  reaches_land: true\n")
    (tmp_path / "b.yml").write_text("model: glider\nsimulation: {output_step: 1.0}\n")
    (tmp_path / "notes.txt").write_text("not a case\n")
    (tmp_path / ".hidden.swp").write_text("")
    (tmp_path / ".pre-commit-config.yaml").write_text("repos: []\n")  # hidden: not a case, not named
    result = cli("run", tmp_path, "--no-plots")
    assert result.exit_code == 0
    assert [line[:6] for line in result.stdout.splitlines()[:2]] == ["PASS a", "PASS b"]
    assert result.stderr == f"skipped {tmp_path / 'notes.txt'}: not a *.yaml or *.yml file\n"


def test_a_case_file_that_is_a_link_to_nothing_or_a_pipe_is_named_as_such(cli, tmp_path):
    import os

    write_case(tmp_path, "a", "  reaches_land: true\n")
    (tmp_path / "gone.yaml").symlink_to(tmp_path / "nowhere.yaml")
    os.mkfifo(tmp_path / "pipe.yaml")  # never opened: it would wait for a writer
    result = cli("run", tmp_path, "--no-plots")
    assert result.exit_code == 0, result.output
    assert result.stderr == (
        f"skipped {tmp_path / 'gone.yaml'}: a link to nothing\n"
        f"skipped {tmp_path / 'pipe.yaml'}: not a regular file\n"
    )


def test_k_runs_the_cases_whose_name_matches(cli, tmp_path):
    for name in ("glide_a", "glide_b", "other"):
        write_case(tmp_path, name, "  reaches_land: true\n")
    result = cli("run", tmp_path, "--no-plots", "-k", "GLIDE")
    assert [line.split(":")[0] for line in result.stdout.splitlines()] == [
        "PASS glide_a",
        "PASS glide_b",
        f"2/2 cases passed; index in {_out('index.json')}, report in {_out('report.html')}",
    ]
    assert cli("run", tmp_path, "--no-plots", "-k", "*_b").stdout.startswith("PASS glide_b:")
    result = cli("run", tmp_path, "--no-plots", "-k", "nothing")
    assert result.exit_code == 2 and "no case name matches -k 'nothing'" in result.stderr


@pytest.mark.parametrize("jobs", ["1", "2"])
def test_fail_fast_stops_at_the_first_case_that_does_not_pass(cli, tmp_path, jobs):
    write_case(tmp_path, "a_fails", "  reaches_land: false\n")
    write_case(tmp_path, "b_fine", "  reaches_land: true\n")
    result = cli("run", tmp_path, "--no-plots", "--fail-fast", "--jobs", jobs)
    assert result.exit_code == 1
    lines = result.stdout.splitlines()
    assert lines[0].startswith("FAIL a_fails:") and lines[1].startswith("SKIP b_fine: not run: --fail-fast")
    assert lines[2].startswith("0/2 cases passed, 1 failed, 1 skipped;")
    assert not (tmp_path / "out" / "b_fine").exists() or jobs == "2"  # a worker may have started it


def test_quiet_prints_what_did_not_pass_and_verbose_every_check(cli, tmp_path):
    write_case(tmp_path, "a", "  reaches_land: true\n")
    write_case(tmp_path, "b", "  reaches_land: false\n")
    quiet = cli("run", tmp_path, "--no-plots", "-q").stdout.splitlines()
    assert [line[:6] for line in quiet] == ["FAIL b", "1/2 ca"]
    verbose = cli("run", tmp_path, "--no-plots", "-v").stdout.splitlines()
    assert verbose[1] == "  pass  expect `reaches_land`: expected true, got true"
    assert verbose[3] == "  FAIL  expect `reaches_land`: expected false, got true"


def _tree(folder: Path) -> dict[str, bytes | None]:
    """Every entry below ``folder`` (hidden ones included): a file's bytes, None for a folder."""
    return {
        str(p.relative_to(folder)): None if p.is_dir() else p.read_bytes() for p in sorted(folder.rglob("*"))
    }


@pytest.mark.parametrize(("signum", "code", "jobs"), [("SIGINT", 130, "1"), ("SIGTERM", 143, "2")])
def test_a_stopped_run_leaves_its_folder_as_it_was(tmp_path, signum, code, jobs):
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "out"
    flightsim = [sys.executable, "-m", "flightsim", "run"]
    subprocess.run(
        [*flightsim, CONFIGS / "glider.yaml", "--out", out, "--no-plots"], check=True, capture_output=True
    )
    (out / "glider" / "notes.txt").write_text("mine")
    (out / "old.txt").write_text("kept")
    before = _tree(out)
    old_summary = before["glider/summary.json"]
    # The glider first (a second), then cases that run for several seconds more.
    cases = [CONFIGS / name for name in ("glider.yaml", "b727_beta_dispersion.yaml", "b727_alpha.yaml")]
    run = subprocess.Popen(
        [*flightsim, *cases, "--out", out, "--jobs", jobs], stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )
    deadline = time.monotonic() + 120
    summary = out / "glider" / "summary.json"
    while time.monotonic() < deadline and run.poll() is None:  # until the glider's folder is rewritten
        if summary.exists() and summary.read_bytes() != old_summary:
            break
        time.sleep(0.02)
    assert run.poll() is None, "the run ended before it could be stopped"
    assert summary.read_bytes() != old_summary and (out / "glider" / "trajectory.png").exists()
    run.send_signal(getattr(signal, signum))
    _, stderr = run.communicate(timeout=60)
    assert run.returncode == code, stderr.decode()[-500:]
    assert "Traceback" not in stderr.decode()
    assert _tree(out) == before  # the replaced case folder back, no new folder, no backup left


def test_set_overrides_a_key_of_every_case_run(cli, tmp_path):
    # The API's example: at CL = 0.6 the glider touches down at 22,973.4 ft (0.9 by default).
    for name in ("a", "b"):
        write_case(tmp_path, name, "  x_touchdown_ft: {value: 22973.4, tol: 0.1}\n")
    assert cli("run", tmp_path, "--no-plots").exit_code == 1
    result = cli("run", tmp_path, "--no-plots", "--set", "parameters.cl=0.6")
    assert result.exit_code == 0, result.output
    for name in ("a", "b"):
        summary = json.loads((tmp_path / "out" / name / "summary.json").read_text())
        assert summary["results"]["x_touchdown_ft"] == pytest.approx(22973.4, abs=0.05)


def test_set_on_a_dispersion_changes_its_size(cli, tmp_path):
    # The command, with fewer draws: the file's own `expect: n_cases: 2000` then fails.
    config = CONFIGS / "glider_monte_carlo.yaml"
    result = cli("run", config, "--no-plots", "--set", "dispersion.n=2500")
    assert result.exit_code == 1
    assert result.stdout.startswith("FAIL glider_monte_carlo: 2,500 draws:")
    assert "`n_cases` expected 2000, got 2500" in result.stdout
    summary = json.loads((tmp_path / "out" / "glider_monte_carlo" / "summary.json").read_text())
    assert summary["results"]["n_cases"] == 2500


def test_a_set_key_a_case_does_not_take_names_the_file_and_the_option(cli, tmp_path):
    cases = tmp_path / "cases"
    cases.mkdir()
    write_case(cases, "good", "  reaches_land: true\n")
    result = cli("run", cases, "--no-plots", "--set", "parameters.clx=1")
    assert result.exit_code == 2
    path = cases / "good.yaml"
    assert result.stderr == (
        f"Error: {path}, option --set parameters.clx: `parameters.clx` is not a known key; "
        "did you mean `parameters.cl`?\n"
    )
    assert files_under(tmp_path / "out") == ["index.json", "report.html"]  # nothing ran
    result = cli("run", cases, "--no-plots", "--set", "dispersion.n=10")  # a case without a dispersion
    assert result.exit_code == 2
    assert result.stderr.startswith(f"Error: {path}, option --set dispersion.n: `dispersion` disperses")


def test_a_file_that_is_not_yaml_is_named_once(cli, tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("model: glider\nparameters: {cl: [\n")
    result = cli("run", bad, "--no-plots")
    assert result.exit_code == 2
    assert result.stderr == (
        f"Error: {bad}: is not valid YAML: expected the node content, but found '<stream end>' "
        "(line 3, column 1).\n"
    )


@pytest.mark.parametrize(("option", "value"), [("--out", "afile/out"), ("--junit", "afile/junit.xml")])
def test_run_refuses_a_destination_under_a_file_before_it_runs(cli, tmp_path, monkeypatch, option, value):
    from flightsim import suite

    (tmp_path / "afile").write_text("")
    monkeypatch.setattr(suite, "run_all", lambda *args, **kwargs: pytest.fail("the batch ran"))
    result = cli("run", CONFIGS / "glider.yaml", "--no-plots", option, value)
    assert result.exit_code == 2
    assert result.stderr == f"Error: cannot write the results {value}: Not a directory.\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile"]


def test_run_makes_the_folders_of_its_junit_file_and_removes_them_if_stopped(cli, tmp_path, monkeypatch):
    junit = Path("reports") / "ci" / "junit.xml"
    result = cli("run", CONFIGS / "glider.yaml", "--no-plots", "--junit", junit)
    assert result.exit_code == 0, result.output
    assert result.stdout.endswith(f", JUnit XML in {junit}\n")
    assert "<testsuites" in (tmp_path / junit).read_text()

    import flightsim.reports.junit

    made = []

    def interrupted(path, data):
        made.append((tmp_path / "more").is_dir())
        raise KeyboardInterrupt

    monkeypatch.setattr(flightsim.reports.junit, "atomic_write", interrupted)
    result = cli("run", CONFIGS / "glider.yaml", "--no-plots", "--out", "again", "--junit", "more/j.xml")
    assert result.exit_code == 130
    assert made == [True]  # the folder was there when the run stopped
    assert not (tmp_path / "more").exists() and not (tmp_path / "again").exists()


def test_run_refuses_a_case_folder_it_cannot_write_before_any_case_runs(cli, tmp_path, monkeypatch):
    from flightsim import suite

    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "glider").write_text("")  # the second case's folder
    run_all = suite.run_all
    monkeypatch.setattr(suite, "run_all", lambda *args, **kwargs: pytest.fail("the batch ran"))
    result = cli("run", CONFIGS / "glider_cl_sweep.yaml", CONFIGS / "glider.yaml", "--no-plots")
    assert result.exit_code == 2
    assert result.stderr == f"Error: cannot write the results {Path('out/glider')}: Not a directory.\n"
    monkeypatch.setattr(suite, "run_all", run_all)  # a case not chosen by -k: its folder is not written
    result = cli(
        "run", CONFIGS / "glider_cl_sweep.yaml", CONFIGS / "glider.yaml", "--no-plots", "-k", "sweep"
    )
    assert result.exit_code == 0, result.output
    assert (tmp_path / "out" / "glider").read_text() == ""


def test_run_refuses_a_github_step_summary_it_cannot_write_before_it_runs(cli, tmp_path, monkeypatch):
    from flightsim import suite

    (tmp_path / "afile").write_text("")
    monkeypatch.setenv("GITHUB_ACTIONS", "true")
    monkeypatch.setenv("GITHUB_STEP_SUMMARY", "afile/summary.md")
    monkeypatch.setattr(suite, "run_all", lambda *args, **kwargs: pytest.fail("the batch ran"))
    result = cli("run", CONFIGS / "glider.yaml", "--no-plots")
    assert result.exit_code == 2
    assert result.stderr == (
        "Error: cannot append to afile/summary.md, the step summary GITHUB_STEP_SUMMARY names: "
        "Not a directory.\n"
    )
    monkeypatch.setenv("GITHUB_STEP_SUMMARY", "made/summary.md")  # appended to, so never made
    assert cli("run", CONFIGS / "glider.yaml", "--no-plots").exit_code == 2
    assert not (tmp_path / "made").exists()


def test_run_refuses_a_junit_file_that_is_one_of_its_case_files(cli, tmp_path):
    write_case(tmp_path, "good", "  reaches_land: true\n")
    before = (tmp_path / "good.yaml").read_text()
    result = cli("run", tmp_path, "--no-plots", "--junit", "good.yaml")
    assert result.exit_code == 2
    assert "Invalid value for '--junit': good.yaml is one of the case files the batch reads" in result.stderr
    assert (tmp_path / "good.yaml").read_text() == before and not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    ("summary", "why"),
    [
        ("gh/good.yaml", "is one of the case files the batch reads; give another path"),
        ("out/good/summary.json", "is among what the batch writes in out (index.json, report.html, the"),
        ("out/index.json", "is among what the batch writes in out"),
        ("report.xml", "is the --junit file; give another path"),
    ],
)
def test_run_refuses_a_github_step_summary_in_the_batchs_way(cli, tmp_path, monkeypatch, summary, why):
    """GitHub's step summary is appended to at the end: pointed at a case file, a result or the
    JUnit file, it left broken YAML, JSON or XML behind; refused as `--junit` there is."""
    (tmp_path / "gh").mkdir()
    write_case(tmp_path / "gh", "good", "  reaches_land: true\n")
    before = (tmp_path / "gh" / "good.yaml").read_text()
    monkeypatch.setenv("GITHUB_ACTIONS", "true")
    monkeypatch.setenv("GITHUB_STEP_SUMMARY", summary)
    result = cli("run", "gh", "--no-plots", "--junit", "report.xml")
    assert result.exit_code == 2, result.output
    assert (
        result.stderr
        == f"Error: GITHUB_STEP_SUMMARY (the step summary) names {summary}, which "
        + (result.stderr.partition(" which ")[2])
    )
    assert why in result.stderr and result.stderr.count("\n") == 1
    assert (tmp_path / "gh" / "good.yaml").read_text() == before
    assert not (tmp_path / "out").exists() and not (tmp_path / "report.xml").exists()


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (
            ["glider", "--out", ""],
            "Invalid value for '--out': is empty; give a path ('.' for the current folder).",
        ),
        (["glider", "--config", ""], "Invalid value for '--config': is empty; give a path."),
        (["run", ""], "Invalid value for 'CASES...': is empty; give a path ('.' for the current folder)."),
        (["check", ""], "Invalid value for 'CASES...': is empty"),
        (["run", "g.yaml", "--junit", ""], "Invalid value for '--junit': is empty; give a path."),
        (["run", "g.yaml", "--out", ""], "Invalid value for '--out': is empty"),
    ],
)
def test_an_empty_path_is_refused_not_read_as_the_current_folder(cli, tmp_path, args, words):
    """pathlib reads '' as '.': `--out "$DIR"` with DIR unset wrote the run into the current
    folder, and `flightsim run ""` ran its case files."""
    (tmp_path / "g.yaml").write_text("model: glider\n")
    result = cli(*args)
    assert result.exit_code == 2, result.output
    assert words in result.stderr
    assert files_under(tmp_path) == ["g.yaml"]
