"""The suite's reference values, read from ``tests/references.yaml``: ``ref(name)``.

>>> ref("glider.flight.t_touchdown_s").value
514.44464

``ref(name).approx()`` is ``pytest.approx`` of the value within the table's tolerance; a test
whose own run is coarser than the reference may widen it (``approx(abs=1.0)``), never narrow it.
"""

from __future__ import annotations

import dataclasses
import difflib
import functools
import re
from pathlib import Path

import pytest

from flightsim.cases.yamlsafe import read_yaml

TABLE = Path(__file__).with_name("references.yaml")
KINDS = ("independent", "regression")
NAME = re.compile(r"^[a-z0-9_]+(\.[a-z0-9_]+)+$")


@dataclasses.dataclass(frozen=True)
class Reference:
    """One entry of the table: a value, its tolerance, and where it comes from."""

    name: str
    value: float
    kind: str
    note: str
    tol: float | None = None
    rtol: float | None = None
    source: str | None = None
    set: str | None = None

    def __post_init__(self) -> None:
        problems = []
        if not NAME.match(self.name):
            problems.append("the name must be dotted lower-case words")
        if isinstance(self.value, bool) or not isinstance(self.value, int | float):
            problems.append(f"`value` must be a number, got {self.value!r}")
        if (self.tol is None) == (self.rtol is None):
            problems.append("give exactly one of `tol` (absolute) and `rtol` (relative)")
        elif (self.tol if self.tol is not None else self.rtol) < 0:
            problems.append("the tolerance must be >= 0")
        if self.kind not in KINDS:
            problems.append(f"`kind` must be one of {', '.join(KINDS)}, got {self.kind!r}")
        if self.kind == "independent" and not self.source:
            problems.append("an independent value needs its `source`")
        if self.kind == "regression" and not self.set:
            problems.append("a regression value needs `set`: the commit (and date) that set it")
        if not self.note or "\n" in self.note:
            problems.append("`note` must be one line")
        if problems:
            raise ValueError(f"{TABLE.name}: `{self.name}`: " + "; ".join(problems))

    @property
    def tolerance(self) -> float:
        """The absolute tolerance: ``tol``, or ``rtol`` times ``|value|``."""
        return self.tol if self.tol is not None else self.rtol * abs(self.value)

    def approx(self, *, abs: float | None = None):
        """``pytest.approx(value, abs=tol)``; ``abs`` widens it for a coarser run, never narrows it."""
        if abs is not None and abs < self.tolerance:
            raise ValueError(
                f"`{self.name}` is known to {self.tolerance:g}; a test cannot check it to {abs:g}"
            )
        return pytest.approx(self.value, rel=0, abs=self.tolerance if abs is None else abs)


def entries() -> list[dict]:
    """The table as read: one mapping an entry, its ``name`` first, in the file's order."""
    return [{"name": name, **fields} for name, fields in read_yaml(TABLE).items()]


@functools.cache
def table() -> dict[str, Reference]:
    """Every reference by name."""
    found = {}
    for entry in entries():
        fields = {f.name for f in dataclasses.fields(Reference)}
        unknown = set(entry) - fields
        if unknown:
            raise ValueError(f"{TABLE.name}: `{entry['name']}` has unknown keys {sorted(unknown)}")
        found[entry["name"]] = Reference(**entry)
    return found


def ref(name: str) -> Reference:
    """The reference called ``name`` (``glider.flight.t_touchdown_s``)."""
    try:
        return table()[name]
    except KeyError:
        near = difflib.get_close_matches(name, table(), n=1)
        hint = f"; did you mean `{near[0]}`?" if near else ""
        raise KeyError(f"`{name}` is not in {TABLE.name}{hint}") from None
