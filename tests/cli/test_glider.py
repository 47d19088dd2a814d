"""`flightsim glider` as a user meets it: the answer, the file contract, reruns, bad input."""

from __future__ import annotations

import json

import pytest

from flightsim import __version__
from tests.conftest import files_under
from tests.references import ref

GLIDER_COLUMNS = "t_s,x_ft,h_ft,vx_ftps,vh_ftps,v_ftps,gamma_rad"
SWEEP_COLUMNS = ["cl", "cd", "t_touchdown_s", "x_touchdown_ft", "reaches_land"]


def test_glider_default_answers_the_question_and_writes_the_contract(cli, tmp_path):
    result = cli("glider")
    assert result.exit_code == 0, result.output
    assert "reaches the land" in result.stdout
    for name, shown in (
        ("t_at_land_distance_s", "{:.3f} s"),
        ("t_touchdown_s", "{:.3f} s"),
        ("x_touchdown_ft", "{:,.1f} ft"),
    ):
        assert shown.format(ref(f"glider.flight.{name}").value) in result.stdout, name  # 415.892 s ...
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
    (ALIAS_BOMB, "holds more than 100,000 nodes (an alias counted as what it expands to)"),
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
    # `run` writes its index and report on every run (for CI), no case folder
    assert written == [] or (command == "run" and written == ["out/index.json", "out/report.html"])


def test_unreadable_config_exits_2(cli, tmp_path):
    result = cli("glider", "--config", tmp_path / "missing.yaml")
    assert result.exit_code == 2
    assert "missing.yaml" in result.stderr


def test_numerical_failure_exits_3_and_writes_nothing(cli, tmp_path, broken_rhs):
    import numpy as np

    broken_rhs("glider", lambda t, y, p: np.full(4, np.nan))
    result = cli("glider")
    assert result.exit_code == 3
    assert "numerical failure" in result.stderr and "non-finite" in result.stderr
    assert files_under(tmp_path) == []


def test_rerun_into_an_existing_folder_overwrites(cli, tmp_path):
    assert cli("glider", "--no-plots").exit_code == 0
    assert cli("glider", "--no-plots", "--cl", "0.7", "--out", "out/glider").exit_code == 0
    summary = json.loads((tmp_path / "out" / "glider" / "summary.json").read_text())
    assert summary["case"]["parameters"]["cl"] == 0.7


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


def test_glider_refuses_an_out_folder_under_a_file_before_it_flies(cli, tmp_path, monkeypatch):
    from flightsim import studies

    (tmp_path / "afile").write_text("")
    monkeypatch.setattr(studies, "study", lambda *args, **kwargs: pytest.fail("the case ran"))
    result = cli("glider", "--out", "afile/out")
    assert result.exit_code == 2
    assert result.stderr == "Error: cannot write the results afile/out: Not a directory.\n"
    assert result.stdout == ""


@pytest.mark.parametrize("plots", [(), ("--no-plots",)])
def test_a_cl_sweep_whose_flights_end_before_touchdown_is_refused_leaving_nothing(cli, tmp_path, plots):
    """The CL study compares ranges at touchdown; a t_final that ends some flights in the air
    gave a traceback (from the answer's words, or from the figure's zoom on a NaN optimum)."""
    short = ("--set", "simulation.t_final=300")
    result = cli("glider", "--sweep-cl", "0.3:1.8:0.5", *short, "--out", "o", *plots)
    assert result.exit_code == 2
    assert result.stderr == (
        "Error: option --set simulation.t_final: `simulation.t_final` = 300 s ends 3 of 4 flights of "
        "the CL sweep before touchdown (CL 0.8 to 1.8); the CL study compares the ranges at "
        "touchdown: give a longer t_final.\n"
    )
    assert not (tmp_path / "o").exists()


@pytest.fixture
def no_run(monkeypatch):
    """Fail the test if a case's study starts."""
    from flightsim import studies

    def study(case, progress=None):
        raise AssertionError("the case ran")

    monkeypatch.setattr(studies, "study", study)


@pytest.mark.parametrize(
    ("args", "where"),
    [
        (["--config", "typo.yaml"], "typo.yaml: `expect.best.cll` names no result; did you mean `best_cl`?"),
        (
            ["--sweep-cl", "0.5:1:0.1", "--set", "expect.bestcl=1"],
            "option --set expect.bestcl: `expect.bestcl`",
        ),
        (
            ["--set", "expect={x_touchdwn_ft: 1}"],
            "option --set expect: `expect.x_touchdwn_ft` names no result",
        ),
    ],
)
def test_an_expect_path_no_result_will_have_is_refused_before_the_run(cli, tmp_path, no_run, args, where):
    """`flightsim glider` judged its checks' paths only after the study (a whole sweep, to be
    told of a typo); now before, as `flightsim run` and `check` do, naming the option that set it."""
    (tmp_path / "typo.yaml").write_text(
        "model: glider\nsweep: {cl: {start: 0.3, stop: 1.8, step: 0.1}}\nexpect: {best.cll: 1}\n"
    )
    result = cli("glider", *args)
    assert result.exit_code == 2, result.output
    assert result.stderr == f"Error: {where}" + result.stderr.partition(where)[2]
    assert result.stderr.count("\n") == 1
    assert files_under(tmp_path) == ["typo.yaml"]


def test_run_names_the_file_and_the_option_that_set_a_bad_expect_path(cli, tmp_path):
    (tmp_path / "g.yaml").write_text("model: glider\n")
    result = cli("run", "g.yaml", "--set", "expect.nosuch=1")
    assert result.exit_code == 2, result.output
    assert "g.yaml, option --set expect.nosuch: `expect.nosuch` names no result;" in result.stdout


def test_a_set_into_a_value_of_the_file_that_is_no_mapping_names_the_file_and_the_option(cli, tmp_path):
    (tmp_path / "p.yaml").write_text("model: glider\nparameters: 5\n")
    result = cli("glider", "--config", "p.yaml", "--set", "parameters.cl=1", "--out", "bad")
    assert result.exit_code == 2, result.output
    assert result.stderr == (
        "Error: p.yaml: `parameters` must be a mapping, got 5 (needed for option --set parameters.cl).\n"
    )
