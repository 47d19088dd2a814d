"""Case validation: every mistake names the file and the dotted key, and says what was expected."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from flightsim.cases import Override, Simulation, case_from_mapping, default_case, load_case
from flightsim.errors import CaseError
from flightsim.models.glider.case import GliderCase
from flightsim.schema import Invalid, to_plain


def bad(data: dict, pattern: str) -> None:
    with pytest.raises(CaseError, match=pattern):
        case_from_mapping({"model": "glider", **data}, "case.yaml")


def test_defaults_are_the_source_case():
    case = default_case("glider")
    p, y0 = case.parameters, case.initial
    assert (p.cl, p.cd0, p.k_induced, p.k_aero_per_ft, p.g_ftps2) == (0.9, 0.035, 0.04681, 0.0153, 32.17)
    assert (y0.vx_ftps, y0.vh_ftps, y0.h_ft, y0.x_ft) == (51.0, 0.0, 2000.0, 0.0)
    assert p.land_distance_ft == 20_000.0
    assert case.sweep is None and len(case.expect) == 0


def test_partial_section_keeps_the_models_other_defaults():
    case = case_from_mapping({"model": "glider", "simulation": {"rtol": 1e-9}}, "x.yaml")
    assert case.simulation.rtol == 1e-9
    assert case.simulation.t_final == default_case("glider").simulation.t_final


def test_records_are_frozen_and_self_checking():
    case = default_case("glider")
    with pytest.raises(dataclasses.FrozenInstanceError):
        case.name = "other"
    with pytest.raises(Invalid, match="`t_final` must be > 0"):
        Simulation(t_final=-5)


@pytest.mark.parametrize(
    ("data", "pattern"),
    [
        ({"simulaton": {}}, r"case\.yaml: `simulaton` is not a known key; did you mean `simulation`\?"),
        (
            {"simulation": {"rtoll": 1e-6}},
            r"`simulation\.rtoll` is not a known key; did you mean `simulation\.rtol`\?",
        ),
        ({"parameters": {"cl": True}}, r"`parameters\.cl` must be a number, got true"),
        ({"parameters": {"cl": "0.9"}}, r"`parameters\.cl` must be a number, got the string '0\.9'"),
        ({"parameters": {"cl": float("inf")}}, r"`parameters\.cl` must be a finite number, got inf"),
        ({"parameters": {"cd0": float("nan")}}, r"`parameters\.cd0` must be a finite number, got nan"),
        ({"parameters": {"cl": 0}}, r"`parameters\.cl` must be > 0, got 0"),
        ({"parameters": {"cl": 3.5}}, r"`parameters\.cl` must be <= 3, got 3\.5"),
        ({"parameters": [1, 2]}, r"`parameters` must be a mapping of keys, got a list"),
        ({"simulation": {"t_final": 0}}, r"`simulation\.t_final` must be > 0, got 0"),
        ({"simulation": {"rtol": -1e-6}}, r"`simulation\.rtol` must be > 0"),
        ({"simulation": {"rtol": 1e-16}}, r"`simulation\.rtol` must be >= 1e-13"),
        ({"simulation": {"atol": -1}}, r"`simulation\.atol` must be >= 0"),
        ({"simulation": {"method": "RK54"}}, r"`simulation\.method` must be one of .*did you mean `RK45`\?"),
        (
            {"simulation": {"t_final": 1e12, "output_step": 1e-3}},
            r"`simulation\.output_step` gives 1e\+15 rows .* must be >= 5e\+05 s",
        ),
        ({"initial": {"h_ft": -10}}, r"`initial\.h_ft` must be > 0"),
        ({"initial": {"x_ft": 25000}}, r"`initial\.x_ft` must be short of the land"),
        ({"name": "../escape"}, r"`name` must be letters, digits"),
        (
            {"name": "a" * 101},
            r"`name` must be .* at most 100 of them, .*, got the string 'a{60}'\.\.\. \(101 characters\)",
        ),
        ({"name": 5}, r"`name` must be a string, got 5"),
        ({"sweep": {"cl": {"start": 0.5, "stop": 0.2, "step": 0.1}}}, r"`sweep\.cl\.stop` must be >= start"),
        ({"sweep": {"cl": {"start": 0.5, "stop": 1, "step": 0}}}, r"`sweep\.cl\.step` must be > 0"),
        (
            {"sweep": {"cl": {"start": 0.5, "stop": 1, "step": 2}}},
            r"`sweep\.cl\.step` is 2, more than stop - start = 0\.5: the range would hold 0\.5 alone; give a "
            r"smaller step, or stop = start for one value\.",
        ),
        (
            {"sweep": {"cl": {"start": 0.5, "stop": 5, "step": 0.1}}},
            r"`sweep\.cl` reaches 5, but `parameters\.cl` must be <= 3",
        ),
        (
            {"sweep": {"cl": {"start": 0.5, "stop": 1}}},
            r"`sweep\.cl` is a range without `step`; a range gives start, stop and step",
        ),
        (
            {"sweep": {"cl": {"start": 0.5, "stop": 1, "stp": 0.1}}},
            r"`sweep\.cl\.stp` is not a key of a range \(start, stop, step\)",
        ),
        ({"sweep": {"cl": []}}, r"`sweep\.cl` must hold at least one value, got an empty list"),
        ({"sweep": {"cl": {"values": []}}}, r"`sweep\.cl\.values` must hold at least one value"),
        ({"sweep": {"cl": {"values": 5}}}, r"`sweep\.cl\.values` must be a list of values, got 5"),
        (
            {"sweep": {"cl": {"values": {"start": 0.8, "stop": 0.9, "step": 0.1}}}},
            r"`sweep\.cl\.values` must be a list of values, got a mapping",
        ),
        (
            {"sweep": {"cl": 3}},
            r"`sweep\.cl` must be \{start, stop, step\} or a list of values, got 3",
        ),
        (
            {"sweep": {"cdo": [0.1, 0.2]}},
            r"`sweep\.cdo` is not a number of parameters or initial; did you mean `parameters\.cd0`\?",
        ),
        (
            {"sweep": {"initial.h_ft": [-5, 100]}},
            r"`sweep\.initial\.h_ft` reaches -5, but `initial\.h_ft` must be > 0",
        ),
        (
            {"sweep": {"cl": [0.5], "h_ft": [1e3], "vx_ftps": [50]}},
            r"`sweep` sweeps one key or a grid of two, got 3",
        ),
        ({"sweep": {"cl": [0.5], "parameters.cl": [0.6]}}, r"`sweep\.parameters\.cl` is `cl` again"),
        ({"sweep": {"cl": [0.5], "result": "range"}}, r"`sweep\.result` is not a result of a glider batch"),
        ({"dispersion": {"cl": {"dist": "normal", "mean": 0.9, "std": 0.01}}}, r"`dispersion\.n` is missing"),
        (
            {"dispersion": {"n": 0, "cl": {"dist": "normal", "mean": 0.9, "std": 0.01}}},
            r"`dispersion\.n` must be between 1",
        ),
        (
            {"dispersion": {"n": 10**400, "cl": {"dist": "normal", "mean": 0.9, "std": 0.01}}},
            r"`dispersion\.n` must be between 1 and 10,000,000, got an integer of about 400 digits\.$",
        ),
        (
            {"dispersion": {"n": 1, "cl": {"dist": "normal", "mean": 0.9, "std": 10}}},
            r"`dispersion\.cl` reaches .*, but `parameters\.cl` must be <= 3, got .* \(1 of 1 draw; narrow",
        ),
        (
            {"dispersion": {"n": 10, "seed": -1, "cl": {"dist": "normal", "mean": 0.9, "std": 0.01}}},
            r"`dispersion\.seed` must be >= 0",
        ),
        (
            {"dispersion": {"n": 10, "cl": {"dist": "normal", "mean": 0.9}}},
            r"`dispersion\.cl\.std` is missing",
        ),
        (
            {"dispersion": {"n": 10, "cl": {"dist": "normal", "mean": 0.9, "std": -1}}},
            r"`dispersion\.cl\.std` must be >= 0",
        ),
        (
            {"dispersion": {"n": 10, "cl": {"dist": "gauss", "mean": 0.9, "std": 1}}},
            r"`dispersion\.cl\.dist` must be one of 'normal', 'uniform'",
        ),
        (
            {"dispersion": {"n": 10, "cl": {"dist": "uniform", "low": 0.9, "high": 0.5}}},
            r"`dispersion\.cl\.high` must be > low",
        ),
        (
            {"dispersion": {"n": 10, "cl": {"dist": "uniform", "low": 0.5, "high": 0.9, "std": 1}}},
            r"`dispersion\.cl\.std` does not belong to a uniform",
        ),
        (
            {"dispersion": {"n": 1000, "cl": {"dist": "normal", "mean": 0.9, "std": 0.5}}},
            r"`dispersion\.cl` reaches .* but `parameters\.cl` must be > 0.* of 1,000 draws; narrow the",
        ),
        ({"dispersion": {"n": 10}}, r"`dispersion` disperses nothing"),
        (
            {
                "dispersion": {
                    "n": 10,
                    "cl": {"dist": "uniform", "low": 0.5, "high": 0.9},
                    "results": ["nope"],
                }
            },
            r"`dispersion\.results\.0` is not a result",
        ),
        (
            {
                "dispersion": {"n": 10, "cl": {"dist": "uniform", "low": 0.5, "high": 0.9}},
                "sweep": {"cl": [1]},
            },
            r"`dispersion` cannot be combined with `sweep`",
        ),
        ({"sweep": {"cl": [0.5, "x"]}}, r"`sweep\.cl\.1` must be a number"),
        (
            {"sweep": {"cl": {"start": 0.1, "stop": 3, "step": 1e-6}}},
            r"`sweep\.cl\.step` gives .* cases; at most",
        ),
        (
            {"expect": {"x_touchdown_ft": {"value": 1}}},
            r"`expect\.x_touchdown_ft` needs both `value` and `tol`",
        ),
        (
            {"expect": {"x_touchdown_ft": {"value": 1, "tol": -1}}},
            r"`expect\.x_touchdown_ft\.tol` must be >= 0",
        ),
        (
            {"expect": {"x_touchdown_ft": {"min": 2, "max": 1}}},
            r"`expect\.x_touchdown_ft` has `min` 2 above `max` 1",
        ),
        ({"expect": {"x_touchdown_ft": {"near": 1}}}, r"`expect\.x_touchdown_ft` has the unknown key `near`"),
        ({"expect": [1]}, r"`expect` must be a mapping of result paths"),
    ],
)
def test_bad_values_name_the_key(data, pattern):
    bad(data, pattern)


def test_model_is_required_and_checked():
    with pytest.raises(CaseError, match=r"f\.yaml: `model` is missing; expected one of 'glider'"):
        case_from_mapping({"name": "x"}, "f.yaml")
    with pytest.raises(CaseError, match=r"`model` is the string 'glidr'.*did you mean `glider`\?"):
        case_from_mapping({"model": "glidr"}, "f.yaml")


def test_top_level_must_be_a_mapping():
    with pytest.raises(CaseError, match=r"f\.yaml: the top level must be a mapping of case keys, got a list"):
        case_from_mapping([1, 2], "f.yaml")


def test_override_errors_name_the_option():
    with pytest.raises(CaseError, match=r"^option --cl: `parameters\.cl` must be > 0, got -1\.$"):
        default_case("glider", {"parameters.cl": Override(-1.0, "--cl")})


@pytest.mark.parametrize("stem", ["my case", ".hidden", "-k"])
def test_a_file_name_that_cannot_name_the_case_says_so(tmp_path, stem):
    path = tmp_path / f"{stem}.yaml"
    path.write_text("model: glider\n")
    with pytest.raises(CaseError) as caught:
        load_case(path)
    assert caught.value.key == "name" and caught.value.file == str(path)
    assert f"the case is named after the file, {stem!r}, and a name must be letters" in str(caught.value)
    assert "rename the file, or give the case a `name`" in str(caught.value)
    assert load_case(path, {"name": Override("fine", "--set name")}).name == "fine"


def test_file_name_defaults_from_stem_and_round_trips(tmp_path):
    path = tmp_path / "my_case.yaml"
    path.write_text("model: glider\nparameters: {cl: 0.8}\nsimulation: {rtol: 1e-9}\n")
    case = load_case(path)
    assert case.name == "my_case"
    again = case_from_mapping(to_plain(case), "round-trip")
    assert again == case


def test_exponent_tolerance_in_a_file(tmp_path):
    path = tmp_path / "tol.yaml"
    path.write_text("model: glider\nsimulation:\n  rtol: 1e-10\n  atol: 1e-10\n")
    assert load_case(path).simulation.rtol == 1e-10


def test_sweep_forms():
    by_range = case_from_mapping(
        {"model": "glider", "sweep": {"cl": {"start": 0.5, "stop": 1.0, "step": 0.1}}}, "s"
    )
    ((key, axis),) = by_range.sweep.axes
    assert key == "cl" and len(axis.values) == 6 and axis.values[-1] == pytest.approx(1.0)
    by_list = case_from_mapping({"model": "glider", "sweep": {"parameters.cl": [0.6, 0.7]}}, "s")
    assert by_list.sweep.axes[0][1].values == (0.6, 0.7)
    assert isinstance(by_list, GliderCase)


def test_overrides_from_python_are_plain_values():
    assert default_case("glider", {"parameters.cl": 0.7}).parameters.cl == 0.7
    with pytest.raises(CaseError) as plain:
        default_case("glider", {"parameters.cl": -1})
    assert str(plain.value) == "`parameters.cl` must be > 0, got -1."


def test_draws_are_keyed_by_block_not_by_n_nor_by_how_they_are_cut():
    from flightsim.cases.ensembles import DRAW_BLOCK, Dispersion

    def block(n):
        return Dispersion.from_yaml(
            {
                "n": n,
                "seed": 11,
                "cl": {"dist": "normal", "mean": 0.9, "std": 0.05},
                "h_ft": {"dist": "uniform", "low": 1900, "high": 2100},
            },
            ("dispersion",),
        )

    big = block(3 * DRAW_BLOCK + 17)
    whole = big.draws()
    assert [v.size for v in whole.values()] == [3 * DRAW_BLOCK + 17] * 2
    for start, stop in [(0, 5), (DRAW_BLOCK - 3, DRAW_BLOCK + 3), (5000, 3 * DRAW_BLOCK + 17), (7, 7)]:
        part = big.draws(start, stop)
        for key in whole:
            assert np.array_equal(part[key], whole[key][start:stop])
    small = block(100).draws()  # a shorter dispersion draws the same first values
    assert all(np.array_equal(small[key], whole[key][:100]) for key in whole)
    # Block b comes from the b-th child of SeedSequence(seed): each key's block in turn.
    rng = np.random.default_rng(np.random.SeedSequence(11).spawn(3)[2])
    cl, h = rng.normal(0.9, 0.05, DRAW_BLOCK), rng.uniform(1900, 2100, DRAW_BLOCK)
    assert np.array_equal(whole["cl"][2 * DRAW_BLOCK : 3 * DRAW_BLOCK], cl)
    assert np.array_equal(whole["h_ft"][2 * DRAW_BLOCK : 3 * DRAW_BLOCK], h)


def test_ten_million_draws_are_allowed_and_more_are_not():
    case = case_from_mapping(
        {
            "model": "glider",
            "dispersion": {"n": 10_000_000, "cl": {"dist": "normal", "mean": 0.9, "std": 0.01}},
        },
        "case.yaml",
    )
    assert case.dispersion.n == 10_000_000
    bad(
        {"dispersion": {"n": 10_000_001, "cl": {"dist": "normal", "mean": 0.9, "std": 0.01}}},
        r"`dispersion\.n` must be between 1 and 10,000,000, got 10000001",
    )


def test_a_dispersions_check_looks_at_its_draws_a_part_at_a_time_with_the_same_verdict(monkeypatch):
    # The draws' range and the count of draws out of bounds are gathered over parts of
    # CHECK_DRAWS draws (so the check's memory does not grow with n): the same message as the
    # check over all draws at once.
    from flightsim.cases import ensembles

    mapping = {"model": "glider", "dispersion": {"n": 500, "cl": {"dist": "normal", "mean": 0.2, "std": 0.2}}}

    def message():
        with pytest.raises(CaseError) as caught:
            case_from_mapping(mapping, "t.yaml")
        return str(caught.value)

    whole = message()
    assert "(" in whole and "of 500 draws; narrow the distribution)" in whole
    draws = ensembles.Dispersion.draws
    monkeypatch.setattr(ensembles, "CHECK_DRAWS", 64)
    asked = []
    monkeypatch.setattr(
        ensembles.Dispersion, "draws", lambda self, a=0, b=None: asked.append((a, b)) or draws(self, a, b)
    )
    assert message() == whole
    assert asked[:2] == [(0, 64), (64, 128)] and all(b - a == 64 for a, b in asked)
