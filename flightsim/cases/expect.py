"""`expect:` checks: parsed with the case, evaluated against a run's ``results``.

A check maps a dotted path into ``results`` to one of:

* a literal — equality (``reaches_land: true``);
* ``{value: X, tol: T}`` — ``|got - X| <= T``;
* ``{min: A, max: B}`` — ``A <= got <= B``, either bound optional.

A path steps into mappings by key and into lists by index or by the ``name`` of an element
(``modes.dutch_roll.zeta``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from flightsim.errors import CaseError
from flightsim.schema import Invalid, convert, describe, is_bool, is_number

MISSING = object()


@dataclass(frozen=True)
class Check:
    """One expectation on ``results[path]``."""

    path: str
    kind: str  # "equals" | "near" | "range"
    equals: object = None
    value: float | None = None
    tol: float | None = None
    min: float | None = None
    max: float | None = None

    def to_plain(self) -> object:
        if self.kind == "equals":
            return self.equals
        if self.kind == "near":
            return {"value": self.value, "tol": self.tol}
        return {k: v for k, v in (("min", self.min), ("max", self.max)) if v is not None}

    def judge(self, got: object) -> tuple[bool, str]:
        """Whether ``got`` passes, and a sentence saying how it compares."""
        if self.kind == "equals":
            same_type = type(got) is type(self.equals)
            ok = (same_type and got == self.equals) or _same_number(got, self.equals)
            return ok, f"expected {describe(self.equals)}, got {describe(got)}"
        if not _is_number(got):
            return False, f"expected a number, got {describe(got)}"
        if self.kind == "near":
            off = abs(got - self.value)
            return off <= self.tol, f"got {got:.10g}, {off:.3g} from {self.value:.10g} (tol {self.tol:g})"
        if self.min is not None and got < self.min:
            return False, f"got {got:.10g}, {self.min - got:.3g} below the minimum {self.min:.10g}"
        if self.max is not None and got > self.max:
            return False, f"got {got:.10g}, {got - self.max:.3g} above the maximum {self.max:.10g}"
        return True, f"got {got:.10g}, within [{_fmt(self.min, '-inf')}, {_fmt(self.max, 'inf')}]"


@dataclass(frozen=True)
class Expectations:
    """The ``expect:`` block of a case: zero or more checks."""

    checks: tuple[Check, ...] = ()

    @classmethod
    def from_yaml(cls, value: object, path: tuple[str, ...]) -> Expectations:
        if value is None:
            return cls()
        if not isinstance(value, Mapping):
            raise Invalid(path, f"must be a mapping of result paths to checks, got {describe(value)}")
        return cls(tuple(_parse_check(str(key), spec, (*path, str(key))) for key, spec in value.items()))

    def to_plain(self) -> object:
        return {c.path: c.to_plain() for c in self.checks}

    def __len__(self) -> int:
        return len(self.checks)


def _parse_check(key: str, spec: object, path: tuple[str, ...]) -> Check:
    if not key or any(not part for part in key.split(".")):
        raise Invalid(path, "is not a dotted path into `results`")
    if (is_bool(spec) or is_number(spec)) and hasattr(spec, "item"):
        spec = spec.item()  # numpy's literal as Python's
    if isinstance(spec, bool | int | float | str) or spec is None:
        if isinstance(spec, float) and not math.isfinite(spec):
            raise Invalid(path, f"must be a finite number, got {spec}")
        return Check(key, "equals", equals=spec)
    if not isinstance(spec, Mapping):
        raise Invalid(path, f"must be a literal, {{value, tol}} or {{min, max}}, got {describe(spec)}")
    keys = set(spec)
    if keys and keys <= {"value", "tol"}:
        if keys != {"value", "tol"}:
            raise Invalid(path, "needs both `value` and `tol`")
        value = convert(float, spec["value"], (*path, "value"))
        tol = convert(float, spec["tol"], (*path, "tol"))
        if tol < 0:
            raise Invalid((*path, "tol"), f"must be >= 0, got {tol:g}")
        return Check(key, "near", value=value, tol=tol)
    if keys and keys <= {"min", "max"}:
        low = convert(float | None, spec.get("min"), (*path, "min"))
        high = convert(float | None, spec.get("max"), (*path, "max"))
        if low is not None and high is not None and low > high:
            raise Invalid(path, f"has `min` {low:g} above `max` {high:g}")
        return Check(key, "range", min=low, max=high)
    unknown = sorted(str(k) for k in keys - {"value", "tol", "min", "max"})
    what = "mixes `value`/`tol` with `min`/`max`" if keys else "is an empty mapping"
    what = f"has the unknown key `{unknown[0]}`" if unknown else what
    raise Invalid(path, f"{what}; a check is a literal, {{value, tol}} or {{min, max}}")


@dataclass(frozen=True)
class Outcome:
    """A check's verdict: the sentence, and the numbers behind it (:meth:`numbers`)."""

    path: str
    passed: bool
    detail: str
    check: Check | None = None
    got: object = None

    def to_plain(self) -> dict:
        return {"path": self.path, "passed": self.passed, "detail": self.detail}

    def numbers(self) -> dict:
        """``key``, ``got``, ``expected`` or ``min``/``max``, ``tol``, ``passed``, ``excess``.

        ``excess`` is how far ``got`` lies outside what was expected (0 when it passed; null
        when the miss is not a number: a wrong literal or a value that is not a number).
        """
        out: dict = {"key": self.path, "got": self.got}
        check = self.check
        if check is not None and check.kind == "equals":
            out["expected"] = check.equals
        elif check is not None and check.kind == "near":
            out |= {"expected": check.value, "tol": check.tol}
        elif check is not None:
            out |= {"min": check.min, "max": check.max}
        return {**out, "passed": self.passed, "excess": self.excess, "detail": self.detail}

    @property
    def excess(self) -> float | None:
        if self.passed:
            return 0.0
        check, got = self.check, self.got
        if check is None or not _is_number(got):
            return None
        if check.kind == "equals":
            return abs(got - check.equals) if _is_number(check.equals) else None
        if check.kind == "near":
            return abs(got - check.value) - check.tol
        return max(
            check.min - got if check.min is not None else 0.0,
            got - check.max if check.max is not None else 0.0,
        )


def evaluate(expectations: Expectations, results: Mapping) -> list[Outcome]:
    """Judge every check against ``results``.

    Raises
    ------
    CaseError
        A check names a path that ``results`` does not have (a mistake in the case file).
    """
    outcomes = []
    for check in expectations.checks:
        got = lookup(results, check.path)
        if got is MISSING:
            raise CaseError(
                f"`expect.{check.path}` names no result{_nearest(check.path, leaf_paths(results))}"
            )
        passed, detail = check.judge(got)
        outcomes.append(Outcome(check.path, passed, detail, check, got))
    return outcomes


def check_paths(expectations: Expectations, patterns: tuple[str, ...] | None) -> None:
    """Refuse a check whose path none of ``patterns`` (the results a run will have) stands for.

    ``patterns`` None (a model that does not declare its results) checks nothing here: the
    paths are then judged after the run, by :func:`evaluate`.

    A pattern is a dotted path in which ``*`` stands for one key or list element and ``**``
    for anything below (:mod:`flightsim.studies.paths`).

    Raises
    ------
    CaseError
        As :func:`evaluate` would after the run, with the nearest declared path.
    """
    for check in [] if patterns is None else expectations.checks:
        if not any(matches(check.path, p) for p in patterns):
            shown = list(dict.fromkeys(_fill(p, check.path) for p in patterns))
            key = f"expect.{check.path}"
            raise CaseError(f"`{key}` names no result{_nearest(check.path, shown)}", key=key)


def _fill(pattern: str, path: str) -> str:
    """``pattern`` with each ``*`` taken from ``path`` where it has that part (for the suggestion)."""
    parts = path.split(".")
    filled = [parts[i] if w == "*" and i < len(parts) else w for i, w in enumerate(pattern.split("."))]
    return ".".join(filled).replace(".**", ".…").replace("*", "<name>")


def matches(path: str, pattern: str) -> bool:
    """Whether the dotted ``path`` is one of those ``pattern`` stands for."""
    parts, want = path.split("."), pattern.split(".")
    if "**" in want:
        head = want[: want.index("**")]
        return len(parts) > len(head) and all(w in ("*", p) for w, p in zip(head, parts, strict=False))
    return len(parts) == len(want) and all(w in ("*", p) for w, p in zip(want, parts, strict=True))


def lookup(tree: object, path: str) -> object:
    """``tree`` followed along dotted ``path``; lists by index or by their elements' ``name``."""
    node = tree
    for part in path.split("."):
        if isinstance(node, Mapping):
            node = node.get(part, MISSING)
        elif isinstance(node, list):
            named = [item for item in node if isinstance(item, Mapping) and item.get("name") == part]
            if named:
                node = named[0]
            elif part.isdigit() and int(part) < len(node):
                node = node[int(part)]
            else:
                return MISSING
        else:
            return MISSING
        if node is MISSING:
            return MISSING
    return node


def leaf_paths(tree: object, prefix: str = "") -> list[str]:
    """Every dotted path to a scalar in ``tree`` (lists by element name where they have one)."""
    if isinstance(tree, Mapping):
        items = [(str(k), v) for k, v in tree.items()]
    elif isinstance(tree, list):
        items = [
            (str(item.get("name", i)) if isinstance(item, Mapping) else str(i), item)
            for i, item in enumerate(tree)
        ]
    else:
        return [prefix]
    paths = []
    for key, value in items:
        paths += leaf_paths(value, f"{prefix}.{key}" if prefix else key)
    return paths


def _nearest(path: str, paths: list[str], shown: int = 8) -> str:
    """'; did you mean `x`?' for the closest result path, else a few of them."""
    import difflib

    close = difflib.get_close_matches(path, paths, n=1, cutoff=0.6)
    if close:
        return f"; did you mean `{close[0]}`?"
    listed = ", ".join(f"`{p}`" for p in paths[:shown])
    more = f" and {len(paths) - shown} more (see summary.json's `results`)" if len(paths) > shown else ""
    return f"; this case's results include {listed}{more}."


def _is_number(x: object) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool)


def _same_number(a: object, b: object) -> bool:
    return _is_number(a) and _is_number(b) and a == b


def _fmt(x: float | None, unbounded: str) -> str:
    return unbounded if x is None else f"{x:.10g}"
