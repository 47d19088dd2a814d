"""The public API: its doctested examples (docstrings and docs/api.md) and its contracts."""

from __future__ import annotations

import doctest
import json

import numpy as np
import pytest

import flightsim
from flightsim import api
from tests.conftest import CONFIGS, ROOT, files_under


def test_the_api_docstrings_run_as_written():
    failed, attempted = doctest.testmod(api, optionflags=doctest.ELLIPSIS)
    assert attempted >= 15 and failed == 0


def test_the_api_page_runs_as_written(monkeypatch):
    monkeypatch.chdir(ROOT)  # the page opens configs/ from the repository's root
    failed, attempted = doctest.testfile(str(ROOT / "docs" / "api.md"), module_relative=False)
    assert attempted >= 15 and failed == 0


def test_the_public_names_are_exported():
    for name in ("run", "load", "glider", "b727", "tune_pid", "Result", "CaseError", "IntegrationError"):
        assert name in flightsim.__all__ and hasattr(flightsim, name)
    assert (ROOT / "flightsim" / "py.typed").is_file()


def test_save_writes_exactly_what_the_command_writes(cli, tmp_path):
    assert cli("glider", "--cl", "0.8", "--out", "by_command").exit_code == 0
    written = flightsim.glider(cl=0.8).save(tmp_path / "by_api")
    assert sorted(p.name for p in written) == files_under(tmp_path / "by_command")
    for name in ("timeseries.csv",):
        assert (tmp_path / "by_api" / name).read_text() == (tmp_path / "by_command" / name).read_text()
    ours = json.loads((tmp_path / "by_api" / "summary.json").read_text())
    theirs = json.loads((tmp_path / "by_command" / "summary.json").read_text())
    for summary in (ours, theirs):
        summary["solver"].pop("wall_time_s")
    assert ours == theirs


def test_nothing_is_written_until_save(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    flightsim.run(CONFIGS / "glider_cl_sweep.yaml").figures()
    assert files_under(tmp_path) == []


def test_run_takes_a_path_a_mapping_or_a_loaded_case():
    by_path = flightsim.run(CONFIGS / "b727_alpha.yaml")
    by_mapping = flightsim.run({"model": "b727", "initial": {"alpha_rad": 0.1}})
    by_case = flightsim.run(flightsim.load(str(CONFIGS / "b727_alpha.yaml")))
    assert by_path.passed is True and by_case.passed is True and by_mapping.passed is None
    np.testing.assert_array_equal(by_path.timeseries["h_ft"], by_mapping.timeseries["h_ft"])
    with pytest.raises(TypeError, match="must be a path, a mapping or a flightsim Case"):
        flightsim.run(42)


def test_keywords_set_dotted_keys_and_a_key_given_twice_is_refused():
    assert flightsim.b727(alpha0=0.05, t_final=2.0).results["final"]["t_s"] == 2.0
    with pytest.raises(TypeError, match=r"cl and parameters__cl both set `parameters\.cl`"):
        flightsim.glider(cl=0.8, parameters__cl=0.7)
    with pytest.raises(TypeError, match=r"`simulation\.rtol` is given twice"):
        flightsim.glider(set={"simulation.rtol": 1e-9}, simulation__rtol=1e-10)


def test_a_bad_keyword_value_names_the_argument():
    with pytest.raises(flightsim.CaseError) as caught:
        flightsim.glider(cl=-1)
    assert str(caught.value) == "argument cl: `parameters.cl` must be > 0, got -1."
    assert (caught.value.key, caught.value.option) == ("parameters.cl", "cl")


def test_the_bundled_scenarios_are_the_commands(cli):
    case_b = flightsim.b727(beta0=0.1, t_final=30.0)
    assert case_b.case.name == "b727_beta" and case_b.case.simulation.t_final == 30.0
    assert flightsim.glider(sweep_cl=(0.8, 1.0, 0.1)).case.name == "glider_cl_sweep"
