"""A case's ``sweep:`` (any keys, one or a grid of two) or ``dispersion:`` (Monte Carlo), for any model.

The flight study supplies ``columns``: the per-case results as arrays, from one batch. This
module turns them into ``sweep.csv`` or ``dispersion.csv`` and the summary results; the words
(:mod:`flightsim.text`) and the figure (:mod:`flightsim.plots`) are rendered from the
:class:`Ensemble` it leaves in the study's ``data``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flightsim.analysis import ensemble as statistics
from flightsim.studies import Study


@dataclass(frozen=True)
class Ensemble:
    """What the words and the figure of a sweep or dispersion are drawn from.

    ``varied`` maps each swept or drawn key (by field name) to its values per case; ``axes``
    holds a sweep's axes (one array per key); ``shown`` the results summarised.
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


def study(
    model, case, variations, columns: dict[str, np.ndarray], solver: dict, *, extra_tables=None
) -> Study:
    """The study of a sweep or a dispersion, from its batch's per-case ``columns``."""
    if case.sweep is not None:
        return sweep(case, variations, columns, solver, model.ode.sweep_result, extra_tables or {})
    return dispersion(case, variations, columns, solver, model.ode.dispersion_results, extra_tables or {})


def sweep(case, variations, columns, solver, default_result, extra_tables) -> Study:
    varied = inputs(variations)
    result = case.sweep.result or default_result or next(iter(columns))
    values = np.asarray(columns[result], dtype=float)
    results = {"n_cases": int(values.size), "result": result, **statistics.extremes(values, varied)}
    axes = tuple(np.asarray(axis.values) for _, axis in case.sweep.axes)
    return Study(
        kind="sweep",
        results=results,
        solver=solver,
        tables={"sweep.csv": {**varied, **columns}, **extra_tables},
        data=Ensemble(varied, columns, (result,), axes),
    )


def dispersion(case, variations, columns, solver, default_results, extra_tables) -> Study:
    block = case.dispersion
    drawn = inputs(variations)
    chosen = tuple(block.results or default_results or columns)
    numeric = [r for r in chosen if columns[r].dtype != bool]
    flags = [r for r in chosen if columns[r].dtype == bool]
    results = {
        "n_cases": block.n,
        "seed": block.seed,
        "percentiles": {r: statistics.distribution(np.asarray(columns[r], dtype=float)) for r in numeric},
        **{f"probability_{r}": statistics.probability(columns[r]) for r in flags},
    }
    return Study(
        kind="dispersion",
        results=results,
        solver=solver,
        tables={"dispersion.csv": {"draw": np.arange(block.n), **drawn, **columns}, **extra_tables},
        data=Ensemble(drawn, columns, chosen),
    )
