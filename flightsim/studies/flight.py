"""Flights of any ODE model: one flight, a sweep or a dispersion, written once for every model.

A model's :class:`~flightsim.models.Ode` says what to integrate and what to report; this
module turns a case into runner calls (:func:`fly`, :func:`fly_batch`, :func:`fly_batches`)
and the results into a :class:`~flightsim.studies.Study`:

* one flight: ``results`` from :attr:`Ode.results`, ``timeseries.csv`` on the output grid;
* a sweep or dispersion: one batch of every case, handed back a window of cases at a time
  (:mod:`flightsim.studies.ensemble`), the per-case results from :attr:`Ode.batch_results`,
  and the nominal flight's timeseries.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass

import numpy as np

from flightsim.errors import IntegrationError
from flightsim.integrate import (
    BatchTrajectory,
    Event,
    Settings,
    Trajectory,
    per_case,
    simulate,
    simulate_windows,
)
from flightsim.integrate.batch import WINDOW_CASES
from flightsim.studies import Study


@dataclass(frozen=True)
class WithInputs:
    """``rhs(t, y, params, inputs)`` called as the runner calls it, ``f(t, y, (params, inputs))``."""

    rhs: Callable

    def __call__(self, t, y, args):
        return self.rhs(t, y, args[0], args[1])


@dataclass(frozen=True)
class OnParams:
    """An event ``f(t, y, params)`` of a model with inputs, called with ``(params, inputs)``."""

    function: Callable

    def __call__(self, t, y, args):
        return self.function(t, y, args[0])


def events(ode, inputs: bool = False) -> tuple[Event, ...]:
    """The runner's events from a model's event functions (scipy's attributes)."""
    return tuple(
        Event(
            f.__name__,
            OnParams(f) if inputs else f,
            terminal=bool(getattr(f, "terminal", False)),
            direction=float(getattr(f, "direction", 0.0)),
        )
        for f in ode.events
    )


def _problem(ode, params, inputs) -> dict:
    """What the runner is handed for ``ode``: right-hand side, its argument, events, breakpoints."""
    if inputs is None:
        return {"rhs": ode.rhs, "params": params, "events": events(ode), "breakpoints": ()}
    return {
        "rhs": WithInputs(ode.rhs),
        "params": (params, inputs),
        "events": events(ode, inputs=True),
        "breakpoints": inputs.switching_times(),
    }


def _failures(ode) -> dict[str, str]:
    return {f.__name__: f.failure for f in ode.events if getattr(f, "failure", None)}


def initial_state(ode, params, initial) -> np.ndarray:
    """The initial state from the ``parameters`` and ``initial`` records, ``(n,)`` or ``(n, n_cases)``."""
    if ode.initial_state is not None:
        values = ode.initial_state(params, initial)
    else:
        values = [getattr(initial, s.column) for s in ode.states]
    return np.array(np.broadcast_arrays(*values), dtype=float)


def fly(
    model, params, initial, settings: Settings, inputs=None, *, sample: bool = True, progress=None
) -> Trajectory:
    """One flight of ``model`` from the ``initial`` record, with ``params`` and optional ``inputs``.

    The solver restarts at every switching time of the inputs; ``progress(fraction)`` is told
    how far a long flight has come.

    Raises
    ------
    IntegrationError
        The runner failed, or an event that marks a failure ended the run.
    """
    ode = model.ode
    problem = _problem(ode, params, inputs)
    y0 = initial_state(ode, params, initial)
    rhs, args = problem.pop("rhs"), problem.pop("params")
    run = simulate(rhs, y0, args, settings, names=ode.columns, sample=sample, progress=progress, **problem)
    failure = _failures(ode).get(run.stats.terminal_event)
    if failure is not None:
        t, _ = run.first(run.stats.terminal_event)
        raise IntegrationError(failure.format(t=t) + "; the run stops there")
    return run


def fly_case(model, case, *, sample: bool = True, progress=None) -> Trajectory:
    """The flight of ``case``: its parameters, initial state, inputs (if any) and simulation."""
    inputs = getattr(case, "inputs", None)
    return fly(
        model, case.parameters, case.initial, case.simulation, inputs, sample=sample, progress=progress
    )


class Variations:
    """Many cases of one model as arrays: ``(section, field)`` to one value per case.

    ``section`` is ``parameters`` or ``initial`` (a case's sweep or dispersion, resolved). From
    the nominal records it builds the per-case parameters and initial states of a batch, and
    names a case by its values in messages.
    """

    def __init__(self, varied: Mapping[tuple[str, str], object]):
        self.arrays = {key: np.asarray(v, dtype=float) for key, v in varied.items()}
        self.n = next(iter(self.arrays.values())).size

    def record(self, section: str, nominal):
        """``nominal`` with every varied field of ``section`` an array of one value per case."""
        fields = {name: v for (where, name), v in self.arrays.items() if where == section}
        return per_case(nominal, **fields) if fields else nominal

    def label(self, i: int) -> str:
        """``the flight with cl = 0.5, h_ft = 1000``: case ``i`` named by its varied values."""
        return "the flight with " + ", ".join(f"{name} = {v[i]:.10g}" for (_, name), v in self.arrays.items())


def fly_batch(
    model, params, initial, settings: Settings, varied, inputs=None, progress=None
) -> BatchTrajectory:
    """One flight per index of the ``varied`` arrays (``(section, field)`` to values), as one batch.

    ``section`` is ``parameters`` or ``initial``; the inputs are the same for every case. Every
    case is as accurate as its single flight (:func:`flightsim.integrate.simulate_batch`).

    Raises
    ------
    IntegrationError
        A case failed, or an event that marks a failure ended one; the message names its values.
    """
    n = Variations(varied).n
    cases = lambda start, stop: {key: np.asarray(v)[start:stop] for key, v in varied.items()}  # noqa: E731
    ((_, batch, _),) = fly_batches(model, params, initial, settings, cases, n, inputs, progress, window=None)
    return batch


def fly_batches(
    model,
    params,
    initial,
    settings: Settings,
    cases: Callable[[int, int], Mapping],
    n: int,
    inputs=None,
    progress=None,
    *,
    window: int | None = WINDOW_CASES,
) -> Iterator[tuple[int, BatchTrajectory, dict]]:
    """:func:`fly_batch` of ``n`` cases, given and handed back ``window`` consecutive cases at a
    time (:func:`flightsim.integrate.simulate_windows`): ``cases(start, stop)`` gives the varied
    values of cases ``start`` to ``stop - 1`` when the batch is about to run them, so a batch of
    any size is never held whole. Yields ``(start, batch, varied)`` of each window, in order,
    ``varied`` its values of the varied keys.

    Raises
    ------
    IntegrationError
        At the first window with a failed case, or with a case that an event marking a failure
        ended; the message names the first such case's values.
    """
    ode = model.ode
    problem = _problem(ode, params, inputs)
    given: dict[int, Variations] = {}  # the windows asked for and not yet handed back
    size = max(n, 1) if window is None else window

    def windows():
        for start in range(0, max(n, 1), size):
            chosen = given[start] = Variations(cases(start, min(start + size, n)))
            p = chosen.record("parameters", params)
            y0 = initial_state(ode, p, chosen.record("initial", initial))
            y0 = np.array(np.broadcast_to(y0.reshape(len(ode.states), -1), (len(ode.states), chosen.n)))
            yield y0, _problem(ode, p, inputs)["params"]

    compiled = getattr(settings, "kernel", "numpy") == "compiled"
    done = simulate_windows(
        problem["rhs"],
        windows(),
        n,
        settings,
        names=ode.columns,
        events=problem["events"],
        breakpoints=problem["breakpoints"],
        progress=progress,
        kernel=ode.kernel if compiled else None,
    )
    with contextlib.closing(done):  # a failed window stops the workers at once
        for start, batch in done:
            chosen = given.pop(start)
            batch.raise_failures(lambda i, chosen=chosen: f"{chosen.label(i)} failed")
            for name, failure in _failures(ode).items():
                t, _ = batch.first(name)
                hit = np.flatnonzero(~np.isnan(t))
                if hit.size:
                    i = int(hit[0])
                    raise IntegrationError(f"{chosen.label(i)}: {failure.format(t=t[i])}")
            yield start, batch, chosen.arrays


def timeseries(model, case, trajectory: Trajectory) -> dict:
    """The columns of ``timeseries.csv``: the model's own, or ``t_s``, the states and the inputs."""
    ode = model.ode
    if ode.timeseries is not None:
        return ode.timeseries(trajectory, case)
    inputs = getattr(case, "inputs", None)
    return {
        "t_s": trajectory.t,
        **dict(zip(trajectory.names, trajectory.y, strict=True)),
        **({} if inputs is None else inputs.history(trajectory.t)),
    }


def batch_results(model, case, batch: BatchTrajectory) -> dict[str, np.ndarray]:
    """Per-case results of a batch: the model's own, or the final value of every state."""
    if model.ode.batch_results is not None:
        return model.ode.batch_results(batch, case)
    return {f"final_{name}": batch.final[i] for i, name in enumerate(batch.names)}


def _final(trajectory: Trajectory, case) -> dict:
    """The results of a flight of a model that declares none: its state at the end."""
    return {"final": {"t_s": float(trajectory.t[-1]), **trajectory.final}}


def run(model, case, progress=None) -> Study:
    """The study of a flight case: one flight, or its sweep or dispersion."""
    from flightsim.studies import ensemble

    if case.sweep is not None or case.dispersion is not None:
        inputs = getattr(case, "inputs", None)
        nominal = case.parameters, case.initial, case.simulation
        windows = fly_batches(model, *nominal, case.variations, case.n_cases, inputs, progress)
        with contextlib.closing(windows):  # an error while the study takes them stops the workers
            parts = (
                (start, varied, batch_results(model, case, batch), batch.stats())
                for start, batch, varied in windows
            )
            found = ensemble.study(model, case, parts)
        found.tables["timeseries.csv"] = timeseries(model, case, fly_case(model, case))
        return found
    trajectory = fly_case(model, case, progress=progress)
    results = model.ode.results or _final
    return Study(
        kind="flight",
        results=results(trajectory, case),
        solver=trajectory.stats.to_plain(),
        tables={"timeseries.csv": timeseries(model, case, trajectory)},
        data=trajectory,
    )
