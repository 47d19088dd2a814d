"""Schedules and controls as a case file writes them (flightsim/cases/inputs.py): every mistake named."""

from __future__ import annotations

import pytest

from flightsim.models.b727.equations import B727Inputs
from flightsim.schedules import Schedule
from flightsim.schema import Invalid, convert

PATH = ("inputs", "elevator_rad")


def parse(value) -> Schedule:
    return convert(Schedule, value, PATH)


@pytest.mark.parametrize(
    ("value", "message"),
    [
        ("up", r"`inputs\.elevator_rad` must be a number \(held constant\) or a mapping with a `kind`"),
        (True, r"`inputs\.elevator_rad` must be a number"),
        ({"amplitude": 1}, r"`inputs\.elevator_rad` needs a `kind`: one of constant, step, pulse"),
        (
            {"kind": "dublet"},
            r"`inputs\.elevator_rad\.kind` is the string 'dublet'.*did you mean `doublet`\?",
        ),
        ({"kind": "pulse", "amplitude": 0.1, "start": 1}, r"`inputs\.elevator_rad\.duration` is missing"),
        (
            {"kind": "doublet", "amplitude": 0.1, "start": 1, "duration": 0},
            r"`inputs\.elevator_rad\.duration` must be > 0, got 0",
        ),
        ({"kind": "step", "amplitude": 0.1, "start": -1}, r"`inputs\.elevator_rad\.start` must be >= 0"),
        (
            {"kind": "step", "amplitude": 0.1, "stat": 1},
            r"`inputs\.elevator_rad\.stat` is not a known key; did you mean `inputs\.elevator_rad\.start`\?",
        ),
        ({"kind": "step", "amplitude": "big"}, r"`inputs\.elevator_rad\.amplitude` must be a number"),
        ({"kind": "step", "amplitude": float("nan")}, r"`inputs\.elevator_rad\.amplitude` must be a finite"),
        ({"kind": "table", "points": [[0, 0]]}, r"`inputs\.elevator_rad\.points` needs at least 2 points"),
        (
            {"kind": "table", "points": [[0, 0], [2, 1], [2, 3]]},
            r"`inputs\.elevator_rad\.points\.2` has t = 2 s after t = 2 s; times must be strictly increasing",
        ),
        (
            {"kind": "table", "points": [[0, 0], [1, 2, 3]]},
            r"`inputs\.elevator_rad\.points\.1` must be a pair",
        ),
        (
            {"kind": "table", "points": [[-1, 0], [1, 2]]},
            r"`inputs\.elevator_rad\.points\.0` starts at t = -1 s",
        ),
        (
            {"kind": "table", "points": [[0, 0], [1, "x"]]},
            r"`inputs\.elevator_rad\.points\.1\.1` must be a number",
        ),
        (
            {"kind": "table", "points": [[t, 0] for t in range(1001)]},
            r"`inputs\.elevator_rad\.points` holds 1,001 points; at most 1,000",
        ),
    ],
)
def test_bad_schedules_name_the_key(value, message):
    with pytest.raises(Invalid, match=message):
        parse(value)


@pytest.mark.parametrize(
    ("key", "message"),
    [
        ("elevator", r"`inputs\.elevator` is not a known key; did you mean `inputs\.elevator_rad`\?"),
        (
            "delta_theta",
            r"`inputs\.delta_theta` is the source's name; flightsim calls this control `elevator_rad`",
        ),
        (
            "delta_alpha",
            r"`inputs\.delta_alpha` is the source's name; flightsim calls this control `aileron_rad`",
        ),
        ("dT", r"`inputs\.dT` is the source's name; flightsim calls this control `throttle`"),
        ("flaps", r"`inputs\.flaps` is not a known key; expected one of `elevator_rad`, `throttle`"),
    ],
)
def test_unknown_controls_are_refused_with_the_name_to_use(key, message):
    with pytest.raises(Invalid, match=message):
        convert(B727Inputs, {key: 0.1}, ("inputs",))
