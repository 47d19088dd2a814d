"""`expect:` checks: literal, value within tol, min/max, and paths into lists by name."""

from __future__ import annotations

import numpy as np
import pytest

from flightsim.cases.expect import MISSING, Expectations, evaluate, lookup
from flightsim.errors import CaseError
from flightsim.schema import convert

RESULTS = {
    "reaches_land": True,
    "t_touchdown_s": 514.4446,
    "count": 3,
    "final": {"x_ft": 100.0},
    "modes": [{"name": "dutch_roll", "zeta": 0.1}, {"name": "spiral", "zeta": 1.0}],
}


def judge(spec: dict) -> list[tuple[str, bool]]:
    return [(o.path, o.passed) for o in evaluate(convert(Expectations, spec, ("expect",)), RESULTS)]


@pytest.mark.parametrize(
    ("spec", "passed"),
    [
        ({"reaches_land": True}, True),
        ({"reaches_land": False}, False),
        ({"count": 3}, True),
        ({"count": 3.0}, True),
        ({"count": True}, False),  # a bool is not the number 1
        ({"t_touchdown_s": {"value": 514.4, "tol": 0.05}}, True),
        ({"t_touchdown_s": {"value": 514.4, "tol": 0.04}}, False),
        ({"t_touchdown_s": {"min": 500}}, True),
        ({"t_touchdown_s": {"max": 500}}, False),
        ({"t_touchdown_s": {"min": 514.5, "max": 600}}, False),
        ({"final.x_ft": {"value": 100, "tol": 0}}, True),
        ({"modes.dutch_roll.zeta": {"max": 0.2}}, True),
        ({"modes.1.zeta": {"value": 1, "tol": 1e-12}}, True),
        ({"reaches_land": {"value": 1, "tol": 1}}, False),  # a bool is not a number
        ({"reaches_land": np.True_}, True),  # numpy's literals, from the API
        ({"count": np.int64(3)}, True),
        ({"count": np.bool_(True)}, False),
    ],
)
def test_verdicts(spec, passed):
    assert judge(spec) == [(next(iter(spec)), passed)]


@pytest.mark.parametrize(
    ("spec", "words"),
    [
        ({}, "is an empty mapping"),
        ({"value": 1, "max": 2}, "mixes `value`/`tol` with `min`/`max`"),
        ({"valu": 1}, "has the unknown key `valu`"),
    ],
)
def test_a_check_of_no_known_shape_says_what_is_wrong(spec, words):
    with pytest.raises(CaseError, match=f"`expect.count` {words}; a check is a literal"):
        judge({"count": spec})


def test_failure_says_by_how_much():
    outcome = evaluate(convert(Expectations, {"t_touchdown_s": {"value": 515.549, "tol": 0.1}}, ()), RESULTS)[
        0
    ]
    assert not outcome.passed
    assert "1.1 from 515.549 (tol 0.1)" in outcome.detail


def test_unknown_path_is_a_case_error_suggesting_the_nearest_result():
    with pytest.raises(
        CaseError, match=r"`expect\.final\.y_ft` names no result; did you mean `final\.x_ft`\?"
    ):
        evaluate(convert(Expectations, {"final.y_ft": 1}, ()), RESULTS)
    with pytest.raises(CaseError, match=r"names no result; this case's results include `reaches_land`, "):
        evaluate(convert(Expectations, {"zzz": 1}, ()), RESULTS)


def test_lookup_by_name_index_and_misses():
    assert lookup(RESULTS, "modes.spiral.zeta") == 1.0
    assert lookup(RESULTS, "modes.0.name") == "dutch_roll"
    assert lookup(RESULTS, "modes.phugoid.zeta") is MISSING
    assert lookup(RESULTS, "modes.7") is MISSING
    assert lookup(RESULTS, "final.x_ft.deeper") is MISSING


@pytest.mark.parametrize(
    ("spec", "numbers"),
    [
        (
            {"t_touchdown_s": {"value": 515.549, "tol": 0.1}},
            {"expected": 515.549, "tol": 0.1, "passed": False, "excess": 515.549 - 514.4446 - 0.1},
        ),
        ({"t_touchdown_s": {"value": 514.4, "tol": 0.05}}, {"expected": 514.4, "tol": 0.05, "excess": 0.0}),
        ({"t_touchdown_s": {"min": 520}}, {"min": 520.0, "max": None, "excess": 520 - 514.4446}),
        ({"t_touchdown_s": {"max": 500}}, {"min": None, "max": 500.0, "excess": 514.4446 - 500}),
        ({"count": 5}, {"expected": 5, "excess": 2}),
        ({"reaches_land": False}, {"expected": False, "got": True, "excess": None}),  # no number to miss by
    ],
)
def test_numbers_give_what_was_expected_and_the_excess(spec, numbers):
    (outcome,) = evaluate(convert(Expectations, spec, ()), RESULTS)
    plain = outcome.numbers()
    assert plain["key"] == next(iter(spec)) and plain["detail"] == outcome.detail
    for key, value in numbers.items():
        assert plain[key] == (pytest.approx(value, rel=1e-12) if isinstance(value, float) else value), key
    assert ("tol" in plain) == ("tol" in numbers) and ("min" in plain) == ("min" in numbers)
