"""The result paths each study kind declares are those its real results have (no drift)."""

from __future__ import annotations

import json

import pytest

from flightsim.cases import load_case
from flightsim.cases.expect import Expectations, check_paths, leaf_paths, matches
from flightsim.errors import CaseError
from flightsim.schema import convert
from flightsim.studies.paths import result_paths
from tests.conftest import CONFIGS

SHIPPED = sorted(CONFIGS.glob("*.yaml"))

# Declared paths that a shipped case cannot show, each the alternative of one that it does:
# `tuned` and `tuning` are null when a case does not tune (then they are leaves themselves);
# a mode is declared by name and by index, and leaf_paths names list elements by name.
ALTERNATIVES = {"tuned", "tuning"}


def alternative(pattern: str) -> bool:
    return pattern in ALTERNATIVES or (pattern.startswith("modes.") and pattern.split(".")[1].isdigit())


@pytest.mark.parametrize("config", SHIPPED, ids=lambda p: p.name)
def test_every_real_result_path_is_declared(config, shipped_run):
    case = load_case(config)
    results = json.loads((shipped_run / case.name / "summary.json").read_text())["results"]
    declared = result_paths(case)
    leaves = leaf_paths(results)
    assert leaves, config
    undeclared = [p for p in leaves if not any(matches(p, d) for d in declared)]
    assert not undeclared, f"{config.name}: results the study does not declare: {undeclared}"
    unseen = [d for d in declared if not any(matches(p, d) for p in leaves) and not alternative(d)]
    assert not unseen, f"{config.name}: declared paths its results do not have: {unseen}"


def test_a_trimmed_and_linearised_flight_declares_its_extra_results():
    import flightsim

    case = {"model": "b727", "trim": {"enabled": True, "u_ftps": 20.0}, "linearize": {"enabled": True}}
    case["simulation"] = {"t_final": 2.0}
    result = flightsim.run(case)
    declared = result_paths(result.case)
    leaves = leaf_paths(result.results)
    assert any(p.startswith("commanded_trim.") for p in leaves)
    assert any(p.startswith("linear_model.") for p in leaves)
    assert [p for p in leaves if not any(matches(p, d) for d in declared)] == []


def test_a_shipped_case_without_tuning_has_the_alternative_leaves(cli, tmp_path):
    (tmp_path / "untuned.yaml").write_text("model: autopilot\ntuning: {enabled: false}\n")
    assert cli("run", "untuned.yaml", "--no-plots").exit_code == 1  # the source's gains miss the spec
    results = json.loads((tmp_path / "out" / "untuned" / "summary.json").read_text())["results"]
    assert results["tuned"] is None and results["tuning"] is None
    declared = result_paths(load_case(tmp_path / "untuned.yaml"))
    assert all(any(matches(p, d) for d in declared) for p in leaf_paths(results))


@pytest.mark.parametrize(
    ("path", "pattern", "expected"),
    [
        ("final.x_ft", "final.x_ft", True),
        ("final.x_ft", "final.*", True),
        ("final.x_ft.more", "final.*", False),
        ("modes.dutch_roll.zeta", "modes.*.zeta", True),
        ("modes.0.zeta", "modes.*.zeta", True),
        ("initial.metrics.overshoot_pct", "initial.**", True),
        ("initial", "initial.**", False),
        ("finale.x_ft", "final.*", False),
    ],
)
def test_matching(path, pattern, expected):
    assert matches(path, pattern) is expected


def test_a_misspelt_path_is_refused_with_the_nearest_declared_one():
    case = load_case(CONFIGS / "b727_alpha.yaml")
    for path, nearest in (("modes.dutch_roll.zta", "modes.dutch_roll.zeta"), ("modes.dutch_rol.zeta", "")):
        expect = convert(Expectations, {path: {"max": 1}}, ("expect",))
        with pytest.raises(CaseError, match=rf"`expect.{path}` names no result; did you mean `{nearest}"):
            check_paths(expect, result_paths(case))
    by_index = convert(Expectations, {"modes.0.zeta": {"max": 1}, "modes.dutch_roll.zeta": 0}, ())
    check_paths(by_index, result_paths(case))  # by index and by name: no error
