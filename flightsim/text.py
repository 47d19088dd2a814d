"""The words of a run, rendered from its study: the answer in sentences, and the one-line summary.

A flight study's words come from its model (:attr:`flightsim.models.Model.words`); the words
of a sweep or a dispersion are the same for every model and are written here.
"""

from __future__ import annotations

from flightsim import models


def words(case, study) -> tuple[str, str]:
    """``(answer, line)`` of ``study``: the printed answer, and the line of ``flightsim run``."""
    if study.kind == "sweep":
        return sweep(study)
    if study.kind == "dispersion":
        return dispersion(case, study)
    model = models.get(case.model)
    if model.words is None:
        return flight(model, case, study)
    return model.words(case, study)


def answer(case, study) -> str:
    return words(case, study)[0]


def line(case, study) -> str:
    return words(case, study)[1]


def flight(model, case, study) -> tuple[str, str]:
    """The words of a flight of a model that words none: where its states end."""
    final = study.results["final"]
    states = ", ".join(
        f"{s.symbol} = {final[s.column]:.6g} {s.unit}" for s in model.ode.states if s.column in final
    )
    return (
        f"{model.title}, {case.name}: at t = {final['t_s']:g} s, {states}.",
        f"t {final['t_s']:g} s: {states}",
    )


def sweep(study) -> tuple[str, str]:
    r, data = study.results, study.data
    (result,) = data.shown
    n = r["n_cases"]
    if r["min"] is None:
        found = f"no case of the sweep has a `{result}`"
    else:

        def at(which):
            return ", ".join(f"{k} = {v:.6g}" for k, v in r[which]["at"].items())

        found = (
            f"`{result}` runs from {r['min']['value']:.6g} ({at('min')}) to "
            f"{r['max']['value']:.6g} ({at('max')})"
        )
    return f"Swept {' x '.join(data.varied)} over {n:,} cases: {found}.", f"sweep of {n:,} cases: {found}"


def dispersion(case, study) -> tuple[str, str]:
    r, data = study.results, study.data
    parts = []
    for name in data.shown:
        p = r.get(f"probability_{name}")
        if p is not None:
            parts.append(
                f"P({name}) = {p['value']:.4f} (95 % interval {p['ci95_low']:.4f} to {p['ci95_high']:.4f})"
            )
    for name, d in r["percentiles"].items():
        if "p50" in d:
            parts.append(f"{name}: median {d['p50']:.6g}, 5-95 % {d['p5']:.6g} to {d['p95']:.6g}")
    draws = f"{r['n_cases']:,} draw{'s' * (r['n_cases'] != 1)}"
    head = f"Monte Carlo of {draws} (seed {r['seed']}) of {', '.join(data.varied)}: "
    return head + "; ".join(parts) + ".", f"{draws}: " + "; ".join(parts)
