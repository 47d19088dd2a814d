"""The autopilot case: round trips through plain data in either form of the plant."""

from __future__ import annotations

from flightsim.cases import case_from_mapping, default_case
from flightsim.schema import to_plain


def test_autopilot_case_round_trips_through_plain_data():
    case = default_case("autopilot")
    assert case_from_mapping(to_plain(case), "round-trip") == case
    flat = case_from_mapping({"model": "autopilot", "plant": {"denominator": [1, 12, 25, 50]}}, "f.yaml")
    assert case_from_mapping(to_plain(flat), "round-trip") == flat
    assert to_plain(flat)["plant"]["denominator"] == [1.0, 12.0, 25.0, 50.0]
