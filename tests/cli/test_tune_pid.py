"""``flightsim tune-pid`` as a user meets it: the table, the file contract, exit codes, bad input."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from tests.conftest import CONFIGS, files_under
from tests.references import ref

CSV_COLUMNS = ["t_s", "theta_ref", "theta_initial", "theta_tuned", "theta_model"]
RESULT_KEYS = {
    "gains",
    "stable",
    "overshoot_pct",
    "rise_time_s",
    "settling_time_s",
    "steady_state_error_pct",
    "relative_gap",
    "gain_margin_db",
    "phase_margin_deg",
    "meets_spec",
}


# The numbers as the table prints them (tests/references.yaml): 17.072, 1.862, 8.243.
INITIAL_OVERSHOOT = f"{ref('autopilot.initial.overshoot_pct').value:.3f}"
TUNED_OVERSHOOT = f"{ref('autopilot.tuned.overshoot_pct').value:.3f}"
TUNED_GAP = f"{100 * ref('autopilot.tuned.relative_gap').value:.3f}"
TUNED_GAINS = ",".join(repr(ref(f"autopilot.tuned.gains.{k}").value) for k in ("kp", "ki", "kd"))
# A quick tuning for tests that are not about the tuner's reach.
QUICK = ("--set", "tuning.starts=1", "--set", "tuning.max_evaluations=300")


def strict_json(path):
    """Parse JSON refusing NaN and Infinity (which are not JSON)."""

    def refuse(name):
        raise ValueError(f"{path} holds {name}")

    return json.loads(path.read_text(), parse_constant=refuse)


def table_row(stdout: str, name: str) -> list[str]:
    line = next(line for line in stdout.splitlines() if line.startswith(name))
    return line[len(name) :].split()


def test_tune_pid_default_answers_and_writes_the_contract(cli, tmp_path, reuse_default_tune):
    result = cli("tune-pid")
    assert result.exit_code == 0, result.output
    assert reuse_default_tune == [True]  # the command tuned the default case's inputs, once
    out = tmp_path / "out" / "autopilot"
    assert files_under(out) == ["bode.png", "step_response.csv", "step_response.png", "summary.json"]
    # The table: each requirement with its limit, then value and verdict for each set of gains.
    assert table_row(result.stdout, "overshoot") == [
        "<=",
        "5",
        "%",
        INITIAL_OVERSHOOT,
        "%",
        "FAIL",
        TUNED_OVERSHOOT,
        "%",
        "PASS",
    ]
    assert table_row(result.stdout, "relative gap to the model")[-3:] == [TUNED_GAP, "%", "PASS"]
    assert table_row(result.stdout, "closed-loop stable") == ["required", "yes", "PASS", "yes", "PASS"]
    assert table_row(result.stdout, "meets the specification") == ["no", "yes"]
    assert "the tuned gains meet the specification" in result.stdout
    summary = strict_json(out / "summary.json")
    results = summary["results"]
    for which in ("initial", "tuned"):
        assert set(results[which]) >= RESULT_KEYS, which
        assert set(results[which]["gains"]) == {"kp", "ki", "kd", "n"}
    assert results["initial"]["gains"] == {"kp": 50.0, "ki": 10.0, "kd": 5.0, "n": 100.0}
    assert results["initial"]["meets_spec"] is False and results["tuned"]["meets_spec"] is True
    assert results["meets_spec"] is True
    assert summary["solver"]["method"] == "exact" and summary["solver"]["nfev"] > 0
    assert summary["case"]["controller"]["kp"] == 50.0
    with open(out / "step_response.csv") as handle:
        assert handle.readline().strip().split(",") == CSV_COLUMNS
    data = np.genfromtxt(out / "step_response.csv", delimiter=",", names=True)
    assert np.allclose(np.diff(data["t_s"]), 0.01) and np.all(data["theta_ref"] == 1.0)
    assert data["theta_tuned"][-1] == pytest.approx(1.0, abs=1e-3)
    assert np.max(data["theta_tuned"]) == pytest.approx(1 + results["tuned"]["overshoot_pct"] / 100, abs=1e-6)


def test_no_tune_evaluates_only_and_exits_1_when_the_gains_miss(cli, tmp_path):
    result = cli("tune-pid", "--no-tune", "--no-plots")
    assert result.exit_code == 1, result.output
    assert (
        "do not meet the specification" in result.stdout
        and f"overshoot {INITIAL_OVERSHOOT} % > 5 %" in result.stdout
    )
    assert "tuned gains" not in result.stdout
    out = tmp_path / "out" / "autopilot"
    assert files_under(out) == ["step_response.csv", "summary.json"]
    results = strict_json(out / "summary.json")["results"]
    assert results["tuned"] is None and results["tuning"] is None
    assert results["initial"]["relative_gap"] == ref("autopilot.initial.relative_gap").approx()
    assert results["meets_spec"] is False
    data = np.genfromtxt(out / "step_response.csv", delimiter=",", names=True)
    assert np.all(np.isnan(data["theta_tuned"]))  # the column is there, its cells empty


def test_given_gains_evaluated_without_tuning_exit_0_when_they_meet(cli, tmp_path):
    result = cli("tune-pid", "--gains", TUNED_GAINS, "--no-tune", "--no-plots")
    assert result.exit_code == 0, result.output
    results = strict_json(tmp_path / "out" / "autopilot" / "summary.json")["results"]
    assert results["initial"]["gains"]["ki"] == ref("autopilot.tuned.gains.ki").value
    assert results["initial"]["relative_gap"] == ref("autopilot.tuned.relative_gap").approx(abs=1e-7)


def test_unstable_gains_report_unstable_with_null_metrics(cli, tmp_path):
    result = cli("tune-pid", "--gains", "200,0,0", "--no-tune")
    assert result.exit_code == 1
    assert "the closed loop is unstable" in result.stdout
    initial = strict_json(tmp_path / "out" / "autopilot" / "summary.json")["results"]["initial"]
    assert initial["stable"] is False and initial["meets_spec"] is False
    assert initial["overshoot_pct"] is None and initial["settling_time_s"] is None
    assert initial["relative_gap"] is None and initial["steady_state_error_pct"] is None
    assert "step_response.png" in files_under(tmp_path / "out" / "autopilot")


def test_gains_whose_response_overflows_are_reported_unstable_not_a_numerical_failure(cli, tmp_path):
    """On altitude per elevator the source's gains put a pole at +96 1/s: the response passes
    1e308 within the 10 s it is written for. The loop is unstable, said so; no number is read
    off the response, and its samples beyond the floats are empty cells."""
    plant = ("--set", "plant.model=b727", "--set", "plant.input=elevator_rad", "--set", "plant.output=h_ft")
    result = cli("tune-pid", *plant, "--no-tune", "--no-plots")
    assert result.exit_code == 1, result.output
    assert "the closed loop is unstable (a pole at Re s = +96" in result.stdout
    out = tmp_path / "out" / "autopilot"
    assert files_under(out) == ["step_response.csv", "summary.json"]
    initial = strict_json(out / "summary.json")["results"]["initial"]
    assert initial["stable"] is False and initial["overshoot_pct"] is None and initial["relative_gap"] is None
    data = np.genfromtxt(out / "step_response.csv", delimiter=",", names=True)
    grows = data["theta_initial"][np.isfinite(data["theta_initial"])]
    assert grows.size > 10 and np.all(np.isnan(data["theta_initial"][grows.size :]))
    assert np.all(np.isfinite(data["theta_model"]))
    # Tuned from there: no start finds the small gains (Kp ~ 0.002) that stabilise it, and it says so.
    result = cli("tune-pid", *plant, "--no-plots")
    assert result.exit_code == 1, result.output
    assert "FAIL  no start of the tuner reached a stable loop (the least unstable is " in result.stdout
    assert "cannot be met" not in result.stdout
    assert strict_json(out / "summary.json")["results"]["tuned"]["stable"] is False


def test_without_integral_action_the_error_is_nonzero_and_the_gap_infinite(cli, tmp_path):
    result = cli("tune-pid", "--gains", "10,0,0", "--no-tune", "--no-plots")
    assert result.exit_code == 1
    initial = strict_json(tmp_path / "out" / "autopilot" / "summary.json")["results"]["initial"]
    assert initial["steady_state_error_pct"] == pytest.approx(100 / (1 + 0.06 * 10), rel=1e-12)
    assert initial["relative_gap"] is None and initial["relative_gap_infinite"] is True
    assert "infinite: the response settles at 0.375, not 1" in result.stdout
    assert table_row(result.stdout, "phase margin") == ["none", "(|L|", "never", "1)"]


def test_infeasible_specification_exits_1_with_the_best_compromise(cli, tmp_path):
    result = cli("tune-pid", "--no-plots", "--set", "specification.max_relative_gap=0.05", *QUICK)
    assert result.exit_code == 1, result.output
    assert "the specification cannot be met within the gain bounds" in result.stdout
    assert f"relative gap to the reference model {TUNED_GAP} % > 5 %" in result.stdout
    results = strict_json(tmp_path / "out" / "autopilot" / "summary.json")["results"]
    assert results["tuned"]["meets_spec"] is False
    assert results["tuned"]["requirements"]["overshoot_pct"]["passed"] is True
    quick = ref("autopilot.tuned.relative_gap").approx(abs=1e-6)  # QUICK stops short of the optimum
    assert results["tuned"]["relative_gap"] == quick


def test_a_hard_limit_the_bounds_cannot_meet(cli, tmp_path):
    """With Kd held at 0 and Kp, Ki small, no gains in the bounds reach the gap."""
    result = cli(
        "tune-pid",
        "--no-plots",
        "--gains",
        "1,1,0",
        "--set",
        "tuning.bounds={kp: {min: 0, max: 2}, ki: {min: 0, max: 2}, kd: {min: 0, max: 0}}",
        *QUICK,
    )
    assert result.exit_code == 1, result.output
    results = strict_json(tmp_path / "out" / "autopilot" / "summary.json")["results"]
    tuned = results["tuned"]
    assert tuned["gains"]["kd"] == 0.0 and tuned["gains"]["kp"] <= 2 and tuned["gains"]["ki"] <= 2
    assert tuned["relative_gap"] > 0.1 and not tuned["meets_spec"]


def test_rerun_into_an_existing_folder_overwrites(cli, tmp_path):
    first = ("tune-pid", "--no-tune", "--gains", "0,11.46,2", "--no-plots")
    assert cli(*first).exit_code == 0
    again = ("tune-pid", "--no-tune", "--gains", "0,11.5,2", "--no-plots", "--out", "out/autopilot")
    assert cli(*again).exit_code == 0
    summary = strict_json(tmp_path / "out" / "autopilot" / "summary.json")
    assert summary["results"]["initial"]["gains"]["ki"] == 11.5
    assert not [f for f in files_under(tmp_path / "out") if f.startswith(".") or "/." in f]


def test_a_glider_case_given_to_tune_pid_exits_2(cli):
    result = cli("tune-pid", "--config", CONFIGS / "glider.yaml")
    assert result.exit_code == 2
    assert "`model` is 'glider', but this is `flightsim tune-pid`" in result.stderr
    assert "flightsim glider --config" in result.stderr
    other = cli("glider", "--config", CONFIGS / "autopilot.yaml")
    assert other.exit_code == 2 and "flightsim tune-pid --config" in other.stderr


BAD = [
    ("plant: {denominator: [0, 12, 25, 50]}\n", "`plant.denominator` has the leading coefficient 0"),
    ("plant: {denominator: [[1, 10], [0, 2, 5]]}\n", "`plant.denominator.1` has the leading coefficient 0"),
    (
        "plant: {numerator: [1, 0, 0, 0]}\n",
        "`plant.numerator` has degree 3, but the plant must be strictly proper",
    ),
    ("plant: {numerator: [0]}\n", "`plant.numerator` is zero"),
    ("plant: {numerator: [.nan]}\n", "`plant.numerator.0` must be a finite number"),
    ("plant: {denominator: [[1, 10], .inf]}\n", "`plant.denominator` mixes numbers and lists"),
    ("plant: {denominator: []}\n", "`plant.denominator` must be a non-empty list"),
    ("plant: {denominator: [1, x]}\n", "`plant.denominator.1` must be a number, got the string 'x'"),
    ("plant: {denominatr: [1, 2]}\n", "did you mean `plant.denominator`?"),
    ("controller: {n: -100}\n", "`controller.n` must be > 0, got -100"),
    ("controller: {kp: fifty}\n", "`controller.kp` must be a number, got the string 'fifty'"),
    ("controller: {ki: .inf}\n", "`controller.ki` must be a finite number"),
    ("controller: {form: series}\n", "`controller.form` must be one of 'parallel'"),
    ("controller: {kd: -1}\n", "`controller.kd` is -1, outside `tuning.bounds.kd` [0, 50]"),
    ("tuning: {bounds: {kp: {min: 5, max: 1}}}\n", "`tuning.bounds.kp.max` must be >= `min` (5), got 1"),
    ("specification: {tau_s: 0}\n", "`specification.tau_s` must be > 0, got 0"),
    ("specification: {max_overshoot_pct: -1}\n", "`specification.max_overshoot_pct` must be >= 0"),
    ("tuning: {starts: -2}\n", "`tuning.starts` must be >= 0"),
    ("response: {output_step: 0}\n", "`response.output_step` must be > 0"),
]


@pytest.mark.parametrize(("text", "message"), BAD, ids=[m.split("`")[1] for _, m in BAD])
@pytest.mark.parametrize("command", ["tune-pid", "run"])
def test_bad_entries_exit_2_name_the_key_and_write_nothing(cli, tmp_path, text, message, command):
    case = tmp_path / "bad.yaml"
    case.write_text("model: autopilot\n" + text)
    args = ("tune-pid", "--config", case) if command == "tune-pid" else ("run", case)
    result = cli(*args)
    assert result.exit_code == 2, result.output
    assert "bad.yaml" in result.stderr and message in result.stderr
    assert "Traceback" not in result.output
    # `run` writes its index and report on every run (for CI), no case folder
    written = ["bad.yaml", *(["out/index.json", "out/report.html"] if command == "run" else [])]
    assert files_under(tmp_path) == written


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("--gains", "1,2"), "expected KP,KI,KD, three numbers, got '1,2'"),
        (("--gains", "a,b,c"), "expected KP,KI,KD"),
        (("--gains", "1,nan,2", "--no-tune"), "option --gains: `controller.ki` must be a finite number"),
        (("--gains", "-1,2,3"), "option --gains: `controller.kp` is -1, outside `tuning.bounds.kp`"),
        (("--set", "controller.n=-1"), "option --set controller.n: `controller.n` must be > 0"),
    ],
)
def test_bad_options_exit_2(cli, tmp_path, args, message):
    result = cli("tune-pid", *args)
    assert result.exit_code == 2, result.output
    assert message in result.stderr
    assert files_under(tmp_path) == []


def test_negative_gains_may_be_evaluated_when_not_tuning(cli, tmp_path):
    result = cli("tune-pid", "--gains", "-0.1,11.46,2.0", "--no-tune", "--no-plots")
    assert result.exit_code == 0, result.output
    initial = strict_json(tmp_path / "out" / "autopilot" / "summary.json")["results"]["initial"]
    assert initial["gains"]["kp"] == -0.1 and math.isfinite(initial["relative_gap"])


def test_a_fast_derivative_filter_leaves_the_loop_stable(cli, tmp_path):
    """N = 1e9 puts a pole at -1e9 1/s; the slow poles (-0.155 1/s ...) are no nearer the axis."""
    result = cli("tune-pid", "--set", "controller.n=1e9", "--no-tune", "--no-plots")
    assert result.exit_code == 1, result.output  # the source's gains overshoot by 16 %
    assert table_row(result.stdout, "closed-loop stable") == ["required", "yes", "PASS"]
    assert "stable" not in result.stdout.split("Evaluated without tuning")[1]
    initial = strict_json(tmp_path / "out" / "autopilot" / "summary.json")["results"]["initial"]
    assert initial["stable"] is True and initial["overshoot_pct"] == pytest.approx(16.194, abs=1e-3)


def test_a_pole_on_the_imaginary_axis_to_rounding_is_not_called_unstable(cli, tmp_path):
    """Ki = 1e-290 puts the integrator's pole at Re s = 0 to rounding: not stable (no final value
    to measure against), but not a growing response either, and the words say which."""
    result = cli("tune-pid", "--gains", "1,1e-290,0", "--no-tune", "--no-plots")
    assert result.exit_code == 1
    assert "the closed loop is not stable (a pole at Re s = " in result.stdout
    assert ": on the imaginary axis to rounding), so overshoot" in result.stdout
    assert "unstable" not in result.stdout
    initial = strict_json(tmp_path / "out" / "autopilot" / "summary.json")["results"]["initial"]
    assert initial["stable"] is False
