"""The compiled kernel (``pip install "flightsim[fast]"``): scipy's RK45 in numba, a case at a time.

A batch whose case says ``simulation.kernel: compiled`` runs here instead of through the numpy
batch stepper (:mod:`flightsim.integrate.rk45`), one case per iteration of a compiled loop. Each
case follows its own ``solve_ivp(method="RK45")`` run rule for rule: the same Dormand-Prince
tableau (read from ``scipy.integrate.RK45``), initial step (``select_initial_step``), step-size
controller and RMS error norm (``RK45._step_impl``), the same event rules (``find_active_events``
and ``handle_events``) and each root found by Brent's method (scipy's ``brentq``, transcribed
with its ``xtol = rtol = 4 eps``) on the same dense output (``RkDenseOutput``). Its arithmetic
differs only in the order of a few sums (scipy's go through BLAS), so it takes the same steps to
rounding: ``tests/integrate/test_compiled.py`` holds it to that. docs/numerics.md says why the
numpy path stays the default. From ``LANES_FROM`` cases a call flies them eight at a time in
lockstep lanes (:mod:`flightsim.integrate._lanes`, vector instructions across the cases), with
the one-case results to the last bit.

A model takes part by naming, in its ``Ode.kernel``, a module of scalar functions numba can
compile: ``rhs(t, y, p, dydt)``, ``events(t, y, p, g)``, ``EVENTS`` (the names of the events in
order) and ``NAMES`` (what each entry of ``p`` is; :func:`run` checks ``p``'s width against it).
``p`` is the case's parameters as floats in the order of its record's fields, then, for a model
with inputs, its controls' values on the stretch being flown, in the order of theirs (a case
runs stretch by stretch between the inputs' switching times: :func:`run`). The functions
allocate no arrays, since the step loop that inlines them is compiled without numba's reference
counts (:func:`flightsim.integrate._kernel.steps`). numba is imported the first time a kernel
is used; its compilation is cached on disk (``cache=True``, in :func:`cache_dir`), keyed by the
model's module and the hash of its source and constants, so a second run pays no compile time.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import importlib
import importlib.util
import inspect
import math
import os
import time
import types

import numpy as np

from flightsim.integrate import _kernel, _lanes
from flightsim.integrate.results import LARGE, MAX_EVALUATIONS, MAX_WALL_TIME_S, too_long
from flightsim.integrate.rk45 import Outcomes

INSTALL = 'pip install "flightsim[fast]"'
"""What installs the compiled kernel's one dependency, numba."""
BLOCK = 256
"""Cases per compiled call: between two calls progress is told and the wall clock is checked."""
LANES_FROM = _lanes.LANES
"""Cases from which a compiled call flies them in lanes (:mod:`flightsim.integrate._lanes`)."""

WHY = {
    _kernel.START: "the derivative is not finite at the initial state",
    _kernel.NON_FINITE: "the state or its derivative became non-finite",
    _kernel.OVERFLOW: f"the state or its derivative grew beyond {LARGE:.0e} (overflow)",
    _kernel.COLLAPSED: "the step size collapsed (stiff or singular?)",
    _kernel.EVALUATIONS: f"took more than {MAX_EVALUATIONS:,} evaluations",
}
"""The failure codes of :mod:`flightsim.integrate._kernel`, worded as the numpy batch words them."""


def available() -> bool:
    """Whether numba is installed (without importing it)."""
    return importlib.util.find_spec("numba") is not None


@functools.cache
def kernel(module: str):
    """The compiled functions of the model ``module`` (a namespace: ``cases``, ``fly``).

    The functions of :mod:`flightsim.integrate._kernel` are rebuilt around the model's ``rhs``
    and ``events`` (as their globals) and compiled under names of their own, so that each
    model's machine code is cached apart and an edit of the model's source, or of a constant it
    takes from elsewhere (a state's index, the order of ``NAMES``), compiles afresh: numba
    freezes a function's global numbers into its machine code.
    """
    try:
        import numba
    except ImportError as err:
        raise ImportError(f"the compiled kernel needs numba: {INSTALL}") from err
    model = importlib.import_module(module)
    with _cached_in(cache_dir(), numba):
        return _compiled(numba, model, cache_tag(model))


def cache_tag(model: types.ModuleType) -> str:
    """The name under which the kernel of the model module ``model`` is compiled and cached:
    the module's name and a hash of its source and of its global numbers, strings and tuples
    (numba freezes them into the machine code, wherever they come from)."""
    constants = sorted(
        (k, repr(v))
        for k, v in vars(model).items()
        if isinstance(v, int | float | str | tuple) and not k.startswith("__")
    )
    source = inspect.getsource(model).encode() + repr(constants).encode()
    return model.__name__.replace(".", "_") + "_" + hashlib.sha256(source).hexdigest()[:16]


def cache_dir() -> str:
    """Where the kernels' machine code is cached: ``$XDG_CACHE_HOME/flightsim/numba`` (by
    default ``~/.cache/flightsim/numba``), unless numba's own ``NUMBA_CACHE_DIR`` is set.

    Not numba's default, the ``__pycache__`` beside the source: in an installed package those
    files outlive ``pip uninstall``, and the folder they keep in ``site-packages`` then hides a
    later editable install of flightsim (an empty namespace package).
    """
    home = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(home, "flightsim", "numba")


@contextlib.contextmanager
def _cached_in(folder: str, numba):
    """numba's cache folder for the functions decorated inside (numba picks it as it decorates
    them): ``folder``, unless the user named one (``NUMBA_CACHE_DIR``). An unwritable folder
    makes numba fall back to its default."""
    config = numba.core.config
    if config.CACHE_DIR:
        yield
        return
    config.CACHE_DIR = folder
    try:
        yield
    finally:
        config.CACHE_DIR = ""


def _compiled(numba, model, tag: str) -> types.SimpleNamespace:
    space = {**vars(_lanes), **vars(_kernel)}
    space["fma"] = _fma(numba)
    try:
        space["on_stack"], space["copy_back"], space["column"] = _lane_arrays(numba)
        sources = (_kernel, _lanes)
    except (ImportError, AttributeError):  # a numba without the internals the lanes build on
        sources = (_kernel,)
    if getattr(numba.config, "USING_SVML", False):
        # Intel's vector maths library: LLVM could take the lanes' pow (and a model's sin) into
        # its vector functions, which do not round as the C library's scalar ones do.
        sources = (_kernel,)
    # Calls between compiled functions cost (reference counts): the small ones are inlined, and
    # the step loop is compiled without numba's reference counting (_nrt=False, numba's option
    # for code that allocates nothing: an array it holds is counted by its caller).
    # error_model="numpy": a division by zero gives inf or nan, as in numpy, not an exception.
    inline = numba.njit(cache=True, inline="always", error_model="numpy")
    space["rhs"] = inline(model.rhs)
    space["events"] = inline(getattr(model, "events", _kernel.no_events))
    for source in sources:
        for name in source.COMPILED:
            plain = getattr(source, name)
            function = types.FunctionType(plain.__code__, space, name, plain.__defaults__)
            function.__qualname__ = f"{name}__{tag}"
            if name in source.INLINED:
                space[name] = inline(function)
            else:
                uncounted = _without_counts() if name in source.UNCOUNTED else {}
                space[name] = numba.njit(cache=True, error_model="numpy", **uncounted)(function)
    return types.SimpleNamespace(
        cases=space["run_cases"],
        lanes=_vectorised(numba, space["run_lanes"], space["run_cases"])
        if _lanes in sources
        else space["run_cases"],
        fly=space["fly"],
        events=tuple(getattr(model, "EVENTS", ())),
        names=model.NAMES,
    )


def _without_counts() -> dict:
    """``{"_nrt": False}`` where this numba has that private option, else nothing.

    numba refuses an option it does not know only when it compiles (a ``KeyError``); a numba
    without this one compiles the step loop with its reference counts instead: slower (about a
    third, 2026-12-16), the same answer.
    """
    try:
        from numba.core.cpu import CPUTargetOptions
    except ImportError:
        return {}
    return {"_nrt": False} if hasattr(CPUTargetOptions, "_nrt") else {}


def _vectorised(numba, function, fallback):
    """``function`` compiled, at its first call, with LLVM's SLP vectoriser, which numba leaves
    off by default (``NUMBA_SLP_VECTORIZE``): it forms the lanes' loops, unrolled, into vector
    instructions (:mod:`flightsim.integrate._lanes`). It changes no result: the vectors' operations
    are those of the scalar code, in the same order. Should this numba fail to compile the lanes
    (they build on its internals, :func:`_lane_arrays`), ``fallback``, the one-case loop with the
    same arguments and results, runs instead."""
    config = numba.core.config
    failed = []

    def run(*args):
        if failed:
            return fallback(*args)
        vectorise = hasattr(config, "SLP_VECTORIZE") and not config.SLP_VECTORIZE
        if vectorise:
            config.SLP_VECTORIZE = 1
        try:
            return function(*args)
        except numba.core.errors.NumbaError:  # raised by the compiler, before anything ran
            failed.append(True)
            return fallback(*args)
        finally:
            if vectorise:
                config.SLP_VECTORIZE = 0

    return run


def _lane_arrays(numba):
    """``on_stack(a)``, ``copy_back(a, copy)`` and ``column(a, c)`` of
    :mod:`flightsim.integrate._lanes` for compiled code: a copy of the C-ordered array ``a`` in the
    caller's stack frame, its last axis (the lanes) ``LANES`` long as the compiler sees it; the view
    ``a[:, c]`` formed without the checks of numba's indexing (whose branches would part the
    lanes' code into blocks the vectoriser takes one at a time)."""
    import numba.extending
    from numba.core import cgutils
    from numba.np.arrayobj import make_array, populate_array

    @numba.extending.intrinsic
    def stack_array(typingctx, like):
        copy_type = numba.types.Array(like.dtype, like.ndim, "C")

        def codegen(context, builder, signature, args):
            intp = context.get_value_type(numba.types.intp)
            shape = cgutils.unpack_tuple(builder, make_array(like)(context, builder, value=args[0]).shape)
            shape[-1] = intp(_lanes.LANES)
            item = context.get_data_type(like.dtype)
            strides, size = [], intp(context.get_abi_sizeof(item))
            for extent in reversed(shape):
                strides.insert(0, size)
                size = builder.mul(size, extent)
            items = builder.udiv(size, intp(context.get_abi_sizeof(item)))
            copy = make_array(copy_type)(context, builder)
            data = builder.alloca(item, size=items)
            populate_array(copy, data=data, shape=shape, strides=strides, itemsize=strides[-1], meminfo=None)
            return copy._getvalue()

        return copy_type(like), codegen

    @numba.extending.intrinsic
    def column(typingctx, a, c):
        view_type = numba.types.Array(a.dtype, 1, "A")

        def codegen(context, builder, signature, args):
            array = make_array(a)(context, builder, value=args[0])
            shape, strides = (cgutils.unpack_tuple(builder, v) for v in (array.shape, array.strides))
            offset = builder.mul(context.cast(builder, args[1], c, numba.types.intp), strides[1])
            data = cgutils.pointer_add(builder, array.data, offset)
            view = make_array(view_type)(context, builder)
            populate_array(
                view, data=data, shape=shape[:1], strides=strides[:1], itemsize=array.itemsize, meminfo=None
            )
            return view._getvalue()

        return view_type(a, c), codegen

    inline = numba.njit(inline="always")

    @inline
    def on_stack(a):
        copy = stack_array(a)
        copy_back(copy, a)
        return copy

    @inline
    def copy_back(a, copy):
        into, source = a.reshape(a.size), copy.reshape(copy.size)
        for k in range(into.size):
            into[k] = source[k]

    return on_stack, copy_back, column


def _fma(numba):
    """``fma(a, b, c)`` for compiled code: LLVM's fused multiply-add of three floats."""
    import numba.extending

    f64 = numba.types.float64

    @numba.extending.intrinsic
    def fma(typingctx, a, b, c):
        def codegen(context, builder, signature, args):
            values = [context.cast(builder, v, t, f64) for v, t in zip(args, signature.args, strict=True)]
            return builder.fma(*values)

        return f64(f64, f64, f64), codegen

    return fma


def parameter_matrix(params, n_cases: int, t: float = 0.0) -> np.ndarray:
    """``params`` as ``(n_cases, n_fields)``: a record of floats (each a number or one per case),
    or ``(record, inputs)`` as a model with controls is run, the controls' values from time
    ``t`` to their next switching time after the record's fields (``inputs.held_from``).
    """
    import dataclasses

    record, inputs = params if isinstance(params, tuple) else (params, None)
    columns = []
    for field in dataclasses.fields(record):
        value = getattr(record, field.name)
        if isinstance(value, bool) or not isinstance(value, float | int | np.ndarray):
            raise TypeError(f"parameter `{field.name}` is not a number: the compiled kernel takes floats")
        columns.append(np.broadcast_to(np.asarray(value, dtype=float), (n_cases,)))
    fields = np.ascontiguousarray(np.stack(columns, axis=1)) if columns else np.zeros((n_cases, 0))
    return fields if inputs is None else _with_controls(fields, inputs, t)


def _prepare(module: str, events, p_width: int | None = None):
    """The compiled kernel of ``module`` with the events' directions and terminal flags, once
    the events and (if given) the width of ``p`` are the kernel's: numba checks no bounds."""
    compiled = kernel(module)
    names = tuple(e.name for e in events)
    if compiled.events != names:
        raise ValueError(f"{module}.EVENTS is {compiled.events}, but the model's events are {names}")
    if p_width is not None and p_width != len(compiled.names):
        raise ValueError(
            f"{module} takes {len(compiled.names)} values a case ({compiled.names[0]} to "
            f"{compiled.names[-1]}), "
            f"given {p_width}; a model with inputs is run with (parameters, inputs)"
        )
    direction = np.array([float(e.direction) for e in events], dtype=float)
    terminal = np.array([bool(e.terminal) for e in events], dtype=np.bool_)
    return compiled, direction, terminal


def load(module: str, events) -> None:
    """Load the machine code of ``module``'s kernel into this process, from numba's cache or compiled.

    Worker processes forked afterwards inherit it instead of each importing numba and loading
    the cache again (about 0.45 s a worker on the 2-core development machine, 2026-12-16). The
    arguments have the types :func:`run` passes, so that the one signature serves both.
    """
    compiled, direction, terminal = _prepare(module, events)
    none, budget = np.zeros((0, 1)), np.zeros(0, dtype=np.int64)
    for run in (compiled.cases, compiled.lanes):
        run(none, none, 0.0, np.zeros(0), 1.0, 1.0, math.inf, direction, terminal, budget)


def run(module: str, y0, params, settings, events, t0: float, stops, ends, progress=None) -> Outcomes:
    """The cases of a batch through the compiled kernel of ``module``, as the batch's Outcomes.

    Arguments as :func:`flightsim.integrate.batch._rk45` takes them. A case runs stretch by
    stretch between its switching times (``stops``), each a fresh start of the solver as the
    single flight's ``solve_ivp`` restarts, with the controls' values of that stretch
    (:func:`parameter_matrix`): the inputs must be constant between switching times.
    """
    record, inputs = params if isinstance(params, tuple) else (params, None)
    fields = parameter_matrix(record, y0.shape[1])
    controls = 0 if inputs is None else len(inputs.schedules)
    compiled, direction, terminal = _prepare(module, events, fields.shape[1] + controls)
    n_states, n = y0.shape
    y = np.array(y0.T, dtype=float, order="C")  # a copy: the stretches move it on
    out = Outcomes(n_states, n, events)
    out.t_end[:], out.final[:] = t0, y0  # where a case has nothing to fly (its end is t0)
    stops = np.minimum(stops, ends[:, None])  # no more switching times: the end
    starts = np.concatenate([np.full((n, 1), float(t0)), stops[:, :-1]], axis=1)
    running, now = np.ones(n, dtype=bool), np.full(n, float(t0))
    work, done = np.sum(stops[:, -1] - t0) or 1.0, 0.0
    limit = getattr(settings, "max_wall_time_s", MAX_WALL_TIME_S)
    deadline = time.perf_counter() + limit
    for k in range(stops.shape[1]):
        stretch = running & (starts[:, k] < stops[:, k])
        for start in np.unique(starts[stretch, k]):
            cases = np.flatnonzero(stretch & (starts[:, k] == start))
            for part in np.array_split(cases, -(-cases.size // BLOCK)):
                if time.perf_counter() > deadline:
                    _out_of_time(out, np.flatnonzero(running), limit, now)
                    return out
                p = fields[part] if inputs is None else _with_controls(fields[part], inputs, start)
                _stretch(
                    compiled, out, events, settings, part, y, p, start, stops[part, k], direction, terminal
                )
                now[part] = stops[part, k]
                running[part] = (out.status[part] == 0) & (stops[part, k] < ends[part])
                ended = part[~running[part]]  # their later stretches count as flown
                done += float(np.sum(stops[part, k] - start) + np.sum(ends[ended] - stops[ended, k]))
                if progress is not None:
                    progress(min(done / work, 1.0))
    if progress is not None:
        progress(1.0)
    return out


def _with_controls(fields: np.ndarray, inputs, t: float) -> np.ndarray:
    """The parameters' columns, then the controls' values from ``t`` (the same for every case)."""
    controls = np.broadcast_to(np.array(inputs.held_from(t)), (fields.shape[0], len(inputs.schedules)))
    return np.ascontiguousarray(np.concatenate([fields, controls], axis=1))


def _stretch(compiled, out, events, settings, cases, y, p, start, bound, direction, terminal) -> None:
    """``cases`` from ``start`` to ``bound`` (per case) or a terminal event: their state ``y``
    moved on, their counts, end and hits into ``out``; ``p`` their rows of parameters."""
    status, code, t_end, final, nfev, n_steps, hits = batch_cases(
        compiled,
        y[cases],
        p,
        float(start),
        np.array(bound, dtype=float),  # writable and contiguous: one compiled signature (load)
        float(settings.rtol),
        float(settings.atol),
        float(settings.max_step or math.inf),
        direction,
        terminal,
        (MAX_EVALUATIONS - out.nfev[cases]).astype(np.int64),
    )
    out.status[cases] = status
    out.nfev[cases] += nfev
    out.n_steps[cases] += n_steps
    done = status >= 0
    y[cases] = np.where(done[:, None], final, y[cases])
    out.t_end[cases] = np.where(done, t_end, np.nan)
    out.final[:, cases] = np.where(done, final.T, np.nan)
    for i in np.flatnonzero(~done):
        why = WHY[int(code[i])]
        out.messages[cases[i]] = f"the integration failed at t = {t_end[i]:.6g} s: {why}."
    _gather(out, events, hits, cases)


def batch_cases(compiled, y0, p, t0, ends, rtol, atol, max_step, direction, terminal, budget):
    """``compiled.cases`` (:func:`flightsim.integrate._kernel.run_cases`), in lanes
    (:mod:`flightsim.integrate._lanes`) from ``LANES_FROM`` cases: the same results to the last
    bit, the hits (rows ``case, event, t, y...``, as many as there are) in the order of their cases."""
    run = compiled.lanes if y0.shape[0] >= LANES_FROM else compiled.cases
    *results, hits, count = run(y0, p, t0, ends, rtol, atol, max_step, direction, terminal, budget)
    hits = hits[:count]
    return *results, hits[np.argsort(hits[:, 0], kind="stable")]


def _out_of_time(out: Outcomes, cases: np.ndarray, limit: float, t: np.ndarray) -> None:
    for i in cases:
        out.status[i] = -1
        out.t_end[i] = out.final[:, i] = np.nan
        out.messages[i] = f"the integration failed at t = {t[i]:.6g} s: {too_long(limit)}."


def _gather(out: Outcomes, events, hits: np.ndarray, cases: np.ndarray) -> None:
    """Hits of a compiled call (rows ``case, event, t, y...``, ``case`` the row of ``cases``)
    into the Outcomes' per-event lists."""
    for k, event in enumerate(events):
        rows = hits[hits[:, 1] == k]
        if rows.size:
            out.hits[event.name].append(
                (cases[rows[:, 0].astype(int)], rows[:, 2].copy(), rows[:, 3:].T.copy())
            )


def accepted_steps(module: str, y0, params, settings, events, t0: float = 0.0, capacity: int = 100_000):
    """One case through the kernel in one stretch (the controls held at their values at
    ``t0``), keeping the time of every accepted step (for tests).

    Returns ``(status, t_end, final, nfev, times, hits)``: ``times`` as ``solve_ivp``'s ``t``
    without its first entry (a terminal event's step ends at the event), ``hits`` the rows
    ``case, event, t, y...`` of the events' crossings.
    """
    p = parameter_matrix(params, 1, t0)[0]
    compiled, direction, terminal = _prepare(module, events, p.size)
    times = np.full(capacity, np.nan)
    y_out = np.empty(len(y0))
    hits = np.empty((4, 3 + len(y0)))
    status, _, t_end, nfev, n_steps, hits, count = compiled.fly(
        0,
        np.asarray(y0, dtype=float),
        p,
        float(t0),
        float(settings.t_final),
        float(settings.rtol),
        float(settings.atol),
        float(settings.max_step or math.inf),
        direction,
        terminal,
        MAX_EVALUATIONS,
        y_out,
        times,
        hits,
        0,
    )
    if status == 1:
        times[min(n_steps, capacity) - 1] = t_end
    return status, t_end, y_out, nfev, times[: min(n_steps, capacity)], hits[:count]
