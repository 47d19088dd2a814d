"""The public API: its doctested examples (docstrings and docs/api.md) and its contracts."""

from __future__ import annotations

import doctest
import json
import re
from fractions import Fraction

import numpy as np
import pytest

import flightsim
from flightsim import api, models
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
    with pytest.raises(
        TypeError, match=r"`parameters\.cl` is given twice, as `set` and as the keyword parameters__cl"
    ):
        flightsim.glider(set={"parameters": {"cl": 0.7}}, parameters__cl=0.7)  # a block and a key in it
    with pytest.raises(TypeError, match=r"as the keyword parameters and as the keyword parameters__cl"):
        flightsim.glider(parameters={"cl": 0.8}, parameters__cl=0.7)
    with pytest.raises(TypeError, match=r"cl and parameters both set `parameters\.cl`"):
        flightsim.glider(cl=0.8, parameters={"cl": 0.7})
    with pytest.raises(
        TypeError, match=r"`overrides` sets `initial\.h_ft` twice, as initial and as initial\.h_ft"
    ):
        flightsim.load({"model": "glider"}, {"initial": {"h_ft": 3}, "initial.h_ft": 4})


@pytest.mark.parametrize(
    ("call", "words"),
    [
        (lambda: flightsim.glider(set=[("parameters.cl", 0.5)]), "`set` maps dotted keys to values"),
        (lambda: flightsim.glider(set="parameters.cl=0.5"), "`set` maps dotted keys to values"),
        (lambda: flightsim.glider(set={1: 0.5}), "`set` maps dotted keys to values"),
        (lambda: flightsim.load(CONFIGS / "glider.yaml", [1]), "`overrides` maps dotted keys"),
        (lambda: flightsim.glider(set={"model": "b727"}), "`model` cannot change from glider here"),
        (lambda: flightsim.tune_pid(set={"model": "glider"}), "`model` cannot change from autopilot here"),
        (lambda: flightsim.b727(model="glider"), "`model` cannot change from b727 here"),
    ],
    ids=["pairs", "text", "key-not-text", "load-list", "glider-to-b727", "tune-pid-to-glider", "keyword"],
)
def test_overrides_that_are_no_mapping_of_keys_or_change_the_model_are_refused(call, words):
    with pytest.raises(TypeError) as caught:
        call()
    assert words in str(caught.value)


@pytest.mark.parametrize(
    ("cluster", "error", "words"),
    [
        ({"workers": 0}, ValueError, "`workers` must be >= 1, got 0"),
        ({"workers": -1}, ValueError, "`workers` must be >= 1, got -1"),  # once hung, starting no worker
        ({"workers": True}, TypeError, "a whole number, got True"),
        ({"workers": "2"}, TypeError, "a whole number, got '2'"),
        ({"workers": 1.5}, TypeError, "a whole number, got 1.5"),
        ({"scheduler": 8786}, TypeError, "`scheduler` is an address such as 'tcp://10.0.0.5:8786', got 8786"),
        ({"scheduler": "tcp://127.0.0.1:1", "workers": 2}, TypeError, "exclude each other"),
    ],
)
def test_cluster_arguments_are_checked_before_any_cluster_starts(cluster, error, words):
    with pytest.raises(error) as caught:
        flightsim.run(CONFIGS / "glider_monte_carlo.yaml", **cluster)
    assert words in str(caught.value)


def test_sequence_arguments_take_lists_and_arrays_and_set_may_name_the_model_itself():
    by_tuple = flightsim.glider(sweep_cl=(0.8, 1.0, 0.1)).results["best_cl"]
    assert flightsim.glider(sweep_cl=np.array([0.8, 1.0, 0.1])).results["best_cl"] == by_tuple
    assert flightsim.glider(sweep_cl=[0.8, 1.0, 0.1], set={"model": "glider"}).results["best_cl"] == by_tuple


@pytest.mark.parametrize(
    ("call", "words"),
    [
        (lambda: flightsim.glider(sweep_cl="0.5:1:0.1"), "`sweep_cl` is (start, stop, step), 3 numbers"),
        (lambda: flightsim.glider(sweep_cl=(0.5, 1)), "`sweep_cl` is (start, stop, step), 3 numbers"),
        (lambda: flightsim.tune_pid(gains=(1, 2)), "`gains` is (kp, ki, kd), 3 numbers; got (1, 2)"),
        (lambda: flightsim.glider(cl=[0.5]), "cl: [0.5] will not do (not a number)"),
        (lambda: flightsim.glider(cl="0.7"), "cl: '0.7' will not do (not a number)"),
        (lambda: flightsim.b727(t_final=True), "t_final: True will not do (not a number)"),
        (
            lambda: flightsim.b727(alpha0=np.bool_(True)),
            f"alpha0: {np.bool_(True)!r} will not do (not a number)",
        ),
        (lambda: flightsim.glider(cl=False), "cl: False will not do (not a number)"),
        (lambda: flightsim.b727(t_final=False), "t_final: False will not do (not a number)"),
        (lambda: flightsim.glider(cl=np.timedelta64(1, "s")), "will not do (not a number)"),
        (lambda: flightsim.tune_pid(tune="no"), "`tune` is True or False; got 'no'"),
    ],
    ids=[
        *("sweep-text", "sweep-two", "gains-two", "cl-list", "cl-text", "t_final-bool", "alpha0-numpy-bool"),
        *("cl-false", "t_final-false", "cl-timedelta", "tune-text"),
    ],
)
def test_a_flag_argument_of_the_wrong_shape_or_type_names_the_argument(call, words):
    with pytest.raises(TypeError) as caught:
        call()
    assert words in str(caught.value)


def test_numpy_numbers_are_numbers_wherever_a_case_takes_one():
    by_float = flightsim.glider(cl=1.0).results["x_touchdown_ft"]
    assert flightsim.glider(cl=np.int64(1)).results["x_touchdown_ft"] == by_float
    assert flightsim.load({"model": "glider", "parameters": {"cl": np.float32(0.5)}}).parameters.cl == 0.5
    spread = {"dist": "normal", "mean": np.float64(0.9), "std": np.float32(0.05)}
    drawn = {"n": np.int64(3), "seed": np.uint8(7), "cl": spread}
    case = flightsim.load({"model": "glider", "dispersion": drawn})
    assert (case.dispersion.n, case.dispersion.seed) == (3, 7) and type(case.dispersion.n) is int
    assert flightsim.load({"model": "glider", "dispersion": {**drawn, "n": np.float32(3)}}).dispersion.n == 3
    assert flightsim.load({"model": "b727", "linearize": {"enabled": np.True_}}).linearize.enabled is True
    texts = flightsim.load({"model": np.str_("glider"), "simulation": {"method": np.str_("DOP853")}})
    assert texts.simulation.method == "DOP853" and type(texts.simulation.method) is str  # numpy's strings
    with pytest.raises(flightsim.CaseError, match=r"`parameters.cl` must be a number, got the string '0\.7'"):
        flightsim.load({"model": "glider"}, {"parameters.cl": "0.7"})
    with pytest.raises(flightsim.CaseError) as refused:  # numpy counts its time spans as integers
        flightsim.load({"model": "glider"}, {"parameters.cl": np.timedelta64(5, "ns")})
    assert str(refused.value) == (
        "argument parameters.cl: `parameters.cl` must be a number, got a timedelta64."
    )
    for value, words in [
        (np.float64(1.0), "got 1.0."),  # the value as Python writes it, not numpy's repr
        (np.int64(5), "got 5."),
        (np.array([True, False]), "got a ndarray."),  # an array is no bool, nor a number
    ]:
        with pytest.raises(flightsim.CaseError) as refused:
            flightsim.load({"model": "glider", "simulation": {"method": value}})
        assert str(refused.value).endswith(words)
    for value in (np.array([True, False]), np.array(True)):
        with pytest.raises(flightsim.CaseError, match="must be true or false, got a ndarray"):
            flightsim.load({"model": "b727", "linearize": {"enabled": value}})
    with pytest.raises(flightsim.CaseError, match="must be a whole number"):
        flightsim.load({"model": "glider", "dispersion": {**drawn, "n": Fraction(10**400, 3)}})


def test_a_number_flag_of_zero_still_chooses_its_scenario():
    b727 = models.get("b727")
    assert b727.scenario({"theta_command": 0.0}) == "b727_pitch_hold"  # 0 == False, yet it is given
    assert b727.scenario({"beta0": 0}) == "b727_beta"
    assert b727.scenario({"beta0": None, "theta_command": None}) is None


@pytest.mark.parametrize("pairs", [[1], "elevator_rad:theta_rad", 5, [None]])
def test_linearize_pairs_are_a_list_of_strings(pairs):
    with pytest.raises(TypeError, match=r"`pairs` is a list of 'INPUT:OUTPUT' strings; got "):
        flightsim.linearize({"model": "b727"}, pairs)


def test_save_refuses_a_plots_that_is_no_bool(tmp_path):
    result = flightsim.glider(simulation__t_final=5.0)
    with pytest.raises(TypeError, match=r"`plots` is True or False; got 'no'"):
        result.save(tmp_path / "out", plots="no")
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("folder", [5, None, b"out"])
def test_save_refuses_a_folder_that_is_no_path(tmp_path, folder):
    result = flightsim.glider(simulation__t_final=5.0)
    with pytest.raises(TypeError, match=rf"^`folder` is the path of a folder to write into; got {folder!r}$"):
        result.save(folder)


def test_a_progress_that_cannot_be_called_is_refused_before_the_run(monkeypatch):
    from flightsim import studies

    monkeypatch.setattr(studies, "study", lambda *args, **kwargs: pytest.fail("the case ran"))
    with pytest.raises(TypeError, match=r"`progress` is a function of the share done, .*; got 3$"):
        flightsim.run({"model": "glider"}, progress=3)
    with pytest.raises(TypeError, match="`progress` is a function"):
        flightsim.glider(progress="yes")


def test_one_draw_is_one_draw_in_words_and_in_the_figure():
    drawn = {"n": 1, "cl": {"dist": "uniform", "low": 0.8, "high": 1.0}}
    result = flightsim.run({"model": "glider", "dispersion": drawn})
    assert result.answer.startswith("Monte Carlo of 1 draw (seed ")
    (figure,) = result.figures().values()
    assert ": 1 draw of " in figure.get_suptitle()


def test_a_bad_keyword_value_names_the_argument():
    with pytest.raises(flightsim.CaseError) as caught:
        flightsim.glider(cl=-1)
    assert str(caught.value) == "argument cl: `parameters.cl` must be > 0, got -1."
    assert (caught.value.key, caught.value.option) == ("parameters.cl", "cl")


def test_the_bundled_scenarios_are_the_commands(cli):
    case_b = flightsim.b727(beta0=0.1, t_final=30.0)
    assert case_b.case.name == "b727_beta" and case_b.case.simulation.t_final == 30.0
    assert flightsim.glider(sweep_cl=(0.8, 1.0, 0.1)).case.name == "glider_cl_sweep"


def test_run_refuses_an_expect_path_no_result_will_have_before_it_runs(monkeypatch, tmp_path):
    from flightsim import studies

    monkeypatch.setattr(studies, "study", lambda case, progress=None: pytest.fail("the case ran"))
    typo = tmp_path / "typo.yaml"
    typo.write_text("model: glider\nexpect: {x_touchdwn_ft: 1}\n")
    with pytest.raises(flightsim.CaseError, match=rf"^{re.escape(str(typo))}: `expect\.x_touchdwn_ft` names"):
        flightsim.run(typo)
    with pytest.raises(flightsim.CaseError, match=r"`expect\.x_touchdwn_ft` names no result; did you mean"):
        flightsim.run({"model": "glider", "expect": {"x_touchdwn_ft": 1}})
    with pytest.raises(
        flightsim.CaseError, match=r"`expect\.best_cll` names no result; did you mean `best_cl`"
    ):
        flightsim.glider(sweep_cl=(0.5, 1.0, 0.1), set={"expect.best_cll": 1})
