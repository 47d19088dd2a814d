"""tune-pid on another model's linear model: ``plant: {model, input, output}``, closed with the
sign that makes its DC gain positive, checked against python-control's feedback loop."""

from __future__ import annotations

import json

import numpy as np
import pytest

import flightsim
from flightsim.models.autopilot import equations, pid

control = pytest.importorskip("control")

AIRCRAFT = {"model": "b727", "input": "elevator_rad", "output": "theta_rad"}


def tune_case(**extra) -> dict:
    return {"model": "autopilot", "plant": dict(AIRCRAFT), **extra}


def test_the_plant_is_the_linear_models_transfer_function_with_the_sign_reversed():
    case = flightsim.load(tune_case())
    (tf,) = flightsim.linearize({"model": "b727"}, ["elevator_rad:theta_rad"])["transfer_functions"]
    assert case.plant.numerator.coefficients.tolist() == tf["numerator"]
    assert case.plant.denominator.coefficients.tolist() == tf["denominator"]
    assert tf["dc_gain"] < 0 and case.plant.sign == -1
    assert (case.plant.model, case.plant.input, case.plant.output) == ("b727", "elevator_rad", "theta_rad")
    positive = flightsim.load(tune_case(plant={"model": "b727", "input": "aileron_rad", "output": "phi_rad"}))
    assert positive.plant.sign == 1  # phi per aileron: a positive DC gain, closed as usual


def test_the_reversed_loop_is_python_controls_feedback_of_minus_c_g():
    plant = flightsim.load(tune_case()).plant
    gains = equations.Gains(kp=2.0, ki=0.5, kd=0.3, n=100.0)
    g = control.tf(plant.numerator.coefficients, plant.denominator.coefficients)
    c = (
        control.tf([gains.kp], [1])
        + control.tf([gains.ki], [1, 0])
        + control.tf([gains.kd * gains.n, 0], [1, gains.n])
    )
    reference = control.feedback(-c * g, 1)
    ours = equations.closed_loop(plant, gains)
    np.testing.assert_allclose(np.sort_complex(ours.poles), np.sort_complex(reference.poles()), rtol=1e-7)
    assert ours.dc_gain() == pytest.approx(1.0, rel=1e-9)  # integral action: no steady-state error
    judged = pid.evaluate(plant, gains, flightsim.load(tune_case()).specification)
    assert judged.stable
    # closed with the usual sign, the same positive gains feed back positively: unstable
    import dataclasses

    wrong = dataclasses.replace(plant, sign=1)
    assert not equations.closed_loop(wrong, gains).is_stable()


def test_results_say_the_sign_and_where_the_plant_came_from(cli, tmp_path):
    (tmp_path / "tune.yaml").write_text(
        "model: autopilot\nplant: {model: b727, input: elevator_rad, output: theta_rad}\n"
    )
    result = cli("tune-pid", "--config", "tune.yaml", "--no-tune", "--gains", "2,0.5,0.3", "--no-plots")
    assert "(theta_rad / elevator_rad of the b727 linear model at trim)" in result.stdout
    assert "the loop closes with the command's sign reversed, u = -C(s) (theta_c - theta)" in result.stdout
    plant = json.loads((tmp_path / "out" / "tune" / "summary.json").read_text())["results"]["plant"]
    assert plant["sign"] == -1 and plant["model"] == "b727" and plant["dc_gain"] < 0


@pytest.mark.parametrize(
    "plant,message",
    [
        (
            "{model: b727, input: elevator_rad, output: theta_rad, numerator: [1]}",
            "`plant.numerator` differs from the b727 linear model's; with `model`, leave it out",
        ),
        ("{model: glider, input: a, output: b}", "`plant.model` is 'glider', which has no linear model"),
        ("{model: b72, input: a, output: b}", "`plant.model` is 'b72', not a model; did you mean `b727`?"),
        ("{model: b727, input: elevator_rad}", "`plant.output` is missing"),
        ("{input: elevator_rad}", "`plant.input` goes with `model`"),
        ("{model: b727, input: elevator_rad, output: theta_rad, sign: 1}", "`plant.sign` differs"),
        ("{model: b727, inputs: elevator_rad, output: theta_rad}", "`plant.inputs` is not a known key"),
        ("{model: b727, input: aileron_rad, output: theta_rad}", "the output does not depend on the input"),
        ("{model: b727, input: elevatr, output: theta_rad}", "names the input 'elevatr'"),
    ],
)
def test_a_bad_model_plant_exits_2_naming_the_key(cli, tmp_path, plant, message):
    (tmp_path / "bad.yaml").write_text(f"model: autopilot\nplant: {plant}\n")
    result = cli("tune-pid", "--config", "bad.yaml", "--no-tune", "--out", "bad")
    assert result.exit_code == 2
    assert message in result.stderr and "bad.yaml" in result.stderr
    assert not (tmp_path / "bad").exists()


def test_a_resolved_model_plant_round_trips():
    from flightsim.cases import case_from_mapping
    from flightsim.schema import to_plain

    case = flightsim.load(tune_case())
    assert case_from_mapping(to_plain(case), "round-trip") == case


def test_no_pid_brings_the_aircraft_within_the_gap_limit_even_without_the_overshoot_limit():
    """docs/autopilot.md: minimising the gap alone gets no lower than 47 %."""
    import scipy.optimize

    case = flightsim.load(tune_case())
    plant, spec = case.plant, case.specification

    def gap(x):
        judged = pid.evaluate(plant, equations.Gains(*np.abs(x), n=100.0), spec)
        return judged.relative_gap if judged.stable and judged.relative_gap is not None else 10.0

    for start in ([1.1, 0.08, 0.07], [20.0, 5.0, 2.0]):
        best = scipy.optimize.minimize(gap, start, method="Nelder-Mead", options={"maxfev": 400})
        assert 0.46 < best.fun < 0.48


@pytest.mark.parametrize(
    "given,wanted,sign",
    [
        ("rudder_rad", "psi_rad", -1),  # an integrator: psi ~ -7.56 / s per rad of rudder
        ("throttle", "u_ftps", 1),  # a zero at s = 0 (exactly: the rounding is written as 0)
        ("aileron_rad", "phi_rad", 1),
    ],
)
def test_the_sign_follows_the_low_frequency_gain_for_poles_and_zeros_at_the_origin(given, wanted, sign):
    case = flightsim.load(tune_case(plant={"model": "b727", "input": given, "output": wanted}))
    assert case.plant.sign == sign
    num, den = case.plant.numerator.coefficients, case.plant.denominator.coefficients
    s = 1e-6j
    assert (
        np.sign(
            (
                np.polyval(num, s)
                / np.polyval(den, s)
                * (s if den[-1] == 0 else 1 / s if num[-1] == 0 else 1)
            ).real
        )
        == sign
    )
