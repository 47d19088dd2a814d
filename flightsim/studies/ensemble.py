"""A case's ``sweep:`` (any keys, one or a grid of two) or ``dispersion:`` (Monte Carlo), for any model.

The flight study supplies the per-case results as arrays, a window of consecutive cases at a
time (:func:`flightsim.studies.flight.fly_batches`). This module writes them into
``sweep.csv`` or ``dispersion.csv`` as they come (a long table goes to temporary files, and is
written as ``.parquet`` where pyarrow is installed: :class:`flightsim.output.TableRows`), keeps
only the results it summarises, and computes the summary; the words (:mod:`flightsim.text`)
and the figure (:mod:`flightsim.plots`) are rendered from the :class:`Ensemble` it leaves in the
study's ``data``.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from flightsim.analysis import ensemble as statistics
from flightsim.integrate import combined_stats
from flightsim.output import TableRows
from flightsim.studies import Study


@dataclass(frozen=True)
class Ensemble:
    """What the words and the figure of a sweep or dispersion are drawn from.

    ``varied`` maps each swept or drawn key (by field name) to its values per case; ``axes``
    holds a sweep's axes (one array per key); ``shown`` the results summarised, and ``columns``
    their values per case (the study's table has every result).
    """

    varied: dict[str, np.ndarray]
    columns: dict[str, np.ndarray]
    shown: tuple[str, ...]
    axes: tuple[np.ndarray, ...] = ()


def inputs(variations: dict[tuple[str, str], np.ndarray]) -> dict[str, np.ndarray]:
    """The varied values per case, by field name (or ``section.field`` where a name repeats)."""
    names = [name for _, name in variations]
    return {
        (name if names.count(name) == 1 else f"{section}.{name}"): values
        for (section, name), values in variations.items()
    }


def study(model, case, parts: Iterable[tuple[int, dict, dict[str, np.ndarray], dict]]) -> Study:
    """The study of a sweep or a dispersion, from its batch's ``parts``: ``(start, variations,
    columns, solver)`` of each window of consecutive cases, in order: the window's varied
    values (``(section, field)`` to values), per-case results and
    :meth:`~flightsim.integrate.BatchTrajectory.stats`."""
    if case.sweep is not None:
        name, numbered = "sweep.csv", False
        wanted = case.sweep.result or model.ode.sweep_result
        pick = lambda columns: (wanted or next(iter(columns)),)  # noqa: E731
    else:
        name, numbered = "dispersion.csv", True
        wanted = case.dispersion.results or model.ode.dispersion_results
        pick = lambda columns: tuple(wanted or columns)  # noqa: E731
    n = case.n_cases
    table, kept, drawn, solvers = TableRows(n), {}, {}, []
    for start, variations, columns, solver in parts:
        varied = inputs(variations)
        stop = start + len(next(iter(columns.values())))
        first = {"draw": np.arange(start, stop)} if numbered else {}
        table.append({**first, **varied, **columns})
        for held, values in ((drawn, varied), (kept, {r: columns[r] for r in pick(columns)})):
            for key, part in values.items():  # into arrays of every case: no window's array is held
                held.setdefault(key, np.empty(n, dtype=np.asarray(part).dtype))[start:stop] = part
        solvers.append(solver)
    found = (sweep if case.sweep is not None else dispersion)(case, drawn, kept, tuple(kept))
    found.solver = combined_stats(solvers)
    found.tables = {name: table.done()}
    return found


def sweep(case, varied, columns, shown) -> Study:
    (result,) = shown
    values = np.asarray(columns[result], dtype=float)
    results = {"n_cases": int(values.size), "result": result, **statistics.extremes(values, varied)}
    axes = tuple(np.asarray(axis.values) for _, axis in case.sweep.axes)
    return Study(kind="sweep", results=results, solver={}, data=Ensemble(varied, columns, shown, axes))


def dispersion(case, drawn, columns, chosen) -> Study:
    block = case.dispersion
    numeric = [r for r in chosen if columns[r].dtype != bool]
    flags = [r for r in chosen if columns[r].dtype == bool]
    results = {
        "n_cases": block.n,
        "seed": block.seed,
        "percentiles": {r: statistics.distribution(np.asarray(columns[r], dtype=float)) for r in numeric},
        **{f"probability_{r}": statistics.probability(columns[r]) for r in flags},
    }
    return Study(kind="dispersion", results=results, solver={}, data=Ensemble(drawn, columns, chosen))
