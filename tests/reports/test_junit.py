"""`flightsim run --junit`: a testcase a case, failures with their numbers, valid against the JUnit schema."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import xmlschema

from tests.conftest import CONFIGS

SCHEMA = xmlschema.XMLSchema(Path(__file__).with_name("junit.xsd"))


def write_case(folder, name, expect, model="glider"):
    (folder / f"{name}.yaml").write_text(
        f"model: {model}\nname: {name}\nsimulation: {{output_step: 1.0}}\nexpect:\n{expect}"
    )


def junit(cli, *args):
    result = cli("run", *args, "--no-plots", "--junit", "junit.xml")
    SCHEMA.validate("junit.xml")  # raises with the offending element if not valid
    return result, ET.parse("junit.xml").getroot()


def test_a_failed_check_is_a_failure_with_its_numbers(cli, tmp_path):
    write_case(tmp_path, "fine", "  reaches_land: true\n")
    write_case(tmp_path, "seed", "  reaches_land: true\n  t_touchdown_s: {value: 515.549, tol: 0.1}\n")
    write_case(tmp_path, "short", "  x_touchdown_ft: {min: 30000}\n")
    result, root = junit(cli, tmp_path)
    assert result.exit_code == 1
    suite = root.find("testsuite")
    assert (suite.get("tests"), suite.get("failures"), suite.get("errors")) == ("3", "2", "0")
    cases = suite.findall("testcase")
    assert [(c.get("classname"), c.get("name")) for c in cases] == [
        ("glider", "fine"),
        ("glider", "seed"),
        ("glider", "short"),
    ]
    assert all(float(c.get("time")) > 0 for c in cases)
    assert cases[0].find("failure") is None
    (near,) = cases[1].findall("failure")
    # the touchdown of the default glider is 514.4446 s (tests/references.yaml): 1.104 s early, 1.004 past tol
    assert near.get("message") == ("t_touchdown_s: got 514.4446394, expected 515.549 ± 0.1 (missed by 1.004)")
    assert "tol: 0.1" in near.text and "line: 6" in near.text
    (low,) = cases[2].findall("failure")
    assert low.get("message").startswith("x_touchdown_ft: got 24740.18481, expected within [30000, inf]")


def test_invalid_and_numerical_failures_are_errors(cli, tmp_path, broken_rhs):
    import numpy as np

    write_case(tmp_path, "nan", "  reaches_land: true\n")
    result, root = junit(cli, tmp_path / "nan.yaml")
    assert result.exit_code == 0  # the rhs is fine until patched
    broken_rhs("glider", lambda t, y, p: np.full(4, np.nan))
    result, root = junit(cli, tmp_path / "nan.yaml")
    assert result.exit_code == 3
    (error,) = root.iter("error")
    assert error.get("type") == "NumericalFailure" and "non-finite" in error.get("message")
    (tmp_path / "bad.yaml").write_text("model: glider\nsimulation: {t_final: -1}\n")
    result, root = junit(cli, tmp_path / "bad.yaml", tmp_path / "nan.yaml")
    assert result.exit_code == 2
    bad, nan = root.iter("testcase")
    assert bad.find("error").get("type") == "InvalidCase" and "`simulation.t_final`" in bad.find("error").text
    assert nan.find("skipped") is not None  # valid, but nothing runs while a file is bad
    assert root.find("testsuite").get("skipped") == "1"


def test_the_shipped_configs_give_one_testcase_each(shipped_run):
    SCHEMA.validate(str(shipped_run / "junit.xml"))
    root = ET.parse(shipped_run / "junit.xml").getroot()
    names = [c.get("name") for c in root.iter("testcase")]
    assert names == sorted(p.stem for p in CONFIGS.glob("*.yaml"))
    assert not list(root.iter("failure")) and not list(root.iter("error"))


def test_the_schema_refuses_what_reporters_would_drop(tmp_path):
    """The schema is a real check: a testcase without a name, or a count that is not a number, fails."""
    (tmp_path / "a.xml").write_text(
        '<testsuites><testsuite name="s" tests="1"><testcase/></testsuite></testsuites>'
    )
    (tmp_path / "b.xml").write_text('<testsuites><testsuite name="s" tests="one"/></testsuites>')
    for name in ("a.xml", "b.xml"):
        assert not SCHEMA.is_valid(str(tmp_path / name))


def test_a_models_own_verdict_is_a_study_failure(cli, tmp_path):
    """The source's starting gains, evaluated without tuning, miss the autopilot's specification."""
    (tmp_path / "untuned.yaml").write_text("model: autopilot\ntuning: {enabled: false}\n")
    result, root = junit(cli, tmp_path / "untuned.yaml")
    assert result.exit_code == 1
    (case,) = root.iter("testcase")
    (failure,) = case.findall("failure")
    assert failure.get("type") == "study" and failure.get("message") == failure.text
    assert case.get("classname") == "autopilot" and root.find("testsuite").get("failures") == "1"
