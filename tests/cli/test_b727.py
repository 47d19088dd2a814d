"""`flightsim b727` as a user meets it: the answer, the output contract, flags and bad input."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from flightsim.models import columns
from flightsim.models.b727 import equations as model
from tests.conftest import CONFIGS, files_under
from tests.references import ref

COLUMNS = "t_s,u_ftps,alpha_rad,q_radps,p_radps,r_radps,beta_rad,theta_rad,phi_rad,psi_rad,x_ft,y_ft,h_ft"
FIGURES = [  # of a longitudinal flight: no ground track, it stays on track (issue 13)
    "angles_rates_vs_time.png",
    "displacements_vs_time.png",
    "range_vs_altitude.png",
]


MODE_KEYS = {"name", "eigenvalue_re", "eigenvalue_im", "wn_radps", "zeta", "period_s", "t_half_s"}


def summary(folder):
    return json.loads((folder / "summary.json").read_text())


def test_case_a_answers_and_writes_the_contract(cli, tmp_path):
    result = cli("b727", "--alpha0", "0.1")
    assert result.exit_code == 0, result.output
    out = tmp_path / "out" / "b727_alpha"  # the scenario: the source's case (a)
    assert "from trim perturbed by alpha_rad = 0.1, no control input, over 10 s" in result.stdout
    x, h = ref("b727.alpha.final.x_ft").value, ref("b727.alpha.final.h_ft").value
    below = 27_000.0 - h  # trim altitude h0
    assert (
        f"{x:,.1f} ft downrange and on track, at h = {h:,.1f} ft ({below:.1f} ft below trim)" in result.stdout
    )
    assert "heading psi = 0.0000 rad" in result.stdout
    for name in ("short_period", "phugoid", "dutch_roll", "roll_subsidence", "spiral"):
        assert name in result.stdout
    assert files_under(out) == sorted([*FIGURES, "summary.json", "timeseries.csv"])
    header = (out / "timeseries.csv").read_text().splitlines()[0]
    assert header.startswith(COLUMNS + ",")
    assert header.split(",")[13:] == ["elevator_rad", "throttle", "aileron_rad", "rudder_rad"]
    data = np.genfromtxt(out / "timeseries.csv", delimiter=",", names=True)
    results = summary(out)["results"]
    final = results["final"]
    assert set(COLUMNS.split(",")) <= set(final)
    for name in columns(model.STATES):
        assert final[name] == pytest.approx(data[name][-1], rel=1e-14, abs=1e-300), name
    assert final["t_s"] == 10.0 and data["t_s"][0] == 0.0 and np.allclose(np.diff(data["t_s"]), 0.05)
    for name in ("u_ftps", "x_ft", "h_ft"):
        assert final[name] == ref(f"b727.alpha.final.{name}").approx(), name
    assert [m["name"] for m in results["modes"]] == [
        "short_period",
        "phugoid",
        "dutch_roll",
        "roll_subsidence",
        "spiral",
    ]
    for mode in results["modes"]:
        assert set(mode) >= MODE_KEYS
    assert results["neutral_states"] == ["psi_rad", "x_ft", "y_ft", "h_ft"]
    assert summary(out)["case"]["initial"]["alpha_rad"] == 0.1


def test_beta0_alone_is_case_b_over_its_1500_s(cli, tmp_path):
    result = cli("b727", "--beta0", "0.1", "--no-plots")
    assert result.exit_code == 0, result.output
    final = summary(tmp_path / "out" / "b727_beta")["results"]["final"]
    assert final["t_s"] == 1500.0
    assert final["psi_rad"] == ref("b727.beta.final.psi_rad").approx()
    assert final["y_ft"] == ref("b727.beta.final.y_ft").approx()
    y, psi = ref("b727.beta.final.y_ft").value, ref("b727.beta.final.psi_rad").value
    assert f"{-y:,.1f} ft to the left" in result.stdout and f"({math.degrees(psi):.2f} deg)" in result.stdout


def test_a_flight_in_trim_draws_its_figures_of_zero_perturbations(cli, tmp_path):
    # No initial perturbation and no input: every state of the attitude figure stays at zero.
    result = cli("b727", "--t-final", "2")
    assert result.exit_code == 0, result.output
    assert "longitudinal: none, every state stays exactly at trim" in result.stdout
    written = files_under(tmp_path / "out")
    assert all(any(path.endswith(figure) for path in written) for figure in FIGURES), written


def test_a_sweep_of_the_altitude_the_case_leaves_at_trim_draws_its_map(cli, tmp_path):
    # initial.h_ft is null (the trim altitude): the map has no marker of the case's own values.
    sweep = "sweep={initial.h_ft: [26000, 28000], alpha_rad: [0.0, 0.01], result: final_h_ft}"
    result = cli("b727", "--set", sweep, "--set", "simulation.t_final=2")
    assert result.exit_code == 0, result.output
    assert [p for p in files_under(tmp_path / "out") if p.endswith(".png")] == ["b727/final_h_ft_sweep.png"]


def test_t_final_and_config_keep_their_span(cli, tmp_path):
    assert cli("b727", "--beta0", "0.1", "--t-final", "20", "--no-plots").exit_code == 0
    assert summary(tmp_path / "out" / "b727_beta")["results"]["final"]["t_s"] == 20.0
    result = cli("b727", "--config", CONFIGS / "b727_alpha.yaml", "--beta0", "0.01", "--no-plots")
    assert result.exit_code == 1  # the file's checks are for case (a): a sideslip breaks them
    assert "FAIL  expect `final.y_ft`" in result.stdout
    case = summary(tmp_path / "out" / "b727_alpha")["case"]
    assert case["simulation"]["t_final"] == 10.0 and case["initial"]["beta_rad"] == 0.01
    assert cli("b727", "--beta0", "0.1", "--set", "simulation={t_final: 3}", "--no-plots").exit_code == 0
    assert summary(tmp_path / "out" / "b727_beta")["results"]["final"]["t_s"] == 3.0


def test_any_initial_state_and_input_from_the_command_line(cli, tmp_path):
    result = cli(
        "b727",
        "--initial",
        "theta_rad=0.05",
        "--initial",
        "h_ft=30000",
        "--input",
        "elevator_rad={kind: step, amplitude: -0.01, start: 1}",
        "--input",
        "throttle=2",
        "--set",
        "parameters.u0_ftps=800",
        "--no-plots",
    )
    assert result.exit_code == 0, result.output
    assert "elevator step to -0.01 rad at 1 s; throttle held at 2" in result.stdout
    case = summary(tmp_path / "out" / "b727")["case"]
    assert case["initial"]["theta_rad"] == 0.05 and case["initial"]["h_ft"] == 30000.0
    assert case["inputs"]["elevator_rad"] == {"kind": "step", "amplitude": -0.01, "start": 1.0}
    assert case["inputs"]["throttle"] == 2.0 and case["parameters"]["u0_ftps"] == 800.0
    data = np.genfromtxt(tmp_path / "out" / "b727" / "timeseries.csv", delimiter=",", names=True)
    assert data["h_ft"][0] == 30000.0
    assert data["elevator_rad"][data["t_s"] == 1.0] == -0.01
    assert data["elevator_rad"][data["t_s"] == 0.95] == 0.0


def test_a_doublet_case_switches_where_it_says_and_passes_its_checks(cli, tmp_path):
    result = cli("run", CONFIGS / "b727_elevator_doublet.yaml")
    assert result.exit_code == 0, result.output
    out = tmp_path / "out" / "b727_elevator_doublet"
    data = np.genfromtxt(out / "timeseries.csv", delimiter=",", names=True)
    at = dict(zip(np.round(data["t_s"], 9), data["elevator_rad"], strict=True))
    assert (at[0.95], at[1.0], at[1.95], at[2.0], at[2.95], at[3.0]) == (0.0, 0.01, 0.01, -0.01, -0.01, 0.0)
    assert files_under(out) == sorted([*FIGURES, "summary.json", "timeseries.csv"])


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("--t-final", "-1"), "option --t-final: `simulation.t_final` must be > 0, got -1."),
        (("--t-final", "abc"), "'abc' is not a valid float"),
        (("--initial", "theta_rad=1.5708"), "option --initial theta_rad: `initial.theta_rad` must be within"),
        (
            ("--alpha0", "2"),
            "option --alpha0: `initial.alpha_rad` must be within +-1.48353 rad (85 deg), got 2",
        ),
        (
            ("--initial", "thta_rad=0.1"),
            "`initial.thta_rad` is not a known key; did you mean `initial.theta_rad`?",
        ),
        (("--initial", "u_ftps=-900"), "`initial.u_ftps` must be > -u0 = -832"),
        (("--initial", "theta_rad"), "expected KEY=VALUE, for example theta_rad=0.05"),
        (
            ("--input", "elevator=0.01"),
            "`inputs.elevator` is not a known key; did you mean `inputs.elevator_rad`?",
        ),
        (("--input", "delta_theta=0.01"), "flightsim calls this control `elevator_rad`"),
        (("--input", "rudder_rad=full"), "`inputs.rudder_rad` must be a number (held constant) or a mapping"),
        (
            ("--input", "elevator_rad={kind: doublet, amplitude: 0.01, start: 1}"),
            "option --input elevator_rad: `inputs.elevator_rad.duration` is missing.",
        ),
        (("--alpha0", "0.1", "--initial", "alpha_rad=0.2"), "--alpha0 and --initial alpha_rad both set"),
        (("--set", "parameters.u0_ftps=0"), "`parameters.u0_ftps` must be > 0, got 0"),
        (("--set", "simulation.method=Euler"), "`simulation.method` must be one of"),
    ],
)
def test_bad_options_exit_2_and_write_nothing(cli, tmp_path, args, message):
    result = cli("b727", *args)
    assert result.exit_code == 2, result.output
    assert message in result.stderr
    assert "Traceback" not in result.output
    assert files_under(tmp_path) == []


BAD_CASES = [
    (
        "inputs: {elevator_rad: {kind: pulse, amplitude: 0.01, start: 1}}\n",
        "`inputs.elevator_rad.duration` is missing",
    ),
    (
        "inputs: {elevator_rad: {kind: sine, amplitude: 0.01}}\n",
        "`inputs.elevator_rad.kind` is the string 'sine'",
    ),
    (
        "inputs: {rudder_rad: {kind: table, points: [[0, 0], [0, 1]]}}\n",
        "`inputs.rudder_rad.points.1` has t = 0 s",
    ),
    ("inputs: {ailerons: 0.1}\n", "`inputs.ailerons` is not a known key; did you mean `inputs.aileron_rad`?"),
    ("inputs: [0.1]\n", "`inputs` must be a mapping of controls to schedules, got a list"),
    (
        "initial: {theta_rad: 1.5708}\n",
        "`initial.theta_rad` must be within +-1.48353 rad (85 deg), got 1.5708",
    ),
    ("initial: {beta: 0.1}\n", "`initial.beta` is not a known key; did you mean `initial.beta_rad`?"),
    ("parameters: {u_alpha: .inf}\n", "`parameters.u_alpha` must be a finite number"),
    ("expect: {modes.dutch_rol.zeta: 0.5}\n", "`expect.modes.dutch_rol.zeta` names no result"),
    # A pitch command is a theta the loop flies to: held to the initial theta's 85 deg.
    (
        "autopilot: {pitch: {enabled: true, command: 100}}\n",
        "`autopilot.pitch.command` must be within +-1.48353 rad (85 deg), got 100 (5729.58 deg)",
    ),
    (
        "autopilot: {pitch: {enabled: true, command: {kind: step, amplitude: -1.6, start: 1}}}\n",
        "`autopilot.pitch.command.amplitude` must be within +-1.48353 rad (85 deg), got -1.6",
    ),
    (
        "autopilot: {pitch: {enabled: true, command: {kind: table, points: [[0, 0], [5, 0.1], [9, 2]]}}}\n",
        "`autopilot.pitch.command.points.2` must be within +-1.48353 rad (85 deg), got 2",
    ),
]


def test_check_refuses_a_pitch_command_the_run_cannot_fly(cli, tmp_path):
    """Before, `check` passed it and the run stopped with exit 3 at a pitch angle of 89 deg."""
    case = tmp_path / "thc2.yaml"
    case.write_text("model: b727\nautopilot:\n  pitch: {enabled: true, command: 100}\n")
    result = cli("check", case)
    assert result.exit_code == 2, result.output
    assert "thc2.yaml: `autopilot.pitch.command` must be within +-1.48353 rad (85 deg)" in result.stderr


@pytest.mark.parametrize(("text", "message"), BAD_CASES)
@pytest.mark.parametrize("command", ["b727", "run"])
def test_bad_b727_case_exits_2_names_the_key_and_writes_nothing(cli, tmp_path, text, message, command):
    case = tmp_path / "bad.yaml"
    case.write_text("model: b727\n" + text)
    result = cli(*(("b727", "--config", case) if command == "b727" else ("run", case)))
    assert result.exit_code == 2, result.output
    assert "bad.yaml" in result.stderr and message in result.stderr
    written = [f for f in files_under(tmp_path) if f != "bad.yaml"]
    # `run` writes its index and report on every run (for CI), no case folder
    assert written == [] or (command == "run" and written == ["out/index.json", "out/report.html"])


def test_a_glider_case_given_to_b727_is_refused(cli, tmp_path):
    result = cli("b727", "--config", CONFIGS / "glider.yaml")
    assert result.exit_code == 2
    assert "`model` is 'glider', but this is `flightsim b727`" in result.stderr
    assert "flightsim run" in result.stderr and files_under(tmp_path) == []


def test_numerical_failure_exits_3(cli, tmp_path):
    result = cli("b727", "--initial", "theta_rad=1.0", "--initial", "q_radps=3")
    assert result.exit_code == 3
    assert "numerical failure" in result.stderr and "pitch angle reached 89 deg" in result.stderr
    assert files_under(tmp_path) == []


def test_a_rerun_into_an_existing_folder_replaces_the_earlier_run_whole(cli, tmp_path):
    out = tmp_path / "out" / "b727_beta"
    out.mkdir(parents=True)
    (out / "notes.txt").write_text("mine")
    assert cli("b727", "--beta0", "0.1", "--t-final", "5").exit_code == 0
    result = cli("b727", "--beta0", "0.05", "--t-final", "5", "--no-plots")
    assert result.exit_code == 0
    assert "Removed what the previous run there left: angles_rates_vs_time.png" in result.stdout
    assert files_under(out) == ["notes.txt", "summary.json", "timeseries.csv"]  # not the user's file
    assert summary(out)["case"]["initial"]["beta_rad"] == 0.05


def test_default_runs_of_different_scenarios_never_share_a_folder(cli, tmp_path):
    assert cli("b727", "--alpha0", "0.1").exit_code == 0
    result = cli("b727", "--beta0", "0.1", "--t-final", "5")
    assert result.exit_code == 0 and "Removed" not in result.stdout
    assert "Wrote out/b727_beta/" in result.stdout
    assert summary(tmp_path / "out" / "b727_alpha")["case"]["initial"]["alpha_rad"] == 0.1  # case (a) kept
    assert "angles_rates_vs_time.png" in files_under(tmp_path / "out" / "b727_alpha")
    assert summary(tmp_path / "out" / "b727_beta")["case"]["initial"]["beta_rad"] == 0.1


def test_help_lists_the_command_and_its_options(cli):
    assert "b727" in cli("--help").stdout
    text = cli("b727", "--help").stdout
    for option in ("--alpha0", "--beta0", "--t-final", "--initial", "--input", "--config", "--set", "--out"):
        assert option in text


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (
            ["--tf", "elevator_rad:psi_rad"],
            "Error: option --tf: `linearize.transfer_functions` elevator_rad:psi_rad",
        ),
        (
            ["--set", "trim.enabled=true", "--set", "trim.u_ftps=-832"],
            "Error: option --set trim.u_ftps: `trim.u_ftps` must be > -u0 = -832, got -832.",
        ),
    ],
)
def test_a_key_refused_once_the_case_is_built_names_the_option_that_set_it(cli, tmp_path, args, words):
    """Refusals found as the run starts (a transfer function the linear model has not, a trim speed
    the aircraft cannot fly) said "the command line:"; they name the option, as load-time ones do."""
    result = cli("b727", *args, "--out", "bad")
    assert result.exit_code == 2, result.output
    assert result.stderr.startswith(words) and result.stderr.count("\n") == 1
    assert not (tmp_path / "bad").exists()


def test_a_set_that_steps_into_a_list_names_its_option_and_says_to_set_the_list(cli, tmp_path):
    (tmp_path / "tab.yaml").write_text(
        "model: b727\ninputs:\n  rudder_rad: {kind: table, points: [[0, 0], [1, 0.02], [2, 0]]}\n"
    )
    result = cli("b727", "--config", "tab.yaml", "--set", "inputs.rudder_rad.points.1.1=0.05", "--out", "bad")
    assert result.exit_code == 2, result.output
    assert result.stderr == (
        "Error: option --set inputs.rudder_rad.points.1.1: `inputs.rudder_rad.points` holds no keys to "
        "set (it is a list: set the whole list).\n"
    )
    assert not (tmp_path / "bad").exists()


@pytest.mark.parametrize("command", [3.2, -3.5, 6.3])
def test_a_heading_command_beyond_pi_turns_the_short_way_in_both_loops(cli, tmp_path, command):
    """3.2 rad from psi = 0 is 3.2 - 2 pi: the hold turns left by 3.08 rad, in the nonlinear flight
    and in the linear loop alike, and is measured against that command, not 2 pi away from it."""
    result = cli(
        "b727", "--autopilot", "heading", "--set", f"autopilot.heading.command={command}", "--no-plots"
    )
    assert result.exit_code == 0, result.output
    out = tmp_path / "out" / "b727_heading_hold"
    heading = json.loads((out / "summary.json").read_text())["results"]["autopilot"]["heading"]
    short = command - 2 * np.pi * round(command / (2 * np.pi))
    data = np.genfromtxt(out / "timeseries.csv", delimiter=",", names=True)
    assert data["psi_command_rad"][-1] == pytest.approx(short, abs=1e-12)
    for psi, run in ((data["psi_rad"], "nonlinear"), (data["linear_psi_rad"], "linear")):
        assert psi[-1] == pytest.approx(short, abs=1e-3)
        assert abs(heading[run]["final_error"]) < 1e-3 and heading[run]["settling_time_s"] is not None
        assert np.max(np.abs(psi)) < np.pi  # the long way would pass +-pi
