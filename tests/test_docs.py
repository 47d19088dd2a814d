"""The documentation says what the program does: printed examples, case reference, output keys.

* Every example of README.md and docs/*.md (a fenced block whose first line starts with
  ``$ flightsim ``, see :mod:`tests.docexamples`) is run, and its output and exit code compared.
* The generated case reference of docs/case-files.md is what the records render to now.
* The `results` and `solver` keys of docs/outputs.md are those of the shipped cases' summaries.
"""

from __future__ import annotations

import importlib.util
import json
import re
import shlex
from pathlib import Path

import pytest
from click.testing import CliRunner

from flightsim import models
from flightsim.cases import case_from_mapping, load_case
from flightsim.cases.yamlsafe import parse_yaml
from flightsim.cli import main
from tests.conftest import CONFIGS, ROOT
from tests.docexamples import examples, fenced_blocks, matches

CASE_TYPES = [(name, model.case) for name, model in models.all_models().items()]


def _load_tool(name: str):
    """``docs/tools/<name>.py`` as a module (docs/ is not a package)."""
    spec = importlib.util.spec_from_file_location(name, ROOT / "docs" / "tools" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


case_reference = _load_tool("case_reference")

PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
EXAMPLES = [example for page in PAGES for example in examples(page, ROOT)]


# -- printed examples --------------------------------------------------------------------------
@pytest.fixture(scope="session")
def run_example(tmp_path_factory):
    """Run ``flightsim ARGS`` once a session, each command in a fresh folder holding ``configs/``."""
    done: dict[str, object] = {}

    def run(args: str):
        if args not in done:
            folder = tmp_path_factory.mktemp("example")
            (folder / "configs").symlink_to(CONFIGS, target_is_directory=True)
            with pytest.MonkeyPatch.context() as patch:
                patch.chdir(folder)
                done[args] = CliRunner().invoke(main, shlex.split(args), catch_exceptions=False)
        return done[args]

    return run


def test_pages_have_examples():
    assert {e.page for e in EXAMPLES} >= {"README.md", "docs/glider.md", "docs/b727.md", "docs/autopilot.md"}


@pytest.mark.parametrize("example", EXAMPLES, ids=[e.id for e in EXAMPLES])
def test_example_prints_what_the_page_says(example, run_example):
    result = run_example(example.args)
    got = result.output.splitlines()
    assert matches(example.output, got), (
        f"{example.id}: the page shows\n"
        + "\n".join(example.output)
        + "\n\nbut the command prints\n"
        + result.output
    )
    assert result.exit_code == example.exit_code, f"{example.id}: exit {result.exit_code}\n{result.output}"


def test_no_wall_times_in_examples():
    for example in EXAMPLES:
        for line in example.output:
            assert not re.search(r"\bin \d+(\.\d+)? s\b", line), f"{example.id}: a wall time: {line}"


def test_matching_with_ellipsis():
    assert matches(["a", "...", "d"], ["a", "b", "c", "d"])
    assert matches(["a", "...", "b"], ["a", "b"])
    assert not matches(["a", "b"], ["a", "b", "c"])
    assert not matches(["a", "...", "d"], ["a", "b", "c"])


# -- the README as the front door --------------------------------------------------------------
def test_readme_front_door():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert len(text.splitlines()) < 300
    blocks = [body for _, tag, body in fenced_blocks(text)]
    assert ["pip install . && flightsim run configs/"] in blocks
    assert ['pip install -e ".[test]" && pytest'] in blocks
    assert re.search(r'^pip install -e "\.\[test\]"', text, re.M)  # what .ci/run greps
    for page in ("glider", "b727", "autopilot", "case-files", "outputs", "numerics", "benchmarks", "api"):
        assert f"(docs/{page}.md)" in text, page


def _slug(heading: str) -> str:
    """GitHub's anchor of a heading."""
    text = re.sub(r"[^\w\- ]", "", heading.strip().lower())
    return text.replace(" ", "-")


def _anchors(path: Path) -> set[str]:
    text = path.read_text(encoding="utf-8")
    outside = "\n".join(line for line in _outside_fences(text.splitlines()) if re.match(r"#{1,6} ", line))
    return {_slug(line.lstrip("#")) for line in outside.splitlines()}


def _outside_fences(lines: list[str]):
    fenced = False
    for line in lines:
        if line.startswith("```"):
            fenced = not fenced
        elif not fenced:
            yield line


@pytest.mark.parametrize("page", PAGES, ids=[str(p.relative_to(ROOT)) for p in PAGES])
def test_links_resolve(page):
    text = "\n".join(_outside_fences(page.read_text(encoding="utf-8").splitlines()))
    for target in re.findall(r"\]\(([^)\s]+)\)", text):
        if re.match(r"[a-z]+://", target):
            continue
        file, _, anchor = target.partition("#")
        path = (page.parent / file).resolve() if file else page
        assert path.exists(), f"{page.name}: link to missing {target}"
        if anchor and path.suffix == ".md":
            assert anchor in _anchors(path), f"{page.name}: no heading for {target}"


# -- case files --------------------------------------------------------------------------------
CASE_PAGE = ROOT / "docs" / "case-files.md"


def test_case_reference_is_generated_from_the_records():
    text = CASE_PAGE.read_text(encoding="utf-8")
    assert case_reference.replace_block(text, case_reference.render(CASE_TYPES)) == text, (
        "docs/case-files.md disagrees with the records; run python docs/tools/case_reference.py"
    )


def test_case_reference_lists_every_model_and_key():
    rendered = case_reference.render(CASE_TYPES)
    for model, _ in CASE_TYPES:
        assert f"### `model: {model}`" in rendered
    for key in ("`cl`", "`p_beta`", "`rudder_rad`", "`max_relative_gap`", "`max_step`"):
        assert key in rendered


def test_case_reference_links_to_prose():
    anchors = _anchors(CASE_PAGE)
    for anchor in {a for _, a in case_reference.FORMS.values()}:
        assert anchor.lstrip("#") in anchors, anchor


YAML_BLOCKS = [
    (line, body) for line, tag, body in fenced_blocks(CASE_PAGE.read_text(encoding="utf-8")) if tag == "yaml"
]


@pytest.mark.parametrize(
    "line,body", YAML_BLOCKS, ids=[f"docs/case-files.md:{line}" for line, _ in YAML_BLOCKS]
)
def test_case_file_examples_are_valid(line, body):
    data = parse_yaml("\n".join(body), f"docs/case-files.md:{line}")
    if "model" not in data:  # a fragment: a block of a glider case
        data = {"model": "glider", **data}
    case_from_mapping(data, f"docs/case-files.md:{line}")


# -- outputs -----------------------------------------------------------------------------------
OUTPUTS_PAGE = ROOT / "docs" / "outputs.md"
TAG = re.compile(r"<!-- keys: (results|solver); runs: ([\w\-, ]+) -->")


def run_kind(path: Path) -> str:
    case = load_case(path)
    if case.model == "autopilot":
        return "tune-pid"
    if getattr(case, "sweep", None) is not None:
        return "glider-cl-sweep" if case.is_cl_sweep else "sweep"
    if getattr(case, "dispersion", None) is not None:
        return "dispersion"
    return case.model


def documented_keys() -> dict[tuple[str, str], list[str]]:
    """``(section, run kind)`` to the keys the page's tagged tables list."""
    keys: dict[tuple[str, str], list[str]] = {}
    lines = OUTPUTS_PAGE.read_text(encoding="utf-8").splitlines()
    for i, line in enumerate(lines):
        tag = TAG.fullmatch(line.strip())
        if not tag:
            continue
        section, kinds = tag.group(1), [k.strip() for k in tag.group(2).split(",")]
        rows = []
        for row in lines[i + 3 :]:
            if not row.startswith("|"):
                break
            cell = re.fullmatch(r"`([^`]+)`( \(optional\))?", row.split("|")[1].strip())
            assert cell, f"docs/outputs.md: a key cell is not one `key`: {row}"
            rows.append(cell.group(1) + ("?" if cell.group(2) else ""))
        for kind in kinds:
            keys.setdefault((section, kind), []).extend(rows)
    return keys


def _pattern(key: str) -> re.Pattern:
    """A key's pattern; ``<name>`` stands for any key of a family, a trailing ``?`` (written
    ``(optional)`` on the page) for a key some cases of the kind have."""
    key = key.removesuffix("?")
    return re.compile(re.sub(r"<\w+>", r"[a-z0-9_]+", re.escape(key).replace(r"\<", "<").replace(r"\>", ">")))


@pytest.fixture(scope="session")
def summaries(shipped_run) -> dict[str, list[tuple[str, dict]]]:
    """Run kind to ``(case name, summary.json)`` of every shipped case, run once a session."""
    out = shipped_run
    found: dict[str, list[tuple[str, dict]]] = {}
    for path in sorted(CONFIGS.glob("*.yaml")):
        summary = json.loads((out / path.stem / "summary.json").read_text(encoding="utf-8"))
        found.setdefault(run_kind(path), []).append((path.stem, summary))
    return found


def test_every_shipped_run_kind_is_documented(summaries):
    documented = {kind for _, kind in documented_keys()}
    assert set(summaries) <= documented
    assert documented <= set(summaries), "a documented run kind has no shipped case to check it"


@pytest.mark.parametrize(
    "section,kind",
    sorted(documented_keys()),
    ids=[f"docs/outputs.md {s} {k}" for s, k in sorted(documented_keys())],
)
def test_output_keys_match_real_summaries(section, kind, summaries):
    listed = documented_keys()[(section, kind)]
    cases = summaries.get(kind, [])
    assert cases, f"no shipped case of run kind {kind}"
    patterns = {key: _pattern(key) for key in listed}
    for name, summary in cases:
        real = list(summary[section])
        for key in listed:
            if "<" in key or key.endswith("?"):  # a family, or optional: at least one case has one
                continue
            assert key in real, (
                f"docs/outputs.md lists {section}.{key} for {kind}, but {name} has no such key"
            )
        for key in real:
            assert any(p.fullmatch(key) for p in patterns.values()), (
                f"{name}: {section}.{key} is not in docs/outputs.md for {kind}"
            )
    for key, pattern in patterns.items():
        if "<" in key or key.endswith("?"):
            assert any(pattern.fullmatch(k) for _, s in cases for k in s[section]), (
                f"docs/outputs.md lists {section}.{key} for {kind}, but no shipped case has one"
            )
