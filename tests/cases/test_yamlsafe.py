"""The strict YAML reader: safe_load semantics with the YAML 1.1 traps closed."""

from __future__ import annotations

import pytest

from flightsim.cases.yamlsafe import MAX_BYTES, parse_yaml, read_yaml
from flightsim.errors import CaseError


@pytest.mark.parametrize(
    ("text", "value"),
    [("1e-8", 1e-8), ("-2E+3", -2000.0), ("1.5e-3", 1.5e-3), ("7", 7), ("1_000", 1000), ("0.1", 0.1)],
)
def test_numbers_read_as_numbers(text, value):
    got = parse_yaml(f"a: {text}")["a"]
    assert got == value
    assert type(got) is type(value)


def test_quoted_exponent_stays_a_string():
    assert parse_yaml("a: '1e-8'")["a"] == "1e-8"


def test_exponent_floats_do_not_leak_into_pyyaml_itself():
    import yaml

    assert yaml.safe_load("a: 1e-8")["a"] == "1e-8"  # PyYAML's own YAML 1.1 behaviour, unchanged


def test_duplicate_key_names_the_dotted_key_and_lines():
    with pytest.raises(CaseError, match=r"f\.yaml: duplicate key `simulation\.rtol` \(lines 2 and 3\)"):
        parse_yaml("simulation:\n  rtol: 1\n  rtol: 2\n", source="f.yaml")


@pytest.mark.parametrize(
    "text",
    [
        "a: !!python/object:os.system ls",
        "!!python/name:os.system",
        "a: !!binary aGk=",
        "a: !mine 3",
        "a: !!set {x}",
    ],
)
def test_tags_are_refused(text):
    with pytest.raises(CaseError, match="tags are not allowed"):
        parse_yaml(text, source="f.yaml")


def test_alias_bomb_is_refused_without_expanding():
    levels = ["a: &a [x, x, x, x, x, x, x, x, x, x]"]
    for i, name in enumerate("bcdefghij"):
        prev = "abcdefghij"[i]
        levels.append(f"{name}: &{name} [" + ", ".join([f"*{prev}"] * 10) + "]")
    with pytest.raises(
        CaseError, match=r"holds more than 100,000 nodes \(an alias counted as what it expands"
    ):
        parse_yaml("\n".join(levels), source="bomb.yaml")  # 10**10 nodes if expanded


def test_a_file_of_too_many_plain_keys_is_refused_without_a_word_of_aliases():
    text = "".join(f"k{i}: 1\n" for i in range(60_000))  # 600 kB: within the size limit
    with pytest.raises(CaseError, match=r"^many\.yaml: `<top level>` holds more than 100,000 nodes"):
        parse_yaml(text, source="many.yaml")


def test_modest_aliases_are_fine():
    data = parse_yaml("base: &b {rtol: 1e-9}\nsimulation: *b\n")
    assert data["simulation"] == {"rtol": 1e-9}


def test_recursive_alias_is_refused():
    with pytest.raises(CaseError, match="refers to itself"):
        parse_yaml("a: &a [1, *a]")


@pytest.mark.parametrize("text", ["", "   \n", "# only a comment\n"])
def test_empty_document(text):
    with pytest.raises(CaseError, match="is empty"):
        parse_yaml(text, source="e.yaml")


def test_syntax_error_gives_line_and_column():
    with pytest.raises(CaseError, match=r"not valid YAML: .*line 2, column"):
        parse_yaml("a: [1, 2\nb: 3", source="s.yaml")


def test_deep_nesting_is_an_error_not_a_crash():
    with pytest.raises(CaseError, match="nested too deeply"):
        parse_yaml("[" * 5000 + "]" * 5000)


def test_file_errors(tmp_path):
    with pytest.raises(CaseError, match="cannot be read"):
        read_yaml(tmp_path / "missing.yaml")
    with pytest.raises(CaseError, match="is a folder"):
        read_yaml(tmp_path)
    binary = tmp_path / "bin.yaml"
    binary.write_bytes(b"a: \xff\xfe")
    with pytest.raises(CaseError, match="not UTF-8"):
        read_yaml(binary)
    big = tmp_path / "big.yaml"
    big.write_text("#" * (MAX_BYTES + 1))
    with pytest.raises(CaseError, match="bytes; a case file may be"):
        read_yaml(big)


def test_key_lines_give_the_line_of_every_key_by_dotted_path(tmp_path):
    from flightsim.cases.yamlsafe import key_lines

    path = tmp_path / "case.yaml"
    path.write_text(
        "# a comment\nmodel: glider\nexpect:\n  reaches_land: true\n\n  modes.dutch_roll.zeta: {max: 0.2}\n"
    )
    lines = key_lines(path)
    assert lines["model"] == 2 and lines["expect"] == 3
    assert lines["expect.reaches_land"] == 4 and lines["expect.modes.dutch_roll.zeta"] == 6
    assert lines["expect.modes.dutch_roll.zeta.max"] == 6
    path.write_text("model: [unclosed\n")
    assert key_lines(path) == {}
