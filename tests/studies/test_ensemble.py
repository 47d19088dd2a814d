"""Sweeps of any key (line or grid) and Monte Carlo dispersions, through the command line."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from flightsim.integrate import Settings
from flightsim.models.glider import equations as model
from flightsim.models.glider import study as glide
from tests.conftest import files_under

SETTINGS = Settings(3600.0, 0.1)


def read_csv(path):
    return np.genfromtxt(path, delimiter=",", names=True, dtype=None, encoding="utf-8")


def test_one_key_sweep_writes_a_row_per_case_and_a_line_plot(cli, tmp_path):
    result = cli("glider", "--set", "sweep={h_ft: [1000, 1500, 2500]}", "--out", "o")
    assert result.exit_code == 0, result.output
    assert "Swept h_ft over 3 cases" in result.stdout
    assert files_under(tmp_path / "o") == [
        "summary.json",
        "sweep.csv",
        "timeseries.csv",
        "x_touchdown_ft_sweep.png",
    ]
    rows = read_csv(tmp_path / "o" / "sweep.csv")
    assert rows.dtype.names[:2] == ("h_ft", "reaches_land")
    for h, x in zip(rows["h_ft"], rows["x_touchdown_ft"], strict=True):
        single = glide.Flight.of(glide.fly(model.GliderParams(), model.GliderInitial(h_ft=h), SETTINGS), None)
        assert x == pytest.approx(single.x_touchdown_ft, abs=1e-3)
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())["results"]
    assert summary["max"]["at"] == {"h_ft": 2500.0} and summary["n_cases"] == 3


def test_grid_sweep_rows_vary_the_last_key_fastest(cli, tmp_path):
    result = cli(
        "glider",
        "--set",
        "sweep={cl: [0.6, 0.9], initial.vx_ftps: [40, 50, 60], result: t_touchdown_s}",
        "--out",
        "g",
        "--no-plots",
    )
    assert result.exit_code == 0, result.output
    rows = read_csv(tmp_path / "g" / "sweep.csv")
    assert list(rows["cl"]) == [0.6, 0.6, 0.6, 0.9, 0.9, 0.9]
    assert list(rows["vx_ftps"]) == [40, 50, 60, 40, 50, 60]
    p = dataclasses.replace(model.GliderParams(), cl=0.9)
    single = glide.Flight.of(glide.fly(p, model.GliderInitial(vx_ftps=50.0), SETTINGS), p)
    assert rows["t_touchdown_s"][4] == pytest.approx(single.t_touchdown_s, abs=1e-6)
    summary = json.loads((tmp_path / "g" / "summary.json").read_text())["results"]
    assert summary["result"] == "t_touchdown_s"


def test_grid_sweep_draws_a_heat_map(cli, tmp_path):
    result = cli("glider", "--set", "sweep={cl: [0.6, 0.9], h_ft: [1000, 2000]}", "--out", "h")
    assert result.exit_code == 0
    assert "x_touchdown_ft_sweep.png" in files_under(tmp_path / "h")


DISPERSION = (
    "dispersion={n: 300, seed: 5, cl: {dist: normal, mean: 0.9, std: 0.1},"
    " h_ft: {dist: uniform, low: 1500, high: 1800}}"
)


def test_dispersion_is_reproducible_for_a_seed(cli, tmp_path):
    assert cli("glider", "--set", DISPERSION, "--out", "a", "--no-plots").exit_code == 0
    assert cli("glider", "--set", DISPERSION, "--out", "b", "--no-plots").exit_code == 0
    assert (tmp_path / "a" / "dispersion.csv").read_text() == (tmp_path / "b" / "dispersion.csv").read_text()
    other = DISPERSION.replace("seed: 5", "seed: 6")
    assert cli("glider", "--set", other, "--out", "c", "--no-plots").exit_code == 0
    assert (tmp_path / "a" / "dispersion.csv").read_text() != (tmp_path / "c" / "dispersion.csv").read_text()


def test_dispersion_statistics_agree_with_its_own_table(cli, tmp_path):
    result = cli("glider", "--set", DISPERSION, "--out", "m")
    assert result.exit_code == 0, result.output
    assert "dispersion.png" in files_under(tmp_path / "m")
    rows = read_csv(tmp_path / "m" / "dispersion.csv")
    summary = json.loads((tmp_path / "m" / "summary.json").read_text())["results"]
    assert rows.size == 300 and list(rows["draw"]) == list(range(300))
    assert rows["cl"].mean() == pytest.approx(0.9, abs=3 * 0.1 / np.sqrt(300))
    assert rows["h_ft"].min() >= 1500 and rows["h_ft"].max() <= 1800
    reach = summary["probability_reaches_land"]
    assert reach["count"] == int(np.sum(rows["reaches_land"])) and reach["value"] == reach["count"] / 300
    x = summary["percentiles"]["x_touchdown_ft"]
    assert x["p50"] == pytest.approx(np.median(rows["x_touchdown_ft"]), rel=1e-12)
    assert "P(reaches_land) = " in result.stdout


@pytest.mark.parametrize(
    ("setting", "message"),
    [
        (
            "sweep={cll: [1]}",
            "`sweep.cll` is not a number of parameters or initial; did you mean `parameters.cl`?",
        ),
        ("sweep={cl: {start: 1, stop: 2}}", "`sweep.cl` is a range without `step`"),
        ("sweep={cl: {begin: 1}}", "`sweep.cl` must be {start, stop, step} or a list of values"),
        ("sweep={cl: [1], result: height}", "`sweep.result` is not a result of a glider batch"),
        ("dispersion={n: 10, cl: {dist: normal, mean: 0.9}}", "`dispersion.cl.std` is missing"),
        (
            "dispersion={n: 10, seed: x, cl: {dist: uniform, low: 0.5, high: 1}}",
            "`dispersion.seed` must be a whole",
        ),
        (
            "dispersion={n: 500, cl: {dist: normal, mean: 0.2, std: 0.2}}",
            "of 500 draws; narrow the distribution",
        ),
    ],
)
def test_bad_sweep_and_dispersion_entries_exit_2(cli, tmp_path, setting, message):
    result = cli("glider", "--set", setting)
    assert result.exit_code == 2
    assert message in result.stderr
    assert files_under(tmp_path) == []


def test_b727_sweep_and_dispersion_through_the_command_line(cli, tmp_path):
    result = cli(
        "b727", "--t-final", "60", "--set", "sweep={beta_rad: [-0.05, 0.0, 0.05]}", "--out", "s", "--no-plots"
    )
    assert result.exit_code == 0, result.output
    rows = read_csv(tmp_path / "s" / "sweep.csv")
    assert rows.dtype.names[:2] == ("beta_rad", "final_u_ftps")
    assert rows["final_y_ft"][0] == pytest.approx(-rows["final_y_ft"][2], rel=1e-9)
    assert rows["final_y_ft"][1] == 0.0
    summary = json.loads((tmp_path / "s" / "summary.json").read_text())["results"]
    assert summary["result"] == "final_y_ft"

    setting = "dispersion={n: 50, seed: 4, alpha_rad: {dist: normal, mean: 0, std: 0.02}}"
    result = cli("b727", "--t-final", "10", "--set", setting, "--out", "d")
    assert result.exit_code == 0, result.output
    summary = json.loads((tmp_path / "d" / "summary.json").read_text())["results"]
    assert set(summary["percentiles"]) == {"final_x_ft", "final_y_ft", "final_h_ft", "final_psi_rad"}
    assert summary["percentiles"]["final_y_ft"]["max"] == 0.0  # longitudinal draws stay on track
    assert "dispersion.png" in files_under(tmp_path / "d")


def test_b727_bad_dispersion_key_exits_2(cli, tmp_path):
    result = cli("b727", "--set", "dispersion={n: 5, theta_rad: {dist: uniform, low: 1.4, high: 1.6}}")
    assert result.exit_code == 2
    assert "`dispersion.theta_rad` reaches 1.5" in result.stderr and "85 deg" in result.stderr


@pytest.mark.parametrize(("window", "spool"), [(64, 100), (1000, 100), (64, 10_000)])
def test_a_dispersion_in_windows_or_spooled_writes_the_same_files(cli, tmp_path, monkeypatch, window, spool):
    # Against the whole batch held (one window, no spool), the same files to the last byte,
    # whether the batch comes back in windows of 64 draws, or its table goes to temporary files.
    from flightsim import output
    from flightsim.integrate import batch as runner

    assert cli("glider", "--set", DISPERSION, "--out", "whole", "--no-plots").exit_code == 0
    monkeypatch.setattr(runner, "WINDOW_CASES", window)
    monkeypatch.setattr(output, "PARQUET_MIN_ROWS", spool)
    monkeypatch.setattr(output, "_pyarrow", lambda: None)  # CSV whatever the size: bytes to compare
    made = []
    real = output.SpooledTable.__init__
    monkeypatch.setattr(output.SpooledTable, "__init__", lambda self: made.append(1) or real(self))
    assert cli("glider", "--set", DISPERSION, "--out", "cut", "--no-plots").exit_code == 0
    assert len(made) == (spool <= 300)
    for name in ("dispersion.csv", "timeseries.csv"):
        assert (tmp_path / "cut" / name).read_bytes() == (tmp_path / "whole" / name).read_bytes()
    whole, cut = (json.loads((tmp_path / f / "summary.json").read_text()) for f in ("whole", "cut"))
    for part in (whole, cut):
        part["solver"].pop("wall_time_s")
    assert cut == whole
