"""Autopilots flown in the B727's 6-DOF equations: limits, anti-windup, linear agreement, contracts."""

from __future__ import annotations

import csv
import dataclasses
import json
import os

import numpy as np
import pytest

import flightsim
from flightsim.analysis import tracking
from flightsim.cases import default_case
from flightsim.models import loops
from flightsim.models.b727 import autopilot as ap
from flightsim.models.b727 import case as case_module
from flightsim.models.b727 import closed_loop, linear
from flightsim.models.b727 import equations as model
from tests.conftest import CONFIGS

P = model.B727Params()


def case_with(**keys):
    return default_case("b727", {"simulation.method": "LSODA", **keys})


def columns(path) -> dict[str, np.ndarray]:
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return {name: np.array([float(r[k]) for r in rows[1:]]) for k, name in enumerate(rows[0])}


# -- the blocks ---------------------------------------------------------------------------------
def test_the_servo_moves_at_its_rate_limit_towards_the_clipped_demand():
    a = loops.Actuator(limit_rad=0.35, rate_radps=0.5, tau_s=0.05)
    assert loops.servo_rate(a, 10.0, 0.0) == 0.5  # far demand: the rate limit
    assert loops.servo_rate(a, 0.01, 0.0) == pytest.approx(0.2)  # small: first order, 0.01 / 0.05
    assert loops.servo_rate(a, 10.0, 0.35) == 0.0  # at the deflection limit, pushed further: still
    assert loops.saturated(a, 10.0, 0.35) == 1.0 and loops.saturated(a, 0.01, 0.0) == 0.0
    assert loops.saturated(a, -0.2, 0.0) == -1.0  # the rate limit holds it: 4 rad/s wanted


def test_the_integrator_holds_only_while_the_error_pushes_into_the_limit():
    assert loops.integrator_rate(0.1, 0.1, 1.0) == 0.0
    assert loops.integrator_rate(-0.1, -0.1, 1.0) == -0.1  # the error pulls it out: integrate
    assert loops.integrator_rate(0.1, 0.1, 0.0) == 0.1


def test_tracking_metrics_of_a_sampled_first_order_step_are_the_analytic_ones():
    t = np.linspace(0.0, 20.0, 200_001)
    command = np.where(t >= 1.0, 2.0, 0.0)
    response = np.where(t >= 1.0, 2.0 * (1.0 - np.exp(-(t - 1.0))), 0.0)
    found = tracking.metrics(t, command, response)
    assert found["overshoot_pct"] == 0.0
    assert found["rise_time_s"] == pytest.approx(np.log(9.0), abs=1e-4)  # 10 % to 90 %: ln 9
    assert found["settling_time_s"] == pytest.approx(np.log(50.0), abs=1e-4)  # 2 %: ln 50
    assert found["final_error"] == pytest.approx(2.0 * np.exp(-19.0))


# -- the linear closed loop against python-control ----------------------------------------------
def test_the_linear_pitch_loop_is_the_closed_loop_python_control_builds_from_the_transfer_function():
    control = pytest.importorskip("control")
    case = case_with(
        **{
            "autopilot.pitch.enabled": True,
            "simulation.t_final": 40.0,
            "simulation.rtol": 1e-10,
            "simulation.atol": 1e-12,
            "simulation.output_step": 0.01,
            "autopilot.pitch.command": {"kind": "step", "amplitude": 0.05, "start": 0.0},
        }
    )
    _, linear_run, *_ = closed_loop.fly(case)
    a, b = linear.matrices(P)
    tf = linear.transfer_function(
        a, b, linear.INPUTS.index("elevator_rad"), linear.STATE_COLUMNS.index("theta_rad")
    )
    g = ap.PITCH_GAINS
    s = control.tf("s")
    plant = control.tf(tf["numerator"], tf["denominator"])
    pid = g.kp + g.ki / s + g.kd * g.n * s / (s + g.n)
    servo = 1 / (0.05 * s + 1)
    loop = control.feedback(-pid * servo * plant, 1)  # sign -1: the plant's DC gain is negative
    t = linear_run.t
    _, expected = control.forced_response(loop, t, 0.05 * np.ones_like(t))
    assert np.max(np.abs(linear_run["theta_rad"] - expected)) < 1e-7


def test_small_motions_of_the_nonlinear_loop_follow_the_linear_one():
    case = case_with(
        **{"autopilot.pitch.enabled": True, "autopilot.pitch.command": 1e-4, "simulation.t_final": 30.0}
    )
    nonlinear, linear_run, *_ = closed_loop.fly(case)
    assert np.max(np.abs(nonlinear["theta_rad"] - linear_run["theta_rad"])) < 1e-3 * 1e-4


def test_lsoda_and_tight_rk45_fly_the_closed_loop_alike():
    keys = {
        "autopilot.bank.enabled": True,
        "autopilot.heading.enabled": True,
        "autopilot.heading.command": {"kind": "step", "amplitude": 0.2, "start": 1.0},
        "simulation.t_final": 60.0,
        "simulation.rtol": 1e-10,
        "simulation.atol": 1e-10,
    }
    stiff, *_ = closed_loop.fly(case_with(**keys))
    explicit, *_ = closed_loop.fly(default_case("b727", {**keys, "simulation.method": "DOP853"}))
    assert np.max(np.abs(stiff["psi_rad"] - explicit["psi_rad"])) < 1e-6
    assert abs(stiff["y_ft"][-1] - explicit["y_ft"][-1]) < 1e-2


# -- limits and anti-windup ---------------------------------------------------------------------
@pytest.mark.parametrize(
    "keys, surface, limit, rate",
    [
        (
            {
                "autopilot.pitch.enabled": True,
                "autopilot.pitch.command": {"kind": "step", "amplitude": 0.3, "start": 1},
                "autopilot.pitch.elevator": {"limit_rad": 0.1, "rate_radps": 0.2},
            },
            "elevator_rad",
            0.1,
            0.2,
        ),
        (
            {
                "autopilot.bank.enabled": True,
                "autopilot.heading.enabled": True,
                "autopilot.heading.command": {"kind": "step", "amplitude": 0.5, "start": 1},
            },
            "aileron_rad",
            0.35,
            0.5,
        ),
    ],
)
def test_no_sample_exceeds_its_deflection_or_rate_limit(keys, surface, limit, rate, cli, tmp_path):
    case = case_with(**keys, **{"simulation.t_final": 60.0})
    report = flightsim.run(case)
    series = report.timeseries
    assert np.max(np.abs(series[surface])) <= limit  # every sample
    assert np.max(np.abs(series[surface])) == pytest.approx(limit)  # and it did saturate
    slopes = np.abs(np.diff(series[surface]) / np.diff(series["t_s"]))
    assert np.max(slopes) <= rate * (1 + 1e-6)


def test_anti_windup_holds_the_integrator_at_the_limit_and_cuts_the_overshoot(monkeypatch):
    keys = {
        "autopilot.pitch.enabled": True,
        "autopilot.pitch.command": {"kind": "step", "amplitude": 0.2, "start": 1},
        "autopilot.pitch.elevator": {"limit_rad": 0.02, "rate_radps": 0.5},
        "simulation.t_final": 120.0,
    }
    case = case_with(**keys)
    held = flightsim.run(case).results["autopilot"]["pitch"]["nonlinear"]
    monkeypatch.setattr(loops, "integrator_rate", lambda e, push, held: e + 0.0 * held)
    wound = flightsim.run(case).results["autopilot"]["pitch"]["nonlinear"]
    assert held["surface"]["saturated_s"] > 5.0
    assert held["overshoot_pct"] < wound["overshoot_pct"] - 5.0


# -- the loops do what they are for -------------------------------------------------------------
def test_the_yaw_damper_damps_the_dutch_roll_and_its_washout_leaves_a_steady_turn_alone():
    def dutch_roll_zeta(autopilot):
        lin = ap.ClosedLoop(P, autopilot, closed_loop.signs(P), closed_loop.linear_aircraft(P))
        poles = closed_loop.poles(lin)["lateral"]
        dutch = poles[np.argmax(np.abs(poles.imag) * (np.abs(poles.imag) > 1.0))]
        return -dutch.real / abs(dutch)

    open_loop = next(m for m in flightsim.b727().results["modes"] if m["name"] == "dutch_roll")["zeta"]
    damped = dutch_roll_zeta(ap.Autopilot(yaw_damper=ap.YawDamper(enabled=True)))
    assert damped > open_loop + 0.1
    turn = case_with(
        **{
            "autopilot.bank.enabled": True,
            "autopilot.bank.command": 0.2,
            "autopilot.yaw_damper.enabled": True,
            "simulation.t_final": 60.0,
        }
    )
    series = flightsim.run(turn).timeseries
    assert series["r_radps"][-1] > 0.005  # turning right at about g tan(phi) / U
    assert abs(series["rudder_rad"][-1]) < 0.01 * np.max(np.abs(series["rudder_rad"]))


def test_the_loops_close_with_the_sign_of_their_plants_dc_gain():
    assert closed_loop.signs(P) == {"pitch": -1, "bank": 1, "heading": 1, "yaw_damper": 1}


def test_the_shipped_gains_are_what_tune_pid_finds_on_the_aircrafts_own_plants():
    for given, wanted, gains in (
        ("elevator_rad", "theta_rad", ap.PITCH_GAINS),
        ("aileron_rad", "phi_rad", ap.BANK_GAINS),
    ):
        tuned = flightsim.tune_pid(set={"plant": {"model": "b727", "input": given, "output": wanted}})
        found = tuned.results["tuned"]["gains"]
        for key in ("kp", "ki", "kd", "n"):
            assert found[key] == pytest.approx(getattr(gains, key), rel=1e-6, abs=1e-9), (given, key)


# -- the shipped cases and the command line -----------------------------------------------------
def test_the_shipped_autopilot_cases_pass_their_checks(cli, tmp_path):
    result = cli(
        "run", CONFIGS / "b727_pitch_hold.yaml", CONFIGS / "b727_beta_autopilot.yaml", "--out", "runs"
    )
    assert result.exit_code == 0, result.output
    assert "PASS b727_pitch_hold" in result.stdout and "PASS b727_beta_autopilot" in result.stdout
    summary = json.loads((tmp_path / "runs" / "b727_beta_autopilot" / "summary.json").read_text())
    assert abs(summary["results"]["final"]["y_ft"]) < 5000  # 492,443 ft without the loops
    files = summary["files"]
    assert "autopilot_bank.png" in files and "autopilot_heading.png" in files


def test_the_command_line_engages_the_bundled_loops(cli, tmp_path):
    pitch = cli("b727", "--autopilot", "pitch", "--no-plots", "--out", "p")
    assert pitch.exit_code == 0, pitch.output
    assert "with the pitch hold (theta_c step to 0.05 rad at 1 s) engaged, over 150 s" in pitch.stdout
    series = columns(tmp_path / "p" / "timeseries.csv")
    assert list(series) == [
        "t_s",
        *(s.column for s in model.STATES),
        *("elevator_rad", "throttle", "aileron_rad", "rudder_rad"),
        *("theta_command_rad", "elevator_command_rad", "linear_theta_rad", "linear_elevator_rad"),
    ]
    held = cli("b727", "--theta-command", "0.02", "--no-plots", "--out", "t")
    assert held.exit_code == 0, held.output
    assert "theta_c held at 0.02 rad" in held.stdout
    heading = cli("b727", "--beta0", "0.1", "--autopilot", "heading", "--out", "h")
    assert heading.exit_code == 0, heading.output
    assert (
        "with the bank hold (its command the heading hold's) and heading hold (psi_c held at 0 rad) engaged"
        in heading.stdout
    )
    assert (tmp_path / "h" / "autopilot_heading.png").is_file()


@pytest.mark.parametrize(
    "setting, words",
    [
        (
            "autopilot.pitch.gains.kp=20",
            "the pitch hold is unstable: the linear closed loop has a pole at +0.6932 +- 7.104j rad/s; in",
        ),
        (
            "autopilot.pitch.elevator.limit_rad=0",
            "the pitch hold cannot move the elevator: its deflection limit is 0 rad",
        ),
    ],
)
def test_a_broken_loop_fails_the_run_naming_the_loop(setting, words, cli, tmp_path):
    result = cli(
        "b727", "--autopilot", "pitch", "--set", setting, "--set", "simulation.t_final=20", "--no-plots"
    )
    assert result.exit_code in (1, 3), result.output
    assert words in result.output
    assert "Traceback" not in result.output


@pytest.mark.parametrize(
    "setting, words",
    [
        ("autopilot.pitch.gains.kp=-1", "`autopilot.pitch.gains.kp` must be >= 0, got -1"),
        ("autopilot.heading.enabled=true", "`autopilot.heading.enabled` needs the bank hold"),
        ("inputs.elevator_rad=0.01", "`inputs.elevator_rad` is driven by the autopilot's pitch loop"),
        ("autopilot.pich.enabled=true", "did you mean `autopilot.pitch`?"),
        ("autopilot.pitch.command={kind: ramp}", "`autopilot.pitch.command.kind`"),
        ("autopilot.pitch.elevator.tau_s=0", "`autopilot.pitch.elevator.tau_s` must be > 0"),
    ],
)
def test_bad_autopilot_input_exits_2_naming_the_key_and_writes_nothing(setting, words, cli, tmp_path):
    args = ["--autopilot", "pitch"] if not setting.startswith("autopilot.heading") else []
    result = cli("b727", *args, "--set", setting, "--out", "bad")
    assert result.exit_code == 2, result.output
    assert words in result.stderr
    assert not (tmp_path / "bad").exists()


def test_the_closed_loop_states_follow_the_aircrafts_in_one_state_vector():
    autopilot = ap.Autopilot(pitch=ap.PitchHold(enabled=True), yaw_damper=ap.YawDamper(enabled=True))
    names = [s.column for s in ap.controller_states(autopilot)]
    assert names == [
        "pitch_integral_rad_s",
        "pitch_filter_rad",
        "elevator_rad_servo",
        "yaw_damper_washout_radps",
        "rudder_rad_servo",
    ]
    closed = ap.ClosedLoop(P, autopilot, closed_loop.signs(P))
    y = np.concatenate([model.trim_state(P), np.zeros(5)])
    assert ap.closed_loop_rhs(0.0, y, closed, model.NO_INPUTS).shape == (17,)
    assert dataclasses.is_dataclass(closed)


def test_the_derivative_on_the_measurement_keeps_the_poles_and_drops_the_kick():
    def loop(derivative):
        gains = dataclasses.replace(ap.PITCH_GAINS, derivative=derivative)
        autopilot = ap.Autopilot(pitch=ap.PitchHold(enabled=True, gains=gains))
        return ap.ClosedLoop(P, autopilot, closed_loop.signs(P), closed_loop.linear_aircraft(P))

    on_error, on_measurement = (
        np.sort_complex(closed_loop.poles(loop(d))["longitudinal"]) for d in ("error", "measurement")
    )
    np.testing.assert_allclose(on_error, on_measurement, rtol=1e-9)
    step = {"autopilot.pitch.enabled": True, "autopilot.pitch.command": 0.05, "simulation.t_final": 5.0}
    kicked = flightsim.run(case_with(**step)).timeseries["elevator_command_rad"][0]
    smooth = flightsim.run(case_with(**step, **{"autopilot.pitch.gains.derivative": "measurement"}))
    g = ap.PITCH_GAINS
    assert kicked == pytest.approx(-(g.kp + g.kd * g.n) * 0.05, rel=1e-12)  # kp e + kd n e at t = 0
    assert smooth.timeseries["elevator_command_rad"][0] == pytest.approx(-g.kp * 0.05, rel=1e-12)


def test_the_api_engages_the_loops_as_the_command_line_does():
    held = flightsim.b727(theta_command=0.02, t_final=20.0)
    assert held.case.autopilot.engaged == ("pitch",) and held.case.simulation.method == "LSODA"
    assert held.timeseries["theta_command_rad"][0] == 0.02
    with pytest.raises(ValueError, match="`autopilot` must be one of 'pitch', 'heading', got 'roll'"):
        flightsim.b727(autopilot="roll")


def test_gains_are_taken_from_a_tune_pid_run(cli, tmp_path):
    plant = [
        "--set",
        "plant.model=b727",
        "--set",
        "plant.input=elevator_rad",
        "--set",
        "plant.output=theta_rad",
    ]
    tuned = cli("tune-pid", *plant, "--no-plots", "--out", "tp")
    assert tuned.exit_code == 1  # the specification cannot be met; the best compromise is tuned
    gains = json.loads((tmp_path / "tp" / "summary.json").read_text())["results"]["tuned"]["gains"]
    case = flightsim.load(
        {"model": "b727", "autopilot": {"pitch": {"enabled": True, "gains": {"from": "tp/summary.json"}}}}
    )
    got = case.autopilot.pitch.gains
    assert (got.kp, got.ki, got.kd, got.n) == (gains["kp"], gains["ki"], gains["kd"], gains["n"])


@pytest.mark.parametrize(
    "content, words",
    [
        (None, "`autopilot.pitch.gains.from` cannot read missing.json: No such file or directory"),
        ("not json", "`autopilot.pitch.gains.from` names summary.json, which is not JSON"),
        ('{"results": {"meets_spec": true}}', "which is not the summary.json of a tune-pid run"),
        (
            '{"results": {"plant": {"model": "b727", "input": "aileron_rad", "output": "phi_rad"}}}',
            "names gains tuned on phi_rad / aileron_rad of b727; the pitch hold needs them tuned on "
            "plant: {model: b727, input: elevator_rad, output: theta_rad}",
        ),
    ],
)
def test_gains_from_anything_but_the_loops_own_tune_pid_run_are_refused(content, words, cli, tmp_path):
    name = "missing.json" if content is None else "summary.json"
    if content is not None:
        (tmp_path / name).write_text(content)
    result = cli(
        "b727", "--autopilot", "pitch", "--set", f"autopilot.pitch.gains.from={name}", "--out", "bad"
    )
    assert result.exit_code == 2, result.output
    assert words in result.stderr
    assert not (tmp_path / "bad").exists()


def test_gains_written_in_part_keep_the_loops_own_defaults():
    case = flightsim.load({"model": "b727", "autopilot": {"pitch": {"enabled": True, "gains": {"kp": 2.0}}}})
    assert case.autopilot.pitch.gains == dataclasses.replace(ap.PITCH_GAINS, kp=2.0)
    bank = flightsim.load({"model": "b727", "autopilot": {"bank": {"gains": {"derivative": "measurement"}}}})
    assert bank.autopilot.bank.gains == dataclasses.replace(ap.BANK_GAINS, derivative="measurement")


@pytest.mark.parametrize("source", ["/dev/zero", "fifo", "big.json"])
def test_gains_from_a_device_a_pipe_or_a_huge_file_are_refused_without_reading_on(source, cli, tmp_path):
    """`/dev/zero` has no size to check and no end: read whole, it filled the machine's memory;
    a FIFO with no writer blocked the run. Neither is a summary.json, and a file is read no further
    than its limit."""
    if source == "fifo":
        os.mkfifo(tmp_path / source)
    elif source == "big.json":
        (tmp_path / source).write_text(" " * (case_module.MAX_SUMMARY_BYTES + 1))
    result = cli(
        "b727", "--autopilot", "pitch", "--set", f"autopilot.pitch.gains.from={source}", "--out", "bad"
    )
    assert result.exit_code == 2, result.output
    words = "over" if source == "big.json" else "which is not a file (a tune-pid summary.json)"
    assert f"`autopilot.pitch.gains.from` names {source}" in result.stderr and words in result.stderr
    assert not (tmp_path / "bad").exists()
