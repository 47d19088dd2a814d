"""Budgets and guards (flightsim/limits.py and its users): every example of issue 11's fuzzing
campaign is refused cleanly (exit 2), stopped as a numerical failure (exit 3), or runs."""

from __future__ import annotations

import numpy as np
import pytest

from flightsim.cases import Simulation
from flightsim.cases.ensembles import Axis
from flightsim.cases.yamlsafe import MAX_BYTES, parse_yaml, read_yaml
from flightsim.errors import CaseError, IntegrationError
from flightsim.integrate import Settings, pace, simulate
from flightsim.limits import MAX_STEPS
from flightsim.schema import Invalid, describe
from tests.conftest import files_under


def clean(result, code: int) -> str:
    """stderr of ``result``, checked: exit ``code``, no traceback, at most three lines (click's
    usage and hint, and the error)."""
    assert result.exit_code == code, (result.stdout, result.stderr)
    assert "Traceback" not in result.stderr
    assert len([line for line in result.stderr.splitlines() if line.strip()]) <= 3, result.stderr
    return result.stderr


@pytest.mark.parametrize("char", ["\0", "\x1b", "\x7f", "\x9b", "\ufffe"])
def test_control_characters_are_refused_with_their_line(char):
    with pytest.raises(CaseError, match=r"x\.yaml: holds the control character .* \(line 2\)"):
        parse_yaml(f"model: m\nname: a{char}\n", source="x.yaml")


def test_tabs_and_newlines_are_text():
    assert parse_yaml("a: 'x\ty'\r\nb: 2\n") == {"a": "x\ty", "b": 2}


def test_an_endless_file_is_refused_after_max_bytes():
    with pytest.raises(CaseError, match=f"is over {MAX_BYTES:,} bytes"):
        read_yaml("/dev/zero")


def test_an_integer_too_long_for_python_is_refused():
    with pytest.raises(CaseError, match="an integer of over 4,300 digits"):
        parse_yaml("a: " + "1" * 4400)


def test_a_timestamp_out_of_range_is_refused():
    with pytest.raises(CaseError, match="holds a value that cannot be read"):
        parse_yaml("a: 2024-13-40")


def test_an_integer_too_big_for_a_float_names_its_size(cli):
    stderr = clean(cli("glider", "--set", "parameters.cl=1" + "0" * 400), 2)
    assert "`parameters.cl` must be a finite number, got an integer of about 400 digits" in stderr


def test_a_long_value_is_echoed_cut():
    text = describe("a" * 200_000)
    assert len(text) < 120 and "200,000 characters" in text


def test_a_sweep_whose_count_overflows_is_refused():
    with pytest.raises(Invalid, match=r"`step` gives more than 1e308 cases"):
        Axis.from_range(0.0, 1.0, 5e-324)


def test_a_max_step_over_the_step_budget_is_refused_before_the_run():
    with pytest.raises(Invalid, match=r"`max_step` gives at least .* steps") as err:
        Simulation(t_final=600.0, max_step=600.0 / MAX_STEPS / 2)
    assert err.value.key == "max_step"
    Simulation(t_final=600.0, max_step=600.0 / MAX_STEPS)  # the budget itself is allowed


def test_an_impossible_gravity_is_a_numerical_failure_not_a_touchdown_at_t_0(cli, tmp_path):
    stderr = clean(cli("glider", "--set", "parameters.g_ftps2=1e300"), 3)
    assert "grew beyond 1e+150 (overflow)" in stderr
    assert files_under(tmp_path) == []


def test_an_overflowing_derivative_stops_the_runner():
    with pytest.raises(IntegrationError, match="the derivative of `x` grew beyond 1e\\+150"):
        simulate(lambda t, y, p: np.array([1e200]), [0.0], None, Settings(1.0, 0.1), names=("x",))


def test_the_wall_time_guard_stops_a_slow_case():
    def slow(t, y, p):
        import time

        time.sleep(1e-3)
        return -1e4 * y  # stiff: RK45 crawls

    with pytest.raises(
        IntegrationError, match=r"ran longer than 0.2 s of wall time \(simulation.max_wall_time_s\)"
    ):
        simulate(slow, [1.0], None, Settings(100.0, 1.0, max_wall_time_s=0.2), names=("x",))


@pytest.mark.parametrize("setting", ["parameters.cd0=1e6", "parameters.k_aero_per_ft=1e10"])
def test_a_stiff_glider_stops_after_two_pace_windows(cli, tmp_path, broken_rhs, setting):
    # Drag relaxes the speed within milliseconds: RK45's steps are held to its stability limit
    # and would need 1e7 (cd0) to 6e9 (k_aero) evaluations to reach t_final = 3600 s.
    from flightsim import models

    rhs, calls = models.get("glider").ode.rhs, []

    def counted(t, y, p):
        calls.append(None)
        return rhs(t, y, p)

    broken_rhs("glider", counted)
    stderr = clean(cli("glider", "--set", setting), 3)
    assert "the last 50,000 evaluations advanced t by " in stderr
    assert "reaching t_final = 3600 s takes about " in stderr
    assert "over the 5,000,000 a case may take (stiff? simulation.method: Radau" in stderr
    assert len(calls) == 2 * pace.WINDOW - 1  # stopped by its evaluations, not by the clock
    assert files_under(tmp_path) == []


def test_the_stiff_glider_runs_with_the_method_the_message_suggests(cli):
    stdout = cli("glider", "--set", "parameters.cd0=1e6", "--set", "simulation.method=Radau", "--no-plots")
    assert stdout.exit_code == 0, stdout.stderr
    assert "still airborne at t = 3600 s" in stdout.stdout


def test_zero_atol_with_a_zero_state_says_why_not_t_nan(cli):
    stderr = clean(cli("glider", "--set", "simulation.rtol=1e-13", "--set", "simulation.atol=0"), 3)
    assert "nan" not in stderr and "atol" in stderr


@pytest.mark.parametrize(
    "args",
    [
        ("glider", "--set", "parameters.cl=0.5", "--cl", "0.6"),
        ("glider", "--set", "parameters.cl=0.5", "--set", "parameters.cl=0.6"),
        ("b727", "--initial", "h_ft=1", "--initial", "h_ft=2"),
        ("b727", "--input", "elevator_rad=0.01", "--input", "elevator_rad=0.02"),
        ("b727", "--alpha0", "0.1", "--initial", "alpha_rad=0.2"),
    ],
)
def test_two_options_for_one_key_are_refused(cli, tmp_path, args):
    assert " both set `" in clean(cli(*args), 2)
    assert files_under(tmp_path) == []


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (("b727", "--alpha0", "0.02", "--set", "initial={alpha_rad: 0.01}"), "--alpha0 and --set initial"),
        (
            ("b727", "--set", "inputs={elevator_rad: 0.01}", "--input", "elevator_rad=0.02"),
            "--input elevator_rad and --set inputs",
        ),
        (
            ("glider", "--set", "simulation={t_final: 5}", "--set", "simulation.t_final=6"),
            "--set simulation and",
        ),
    ],
)
def test_a_block_and_a_key_inside_it_are_refused_as_two_options_for_one_key(cli, tmp_path, args, words):
    """Before, the block won (or the last option did), silently."""
    stderr = clean(cli(*args), 2)
    assert words in stderr and " both set `" in stderr
    assert files_under(tmp_path) == []


@pytest.mark.parametrize(
    ("setting", "key"),
    [
        ("response.output_step=1e-9", "response.output_step"),
        ("specification.tau_s=1e6", "specification.tau_s"),
        ("specification.max_overshoot_pct=99.999", "specification.max_overshoot_pct"),
    ],
)
def test_a_response_grid_over_the_row_budget_is_refused_before_the_run(cli, tmp_path, setting, key):
    stderr = clean(cli("tune-pid", "--no-tune", "--no-plots", "--set", setting), 2)
    assert f"`{key}` gives a reference response of at least" in stderr
    assert "set `response.t_final` or a larger `response.output_step`" in stderr
    assert files_under(tmp_path) == []


def test_a_reference_model_too_fast_for_double_precision_is_a_numerical_failure(cli, tmp_path):
    stderr = clean(cli("tune-pid", "--no-tune", "--no-plots", "--set", "specification.tau_s=1e-6"), 3)
    assert "the Lyapunov solution lost its precision" in stderr
    assert files_under(tmp_path) == []


@pytest.mark.parametrize("tau", ["1e-160", "5e-324"])
def test_a_reference_model_beyond_the_floats_is_a_numerical_failure_too(cli, tmp_path, tau):
    """wn = 1/tau overflows wn**2 (an OverflowError traceback before) or wn itself."""
    stderr = clean(cli("tune-pid", "--no-tune", "--no-plots", "--set", f"specification.tau_s={tau}"), 3)
    assert "came out nan (reference) and nan (mismatch): the Lyapunov solution lost its precision" in stderr
    assert files_under(tmp_path) == []


def test_a_tune_over_the_evaluation_budget_is_refused_before_the_run(cli, tmp_path):
    stderr = clean(cli("tune-pid", "--set", "tuning.starts=100", "--set", "tuning.max_evaluations=100000"), 2)
    assert "`tuning.max_evaluations` gives up to 10,100,000 closed-loop evaluations over 101 starts" in stderr
    assert files_under(tmp_path) == []


@pytest.mark.parametrize("t_final", [1.0, 10.0, 600.0, 1500.0, 3600.0, 12345.678, 1e5])
@pytest.mark.parametrize("key", ["max_step", "output_step"])
def test_the_smallest_step_a_refusal_names_is_allowed(t_final, key):
    import re

    with pytest.raises(Invalid) as err:
        Simulation(t_final=t_final, **{key: t_final * 1e-9})
    smallest = float(re.search(rf"so {key} must be >= (\S+) s", str(err.value)).group(1))
    Simulation(t_final=t_final, **{key: smallest})  # what the message names runs
    with pytest.raises(Invalid):
        Simulation(t_final=t_final, **{key: smallest * (1 - 1e-2)})  # and it is (nearly) the least
