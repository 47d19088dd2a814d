"""The Python API: run a case, or a bundled case as the commands do, and get a :class:`Result`.

Nothing here writes a file until :meth:`Result.save` is called, prints, or touches
matplotlib's backend: figures are built without pyplot, so they show in a notebook (with
``%matplotlib inline`` or any other backend) and in scripts alike.

Examples
--------
>>> import flightsim
>>> result = flightsim.glider(cl=0.9)
>>> result.results["reaches_land"]
True
>>> round(result.results["t_touchdown_s"], 3)
514.445
>>> sorted(result.timeseries)[:3]
['gamma_rad', 'h_ft', 't_s']
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Callable, Mapping
from pathlib import Path

__all__ = ["Result", "b727", "glider", "linearize", "load", "run", "to_control", "tune_pid"]


class Result:
    """The outcome of one case: its numbers, tables, verdict and figures.

    Made by :func:`run` (and the functions of the bundled cases); nothing is written until
    :meth:`save`.

    Attributes
    ----------
    case : flightsim.cases.Case
        The case, validated and with every default filled in.
    study : flightsim.studies.Study
        What the model's study computed (its ``data`` is what the figures are drawn from).
    """

    def __init__(self, report):
        self._report = report
        self.case = report.case
        self.study = report.study

    @property
    def results(self) -> dict:
        """The numbers of the run: ``summary.json``'s ``results``."""
        return self.study.results

    @property
    def solver(self) -> dict:
        """How the numbers were computed: ``summary.json``'s ``solver``."""
        return self.study.solver

    @property
    def tables(self) -> dict[str, dict]:
        """Every CSV file of the run, by file name: column name to numpy array.

        A per-case table of 100,000 rows or more is read back from the run's temporary files
        (:class:`flightsim.output.SpooledTable`) each time this is asked for.
        """
        import numpy as np

        return {
            name: {k: np.asarray(v) for k, v in table.items()} for name, table in self.study.tables.items()
        }

    @property
    def timeseries(self) -> dict | None:
        """The columns of ``timeseries.csv`` (column name to numpy array); None if the run has none."""
        return self.tables.get("timeseries.csv")

    @property
    def checks(self) -> list[dict]:
        """The verdict of each ``expect:`` check: ``{path, passed, detail}``."""
        return [c.to_plain() for c in self._report.checks]

    @property
    def passed(self) -> bool | None:
        """The ``expect:`` verdict: True when every check passed, None when the case has none.

        A study's own failure (tuned gains that miss their specification) counts as a failed
        check, as it does for the command's exit code.
        """
        if not self._report.checks and not self.study.failures:
            return None
        return self._report.exit_code == 0

    @property
    def answer(self) -> str:
        """The answer in words, as the command prints it."""
        from flightsim import text

        return text.answer(self.case, self.study)

    @property
    def summary(self) -> dict:
        """The whole of ``summary.json`` as :meth:`save` writes it (with plots)."""
        from flightsim import plots, studies

        return studies.summary(
            self._report, [*self.study.tables, *self.study.documents, *plots.figures(self.case, self.study)]
        )

    @property
    def linear_model(self) -> dict | None:
        """``linear_model.json`` (A, B, transfer functions at trim); None unless ``linearize.enabled``."""
        return self.study.documents.get("linear_model.json")

    def to_control(self) -> dict:
        """The linear model as python-control objects (python-control is not a dependency of flightsim).

        Returns ``{"state_space": control.StateSpace (every state an output), "INPUT:OUTPUT":
        control.TransferFunction, ...}``.

        Raises
        ------
        ValueError
            The run has no linear model (its case's ``linearize.enabled`` is false).
        ImportError
            python-control is not installed (``pip install control``).
        """
        if self.linear_model is None:
            raise ValueError("this run has no linear model; set `linearize.enabled: true` in its case")
        return to_control(self.linear_model)

    def figures(self, *, dpi: int = 110, title: str | None = None) -> dict:
        """Every figure of the run, by name (its file name without the format): matplotlib Figures.

        ``dpi`` and ``title`` as for :meth:`save` (the format is chosen when a figure is saved).
        """
        from flightsim import plots

        rendering = plots.Rendering(dpi=dpi, title=title)
        return {
            name.removesuffix(".png"): plots.render(draw, rendering)
            for name, draw in plots.figures(self.case, self.study).items()
        }

    def save(
        self,
        folder: str | os.PathLike,
        *,
        plots: bool = True,
        format: str = "png",
        dpi: int = 110,
        title: str | None = None,
    ) -> list[Path]:
        """Write exactly the files the command writes into ``folder``, atomically; return their paths.

        ``format`` is the figures' file format (``png``, ``svg`` or ``pdf``), ``dpi`` their
        resolution, and ``title``, if given, replaces every figure's own title, as the command's
        ``--format``, ``--dpi`` and ``--title`` do.

        Raises
        ------
        ValueError
            ``format`` is not one of the three, ``dpi`` is not between 20 and 1200, or ``title``
            holds math text (between $ signs) that matplotlib cannot draw.
        TypeError
            ``folder`` is not a path, ``dpi`` not a number, ``title`` not a string or ``plots``
            not a bool.
        """
        from flightsim import plots as drawing
        from flightsim import studies

        if not isinstance(folder, str | os.PathLike):
            raise TypeError(f"`folder` is the path of a folder to write into; got {folder!r}")
        if not isinstance(plots, bool):
            raise TypeError(f"`plots` is True or False; got {plots!r}")
        rendering = drawing.Rendering(format, dpi, title)
        return studies.write(self._report, folder, plots=plots, rendering=rendering).files

    def __repr__(self) -> str:
        from flightsim import text

        verdict = "" if self.passed is None else (", passed" if self.passed else ", FAILED")
        return f"<flightsim.Result {self.case.name!r}: {text.line(self.case, self.study)}{verdict}>"


Progress = Callable[[float], None]


def to_control(document: Mapping) -> dict:
    """A ``linear_model.json`` document as python-control objects (see :meth:`Result.to_control`)."""
    import control
    import numpy as np

    a, b = np.array(document["A"]), np.array(document["B"])
    found = {"state_space": control.ss(a, b, np.eye(a.shape[0]), np.zeros(b.shape))}
    for tf in document["transfer_functions"]:
        found[f"{tf['input']}:{tf['output']}"] = control.tf(tf["numerator"], tf["denominator"])
    return found


def linearize(case, pairs=None) -> dict:
    """The linear model of ``case`` about its reference, as ``linear_model.json`` holds it.

    ``case`` as for :func:`run`, of a model that can be linearised; ``pairs`` are
    ``"INPUT:OUTPUT"`` strings [default: the case's ``linearize.transfer_functions``].
    Returns ``{states, inputs, A, B, subsystems, transfer_functions, ...}`` (lists; ``A`` and ``B``
    row-major); :func:`to_control` turns it into python-control objects.

    Raises
    ------
    flightsim.errors.CaseError
        The case is invalid, its model cannot be linearised, or a pair names no input or output.
    TypeError
        ``pairs`` is not a list of strings (a single string among them: give ``[pair]``).

    Examples
    --------
    >>> import flightsim
    >>> lm = flightsim.linearize({"model": "b727"}, ["elevator_rad:theta_rad"])
    >>> len(lm["A"]), len(lm["B"][0])
    (12, 4)
    >>> round(lm["transfer_functions"][0]["dc_gain"], 4)
    -2.5923
    """
    from flightsim import models
    from flightsim.errors import CaseError

    if pairs is not None:
        listed, given = None, pairs
        if not isinstance(pairs, str | bytes):  # a string is one pair, not a list of its letters
            with contextlib.suppress(TypeError):
                listed = tuple(pairs)
        if listed is None or not all(isinstance(pair, str) for pair in listed):
            raise TypeError(f"`pairs` is a list of 'INPUT:OUTPUT' strings; got {given!r}")
        pairs = listed
    case = load(case)
    hook = models.get(case.model).linearize
    if hook is None:
        raise CaseError(f"the model {case.model!r} cannot be linearised", key="model")
    try:
        return hook(case, None if pairs is None else tuple(pairs))
    except ValueError as err:
        raise CaseError(str(err), key="linearize.transfer_functions") from None


def load(case, overrides: Mapping | None = None):
    """A validated case from a path, a mapping with a case file's shape, or a case.

    ``overrides`` maps dotted keys to values set on top (an error names the key).

    Raises
    ------
    flightsim.errors.CaseError
        The case is invalid; the message names the file, the key and what was expected.
    """
    from flightsim.cases import Case, case_from_mapping, load_case

    given = _given(overrides, "overrides")
    if isinstance(case, str | os.PathLike):
        return load_case(case, given)
    if isinstance(case, Mapping):
        return case_from_mapping(case, None, given)
    if isinstance(case, Case):
        if given:
            raise TypeError("`overrides` go with a path or a mapping; change a Case with dataclasses.replace")
        return case
    raise TypeError(f"`case` must be a path, a mapping or a flightsim Case, got {type(case).__name__}")


def run(
    case, *, progress: Progress | None = None, scheduler: str | None = None, workers: int | None = None
) -> Result:
    """Run a case and return its :class:`Result`; writes nothing.

    Parameters
    ----------
    case : str, os.PathLike, mapping or Case
        A case file's path, a mapping with a case file's shape (``{"model": "glider", ...}``),
        or a loaded case (:func:`load`).
    progress : callable, optional
        ``progress(fraction)``, told now and then how far a long batch or flight has come.
    scheduler : str, optional
        The address of a ``dask.distributed`` scheduler (``tcp://host:8786``) to send the
        chunks of a large sweep or dispersion to; the result is the same to the last bit.
    workers : int, optional
        Run them on a local Dask cluster of this many worker processes instead (started and
        stopped by the call). Both need ``pip install "flightsim[distributed]"``; without
        either, nothing of Dask is imported (:mod:`flightsim.integrate.distributed`).

    Returns
    -------
    Result

    Raises
    ------
    flightsim.errors.CaseError
        The case is invalid (or an ``expect:`` path names no result).
    flightsim.errors.IntegrationError
        The integration failed.
    flightsim.errors.WorkerMismatch
        A worker of ``scheduler`` has another flightsim, numpy or scipy than this process
        (or, for a batch through the compiled kernel, another numba).
    ValueError, OSError, TypeError
        ``scheduler`` is not an address, or no scheduler answers there; ``workers`` is not a
        whole number from 1, or both are given (:func:`flightsim.integrate.distributed.cluster`);
        ``progress`` is not callable (TypeError).

    Examples
    --------
    >>> import flightsim
    >>> result = flightsim.run({"model": "glider", "parameters": {"cl": 0.6}})
    >>> result.results["reaches_land"], round(result.results["x_touchdown_ft"], 1)
    (True, 22973.4)
    >>> result.passed is None
    True
    """
    from flightsim import studies

    if progress is not None and not callable(progress):
        raise TypeError(f"`progress` is a function of the share done, progress(fraction); got {progress!r}")
    case = studies.check_expect(load(case), file=str(case) if isinstance(case, str | os.PathLike) else None)
    if scheduler is None and workers is None:
        return Result(studies.judge(case, studies.study(case, progress)))
    from flightsim.integrate import distributed

    with distributed.cluster(scheduler, workers):
        return Result(studies.judge(case, studies.study(case, progress)))


def _named(argument: str, names: tuple[str, ...], values) -> dict:
    """``values`` (``len(names)`` numbers: a tuple, a list, an array) keyed by ``names``; else a
    TypeError naming the ``argument``."""
    try:
        given = () if isinstance(values, str | bytes | Mapping) else tuple(values)  # a list, an array
    except TypeError:
        given = ()
    if len(given) != len(names):
        raise TypeError(f"`{argument}` is ({', '.join(names)}), {len(names)} numbers; got {values!r}")
    return dict(zip(names, given, strict=True))


def _given(overrides: Mapping | None, name: str) -> dict:
    """``overrides`` (dotted keys to values) as the cases module takes them, each naming its key."""
    from flightsim.cases import Override, clash

    if overrides is None:
        return {}
    if not isinstance(overrides, Mapping) or not all(isinstance(key, str) for key in overrides):
        raise TypeError(
            f"`{name}` maps dotted keys to values, such as {{'parameters.cl': 0.5}}; got {overrides!r}"
        )
    given: dict = {}
    for key, value in overrides.items():
        other = clash(key, given)
        if other is not None:
            raise TypeError(f"`{name}` sets `{max(key, other, key=len)}` twice, as {other} and as {key}")
        given[key] = Override(value, key)
    return given


def _bundled(model: str, flags: dict, set: Mapping | None, keys: dict, progress, **cluster) -> Result:
    """A model's bundled case, as its command runs it: the flags by the model's table, then keys."""
    from flightsim import models
    from flightsim.cases import Override, bundled_case, clash, default_case

    spec = models.get(model)
    given = _given(set, "set")
    from_set = list(given)  # `set` is the argument here
    for name, value in keys.items():
        dotted = name.replace("__", ".")
        other = clash(dotted, given)  # the key itself, a block holding it or a key inside it
        if other is not None:
            by = "`set`" if other in from_set else f"the keyword {given[other].option}"
            both = max(dotted, other, key=len)
            raise TypeError(f"`{both}` is given twice, as {by} and as the keyword {name}")
        given[dotted] = Override(value, name)
    if "model" in given and given["model"].value != model:
        raise TypeError(f"`model` cannot change from {model} here; run another model's case by flightsim.run")
    for key, (value, option) in spec.overrides(flags, str).items():
        other = clash(key, given)
        if other is not None:
            both = max(key, other, key=len)
            raise TypeError(f"{option} and {given[other].option} both set `{both}`; give one of them")
        given[key] = Override(value, option)
    scenario = spec.scenario(flags)
    case = default_case(model, given) if scenario is None else bundled_case(model, scenario, given)
    return run(case, progress=progress, **cluster)


def glider(
    cl: float | None = None,
    sweep_cl: tuple[float, float, float] | None = None,
    *,
    set: Mapping | None = None,
    progress: Progress | None = None,
    scheduler: str | None = None,
    workers: int | None = None,
    **keys,
) -> Result:
    """The glider from the mountain top, as ``flightsim glider`` runs it.

    Parameters
    ----------
    cl : float, optional
        Lift coefficient of one flight [default: the source's 0.9].
    sweep_cl : (start, stop, step), optional
        Sweep CL instead (stop included): the best CL and the CL interval that reaches land.
    set : mapping, optional
        Dotted case keys to values, ``{"simulation.rtol": 1e-10}``.
    progress : callable, optional
        ``progress(fraction)`` for long sweeps.
    scheduler, workers : optional
        A Dask cluster for large sweeps and dispersions, as for :func:`run`.
    **keys
        Dotted case keys with ``.`` written ``__``: ``initial__h_ft=2500``.

    Examples
    --------
    >>> import flightsim
    >>> round(flightsim.glider(initial__h_ft=2500).results["x_touchdown_ft"], 1)
    30911.7
    >>> sweep = flightsim.glider(sweep_cl=(0.8, 1.0, 0.05))
    >>> round(sweep.results["best_cl"], 4)
    0.8797
    """
    if cl is not None and sweep_cl is not None:
        raise TypeError("`cl` and `sweep_cl` exclude each other: one flight, or a sweep")
    axis = None if sweep_cl is None else _named("sweep_cl", ("start", "stop", "step"), sweep_cl)
    cluster = {"scheduler": scheduler, "workers": workers}
    return _bundled("glider", {"cl": cl, "sweep_cl": axis}, set, keys, progress, **cluster)


def b727(
    alpha0: float | None = None,
    beta0: float | None = None,
    t_final: float | None = None,
    *,
    autopilot: str | None = None,
    theta_command: float | None = None,
    set: Mapping | None = None,
    progress: Progress | None = None,
    scheduler: str | None = None,
    workers: int | None = None,
    **keys,
) -> Result:
    """The Boeing 727 from a perturbed trim, as ``flightsim b727`` runs it.

    ``alpha0`` runs the source's case (a) over 10 s, ``beta0`` its case (b) over 1500 s
    (unless ``t_final`` says otherwise); ``autopilot`` (``"pitch"`` or ``"heading"``) and
    ``theta_command`` engage the bundled loops as ``--autopilot`` and ``--theta-command`` do
    (docs/b727.md, Autopilots); ``set``, ``keys``, ``scheduler`` and ``workers`` as for
    :func:`glider`
    (``inputs__rudder_rad={"kind": "doublet", "amplitude": 0.02, "start": 1, "duration": 2}``).

    Examples
    --------
    >>> import flightsim
    >>> b = flightsim.b727(beta0=0.1)
    >>> round(b.results["final"]["y_ft"])
    -492443
    >>> [m["name"] for m in b.results["modes"]][:2]
    ['short_period', 'phugoid']
    >>> held = flightsim.b727(beta0=0.1, autopilot="heading")
    >>> round(held.results["final"]["y_ft"])
    1385
    """
    flags = {
        "alpha0": alpha0,
        "beta0": beta0,
        "t_final": t_final,
        "autopilot": autopilot,
        "theta_command": theta_command,
    }
    return _bundled("b727", flags, set, keys, progress, scheduler=scheduler, workers=workers)


def tune_pid(
    gains: tuple[float, float, float] | None = None,
    tune: bool = True,
    *,
    set: Mapping | None = None,
    progress: Progress | None = None,
    **keys,
) -> Result:
    """Tune the pitch autopilot's PID gains, as ``flightsim tune-pid`` does.

    ``gains`` are the starting ``(kp, ki, kd)`` [default: the source's 50, 10, 5]; with
    ``tune=False`` they are only evaluated against the specification.

    Examples
    --------
    >>> import flightsim
    >>> r = flightsim.tune_pid(tune=False)
    >>> r.results["meets_spec"], round(r.results["initial"]["overshoot_pct"], 3)
    (False, 17.072)
    """
    from flightsim.schema import is_bool

    if not is_bool(tune):
        raise TypeError(f"`tune` is True or False; got {tune!r}")
    triple = None if gains is None else _named("gains", ("kp", "ki", "kd"), gains)
    return _bundled("autopilot", {"gains": triple, "no_tune": not tune}, set, keys, progress)
