"""The command line as a user meets it: answers, file contract, exit codes, bad input."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from flightsim import __version__
from tests.conftest import CONFIGS, files_under

GLIDER_COLUMNS = "t_s,x_ft,h_ft,vx_ftps,vh_ftps,v_ftps,gamma_rad"
SWEEP_COLUMNS = ["cl", "cd", "t_touchdown_s", "x_touchdown_ft", "reaches_land"]


def test_version_and_help(cli):
    assert cli("--version").output.strip() == f"flightsim, version {__version__}"
    result = cli("--help")
    assert result.exit_code == 0
    for command in ("glider", "run"):
        assert command in result.output


def test_python_dash_m_works():
    done = subprocess.run(
        [sys.executable, "-m", "flightsim", "--version"], capture_output=True, text=True, check=True
    )
    assert __version__ in done.stdout


def test_glider_default_answers_the_question_and_writes_the_contract(cli, tmp_path):
    result = cli("glider")
    assert result.exit_code == 0, result.output
    assert "reaches the land" in result.stdout
    assert "415.892 s" in result.stdout and "514.445 s" in result.stdout and "24,740.2 ft" in result.stdout
    out = tmp_path / "out" / "glider"
    assert files_under(out) == [
        "altitude_range_vs_time.png",
        "summary.json",
        "timeseries.csv",
        "trajectory.png",
    ]
    with open(out / "timeseries.csv") as handle:
        assert handle.readline().strip() == GLIDER_COLUMNS
    summary = json.loads((out / "summary.json").read_text())
    assert summary["flightsim_version"] == __version__
    assert {"flightsim_version", "case", "results", "solver"} <= set(summary)
    assert {"method", "rtol", "atol", "nfev", "status", "wall_time_s"} <= set(summary["solver"])
    results = summary["results"]
    assert {"reaches_land", "t_at_land_distance_s", "t_touchdown_s", "x_touchdown_ft"} <= set(results)
    assert results["reaches_land"] is True
    assert summary["case"]["parameters"]["cl"] == 0.9
    assert summary["case"]["simulation"]["method"] == "RK45"


def test_timeseries_rows_hold_the_events(cli, tmp_path):
    import numpy as np

    cli("glider", "--no-plots", "--out", "o")
    data = np.genfromtxt(tmp_path / "o" / "timeseries.csv", delimiter=",", names=True)
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())["results"]
    assert data["t_s"][-1] == pytest.approx(summary["t_touchdown_s"], rel=1e-14)
    assert abs(data["h_ft"][-1]) < 1e-6
    row = np.argmin(np.abs(data["t_s"] - summary["t_at_land_distance_s"]))
    assert data["x_ft"][row] == pytest.approx(20_000.0, abs=1e-6)
    assert np.allclose(np.diff(data["t_s"][:100]), 0.1)


def test_no_plots_and_out(cli, tmp_path):
    result = cli("glider", "--cl", "0.5", "--no-plots", "--out", "elsewhere")
    assert result.exit_code == 0
    assert files_under(tmp_path / "elsewhere") == ["summary.json", "timeseries.csv"]
    assert "CL = 0.5" in result.stdout


def test_glider_that_falls_short(cli):
    result = cli("glider", "--cl", "0.2", "--no-plots")
    assert result.exit_code == 0
    assert "does not reach the land" in result.stdout and "short, in the sea" in result.stdout


def test_sweep_from_the_command_line(cli, tmp_path):
    result = cli("glider", "--sweep-cl", "0.4:1.8:0.1")
    assert result.exit_code == 0, result.output
    out = tmp_path / "out" / "glider_cl_sweep"  # its own scenario: a single flight's folder is left alone
    assert "range_vs_cl.png" in files_under(out) and "sweep.csv" in files_under(out)
    header = (out / "sweep.csv").read_text().splitlines()[0].split(",")
    assert header[: len(SWEEP_COLUMNS)] == SWEEP_COLUMNS
    results = json.loads((out / "summary.json").read_text())["results"]
    for key in (
        "best_cl",
        "best_x_touchdown_ft",
        "cl_reach_min",
        "cl_reach_max",
        "analytic_best_cl",
        "analytic_max_glide_ratio",
    ):
        assert isinstance(results[key], float), key
    assert "Best range" in result.stdout and "reaches the land for" in result.stdout


def test_flags_override_the_config(cli, tmp_path):
    case = tmp_path / "c.yaml"
    case.write_text("model: glider\nname: mine\nparameters: {cl: 0.7}\nsweep: {cl: [0.5, 0.6]}\n")
    result = cli("glider", "--config", case, "--cl", "1.1", "--no-plots")
    assert result.exit_code == 0, result.output
    summary = json.loads((tmp_path / "out" / "mine" / "summary.json").read_text())
    assert summary["case"]["parameters"]["cl"] == 1.1 and summary["case"]["sweep"] is None


ALIAS_BOMB = (
    "a: &a [x, x, x, x, x, x, x, x, x, x]\n"
    + "".join(
        f"{n}: &{n} [" + ", ".join([f"*{p}"] * 10) + "]\n"
        for p, n in zip("abcdefgh", "bcdefghi", strict=True)
    )
    + "model: glider\n"
)

BAD_CASES = [
    (ALIAS_BOMB, "expands to more than 100,000 nodes through aliases"),
    ("model: glider\nsimulation: {rtol: -1}\n", "`simulation.rtol` must be > 0"),
    ("model: glider\nsimulation: {rtoll: 1e-6}\n", "did you mean `simulation.rtol`?"),
    ("model: glider\nparameters: {cl: yes}\n", "`parameters.cl` must be a number, got true"),
    ("model: glider\nparameters: {cl: .nan}\n", "`parameters.cl` must be a finite number"),
    ("model: glider\nsimulation: {t_final: 1e12, output_step: 1e-3}\n", "`simulation.output_step` gives"),
    ("model: glider\nsimulation: {rtol: 1}\nsimulation: {rtol: 2}\n", "duplicate key `simulation`"),
    ("model: glider\nname: !!python/object:os.system x\n", "tags are not allowed"),
    ("", "is empty"),
    ("- model\n- glider\n", "the top level must be a mapping"),
    ("model: glider\nexpect: {nope: 1}\n", "`expect.nope` names no result"),
    ("model: b52\n", "`model` is the string 'b52'"),
    ("model: glider\nsweep: {cl: {start: 1, stop: 0.5, step: 0.1}}\n", "`sweep.cl.stop` must be >= start"),
    ("model: glider\nparameters: {cl: [1, 2\n", "is not valid YAML"),
]


@pytest.mark.parametrize(("text", "message"), BAD_CASES)
@pytest.mark.parametrize("command", ["glider", "run"])
def test_bad_case_exits_2_names_the_key_and_writes_nothing(cli, tmp_path, text, message, command):
    case = tmp_path / "bad.yaml"
    case.write_text(text)
    args = ("glider", "--config", case) if command == "glider" else ("run", case)
    result = cli(*args)
    assert result.exit_code == 2, result.output
    assert "bad.yaml" in result.stderr and message in result.stderr
    assert "Traceback" not in result.output
    assert result.stderr.count("\n") <= 3
    written = [f for f in files_under(tmp_path) if f != "bad.yaml"]
    assert written == [] or (command == "run" and written == ["out/index.json"] and "expect" in text)


def test_unreadable_config_exits_2(cli, tmp_path):
    result = cli("glider", "--config", tmp_path / "missing.yaml")
    assert result.exit_code == 2
    assert "missing.yaml" in result.stderr


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("glider", "--cl", "abc"), "'abc' is not a valid float"),
        (("glider", "--cl", "-1"), "option --cl: `parameters.cl` must be > 0, got -1"),
        (("glider", "--sweep-cl", "1:2"), "expected START:STOP:STEP"),
        (("glider", "--cl", "1", "--sweep-cl", "0.5:1:0.1"), "exclude each other"),
        (("glider", "--bogus"), "No such option"),
        (("run",), "Missing argument"),
        (("run", "nowhere"), "nowhere: no such file or folder"),
        (("run", "--jobs", "0", "x.yaml"), "--jobs"),
    ],
)
def test_usage_errors_exit_2(cli, args, message):
    result = cli(*args)
    assert result.exit_code == 2
    assert message in result.stderr


def test_numerical_failure_exits_3_and_writes_nothing(cli, tmp_path, broken_rhs):
    import numpy as np

    broken_rhs("glider", lambda t, y, p: np.full(4, np.nan))
    result = cli("glider")
    assert result.exit_code == 3
    assert "numerical failure" in result.stderr and "non-finite" in result.stderr
    assert files_under(tmp_path) == []


def write_case(folder, name, expect):
    (folder / f"{name}.yaml").write_text(
        f"model: glider\nname: {name}\nsimulation: {{output_step: 1.0}}\nexpect:\n{expect}"
    )


def test_run_exit_0_when_every_check_passes(cli, tmp_path):
    cases = tmp_path / "cases"
    cases.mkdir()
    write_case(cases, "a", "  reaches_land: true\n")
    write_case(cases, "b", "  t_touchdown_s: {min: 500, max: 520}\n")
    result = cli("run", cases, "--no-plots")
    assert result.exit_code == 0, result.output
    lines = result.stdout.strip().splitlines()
    assert len(lines) == 2 and lines[0].startswith("PASS a:") and lines[1].startswith("PASS b:")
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
    first, second = result.stdout.strip().splitlines()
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
    assert not (tmp_path / "out").exists()


def test_run_refuses_two_cases_with_one_name(cli, tmp_path):
    write_case(tmp_path, "same", "  reaches_land: true\n")
    (tmp_path / "other.yaml").write_text("model: glider\nname: same\n")
    result = cli("run", tmp_path, "--no-plots")
    assert result.exit_code == 2 and "'same' is also the name of" in result.stderr


def test_run_exit_3_on_numerical_failure(cli, tmp_path, broken_rhs):
    import numpy as np

    write_case(tmp_path, "nan", "  reaches_land: true\n")
    broken_rhs("glider", lambda t, y, p: np.full(4, np.nan))
    result = cli("run", tmp_path / "nan.yaml", "--no-plots")
    assert result.exit_code == 3
    assert result.stdout.startswith("ERROR nan:") and "non-finite" in result.stdout
    assert files_under(tmp_path / "out") == ["index.json"]


def test_run_jobs_gives_the_same_lines_in_the_same_order(cli, tmp_path):
    for name in ("c1", "c2", "c3"):
        write_case(tmp_path, name, "  reaches_land: true\n")
    serial = cli("run", tmp_path, "--no-plots", "--out", "serial")
    parallel = cli("run", tmp_path, "--no-plots", "--out", "parallel", "--jobs", "2")
    assert parallel.exit_code == serial.exit_code == 0

    def strip(text):
        return [line.split(";")[0] for line in text.splitlines()]

    assert strip(parallel.stdout) == strip(serial.stdout)


def test_rerun_into_an_existing_folder_overwrites(cli, tmp_path):
    assert cli("glider", "--no-plots").exit_code == 0
    assert cli("glider", "--no-plots", "--cl", "0.7", "--out", "out/glider").exit_code == 0
    summary = json.loads((tmp_path / "out" / "glider" / "summary.json").read_text())
    assert summary["case"]["parameters"]["cl"] == 0.7


@pytest.mark.parametrize(
    "config",
    [*sorted(CONFIGS.glob("glider*.yaml")), CONFIGS / "b727_beta_dispersion.yaml"],
    ids=lambda p: p.name,
)
def test_shipped_glider_configs_pass_their_checks(cli, config):
    result = cli("run", config, "--no-plots")
    assert result.exit_code == 0, result.output


def test_set_overrides_any_key_with_a_yaml_value(cli, tmp_path):
    result = cli("glider", "--set", "initial.h_ft=2500", "--set", "simulation.rtol=1e-10", "--no-plots")
    assert result.exit_code == 0, result.output
    case = json.loads((tmp_path / "out" / "glider" / "summary.json").read_text())["case"]
    assert case["initial"]["h_ft"] == 2500.0 and case["simulation"]["rtol"] == 1e-10


@pytest.mark.parametrize(
    ("item", "message"),
    [
        ("initial.h_ft=-3", "option --set initial.h_ft: `initial.h_ft` must be > 0, got -3."),
        ("initial.hh=3", "option --set initial.hh: `initial.hh` is not a known key"),
        ("x", "expected KEY=VALUE"),
        ("x=[1", "is not valid YAML"),
    ],
)
def test_bad_set_exits_2(cli, tmp_path, item, message):
    result = cli("glider", "--set", item)
    assert result.exit_code == 2
    assert message in result.stderr
    assert files_under(tmp_path) == []


def test_a_rerun_removes_only_files_the_previous_run_listed_inside_its_folder(cli, tmp_path):
    out = tmp_path / "out" / "glider"
    out.mkdir(parents=True)
    for name in ("old_plot.png", "mine.txt"):
        (out / name).write_text("x")
    (tmp_path / "out" / "outside.txt").write_text("keep")
    listed = ["old_plot.png", "../outside.txt", str(tmp_path / "out" / "outside.txt"), "summary.json", 5]
    (out / "summary.json").write_text(json.dumps({"files": listed}))
    assert cli("glider", "--no-plots").exit_code == 0
    assert files_under(out) == ["mine.txt", "summary.json", "timeseries.csv"]
    assert (tmp_path / "out" / "outside.txt").read_text() == "keep"


def test_an_unreadable_previous_summary_removes_nothing(cli, tmp_path):
    out = tmp_path / "out" / "glider"
    out.mkdir(parents=True)
    (out / "summary.json").write_text("{not json")
    (out / "plot.png").write_text("x")
    assert cli("glider", "--no-plots").exit_code == 0
    assert "plot.png" in files_under(out)


def test_a_cross_field_error_names_the_option_that_caused_it(cli, tmp_path):
    result = cli("b727", "--t-final", "1e9")
    assert result.exit_code == 2
    assert result.stderr.startswith("Error: option --t-final: `simulation.output_step` gives 2e+10 rows")
    assert files_under(tmp_path) == []
