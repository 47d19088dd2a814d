"""Case files: YAML read strictly into frozen, validated dataclasses (SPEC §2.2).

A case file holds one case of one model::

    name: mine                   # output folder name; defaults to the file's stem
    model: ...                   # a model's name (flightsim.models.names())
    description: free text
    ...                          # the model's sections (its case type: Model.case)
    expect: {...}                # checks on `results`, evaluated by every run

Each model's case type lives with the model (``flightsim/models/<name>/case.py``); the pieces
they share live here: :class:`Case` (the keys every case has), :class:`Simulation`, the
``sweep:`` and ``dispersion:`` blocks (:mod:`~flightsim.cases.ensembles`), the ``expect:``
checks (:mod:`~flightsim.cases.expect`), the readers of control schedules
(:mod:`~flightsim.cases.inputs`) and the strict YAML reader (:mod:`~flightsim.cases.yamlsafe`).

Nothing runs before the whole case has been validated; every error is a
:class:`~flightsim.errors.CaseError` naming the file (or option), the dotted key and what was
expected.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any, Literal, NamedTuple

from flightsim import models
from flightsim.cases import inputs as _inputs  # noqa: F401  (registers the schedule readers)
from flightsim.cases.ensembles import MAX_SWEEP_CASES, Axis, Dispersion, Distribution, FlightCase, Sweep
from flightsim.cases.expect import Expectations
from flightsim.errors import CaseError
from flightsim.limits import MAX_STEPS, MAX_WALL_TIME_S
from flightsim.schema import Invalid, Record, build, describe, param, suggest

__all__ = [
    "MAX_OUTPUT_ROWS",
    "MAX_SWEEP_CASES",
    "Axis",
    "Case",
    "Dispersion",
    "Distribution",
    "Expectations",
    "FlightCase",
    "Override",
    "Simulation",
    "Sweep",
    "bundled_case",
    "case_from_mapping",
    "default_case",
    "load_case",
]

MAX_OUTPUT_ROWS = 2_000_000
"""Rows a timeseries may have."""

Method = Literal["RK45", "RK23", "DOP853", "Radau", "BDF", "LSODA"]
Kernel = Literal["numpy", "compiled"]


class Override(NamedTuple):
    """A value set from outside the file, and the option (or keyword) that set it, named in errors."""

    value: Any
    option: str | None = None


Overrides = Mapping[str, Any]
"""Dotted keys set from outside the file, each to its value or to an :class:`Override`."""


def clash(key: str, keys: Iterable[str]) -> str | None:
    """The first of ``keys`` that sets what the dotted ``key`` sets: the key itself, a block
    holding it (``initial`` for ``initial.alpha_rad``) or a key inside it; None if none does."""
    for other in keys:
        if other == key or other.startswith(key + ".") or key.startswith(other + "."):
            return other
    return None


def _overrides(given: Overrides | None) -> dict[str, Override]:
    return {key: v if isinstance(v, Override) else Override(v) for key, v in (given or {}).items()}


@dataclass(frozen=True)
class Simulation(Record):
    """Integration settings of the one shared runner (SPEC §3); a :class:`~flightsim.integrate.Settings`."""

    t_final: float = param(600.0, gt=0.0, unit="s", doc="end time (earlier if a terminal event fires)")
    output_step: float = param(0.1, gt=0.0, unit="s", doc="spacing of the timeseries.csv grid")
    rtol: float = param(1e-8, gt=0.0, lt=1.0, doc="relative tolerance")
    atol: float = param(1e-8, ge=0.0, doc="absolute tolerance, in each state's unit")
    method: Method = param("RK45", doc="any scipy solve_ivp method")
    max_step: float | None = param(None, gt=0.0, unit="s", doc="largest step; none by default")
    max_wall_time_s: float = param(
        MAX_WALL_TIME_S, gt=0.0, unit="s", doc="wall-clock time one case may take; over it, exit 3"
    )
    kernel: Kernel = param(
        "numpy",
        doc='how sweeps and dispersions run: numpy batch, or compiled (pip install "flightsim[fast]")',
    )

    def check(self) -> None:
        if self.kernel == "compiled":
            import importlib.util

            if self.method != "RK45":
                raise Invalid(
                    "kernel", f"is compiled, which runs RK45 only, but `simulation.method` is {self.method}"
                )
            if importlib.util.find_spec("numba") is None:
                raise Invalid(
                    "kernel", 'is compiled, which needs numba (not installed): pip install "flightsim[fast]"'
                )
        if self.rtol < 1e-13:
            raise Invalid("rtol", f"must be >= 1e-13 (100 machine epsilons), got {self.rtol:g}")
        if self.max_step is not None and self.t_final / self.max_step > MAX_STEPS:
            least = _least_allowed(self.t_final / MAX_STEPS, lambda v: self.t_final / v <= MAX_STEPS)
            raise Invalid(
                "max_step",
                f"gives at least {self.t_final / self.max_step:.3g} steps over t_final = {self.t_final:g} s; "
                f"a case may take {MAX_STEPS:,}, so max_step must be >= {least} s",
            )
        rows = self.t_final / self.output_step
        if rows > MAX_OUTPUT_ROWS:
            least = _least_allowed(
                self.t_final / MAX_OUTPUT_ROWS, lambda v: self.t_final / v <= MAX_OUTPUT_ROWS
            )
            raise Invalid(
                "output_step",
                f"gives {rows:.3g} rows over t_final = {self.t_final:g} s; at most "
                f"{MAX_OUTPUT_ROWS:,} rows are written, so output_step must be >= {least} s",
            )


def _least_allowed(x: float, allowed) -> str:
    """The smallest number of three significant digits, from about ``x`` up, that ``allowed``
    accepts: the value an error message may name as the least a key takes."""
    value = float(f"{x:.3g}")
    while not allowed(value):
        value = float(f"{value + 10.0 ** (math.floor(math.log10(value)) - 2):.3g}")
    return f"{value:.3g}"


NAME_MAX = 100
"""Characters of a case's name at most: it names a folder (a file system takes 255 bytes)."""
NAME_RULE = (
    f"must be letters, digits, '_', '-' or '.', at most {NAME_MAX} of them, and not start with '-' or "
    "'.' (a folder name)"
)


def _name_ok(name: str) -> bool:
    folder_like = re.fullmatch(r"[A-Za-z0-9_][A-Za-z0-9_.-]*", name) and len(name) <= NAME_MAX
    return bool(folder_like) and name not in {".", ".."}


@dataclass(frozen=True)
class Case(Record):
    """Keys every case has."""

    name: str = param("case", doc="name of the case and of its output folder")
    description: str = param("", doc="free text, copied into summary.json")

    def check(self) -> None:
        if not _name_ok(self.name):
            raise Invalid("name", f"{NAME_RULE}, got {describe(self.name)}")


def case_from_mapping(data: object, source: str | None, overrides: Overrides | None = None) -> Case:
    """Validate a case mapping (as read from YAML) and return the case.

    ``source`` names where the mapping came from (a file) in errors. ``overrides`` maps
    dotted keys to values set on top, or to :class:`Override` pairs given on the command line:
    an error in one of those names its option rather than the file.

    Raises
    ------
    CaseError
        The first problem, with its key, file and option.
    """
    if not isinstance(data, Mapping):
        raise CaseError(f"the top level must be a mapping of case keys, got {describe(data)}", file=source)
    data = dict(data)
    overrides = _overrides(overrides)
    for key, (value, option) in overrides.items():
        try:
            _set_path(data, key.split("."), value)
        except Invalid as err:  # a list is the option's mistake; another value, the file's
            into_list = err.text == _INTO_LIST
            needed = "" if into_list or not option else f" (needed for option {option})"
            raise CaseError(
                f"{err.message}{needed}", key=err.key, file=source, option=option if into_list else None
            ) from None
    model = data.get("model")
    known = models.names()
    if not isinstance(model, str) or model not in known:
        what = "is missing" if model is None else f"is {describe(model)}"
        choices = ", ".join(repr(m) for m in known)
        hint = suggest(model, known) if isinstance(model, str) else ""
        hint = hint if "did you mean" in hint else ""
        raise CaseError(f"`model` {what}; expected one of {choices}{hint}", key="model", file=source)
    try:
        return build(models.get(model).case, data)
    except Invalid as err:
        raise err.located(file=source, option=_culprit(err.key or "", overrides)) from None


def _culprit(key: str, overrides: Mapping[str, Override]) -> str | None:
    """The option that set the offending ``key``, or a key inside it (``--set dispersion.n`` made
    a ``dispersion`` that disperses nothing), or, for a cross-field check such as
    `simulation.output_step` against `simulation.t_final`, a sibling of it; else None."""
    option = set_by(key, overrides)
    if option is not None:
        return option
    for given, (_, option) in overrides.items():
        if key and given.startswith(key + "."):
            return option
    section = key.rpartition(".")[0]
    for given, (_, option) in overrides.items():
        if section and given.rpartition(".")[0] == section:
            return option
    return None


def set_by(key: str, overrides: Overrides | None) -> str | None:
    """The option of ``overrides`` that set ``key`` or a block holding it, if one did."""
    for given, (_, option) in _overrides(overrides).items():
        if key == given or key.startswith(given + "."):
            return option
    return None


def load_case(path: str | Path, overrides: Overrides | None = None) -> Case:
    """Read and validate the case file at ``path``; the name defaults to the file's stem."""
    from flightsim.cases.yamlsafe import read_yaml

    path = Path(path)
    data = read_yaml(path)
    if isinstance(data, Mapping) and "name" not in data:  # named after the file
        if not _name_ok(path.stem) and "name" not in (overrides or {}):
            raise CaseError(
                f"the case is named after the file, {path.stem!r}, and a name {NAME_RULE}; "
                "rename the file, or give the case a `name`",
                key="name",
                file=str(path),
            )
        data = {**data, "name": path.stem}
    return case_from_mapping(data, str(path), overrides)


def default_case(model: str, overrides: Overrides | None = None) -> Case:
    """The case of ``model`` with every key at its default (the source's), and ``overrides``."""
    return case_from_mapping({"model": model}, None, overrides)


def bundled_case(model: str, scenario: str, overrides: Overrides | None = None) -> Case:
    """A scenario that ships with ``model``: ``flightsim/models/<model>/cases/<scenario>.yaml``.

    Scenario knowledge (case (b)'s 1500 s span, say) lives in such files, not in the command
    line.
    """
    from flightsim.cases.yamlsafe import parse_yaml

    file = resources.files(f"flightsim.models.{model}") / "cases" / f"{scenario}.yaml"
    data = parse_yaml(file.read_text(encoding="utf-8"), source=f"the bundled case {scenario}")
    return case_from_mapping(data, None, overrides)


_INTO_LIST = "holds no keys to set (it is a list: set the whole list)"


def _set_path(data: dict, parts: list[str], value: object) -> None:
    head, *rest = parts
    if not rest:
        data[head] = value
        return
    child = data.get(head)
    if child is None:
        child = {}
    elif isinstance(child, list):
        raise Invalid(head, _INTO_LIST)
    elif not isinstance(child, Mapping):
        raise Invalid(head, f"must be a mapping, got {describe(child)}")
    child = dict(child)
    data[head] = child
    try:
        _set_path(child, rest, value)
    except Invalid as err:
        raise err.under(head) from None
