"""The model registry: every model flightsim runs, each described once by a :class:`Model`.

A model is one unit of data: its name (the ``model:`` of a case file), its case type, and how
its results are computed, worded and drawn. A model that is a system of ordinary differential
equations also carries an :class:`Ode`: its states, right-hand side and events, from which
single flights, sweeps and dispersions are run for every such model alike
(:mod:`flightsim.studies.flight`).

The bundled models live one per folder (``flightsim/models/glider/``, ``b727/``,
``autopilot/``), each with a ``MODEL`` in its ``__init__.py``; they are imported on first use.
Another model plugs in with :func:`register`::

    from flightsim import models
    models.register(my_model)        # a Model; its cases then run like the bundled ones

This module imports nothing but the standard library, so that reading the registry costs
nothing at start-up; a model's ``equations`` module imports numpy and the record base
(:mod:`flightsim.schema`) only.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

BUNDLED = ("glider", "b727", "autopilot")
"""The models that ship with flightsim, each the folder ``flightsim/models/<name>/``."""

_registered: dict[str, Model] = {}

LEAVE = object()
"""What a flag's function returns for a key the flag's value leaves alone (see :attr:`Model.flags`)."""


def number(value):
    """A flag's number for its key, unchanged (numpy's too: :func:`flightsim.schema.is_number`);
    a TypeError for anything else, a string or a bool among them (the command line has typed its
    flags; the API has not)."""
    from flightsim.schema import is_number

    if is_number(value):
        return value
    raise TypeError("not a number")


@dataclass(frozen=True)
class State:
    """One state of a model: its column name (unit in the name), unit, label and group.

    ``label`` names the quantity and ends in its symbol (``altitude h``); ``group`` sorts the
    states into the model's families (``longitudinal``, ``lateral``, ``position`` ...), which
    the figures and tables use to put related states together. ``glyph`` is the symbol as a
    figure prints it (``α`` for ``alpha``; empty: the symbol itself).
    """

    column: str
    unit: str
    label: str
    group: str = ""
    glyph: str = ""

    @property
    def symbol(self) -> str:
        """The symbol that ends the label: ``h`` for ``altitude h``."""
        return self.label.split()[-1]

    @property
    def printed(self) -> str:
        """The label as a figure prints it, with its glyph: ``angle of attack α``."""
        if not self.glyph:
            return self.label
        return self.label.rpartition(" ")[0] + " " + self.glyph

    @property
    def axis_label(self) -> str:
        """Axis label, for example ``altitude h [ft]`` or ``angle of attack α [rad]``."""
        return f"{self.printed} [{self.unit}]"


def columns(states: tuple[State, ...]) -> tuple[str, ...]:
    """The column names of ``states``, in order."""
    return tuple(s.column for s in states)


@dataclass(frozen=True)
class Ode:
    """A model written as ``dy/dt = rhs(t, y, params)``: what the runner needs, and what it reports.

    Attributes
    ----------
    states : tuple of State
        The state vector's layout, in order.
    rhs : callable
        ``rhs(t, y, params)``, or ``rhs(t, y, params, inputs)`` for a case with an ``inputs``
        section (control schedules). Pure and vectorised: ``y`` of shape ``(n_states,)`` or
        ``(n_states, n_cases)``, fields of ``params`` scalars or arrays of one value per case.
        A shortcut for the numpy batch solver may ride on it: ``rhs.bind(params) -> f(t, y)``,
        with ``f(t, y) == rhs(t, y, params)`` to the last bit (``t`` of shape ``(n_cases,)``,
        ``y`` of ``(n_states, n_cases)``) and what depends on ``params`` alone (a drag
        coefficient, say) worked out once in ``bind``. The batch binds the cases it is about
        to start or restart and, whenever cases leave, those still running, and calls ``f`` at
        every stage. Single flights, the compiled kernel, an ``rhs`` with ``inputs`` and a
        ``functools.wraps`` wrapper of ``rhs`` (which copies the attribute) do not use it.
    events : tuple of callable
        ``event(t, y, params) -> float``, scipy's way: a zero crossing is an event, and the
        function's attributes ``terminal`` (bool) and ``direction`` (float) say whether it ends
        the run and which crossings count. An event with a ``failure`` attribute (a sentence)
        ends the run as a numerical failure, not as an answer. Pure and vectorised as ``rhs``
        is, each case's value its own.
    initial_state : callable
        ``initial_state(params, initial) -> y0`` from the case's ``parameters`` and ``initial``
        records (either may hold per-case arrays); by default each state's column of
        ``initial``.
    results : callable, optional
        ``results(trajectory, case) -> dict``: the ``results`` of one flight; by default
        ``{"final": {"t_s": ..., column: value, ...}}``, the state at the end.
    batch_results : callable
        ``batch_results(batch, case) -> {name: array}``: one value per case of a sweep or
        dispersion (the columns of ``sweep.csv`` and ``dispersion.csv``); by default
        ``final_<column>`` of every state.
    timeseries : callable, optional
        ``timeseries(trajectory, case) -> {column: array}``; by default ``t_s``, every state,
        then every input.
    sweep_result : str
        The per-case result a sweep plots unless the case names one.
    dispersion_results : tuple of str
        The per-case results a dispersion summarises unless the case names them.
    result_paths : callable, optional
        ``result_paths(case) -> tuple of str``: every dotted path ``results(trajectory, case)``
        has (``*`` one key or list element, ``**`` anything below), so that ``flightsim check``
        can judge an ``expect:`` path without flying; by default ``final.t_s`` and
        ``final.<column>``. A test holds it to the real results of every shipped case.
    batch_result_kinds : mapping, optional
        What ``batch_results`` returns: name to ``bool`` or ``float`` (a dispersion gives a
        probability of a bool, percentiles of a float); by default ``final_<column>``, floats.
    limits : callable, optional
        ``limits(case) -> {result: (value, text)}``: the value a per-case result is judged
        against (a distance to reach), drawn on the figures of sweeps (a line, or the contour
        of a heat map) and dispersions.
    kernel : str, optional
        The module of the model's equations for the compiled kernel (``simulation.kernel:
        compiled``), imported only then: ``rhs(t, y, p, dydt)``, ``events(t, y, p, g)``,
        ``EVENTS`` and ``NAMES`` (of the entries of ``p``), scalar code numba compiles
        (:mod:`flightsim.integrate.compiled` says how).
        A model without one runs its sweeps and dispersions through the numpy batch only.
    result_names : tuple of State
        How figures name the per-case results that are not a state's value (``final_<column>``
        is named by its state): a :class:`State` per result, its column the result's name and
        its label the words with the symbol (``x_touchdown_ft``: ``touchdown range x``, in ft).
    """

    states: tuple[State, ...]
    rhs: Callable
    events: tuple[Callable, ...] = ()
    initial_state: Callable | None = None
    results: Callable | None = None
    batch_results: Callable | None = None
    timeseries: Callable | None = None
    sweep_result: str | None = None
    dispersion_results: tuple[str, ...] = ()
    result_paths: Callable | None = None
    batch_result_kinds: Mapping[str, type] | None = None
    limits: Callable | None = None
    kernel: str | None = None
    result_names: tuple[State, ...] = ()

    @property
    def columns(self) -> tuple[str, ...]:
        return columns(self.states)


@dataclass(frozen=True)
class Model:
    """Everything flightsim knows about one model.

    Attributes
    ----------
    name : str
        The ``model:`` of its case files.
    title : str
        How a sentence or a figure names it (``Boeing 727``).
    case : type
        Its case type: a frozen record built from a case file (:mod:`flightsim.cases`).
    words : callable, optional
        ``words(case, study) -> (answer, line)``: the answer in sentences and in one line,
        rendered from a study's result (:class:`flightsim.studies.Study`). By default a
        flight is worded by its final state (:func:`flightsim.text.flight`).
    figures : callable or str, optional
        ``figures(case, study) -> {file name: callable returning a matplotlib Figure}``, or
        ``"module:function"`` naming it, imported only when a run draws (so that loading the
        model, for ``flightsim check``, imports no matplotlib). By
        default a flight is drawn as its states against time, a panel per unit
        (:func:`flightsim.plots.flight_figure`).
    ode : Ode, optional
        The equations of an ODE model; its cases run through :mod:`flightsim.studies.flight`.
    study : callable, optional
        ``study(case, progress) -> Study`` for a model whose cases are not (only) flights of
        its ODE, or a study of its own for some cases (the glider's CL sweep); it may return
        None to leave a case to the flight study.
    flags : mapping, optional
        The flags of the model's command (and the keywords of its API function): a flag's
        name to ``{dotted case key: function of the flag's value}``. A flag left out, None or
        False sets nothing, nor does a function that returns :data:`LEAVE` for the flag's value.
    scenarios : mapping, optional
        A flag to the bundled scenario it runs when no case file is given
        (``flightsim/models/<name>/cases/<scenario>.yaml``), or to a mapping of the flag's
        values to scenarios; with several, the last wins.
    linearize : callable, optional
        ``linearize(case, pairs) -> dict`` for a model that can be linearised about its
        reference: the content of ``linear_model.json`` (``states``, ``inputs``, ``A``, ``B``
        and ``transfer_functions``, one per ``"INPUT:OUTPUT"`` of ``pairs``, or the model's
        default pairs for None). It raises ValueError, saying why, for a pair it cannot give.
        :func:`flightsim.linearize` and a linear plant of another model (``plant: {model:
        ...}``) use it.
    result_paths : callable, optional
        ``result_paths(case) -> tuple of str | None``: the result paths of the cases ``study``
        answers itself (patterns as :attr:`Ode.result_paths`); None for a case it leaves to
        the flight study.
    """

    name: str
    title: str
    case: type
    words: Callable | None = None
    figures: Callable | str | None = None
    ode: Ode | None = None
    study: Callable | None = None
    flags: Mapping[str, Mapping[str, Callable]] = field(default_factory=dict)
    scenarios: Mapping[str, str] = field(default_factory=dict)
    linearize: Callable | None = None
    result_paths: Callable | None = None

    def overrides(self, values: Mapping[str, object], option: Callable[[str], str]) -> dict:
        """The dotted keys the flags in ``values`` set, each to ``(value, option(flag))``."""
        found: dict = {}
        for name, keys in self.flags.items():
            value = values.get(name)
            if value is None or (value is False and number not in keys.values()):  # a switch left off
                continue
            for key, convert in keys.items():
                try:
                    converted = convert(value)
                except TypeError as err:  # from the API (the command line has checked the type)
                    raise TypeError(f"{option(name)}: {value!r} will not do ({err})") from None
                if converted is not LEAVE:
                    found[key] = (converted, option(name))
        return found

    def scenario(self, values: Mapping[str, object]) -> str | None:
        """The bundled scenario the flags in ``values`` choose, if any."""
        chosen = []
        for flag, scenario in self.scenarios.items():
            value = values.get(flag)
            if value is not None and value is not False:  # not `in (None, False)`: 0 == False
                chosen.append(scenario.get(value) if isinstance(scenario, Mapping) else scenario)
        chosen = [s for s in chosen if s is not None]
        return chosen[-1] if chosen else None


def register(model: Model) -> Model:
    """Add ``model`` to the registry (replacing a registered model of that name) and return it.

    Examples
    --------
    >>> from flightsim import models
    >>> sorted(models.names())
    ['autopilot', 'b727', 'glider']
    """
    if not isinstance(model, Model):
        raise TypeError(f"`model` must be a flightsim.models.Model, got {type(model).__name__}")
    _registered[model.name] = model
    return model


def unregister(name: str) -> None:
    """Remove a model added with :func:`register` (bundled models stay)."""
    _registered.pop(name, None)


def names() -> tuple[str, ...]:
    """The names of every model: the bundled ones, then those registered."""
    return tuple(dict.fromkeys([*BUNDLED, *_registered]))


def get(name: str) -> Model:
    """The model called ``name``.

    Raises
    ------
    KeyError
        No model has that name.
    """
    if name in _registered:
        return _registered[name]
    if name in BUNDLED:
        return register(importlib.import_module(f"flightsim.models.{name}").MODEL)
    raise KeyError(name)


def all_models() -> Mapping[str, Model]:
    """Every model by name (importing the bundled ones)."""
    return {name: get(name) for name in names()}
