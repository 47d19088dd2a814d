"""The architecture holds: layers point one way, modules stay small, a model lives in one place.

Layers (docs/architecture.md): models <- runner (integrate) <- analysis <- studies <- CLI/API.
Checked from the source's import statements (those inside functions included), so a lazy
import cannot hide a dependency that points the wrong way.
"""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from pathlib import Path

import pytest

from flightsim import models
from tests.conftest import ROOT

PACKAGE = ROOT / "flightsim"
MODULES = sorted(PACKAGE.rglob("*.py"))


def module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports(path: Path) -> set[str]:
    """Every module ``path`` imports, absolute, at any depth of the file."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module:
            found.add(node.module)
            found |= {f"{node.module}.{alias.name}" for alias in node.names}
    return found


def flightsim_imports(path: Path) -> set[str]:
    return {name for name in imports(path) if name.split(".")[0] == "flightsim"}


PURE = [
    PACKAGE / "models" / "__init__.py",
    PACKAGE / "models" / "linear.py",
    PACKAGE / "models" / "loops.py",
    PACKAGE / "schema.py",
    PACKAGE / "schedules.py",
    *sorted(PACKAGE.glob("models/*/equations.py")),
]
ALLOWED_IN_PURE = {"flightsim.schema", "flightsim.schedules", "flightsim.models", "flightsim.errors"}
STDLIB_AND_NUMPY = {
    *("__future__", "math", "numbers", "dataclasses", "typing", "types", "collections", "importlib"),
    "difflib",
    "numpy",
}


@pytest.mark.parametrize("path", PURE, ids=lambda p: str(p.relative_to(ROOT)))
def test_models_import_numpy_and_the_record_base_only(path):
    for name in imports(path):
        top = name.split(".")[0]
        if top == "flightsim":
            assert any(name == a or name.startswith(a + ".") for a in ALLOWED_IN_PURE), (path, name)
            assert (
                not name.startswith("flightsim.models.")
                or name.startswith("flightsim.models.linear")
                or (
                    name.count(".") == 2 and name.rsplit(".", 1)[1][0].isupper()  # State, Model, Ode ...
                )
            ), (path, name)
        else:
            assert top in STDLIB_AND_NUMPY, (path, name)


# A package may not import these (its own members excepted): the layers above it.
FORBIDDEN = {
    "flightsim.integrate": ("flightsim.models", "flightsim.cases", "flightsim.studies", "flightsim.analysis"),
    "flightsim.analysis": ("flightsim.studies", "flightsim.cli", "flightsim.api", "flightsim.cases"),
    "flightsim.cases": ("flightsim.studies", "flightsim.cli", "flightsim.api", "flightsim.integrate"),
    "flightsim.studies": ("flightsim.cli", "flightsim.api"),
    "flightsim.models": ("flightsim.cli", "flightsim.api"),
    "flightsim.output": ("flightsim.models", "flightsim.studies", "flightsim.cli", "flightsim.api"),
    "flightsim.reports": ("flightsim.models", "flightsim.cases", "flightsim.studies", "flightsim.integrate"),
}
COMMON = ("flightsim.cli", "flightsim.api", "flightsim.suite")


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(ROOT)))
def test_layers_point_one_way(path):
    name = module_name(path)
    forbidden = [f for package, banned in FORBIDDEN.items() if name.startswith(package) for f in banned]
    if not name.startswith(("flightsim.cli", "flightsim.api", "flightsim.__main__")) and name != "flightsim":
        forbidden += [c for c in COMMON if not name.startswith(c)]
    for imported in flightsim_imports(path):
        assert not imported.startswith(tuple(forbidden)), f"{name} imports {imported}"


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(ROOT)))
def test_no_module_over_500_lines_no_function_over_80(path):
    source = path.read_text(encoding="utf-8")
    assert len(source.splitlines()) <= 500
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            assert node.end_lineno - node.lineno + 1 <= 80, f"{path}: {node.name}"


def model_modules(model: str) -> set[Path]:
    """A model's own modules: its folder, and the command that runs it (``MODEL = "<name>"``)."""
    own = PACKAGE / "models" / model
    folder = {p for p in MODULES if own in p.parents}
    return folder | {
        p for p in (PACKAGE / "cli").glob("*.py") if f'MODEL = "{model}"' in p.read_text(encoding="utf-8")
    }


EVERY_MODELS_MODULES = set().union(*(model_modules(m) for m in models.BUNDLED))


@pytest.mark.parametrize("model", models.BUNDLED)
def test_outside_the_models_own_modules_only_the_registry_and_the_api_name_a_model(model):
    # A model's name is also a word other models may use for a feature of their own (the B727's
    # `autopilot:` section): what must not name it is the shared code, every module that
    # belongs to no model.
    word = re.compile(rf"\b{model}\b")
    shared = [p for p in MODULES if p not in EVERY_MODELS_MODULES]
    naming = {p.relative_to(PACKAGE).as_posix() for p in shared if word.search(p.read_text(encoding="utf-8"))}
    assert naming <= {"models/__init__.py", "api.py"}, sorted(naming)
    assert "models/__init__.py" in naming  # the registry


@pytest.mark.parametrize("model", models.BUNDLED)
def test_a_models_modules_import_no_other_model(model):
    others = [f"flightsim.models.{m}" for m in models.BUNDLED if m != model]
    for path in model_modules(model):
        for name in flightsim_imports(path):
            assert not any(name == o or name.startswith(o + ".") for o in others), (path, name)


def test_no_module_selects_a_backend_or_imports_pyplot():
    for path in MODULES:
        source = path.read_text(encoding="utf-8")
        assert "matplotlib.use(" not in source, path
        assert "pyplot" not in imports(path) and "matplotlib.pyplot" not in imports(path), path


def run_python(code: str) -> str:
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=False)
    assert done.returncode == 0, done.stderr
    return done.stdout.strip()


def test_importing_and_using_flightsim_keeps_the_users_backend_and_pyplot_untouched():
    code = """
import sys, matplotlib
matplotlib.use("svg")
import pkgutil, importlib, flightsim
for m in pkgutil.walk_packages(flightsim.__path__, "flightsim."):
    if not m.name.endswith("__main__"):  # that one runs the command line
        importlib.import_module(m.name)
result = flightsim.glider(cl=0.8)
figures = result.figures()
print(matplotlib.get_backend(), "matplotlib.pyplot" in sys.modules, type(figures["trajectory"]).__name__)
"""
    assert run_python(code) == "svg False Figure"


def test_the_command_line_imports_no_numpy_until_a_command_runs():
    code = (
        "import sys, flightsim.cli; print([m for m in ('numpy', 'scipy', 'matplotlib') if m in sys.modules])"
    )
    assert run_python(code) == "[]"
