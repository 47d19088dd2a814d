"""The table of reference values (tests/references.yaml): its page, its users, the shipped configs."""

from __future__ import annotations

import importlib.util
import math
import re

import pytest

from flightsim.cases.expect import Expectations, evaluate
from flightsim.cases.yamlsafe import read_yaml
from flightsim.schema import convert
from tests.conftest import CONFIGS, ROOT
from tests.references import TABLE, entries, ref, table

# A config's `expect:` path P is the reference <prefix>.P: the naming rule of the table.
PREFIXES = {
    "glider.yaml": "glider.flight",
    "glider_cl_sweep.yaml": "glider.sweep",
    "b727_alpha.yaml": "b727.alpha",
    "b727_beta.yaml": "b727.beta",
    "autopilot.yaml": "autopilot",
}


def generator():
    spec = importlib.util.spec_from_file_location("reference_values", ROOT / "docs/tools/reference_values.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_every_entry_is_well_formed():
    """Loading checks each entry: a tolerance, a kind, its source or the commit that set it."""
    assert len(table()) == len(entries()) > 0
    for reference in table().values():
        assert reference.tolerance >= 0 and math.isfinite(reference.value), reference.name


def test_a_test_may_widen_a_tolerance_but_not_narrow_it():
    reference = ref("glider.flight.t_touchdown_s")
    assert reference.value + 0.5 == reference.approx(abs=1.0)
    assert reference.value + 2 * reference.tolerance != reference.approx()
    with pytest.raises(ValueError, match="cannot check it to"):
        reference.approx(abs=reference.tolerance / 10)
    with pytest.raises(KeyError, match=r"did you mean `glider\.flight\.t_touchdown_s`"):
        ref("glider.flight.t_touchdown")


def test_the_page_is_generated_from_the_table():
    page = ROOT / "docs" / "reference-values.md"
    assert page.read_text(encoding="utf-8") == generator().render(entries()), (
        "docs/reference-values.md is out of date: run python docs/tools/reference_values.py"
    )


def test_every_entry_is_used_by_a_test():
    """Each name appears, quoted, in a test file other than this one (an f-string's stem counts)."""
    sources = [
        p.read_text(encoding="utf-8")
        for p in (ROOT / "tests").rglob("*.py")
        if p.name not in ("test_references.py", "references.py")
    ]
    text = "\n".join(sources)
    stems = set(re.findall(r"""ref\(f["']([a-z0-9_.]+)\{""", text))
    unused = [
        name
        for name in table()
        if f'"{name}"' not in text and f"'{name}'" not in text and not any(name.startswith(s) for s in stems)
    ]
    assert unused == [], f"entries of {TABLE.name} no test uses"


def shipped_values():
    """(config, expect path, check) for every check of a config whose path has a reference."""
    return [
        (config, path, check)
        for config, prefix in PREFIXES.items()
        for path, check in read_yaml(CONFIGS / config)["expect"].items()
        if f"{prefix}.{path}" in table()
    ]


SHIPPED = shipped_values()


def test_each_mapped_config_has_values_in_the_table():
    assert {config for config, _, _ in SHIPPED} == set(PREFIXES)
    assert len(SHIPPED) >= 18


@pytest.mark.parametrize(("config", "path", "check"), SHIPPED, ids=[f"{c}:{p}" for c, p, _ in SHIPPED])
def test_shipped_expectations_agree_with_the_table(config, path, check):
    """The table's value passes the config's own check, so the file and the tests claim one number."""
    value = ref(f"{PREFIXES[config]}.{path}").value
    results = value
    for key in reversed(path.split(".")):
        results = {key: results}
    (outcome,) = evaluate(convert(Expectations, {path: check}, ("expect",)), results)
    assert outcome.passed, f"{config}: {outcome.detail}"
