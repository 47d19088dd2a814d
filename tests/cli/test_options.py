"""Options shared by the commands (flightsim/cli/_options.py): --set, usage errors, provenance."""

from __future__ import annotations

import json

import pytest

from tests.conftest import files_under


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("glider", "--cl", "abc"), "'abc' is not a valid float"),
        (("glider", "--cl", "-1"), "option --cl: `parameters.cl` must be > 0, got -1"),
        (("glider", "--sweep-cl", "1:2"), "expected START:STOP:STEP"),
        (("glider", "--cl", "1", "--sweep-cl", "0.5:1:0.1"), "exclude each other"),
        (("glider", "--bogus"), "No such option"),
        (("run",), "Missing argument"),
        (("run", "nowhere"), "nowhere: no such file or folder"),
        (("run", "--jobs", "0", "x.yaml"), "--jobs"),
        (("glider", "--format", "gif"), "'gif' is not one of 'png', 'svg', 'pdf'"),
        (("tune-pid", "--dpi", "5"), "5 is not in the range 20<=x<=1200"),
        (("run", "--format", "jpg", "x.yaml"), "--format"),
    ],
)
def test_usage_errors_exit_2(cli, args, message):
    result = cli(*args)
    assert result.exit_code == 2
    assert message in result.stderr


def test_set_overrides_any_key_with_a_yaml_value(cli, tmp_path):
    result = cli("glider", "--set", "initial.h_ft=2500", "--set", "simulation.rtol=1e-10", "--no-plots")
    assert result.exit_code == 0, result.output
    case = json.loads((tmp_path / "out" / "glider" / "summary.json").read_text())["case"]
    assert case["initial"]["h_ft"] == 2500.0 and case["simulation"]["rtol"] == 1e-10


@pytest.mark.parametrize(
    ("item", "message"),
    [
        ("initial.h_ft=-3", "option --set initial.h_ft: `initial.h_ft` must be > 0, got -3."),
        ("initial.hh=3", "option --set initial.hh: `initial.hh` is not a known key"),
        ("x", "expected KEY=VALUE"),
        ("x=[1", "is not valid YAML"),
        (".cl=1", "'.cl' is not a dotted key: a part between its dots is empty"),
        ("simulation..rtol=1", "'simulation..rtol' is not a dotted key"),
    ],
)
def test_bad_set_exits_2(cli, tmp_path, item, message):
    result = cli("glider", "--set", item)
    assert result.exit_code == 2
    assert message in result.stderr
    assert files_under(tmp_path) == []


def test_a_cross_field_error_names_the_option_that_caused_it(cli, tmp_path):
    result = cli("b727", "--t-final", "1e9")
    assert result.exit_code == 2
    assert result.stderr.startswith("Error: option --t-final: `simulation.output_step` gives 2e+10 rows")
    assert files_under(tmp_path) == []
