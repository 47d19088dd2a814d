"""The ``sweep:`` and ``dispersion:`` blocks of a case file, and what a flight case does with them.

A sweep runs every combination of one or two keys' values (:class:`Sweep`, each key an
:class:`Axis`); a dispersion draws ``n`` seeded random values of one or more keys
(:class:`Dispersion`, each key a :class:`Distribution`). Swept and dispersed keys name float
fields of the case's ``parameters`` or ``initial`` (:meth:`FlightCase.resolve`).
"""

from __future__ import annotations

import dataclasses
import difflib
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import ClassVar, Literal

from flightsim.schema import Invalid, Record, build, convert, describe, param, suggest, to_plain

MAX_SWEEP_CASES = 100_000
"""Cases a sweep may run."""
MAX_DRAWS = 10_000_000
"""Draws a dispersion may run: the run's memory grows by about 75 bytes a draw (the drawn values
and the results it summarises are kept): 10,000,000 draws of a four-state model peaked at 1.0 GB
(docs/benchmarks.md)."""
DRAW_BLOCK = 4096
"""Draws per block: block ``b`` holds draws ``b * DRAW_BLOCK`` to ``(b + 1) * DRAW_BLOCK - 1``."""
CHECK_DRAWS = 32 * DRAW_BLOCK
"""Draws a dispersion's check looks at a time: the check's memory does not grow with ``n``."""


@dataclass(frozen=True)
class Axis:
    """Values one swept key takes: ``{start, stop, step}`` (stop included) or a list."""

    values: tuple[float, ...]
    start: float | None = None
    stop: float | None = None
    step: float | None = None

    @classmethod
    def from_yaml(cls, value: object, path: tuple[str, ...]) -> Axis:
        if isinstance(value, Mapping) and set(value) == {"values"}:
            value, path = value["values"], (*path, "values")
            if not isinstance(value, list | tuple):
                raise Invalid(path, f"must be a list of values, got {describe(value)}")
        if isinstance(value, list | tuple):
            values = convert(tuple[float, ...], list(value), path)
            if not values:
                raise Invalid(path, "must hold at least one value, got an empty list")
            return cls(values)
        ranged = ("start", "stop", "step")
        if isinstance(value, Mapping) and set(value) & set(ranged):
            if extra := [str(k) for k in value if k not in ranged]:
                raise Invalid((*path, extra[0]), "is not a key of a range (start, stop, step)")
            if missing := ", ".join(f"`{k}`" for k in ranged if k not in value):
                raise Invalid(path, f"is a range without {missing}; a range gives start, stop and step")
        if not isinstance(value, Mapping) or set(value) != set(ranged):
            raise Invalid(path, f"must be {{start, stop, step}} or a list of values, got {describe(value)}")
        start, stop, step = (convert(float, value[k], (*path, k)) for k in ranged)
        return cls.from_range(start, stop, step, path)

    @classmethod
    def from_range(cls, start: float, stop: float, step: float, path: tuple[str, ...] = ()) -> Axis:
        if step <= 0:
            raise Invalid((*path, "step"), f"must be > 0, got {step:g}")
        if stop < start:
            raise Invalid((*path, "stop"), f"must be >= start ({start:g}), got {stop:g}")
        span = (stop - start) / step  # may overflow to inf (a step of 5e-324)
        if not span < MAX_SWEEP_CASES:
            many = f"{span:,.0f}" if math.isfinite(span) else "more than 1e308"
            raise Invalid((*path, "step"), f"gives {many} cases; at most {MAX_SWEEP_CASES:,} are run")
        count = math.floor(span + 1e-9) + 1
        if count > MAX_SWEEP_CASES:
            raise Invalid((*path, "step"), f"gives {count:,} cases; at most {MAX_SWEEP_CASES:,} are run")
        if count == 1 and stop > start:  # a slip (0.5:1:2), not a sweep: stop = start asks for one value
            raise Invalid(
                (*path, "step"),
                f"is {step:g}, more than stop - start = {stop - start:g}: the range would hold {start:g} "
                "alone; give a smaller step, or stop = start for one value",
            )
        values = tuple(start + i * step for i in range(count))
        return cls(values, start, stop, step)

    def __post_init__(self) -> None:
        if not self.values:
            raise Invalid("values", "must hold at least one value")
        if len(self.values) > MAX_SWEEP_CASES:
            raise Invalid("values", f"holds {len(self.values):,} values; at most {MAX_SWEEP_CASES:,}")

    def to_plain(self) -> object:
        if self.step is not None:
            return {"start": self.start, "stop": self.stop, "step": self.step}
        return list(self.values)


@dataclass(frozen=True)
class Sweep:
    """The ``sweep:`` block: one or two swept keys (a grid), and the result to plot.

    A key is a dotted path (``parameters.cl``, ``initial.h_ft``) or a bare name found in
    ``parameters`` or ``initial``; ``result`` (reserved) names the result plotted against them.
    """

    axes: tuple[tuple[str, Axis], ...]
    result: str | None = None

    @classmethod
    def from_yaml(cls, value: object, path: tuple[str, ...]) -> Sweep:
        if not isinstance(value, Mapping) or not value:
            raise Invalid(path, f"must map a parameter to the values it takes, got {describe(value)}")
        result = convert(str | None, value.get("result"), (*path, "result"))
        axes = tuple((str(k), Axis.from_yaml(v, (*path, str(k)))) for k, v in value.items() if k != "result")
        if not 1 <= len(axes) <= 2:
            raise Invalid(path, f"sweeps one key or a grid of two, got {len(axes)}")
        count = math.prod(len(axis.values) for _, axis in axes)
        if count > MAX_SWEEP_CASES:
            raise Invalid(path, f"gives {count:,} cases; at most {MAX_SWEEP_CASES:,} are run")
        return cls(axes, result)

    @property
    def keys(self) -> tuple[str, ...]:
        return tuple(key for key, _ in self.axes)

    def grid(self) -> dict[str, object]:
        """Every combination of the axes' values, flattened (the first key varies slowest)."""
        import numpy as np

        mesh = np.meshgrid(*(np.asarray(axis.values) for _, axis in self.axes), indexing="ij")
        return {key: m.ravel() for (key, _), m in zip(self.axes, mesh, strict=True)}

    def to_plain(self) -> object:
        plain = {key: axis.to_plain() for key, axis in self.axes}
        return plain if self.result is None else {**plain, "result": self.result}


@dataclass(frozen=True)
class Distribution(Record):
    """How one dispersed key is drawn: ``{dist: normal, mean, std}`` or ``{dist: uniform, low, high}``."""

    dist: Literal["normal", "uniform"]
    mean: float | None = None
    std: float | None = param(None, ge=0.0)
    low: float | None = None
    high: float | None = None

    def check(self) -> None:
        needs = {"normal": ("mean", "std"), "uniform": ("low", "high")}[self.dist]
        other = {"normal": ("low", "high"), "uniform": ("mean", "std")}[self.dist]
        for key in needs:
            if getattr(self, key) is None:
                raise Invalid(
                    key, f"is missing; a {self.dist} distribution needs `{needs[0]}` and `{needs[1]}`"
                )
        for key in other:
            if getattr(self, key) is not None:
                raise Invalid(
                    key, f"does not belong to a {self.dist} distribution (it takes {' and '.join(needs)})"
                )
        if self.dist == "uniform" and not self.low < self.high:
            raise Invalid("high", f"must be > low ({self.low:g}), got {self.high:g}")

    def draw(self, rng, n: int):
        if self.dist == "normal":
            return rng.normal(self.mean, self.std, n)
        return rng.uniform(self.low, self.high, n)


@dataclass(frozen=True)
class Dispersion:
    """The ``dispersion:`` block: ``n`` seeded random draws of one or more keys (Monte Carlo).

    Reserved keys: ``n`` (draws), ``seed`` (same seed, same draws), ``results`` (the results
    whose percentiles are reported; the model's main ones by default). Every other key is a
    dispersed key, as in ``sweep:``, mapped to its :class:`Distribution`.
    """

    n: int
    seed: int
    axes: tuple[tuple[str, Distribution], ...]
    results: tuple[str, ...] | None = None

    @classmethod
    def from_yaml(cls, value: object, path: tuple[str, ...]) -> Dispersion:
        if not isinstance(value, Mapping):
            raise Invalid(path, f"must be a mapping of `n`, `seed` and dispersed keys, got {describe(value)}")
        if "n" not in value:
            raise Invalid((*path, "n"), "is missing: how many draws?")
        n = convert(int, value["n"], (*path, "n"))
        if not 1 <= n <= MAX_DRAWS:
            raise Invalid((*path, "n"), f"must be between 1 and {MAX_DRAWS:,}, got {describe(n)}")
        seed = convert(int, value.get("seed", 0), (*path, "seed"))
        if seed < 0:
            raise Invalid((*path, "seed"), f"must be >= 0, got {seed}")
        results = convert(tuple[str, ...] | None, value.get("results"), (*path, "results"))
        axes = tuple(
            (str(k), build(Distribution, v, (*path, str(k))))
            for k, v in value.items()
            if k not in ("n", "seed", "results")
        )
        if not axes:
            raise Invalid(
                path,
                "disperses nothing; add a key with its distribution, such as "
                "`parameters.<field>: {dist: normal, mean: 0.9, std: 0.02}`",
            )
        return cls(n, seed, axes, results)

    @property
    def keys(self) -> tuple[str, ...]:
        return tuple(key for key, _ in self.axes)

    def draws(self, start: int = 0, stop: int | None = None) -> dict[str, object]:
        """Draws ``start`` to ``stop - 1`` (all by default) of every key, in the order of the keys.

        The draws come in blocks of :data:`DRAW_BLOCK`; block ``b`` has a generator of its own,
        seeded by ``SeedSequence(seed, spawn_key=(b,))`` (the ``b``-th child of
        ``SeedSequence(seed).spawn``), which draws the block's values of each key in turn. Draw
        ``i`` therefore depends on the seed and ``i`` alone: not on ``n``, nor on how the draws
        are cut into chunks or shared among workers, and any range of them can be drawn where
        it is run.
        """
        import numpy as np

        stop = self.n if stop is None else min(stop, self.n)
        first, last = start // DRAW_BLOCK, -(-stop // DRAW_BLOCK)
        parts: dict[str, list] = {key: [] for key in self.keys}
        for b in range(first, last):
            rng = np.random.default_rng(np.random.SeedSequence(self.seed, spawn_key=(b,)))
            lo, hi = max(start - b * DRAW_BLOCK, 0), min(stop - b * DRAW_BLOCK, DRAW_BLOCK)
            for key, dist in self.axes:
                parts[key].append(dist.draw(rng, DRAW_BLOCK)[lo:hi])
        empty = np.empty(0)
        return {key: np.concatenate(p) if p else empty for key, p in parts.items()}

    def to_plain(self) -> object:
        plain = {"n": self.n, "seed": self.seed, **{k: to_plain(d) for k, d in self.axes}}
        return plain if self.results is None else {**plain, "results": list(self.results)}


class FlightCase:
    """Mixin of the case types of ODE models: one flight, or a sweep or dispersion of flights.

    A subclass is a frozen :class:`~flightsim.cases.Case` that declares ``parameters``,
    ``initial``, ``sweep``, ``dispersion``, ``simulation`` and ``expect`` (and ``inputs`` if the
    model has controls) and calls :meth:`check_ensembles` from its ``check``. Swept and
    dispersed keys name float fields of ``parameters`` or ``initial``; ``ENSEMBLE_RESULTS``
    lists the results a batch of the model reports per case.
    """

    VARIED_SECTIONS: ClassVar[tuple[str, ...]] = ("parameters", "initial")
    ENSEMBLE_RESULTS: ClassVar[tuple[str, ...]] = ()

    def resolve(self, key: str, where: tuple[str, ...]) -> tuple[str, str]:
        """``(section, field)`` of a swept or dispersed key (``cl``, ``parameters.cl``, ...)."""
        parts = key.split(".")
        floats = {
            section: [
                f.name
                for f in dataclasses.fields(getattr(self, section))
                if f.type in ("float", float, "float | None")
            ]
            for section in self.VARIED_SECTIONS
        }
        if len(parts) == 2 and parts[0] in floats and parts[1] in floats[parts[0]]:
            return parts[0], parts[1]
        if len(parts) == 1:
            for section, names in floats.items():
                if key in names:
                    return section, key
        full = {n: f"{s}.{n}" for s, names in reversed(floats.items()) for n in names}
        close = difflib.get_close_matches(parts[-1], list(full), n=1, cutoff=0.6)
        hint = f"; did you mean `{full[close[0]]}`?" if close else suggest(key, full.values())
        raise Invalid(where, f"is not a number of {' or '.join(self.VARIED_SECTIONS)}{hint}")

    def with_values(self, changes: Mapping[tuple[str, str], float]) -> FlightCase:
        """This case with single values changed (and checked), its sweep and dispersion dropped."""
        sections: dict[str, dict[str, float]] = {}
        for (section, name), value in changes.items():
            sections.setdefault(section, {})[name] = float(value)
        replaced = {}
        for section, fields in sections.items():
            try:
                replaced[section] = dataclasses.replace(getattr(self, section), **fields)
            except Invalid as err:
                raise err.under(section) from None
        return dataclasses.replace(self, sweep=None, dispersion=None, **replaced)

    def variations(self, start: int = 0, stop: int | None = None) -> dict[tuple[str, str], object]:
        """``(section, field)`` to the array of its values, one per case of the sweep or
        dispersion: cases ``start`` to ``stop - 1`` (all by default)."""
        block = self.sweep or self.dispersion
        if isinstance(block, Sweep):
            name, values = "sweep", {key: v[start:stop] for key, v in block.grid().items()}
        else:
            name, values = "dispersion", block.draws(start, stop)
        return {self.resolve(key, (name, key)): v for key, v in values.items()}

    @property
    def n_cases(self) -> int:
        """Cases of the sweep or dispersion (1 for a single flight)."""
        if self.dispersion is not None:
            return self.dispersion.n
        if self.sweep is not None:
            return math.prod(len(axis.values) for _, axis in self.sweep.axes)
        return 1

    def _outside_bounds(self, resolved: tuple[str, str], values) -> int:
        """How many of ``values`` break the bounds declared on the field."""
        import numpy as np

        section, name = resolved
        field = next(f for f in dataclasses.fields(getattr(self, section)) if f.name == name)
        ok = np.ones(values.shape, dtype=bool)
        for bound, limit in field.metadata.get("bounds", {}).items():
            ok &= {"gt": values > limit, "ge": values >= limit, "lt": values < limit, "le": values <= limit}[
                bound
            ]
        return int(np.sum(~ok))

    def check_ensembles(self) -> None:
        if self.sweep is not None and self.dispersion is not None:
            raise Invalid("dispersion", "cannot be combined with `sweep`; run them as two cases")
        block = self.sweep or self.dispersion
        if block is None:
            return
        name = "sweep" if isinstance(block, Sweep) else "dispersion"
        seen: dict[tuple[str, str], str] = {}
        for key, (low, high) in self._ranges().items():
            resolved = self.resolve(key, (name, key))
            if resolved in seen:
                raise Invalid((name, key), f"is `{seen[resolved]}` again")
            seen[resolved] = key
            for extreme in (low, high):
                try:
                    self.with_values({resolved: extreme})
                except Invalid as err:
                    how_many = ""
                    if isinstance(block, Dispersion):
                        outside = sum(self._outside_bounds(resolved, part[key]) for part in self._parts())
                        if outside:
                            draws = f"draw{'s' * (block.n != 1)}"
                            how_many = f" ({outside:,} of {block.n:,} {draws}; narrow the distribution)"
                    raise Invalid(
                        (name, key), f"reaches {extreme:g}, but `{err.key}` {err.text}{how_many}"
                    ) from None
        known = self.ENSEMBLE_RESULTS or self._default_results()
        wanted = [(("sweep", "result"), self.sweep.result)] if self.sweep else []
        if self.dispersion and self.dispersion.results:
            wanted += [(("dispersion", "results", str(i)), r) for i, r in enumerate(self.dispersion.results)]
        for where, result in wanted:
            if result is not None and result not in known:
                raise Invalid(where, f"is not a result of a {self.model} batch{suggest(result, known)}")

    def _parts(self):
        """The sweep's grid, or the dispersion's draws :data:`CHECK_DRAWS` at a time (key to values)."""
        if self.sweep is not None:
            yield self.sweep.grid()
            return
        for start in range(0, self.dispersion.n, CHECK_DRAWS):
            yield self.dispersion.draws(start, start + CHECK_DRAWS)

    def _ranges(self) -> dict[str, tuple[float, float]]:
        """Each varied key's smallest and largest value over every case."""
        ranges: dict[str, tuple[float, float]] = {}
        for part in self._parts():
            for key, values in part.items():
                low, high = ranges.get(key, (math.inf, -math.inf))
                ranges[key] = (min(low, float(values.min())), max(high, float(values.max())))
        return ranges

    def _default_results(self) -> tuple[str, ...]:
        """``final_<column>`` of every state: what a batch reports when the model names nothing else."""
        from flightsim import models

        return tuple(f"final_{s.column}" for s in models.get(self.model).ode.states)

    def check_kernel(self) -> None:
        """``simulation.kernel: compiled`` needs a model with a compiled kernel, and inputs (if
        the model has any) constant between their switching times: no table."""
        if getattr(self.simulation, "kernel", "numpy") != "compiled":
            return
        from flightsim import models

        if models.get(self.model).ode.kernel is None:
            raise Invalid(
                ("simulation", "kernel"), f"is compiled, but the {self.model} model has no compiled kernel"
            )
        inputs = getattr(self, "inputs", None)
        if inputs is not None and not inputs.piecewise_constant:
            name = next(n for n, s in inputs.schedules.items() if not s.piecewise_constant)
            raise Invalid(
                ("simulation", "kernel"),
                f"is compiled, which holds each input constant between its switching times, but "
                f"`inputs.{name}` is a table (it ramps between its points); fly it with the numpy kernel",
            )

    def check(self) -> None:
        super().check()
        self.check_kernel()  # first: the checks of the ensembles' cases would repeat its words
        self.check_ensembles()
