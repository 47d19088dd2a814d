"""The result paths a case will have, known without running it (``flightsim check``).

Each study kind declares its paths: a model's own study through :attr:`Model.result_paths`,
one flight through :attr:`Ode.result_paths`, a sweep or dispersion here, from the case's block
and the model's :attr:`Ode.batch_result_kinds`. A pattern is a dotted path whose ``*`` stands
for one key or list element and whose ``**`` stands for anything below. A test holds the
declarations to the real results of every shipped case, so they cannot drift; the matching is
:func:`flightsim.cases.expect.check_paths`.
"""

from __future__ import annotations

from flightsim import models
from flightsim.analysis.ensemble import DISTRIBUTION_KEYS, EXTREMES_KEYS, PROBABILITY_KEYS


def result_paths(case) -> tuple[str, ...] | None:
    """Every path of ``results`` a run of ``case`` gives, as patterns; None if the model does not
    say (a study or ``results`` of its own without declared paths: checked after the run)."""
    model = models.get(case.model)
    if model.result_paths is not None:
        found = model.result_paths(case)
        if found is not None:
            return tuple(found)
    elif model.study is not None:
        return None
    ode = model.ode
    if getattr(case, "sweep", None) is not None or getattr(case, "dispersion", None) is not None:
        return ensemble_paths(ode, case)
    if ode.result_paths is not None:
        return tuple(ode.result_paths(case))
    if ode.results is not None:
        return None
    return ("final.t_s", *(f"final.{c}" for c in ode.columns))


def batch_kinds(ode) -> dict[str, type] | None:
    """The per-case results of a batch, each ``bool`` or ``float`` (None if not declared)."""
    if ode.batch_result_kinds is not None:
        return dict(ode.batch_result_kinds)
    if ode.batch_results is not None:
        return None
    return {f"final_{c}": float for c in ode.columns}


def ensemble_paths(ode, case) -> tuple[str, ...] | None:
    """The results of a sweep (extremes of one result) or a dispersion (its distributions)."""
    kinds = batch_kinds(ode)
    if kinds is None:
        return None
    if case.sweep is not None:
        inputs = _inputs(case, case.sweep.axes)
        at = [f"{end}.at.{name}" for end in ("min", "max") for name in inputs]
        return ("n_cases", "result", *EXTREMES_KEYS, *at)
    block = case.dispersion
    chosen = block.results or ode.dispersion_results or tuple(kinds)
    paths = ["n_cases", "seed"]
    for name in chosen:
        if kinds.get(name) is bool:
            paths += [f"probability_{name}.{key}" for key in PROBABILITY_KEYS]
        else:
            paths += [f"percentiles.{name}.{key}" for key in DISTRIBUTION_KEYS]
    return tuple(paths)


def _inputs(case, axes) -> list[str]:
    """The names a sweep's inputs have in ``results`` (as :func:`flightsim.studies.ensemble.inputs`)."""
    resolved = [case.resolve(key, ("sweep", key)) for key, _ in axes]
    names = [name for _, name in resolved]
    return [name if names.count(name) == 1 else f"{section}.{name}" for section, name in resolved]
