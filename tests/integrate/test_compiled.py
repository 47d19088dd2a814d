"""The compiled kernel (``simulation.kernel: compiled``): every case takes its own solve_ivp run's steps.

The contract (docs/numerics.md): the same number of accepted steps as the case's own
``solve_ivp(method="RK45")`` run, step times equal to within 1e-12 of t_final, event times and
the final state to within 1e-10 relative. Checked on the glider (the model the benchmarks
use) and on an oscillator whose non-terminal event fires many times a run; then the batch
front door, the worker processes, failures, and the cache that spares a second run the
compilation. Skipped without numba (``pip install "flightsim[fast]"``; the test extra has it).
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import os
import re
import subprocess
import sys

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from flightsim import models
from flightsim.integrate import Event, Settings, per_case, simulate_batch
from flightsim.models.b727 import equations as b727
from flightsim.models.glider import equations as glider
from flightsim.schedules import Constant, Doublet, Pulse, Step, Table
from flightsim.studies import flight
from tests.conftest import ROOT

numba = pytest.importorskip("numba", reason='the compiled kernel needs numba: pip install "flightsim[fast]"')

from flightsim.integrate import compiled  # noqa: E402  (after the skip: it is numba's)

GLIDER = "flightsim.models.glider.kernel"
B727 = "flightsim.models.b727.kernel"
OSCILLATOR = "tests.integrate.kernel_models"
SETTINGS = Settings(3600.0, 0.1, rtol=1e-8, atol=1e-8)


def glider_events():
    return flight.events(models.get("glider").ode)


def reference(rhs, events, y0, p, settings):
    """The case's own solve_ivp run, scipy's way (what flightsim.integrate.simulate calls)."""
    scipy_events = []
    for event in events:
        function = lambda t, y, e=event: e.function(t, y, p)  # noqa: E731
        function.terminal, function.direction = event.terminal, event.direction
        scipy_events.append(function)
    return solve_ivp(
        lambda t, y: rhs(t, y, p),
        (0.0, settings.t_final),
        y0,
        rtol=settings.rtol,
        atol=settings.atol,
        events=scipy_events,
    )


def assert_same_steps(module, rhs, events, y0, p, settings):
    sol = reference(rhs, events, y0, p, settings)
    status, _, final, nfev, times, hits = compiled.accepted_steps(module, y0, p, settings, events)
    assert status == sol.status
    assert times.size == sol.t.size - 1, "a different number of accepted steps"
    assert np.max(np.abs(times - sol.t[1:])) <= 1e-12 * settings.t_final
    assert nfev == sol.nfev
    np.testing.assert_allclose(final, sol.y[:, -1], rtol=1e-10, atol=1e-10 * np.abs(sol.y[:, -1]).max())
    for k, t_events in enumerate(sol.t_events):
        mine = hits[hits[:, 1] == k]
        assert mine.shape[0] == t_events.size
        np.testing.assert_allclose(mine[:, 2], t_events, rtol=1e-10)
        if t_events.size:
            np.testing.assert_allclose(
                mine[:, 3:], sol.y_events[k], rtol=1e-10, atol=1e-10 * np.abs(y0).max()
            )


@pytest.mark.parametrize("cl", np.random.default_rng(12).uniform(0.3, 1.8, 12))
def test_every_glider_case_takes_the_steps_of_its_own_solve_ivp_run(cl):
    p = dataclasses.replace(glider.GliderParams(), cl=float(cl))
    assert_same_steps(GLIDER, glider.rhs, glider_events(), glider.GliderInitial().vector(), p, SETTINGS)


@pytest.mark.parametrize(
    ("h_ft", "vx_ftps", "rtol"), [(500.0, 80.0, 1e-6), (2000.0, 51.0, 1e-10), (8000.0, 30.0, 1e-8)]
)
def test_glider_steps_hold_for_other_starts_and_tolerances(h_ft, vx_ftps, rtol):
    y0 = np.array([vx_ftps, 0.0, h_ft, 0.0])
    settings = dataclasses.replace(SETTINGS, rtol=rtol, atol=rtol)
    assert_same_steps(GLIDER, glider.rhs, glider_events(), y0, glider.GliderParams(), settings)


def b727_case(seed):
    """A B727 case from a random perturbed trim, its four controls held at random values."""
    rng = np.random.default_rng(seed)
    y0 = b727.B727Initial(
        beta_rad=rng.normal(0.1, 0.02), phi_rad=rng.uniform(-0.05, 0.05), p_radps=rng.normal(0.0, 0.01)
    ).vector(b727.B727Params())
    held = dict(
        zip(("elevator_rad", "throttle", "aileron_rad", "rudder_rad"), rng.normal(0, 0.002, 4), strict=True)
    )
    inputs = b727.B727Inputs(**{name: Constant(value=float(v)) for name, v in held.items()})
    return y0, (b727.B727Params(), inputs)


def b727_batch(y0, inputs, settings, params=None, **options):
    """B727 cases as the flight study runs them: the controls ``inputs``, their switching
    times the batch's breakpoints; ``options`` for :func:`simulate_batch` (``workers=1`` unless given)."""
    ode = models.get("b727").ode
    return simulate_batch(
        flight.WithInputs(b727.rhs),
        y0,
        (params or b727.B727Params(), inputs),
        settings,
        names=ode.columns,
        events=flight.events(ode, inputs=True),
        breakpoints=inputs.switching_times(),
        **{"workers": 1, **options},
    )


@pytest.mark.parametrize("seed", range(4))
def test_every_b727_case_takes_the_steps_of_its_own_solve_ivp_run(seed):
    # Twelve states, trigonometry and held controls (the parameters' record, then the controls).
    y0, p = b727_case(seed)
    events = flight.events(models.get("b727").ode, inputs=True)
    settings = Settings(300.0, 0.1, rtol=1e-8, atol=1e-8)
    assert_same_steps(B727, flight.WithInputs(b727.rhs), events, y0, p, settings)


def test_a_b727_dispersion_through_the_kernel_agrees_with_the_numpy_batch():
    rng = np.random.default_rng(5)
    n = 200
    y0 = np.repeat(b727.B727Initial().vector(b727.B727Params())[:, None], n, axis=1)
    y0[b727.BETA], y0[b727.PHI] = rng.normal(0.1, 0.02, n), rng.uniform(-0.05, 0.05, n)
    inputs = b727.B727Inputs(aileron_rad=Constant(value=0.001))
    settings = Settings(300.0, 0.1, rtol=1e-8, atol=1e-8)
    ours = b727_batch(y0, inputs, settings, kernel=B727)
    numpy_batch = b727_batch(y0, inputs, settings)
    np.testing.assert_array_equal(ours.status, numpy_batch.status)
    # Both within the tolerances of each case's solve_ivp run (atol 1e-8 on rates of 1e-4 rad/s);
    # the aileron held at 1 mrad moves every final state by at least 6e-6.
    np.testing.assert_allclose(ours.final, numpy_batch.final, rtol=1e-8, atol=5e-7)
    assert np.abs(ours.n_steps - numpy_batch.n_steps).max() <= 1


@dataclasses.dataclass(frozen=True)
class Oscillator:
    k: float = 4.0
    t_stop: float = 17.3


def oscillator_rhs(t, y, p):
    return np.array([y[1], -p.k * y[0], y[3], -(2.25 * p.k) * y[2]])


OSCILLATOR_EVENTS = (
    Event("zero", lambda t, y, p: y[0], terminal=False, direction=0.0),
    Event("stop", lambda t, y, p: t - p.t_stop, terminal=True, direction=1.0),
)


@pytest.mark.parametrize("k", [1.0, 4.0, 25.0])
def test_a_non_terminal_event_that_fires_many_times_is_found_every_time(k):
    settings = Settings(30.0, 0.1, rtol=1e-9, atol=1e-12)
    p = Oscillator(k=k)
    y0 = np.array([1.0, 0.0, 0.5, 0.0])
    assert_same_steps(OSCILLATOR, oscillator_rhs, OSCILLATOR_EVENTS, y0, p, settings)
    _, t_end, final, _, _, hits = compiled.accepted_steps(OSCILLATOR, y0, p, settings, OSCILLATOR_EVENTS)
    zeros = hits[hits[:, 1] == 0][:, 2]
    w = np.sqrt(k)
    np.testing.assert_allclose(zeros, (np.arange(zeros.size) + 0.5) * np.pi / w, rtol=1e-6)  # x = cos(w t)
    assert zeros.size == int(p.t_stop * w / np.pi + 0.5)
    assert t_end == pytest.approx(p.t_stop, rel=1e-12)
    np.testing.assert_allclose(final[:2], [np.cos(w * p.t_stop), -w * np.sin(w * p.t_stop)], atol=1e-6)


def glider_batch(cl, **options):
    y0 = np.repeat(glider.GliderInitial().vector()[:, None], cl.size, axis=1)
    names = models.columns(glider.STATES)
    params = per_case(glider.GliderParams(), cl=cl)
    return simulate_batch(glider.rhs, y0, params, SETTINGS, names=names, events=glider_events(), **options)


def test_the_batch_front_door_runs_the_kernel_and_agrees_with_the_numpy_batch():
    cl = np.random.default_rng(3).uniform(0.3, 1.8, 300)
    ours = glider_batch(cl, workers=1, kernel=GLIDER)
    numpy_batch = glider_batch(cl, workers=1)
    np.testing.assert_array_equal(ours.status, numpy_batch.status)
    np.testing.assert_allclose(ours.t_end, numpy_batch.t_end, rtol=1e-8)
    for event in ("land_distance", "touchdown"):
        np.testing.assert_allclose(ours.first(event)[0], numpy_batch.first(event)[0], rtol=1e-8)
    x_ours, x_numpy = ours.first("touchdown")[1][glider.X], numpy_batch.first("touchdown")[1][glider.X]
    np.testing.assert_allclose(x_ours, x_numpy, rtol=1e-8)
    assert np.all(ours.nfev >= 6 * ours.n_steps)


def test_worker_processes_do_not_change_the_answer_to_the_last_bit():
    cl = np.random.default_rng(4).uniform(0.3, 1.8, 2500)
    one = glider_batch(cl, workers=1, kernel=GLIDER)
    two = glider_batch(cl, workers=2, kernel=GLIDER)
    for field in ("t_end", "final", "status", "nfev", "n_steps"):
        np.testing.assert_array_equal(getattr(two, field), getattr(one, field))
    np.testing.assert_array_equal(two.first("touchdown")[1], one.first("touchdown")[1])


def test_a_case_that_blows_up_fails_alone_with_the_numpy_batchs_words():
    c = np.array([1.0, 0.0, 0.5])  # y' = c y^2 from 1: infinite at t = 1 / c
    settings = Settings(1.5, 0.1, rtol=1e-8, atol=1e-8)

    @dataclasses.dataclass(frozen=True)
    class Growth:
        c: float = 1.0

    batch = simulate_batch(
        lambda t, y, p: p.c * y * y,
        np.ones((1, 3)),
        per_case(Growth(), c=c),
        settings,
        names=("y",),
        workers=1,
        kernel="tests.integrate.kernel_blowup",
    )
    assert batch.status.tolist() == [-1, 0, 0]
    where = re.fullmatch(r"the integration failed at t = (\S+) s: (.+)\.", batch.messages[0])
    assert where is not None and float(where[1]) == pytest.approx(1.0, abs=1e-3)
    assert where[2] in compiled.WHY.values()
    np.testing.assert_allclose(batch.final[0, 1:], [1.0, 1.0 / (1.0 - 0.5 * 1.5)], rtol=1e-6)


def b727_doublet_inputs():
    return b727.B727Inputs(
        elevator_rad=Step(amplitude=-0.002, start=0.5),
        rudder_rad=Doublet(amplitude=0.01, start=1.0, duration=2.0),
    )


def by_stretches(y0, params, inputs, settings):
    """One B727 case as the single flight flies it: solve_ivp afresh on every stretch between
    the switching times, the controls held at the stretch's values; here with the kernel's own
    scalar equations, so that the answer is the kernel's to the last bit."""
    from flightsim.models.b727 import kernel as b727_kernel

    y, nfev, n_steps = np.asarray(y0, dtype=float), 0, 0
    edges = [0.0, *inputs.switching_times(), settings.t_final]
    fields = [getattr(params, f.name) for f in dataclasses.fields(params)]
    for start, stop in itertools.pairwise(edges):
        p = np.array(fields + [float(s(start)) for s in inputs.schedules.values()])

        def rhs(t, y, p=p):
            dydt = np.empty(12)
            b727_kernel.rhs(t, y, p, dydt)
            return dydt

        sol = solve_ivp(rhs, (start, stop), y, rtol=settings.rtol, atol=settings.atol)
        y, nfev, n_steps = sol.y[:, -1], nfev + sol.nfev, n_steps + sol.t.size - 1
    return y, nfev, n_steps


def test_switching_times_restart_the_kernel_as_they_restart_the_single_flight():
    # A step and a doublet: four stretches, each a fresh solve_ivp run with its own controls.
    inputs, params = b727_doublet_inputs(), b727.B727Params()
    settings = Settings(30.0, 0.1, rtol=1e-8, atol=1e-8)
    y0 = np.repeat(b727.B727Initial().vector(params)[:, None], 3, axis=1)
    y0[b727.BETA] = [0.0, 0.05, 0.1]
    ours = b727_batch(y0, inputs, settings, kernel=B727)
    for i in range(3):
        final, nfev, n_steps = by_stretches(y0[:, i], params, inputs, settings)
        assert (ours.nfev[i], ours.n_steps[i]) == (nfev, n_steps)
        np.testing.assert_allclose(ours.final[:, i], final, rtol=1e-13, atol=1e-13)
    numpy_batch = b727_batch(y0, inputs, settings)
    np.testing.assert_allclose(ours.final, numpy_batch.final, rtol=1e-8, atol=5e-7)
    still = b727_batch(y0, b727.B727Inputs(), settings, kernel=B727)
    assert np.abs(ours.final[b727.Y] - still.final[b727.Y]).min() > 1.0  # the inputs were flown


def test_a_switch_at_t_final_changes_no_flight_through_either_kernel():
    # The doublet's middle switch falls on t_final: the flight is the pulse's, which has none.
    settings = Settings(2.0, 0.1, rtol=1e-8, atol=1e-8)
    y0 = b727.B727Initial(theta_rad=1.2).vector(b727.B727Params())[:, None]
    doublet = b727.B727Inputs(rudder_rad=Doublet(amplitude=0.01, start=1.0, duration=2.0))
    pulse = b727.B727Inputs(rudder_rad=Pulse(amplitude=0.01, start=1.0, duration=2.0))
    for kernel in (B727, None):
        flights = [b727_batch(y0, inputs, settings, kernel=kernel) for inputs in (doublet, pulse)]
        assert flights[0].nfev[0] == flights[1].nfev[0]
        np.testing.assert_array_equal(flights[0].final, flights[1].final)


def test_b727_stretches_in_worker_processes_give_the_same_answer_to_the_last_bit():
    y0 = np.repeat(b727.B727Initial().vector(b727.B727Params())[:, None], 2500, axis=1)
    y0[b727.BETA] = np.random.default_rng(8).normal(0.0, 0.05, 2500)
    args = (y0, b727_doublet_inputs(), Settings(20.0, 0.1, rtol=1e-8, atol=1e-8))
    one, two = b727_batch(*args, kernel=B727, workers=1), b727_batch(*args, kernel=B727, workers=2)
    for field in ("t_end", "final", "status", "nfev", "n_steps"):
        np.testing.assert_array_equal(getattr(two, field), getattr(one, field))


@pytest.mark.parametrize("order", ["C", "F"])
def test_the_kernel_leaves_the_callers_initial_states_as_they_were(order):
    # One case (or a Fortran-ordered y0): y0.T is contiguous, and moving the stretches' states
    # on must not write into it.
    y0 = np.array(
        np.repeat(
            b727.B727Initial(beta_rad=0.1).vector(b727.B727Params())[:, None], 1 + (order == "F"), axis=1
        ),
        order=order,
    )
    given = y0.copy()
    b727_batch(y0, b727_doublet_inputs(), Settings(5.0, 0.1, rtol=1e-8, atol=1e-8), kernel=B727)
    np.testing.assert_array_equal(y0, given)


def test_parameters_of_the_wrong_width_are_refused_not_read_past():
    # numba checks no bounds: the B727's kernel reads four controls after its parameters.
    ode = models.get("b727").ode
    with pytest.raises(ValueError, match=r"takes 41 values a case \(u0_ftps to rudder_rad\), given 37"):
        simulate_batch(
            b727.rhs,
            b727.B727Initial().vector(b727.B727Params())[:, None],
            b727.B727Params(),
            SETTINGS,
            names=ode.columns,
            events=flight.events(ode),
            workers=1,
            kernel=B727,
        )


def test_a_case_whose_end_is_its_start_ends_where_it_began_and_progress_ends_at_one():
    told = []
    y0 = np.repeat(glider.GliderInitial().vector()[:, None], 3, axis=1)
    batch = simulate_batch(
        glider.rhs,
        y0,
        per_case(glider.GliderParams(), cl=np.array([0.5, 0.9, 1.2])),
        SETTINGS,
        names=models.columns(glider.STATES),
        events=glider_events(),
        t_final=np.array([0.0, 100.0, 3600.0]),
        workers=1,
        kernel=GLIDER,
        progress=told.append,
    )
    assert batch.status.tolist() == [0, 0, 1] and batch.t_end[0] == 0.0
    np.testing.assert_array_equal(batch.final[:, 0], y0[:, 0])
    assert told[-1] == 1.0 and told == sorted(told)


def test_the_cache_tag_follows_the_constants_a_kernel_takes_from_elsewhere(monkeypatch):
    # numba freezes a global number into the machine code: the B727 kernel's state indices
    # and parameter columns come from equations.py, whose edit leaves kernel.py's source as is.
    from flightsim.models.b727 import kernel as b727_kernel

    before = compiled.cache_tag(b727_kernel)
    monkeypatch.setattr(b727_kernel, "DE", b727_kernel.DE + 1)
    assert compiled.cache_tag(b727_kernel) != before


def test_inputs_that_ramp_between_switching_times_are_refused_not_stepped_over():
    inputs = b727.B727Inputs(rudder_rad=Table(points=((0.0, 0.0), (1.0, 0.01))))
    y0 = b727.B727Initial().vector(b727.B727Params())[:, None]
    with pytest.raises(ValueError, match="ramps between its switching times"):
        b727_batch(y0, inputs, SETTINGS, kernel=B727)


def test_the_second_process_loads_the_compiled_kernel_from_the_cache():
    script = (
        "import json, numpy as np\n"
        "from flightsim.integrate import compiled\n"
        f"k = compiled.kernel({GLIDER!r})\n"
        "y0 = np.array([[51.0, 0.0, 2000.0, 0.0]])\n"
        "p = np.array([[0.9, 0.035, 0.04681, 0.0153, 32.17, 2e4]])\n"
        "k.cases(y0, p, 0.0, np.array([3600.0]), 1e-8, 1e-8, np.inf, np.array([1.0, -1.0]),"
        " np.array([False, True]), np.array([5000000]))\n"
        "stats = k.cases.stats\n"
        "print(json.dumps([sum(stats.cache_hits.values()), sum(stats.cache_misses.values())]))\n"
    )
    for _ in range(2):  # the first may compile (a fresh checkout); the second must not
        out = subprocess.run(
            [sys.executable, "-c", script], capture_output=True, text=True, cwd=ROOT, check=True
        )
    hits, misses = json.loads(out.stdout.splitlines()[-1])
    assert (hits, misses) == (1, 0)


@pytest.mark.parametrize("numba_cache_dir", [False, True])
def test_the_machine_code_is_cached_in_the_users_cache_not_beside_the_package(tmp_path, numba_cache_dir):
    # numba's default, __pycache__ beside the source, outlives `pip uninstall` in site-packages
    # and then hides an editable install; numba's own NUMBA_CACHE_DIR still wins.
    env = {**os.environ, "XDG_CACHE_HOME": str(tmp_path / "xdg")}
    env.pop("NUMBA_CACHE_DIR", None)
    if numba_cache_dir:
        env["NUMBA_CACHE_DIR"] = str(tmp_path / "numba")
    script = (
        "from flightsim.integrate import compiled\n"
        "import numba.core.config\n"
        "k = compiled.kernel('tests.integrate.kernel_blowup')\n"  # decorated: no compilation yet
        "print(k.cases._cache.cache_path)\n"
        "print(repr(numba.core.config.CACHE_DIR))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, cwd=ROOT, env=env, check=True
    )
    path, left = out.stdout.splitlines()[-2:]
    expected = tmp_path / "numba" if numba_cache_dir else tmp_path / "xdg" / "flightsim" / "numba"
    assert path.startswith(str(expected) + os.sep)
    assert left == repr(str(expected) if numba_cache_dir else "")  # the user's own numba left as it was


def test_forked_workers_inherit_the_kernel_the_parent_loaded():
    # numba's cache log (NUMBA_DEBUG_CACHE) names every load: the parent loads the kernel once
    # before forking its two workers, which then load nothing (each would cost ~0.45 s).
    script = (
        "import numpy as np\n"
        "from flightsim.integrate import per_case, simulate_batch\n"
        "from flightsim.models.glider import equations as glider\n"
        "from flightsim import models\n"
        "from flightsim.studies import flight\n"
        "from tests.integrate.test_compiled import SETTINGS, GLIDER\n"
        "cl = np.linspace(0.4, 1.6, 2400)\n"
        "y0 = np.repeat(glider.GliderInitial().vector()[:, None], cl.size, axis=1)\n"
        "b = simulate_batch(glider.rhs, y0, per_case(glider.GliderParams(), cl=cl), SETTINGS,"
        " names=models.columns(glider.STATES), events=flight.events(models.get('glider').ode),"
        " workers=2, kernel=GLIDER)\n"
        "print('landed', int((b.status == 1).sum()))\n"
    )
    env = {**os.environ, "NUMBA_DEBUG_CACHE": "1"}
    for _ in range(2):  # the first run may compile (a fresh checkout); the second loads
        out = subprocess.run(
            [sys.executable, "-c", script], capture_output=True, text=True, cwd=ROOT, env=env, check=True
        )
    assert "landed 2400" in out.stdout
    loads = [line for line in out.stdout.splitlines() if "data loaded" in line and "run_cases" in line]
    assert len(loads) == 1, out.stdout


def test_the_step_loop_skips_reference_counts_only_where_numba_has_the_option(monkeypatch):
    # `_nrt` is numba's private option: a numba without it must compile the loop counted, not
    # fail at the first call with "Unrecognized options".
    import types

    assert compiled._without_counts() == {"_nrt": False}  # this numba has it
    monkeypatch.setitem(sys.modules, "numba.core.cpu", types.SimpleNamespace(CPUTargetOptions=object))
    assert compiled._without_counts() == {}


@pytest.mark.parametrize("kernel", ["numpy", "compiled"])
def test_a_b727_batch_that_pitches_to_the_singularity_stops_naming_the_case(kernel):
    # The terminal event that marks a failure (equations.euler_singularity) ends the batch as
    # the numpy batch ends it, naming the first case and its time.
    from flightsim.cases import Simulation
    from flightsim.errors import IntegrationError
    from flightsim.models.b727 import study as sixdof

    settings = Simulation(t_final=20.0, output_step=0.1, rtol=1e-8, atol=1e-8, kernel=kernel)
    initial = b727.B727Initial(theta_rad=1.0)
    varied = {("initial", "q_radps"): np.array([0.0, 3.0, 0.5])}  # the second pitches up
    with pytest.raises(
        IntegrationError,
        match=r"^the flight with q_radps = 3: the pitch angle reached 89 deg at t = 0\.19\d* s",
    ):
        sixdof.fly_batch(b727.B727Params(), initial, b727.B727Inputs(), settings, varied)
