"""The compiled kernel's lanes (:mod:`flightsim.integrate._lanes`): every case's results are those
of the scalar :func:`~flightsim.integrate._kernel.run_cases`, to the last bit.

Status, failure code, end time, final state, evaluations, accepted steps and every event's hit
(time and state), compared with ``np.array_equal``: glider cases over the CL range and other
starts and tolerances, B727 cases whose pitch crosses the Euler-angle event (terminal and not),
an oscillator whose events fire many times a run, cases that fail (blow-up, the evaluation
budget, a non-finite start) and cases with nothing to fly, in batches of fewer cases than lanes
and of many. Skipped without numba.
"""

from __future__ import annotations

import numpy as np
import pytest

from flightsim.integrate import per_case
from flightsim.models.b727 import equations as b727
from flightsim.models.glider import equations as glider

numba = pytest.importorskip("numba", reason='the compiled kernel needs numba: pip install "flightsim[fast]"')

from flightsim.integrate import _lanes, compiled  # noqa: E402  (after the skip: it is numba's)

GLIDER = "flightsim.models.glider.kernel"
B727 = "flightsim.models.b727.kernel"
OSCILLATOR = "tests.integrate.kernel_models"
BLOWUP = "tests.integrate.kernel_blowup"
DECAY = "tests.integrate.kernel_decay"
FIELDS = ("status", "code", "t_end", "final", "nfev", "n_steps")


def assert_lanes_are_the_scalar_kernel(module, y0, p, ends, direction, terminal, budget=None, **options):
    """Both paths on the same cases: every output equal, hits included (the lanes' sorted by case)."""
    kernel = compiled.kernel(module)
    settings = {"t0": 0.0, "rtol": 1e-8, "atol": 1e-8, "max_step": np.inf, **options}
    budget = np.full(y0.shape[0], 1_000_000, dtype=np.int64) if budget is None else budget
    args = (
        np.ascontiguousarray(y0, dtype=float),
        np.ascontiguousarray(p, dtype=float),
        float(settings["t0"]),
        np.array(ends, dtype=float),
        float(settings["rtol"]),
        float(settings["atol"]),
        float(settings["max_step"]),
        np.array(direction, dtype=float),
        np.array(terminal, dtype=np.bool_),
        budget,
    )
    *scalar, scalar_hits, scalar_count = kernel.cases(*args)
    *lanes, lanes_hits, lanes_count = kernel.lanes(*args)
    for name, ours, theirs in zip(FIELDS, lanes, scalar, strict=True):
        assert np.array_equal(ours, theirs, equal_nan=True), f"{name} differs"
    assert lanes_count == scalar_count
    order = np.argsort(lanes_hits[:lanes_count, 0], kind="stable")
    assert np.array_equal(lanes_hits[:lanes_count][order], scalar_hits[:scalar_count])
    return dict(zip(FIELDS, scalar, strict=True)), scalar_hits[:scalar_count]


def glider_cases(cl, y0=None):
    p = compiled.parameter_matrix(per_case(glider.GliderParams(), cl=cl), cl.size)
    y0 = glider.GliderInitial().vector() if y0 is None else y0
    return np.repeat(np.asarray(y0, dtype=float)[None], cl.size, axis=0), p


GLIDER_EVENTS = ([1.0, -1.0], [False, True])  # land distance (up), touchdown (down, terminal)


def test_three_thousand_glider_cases_over_the_cl_range_are_the_scalar_kernels():
    cl = np.concatenate([np.linspace(0.3, 1.8, 1500), np.random.default_rng(1).uniform(0.3, 1.8, 1500)])
    y0, p = glider_cases(cl)
    results, hits = assert_lanes_are_the_scalar_kernel(
        GLIDER, y0, p, np.full(cl.size, 3600.0), *GLIDER_EVENTS
    )
    assert np.all(results["status"] == 1) and hits.shape[0] >= cl.size  # touchdown everywhere


@pytest.mark.parametrize(("h_ft", "vx_ftps", "tol"), [(500.0, 80.0, 1e-6), (2000.0, 51.0, 1e-10)])
def test_glider_cases_from_other_starts_and_tolerances_and_ends_are_the_scalar_kernels(h_ft, vx_ftps, tol):
    rng = np.random.default_rng(2)
    cl = rng.uniform(0.3, 1.8, 300)
    y0, p = glider_cases(cl, [vx_ftps, 0.0, h_ft, 0.0])
    ends = rng.choice([0.0, 1e-3, 5.0, 40.0, 3600.0], cl.size)  # some with nothing to fly
    results, _ = assert_lanes_are_the_scalar_kernel(GLIDER, y0, p, ends, *GLIDER_EVENTS, rtol=tol, atol=tol)
    assert set(results["status"]) == {0, 1}


def test_a_few_glider_cases_fewer_than_the_lanes_and_a_step_limit():
    for n in (1, 3, _lanes.LANES + 1):
        y0, p = glider_cases(np.linspace(0.4, 1.6, n))
        assert_lanes_are_the_scalar_kernel(GLIDER, y0, p, np.full(n, 3600.0), *GLIDER_EVENTS, max_step=0.7)


def b727_cases(n, seed):
    """B727 cases pitching up near the Euler angles' limit (89 deg), controls held at random."""
    rng = np.random.default_rng(seed)
    params = b727.B727Params()
    y0 = np.repeat(b727.trim_state(params)[None], n, axis=0)
    y0[:, b727.THETA] = rng.uniform(1.45, 1.55, n)
    y0[:, b727.Q] = rng.normal(0.0, 0.02, n)
    y0[:, b727.BETA], y0[:, b727.PHI] = rng.normal(0.0, 0.02, n), rng.uniform(-0.05, 0.05, n)
    fields = compiled.parameter_matrix(params, n)
    controls = rng.normal(0.0, 0.002, (n, 4))
    return y0, np.concatenate([fields, controls], axis=1)


@pytest.mark.parametrize(("direction", "terminal"), [(-1.0, True), (0.0, False)])
def test_b727_cases_whose_pitch_crosses_the_event_are_the_scalar_kernels(direction, terminal):
    y0, p = b727_cases(400, seed=727)
    ends = np.full(y0.shape[0], 60.0)
    results, hits = assert_lanes_are_the_scalar_kernel(B727, y0, p, ends, [direction], [terminal])
    crossed = np.unique(hits[:, 0]).size
    assert 0 < crossed < y0.shape[0], "some cases cross, some do not"
    assert np.any(results["status"] == (1 if terminal else 0))


def test_b727_cases_on_a_later_stretch_are_the_scalar_kernels():
    # A stretch between two switching times starts at its own t0, every case at the same one.
    y0, p = b727_cases(64, seed=12)
    ends = np.random.default_rng(12).uniform(3.0, 40.0, y0.shape[0])
    assert_lanes_are_the_scalar_kernel(B727, y0, p, ends, [-1.0], [True], t0=2.5, max_step=3.0)


def test_oscillator_cases_with_many_events_a_run_are_the_scalar_kernels():
    rng = np.random.default_rng(3)
    n = 200
    y0 = np.repeat(np.array([[1.0, 0.0, 0.5, 0.0]]), n, axis=0)
    p = np.stack([rng.uniform(1.0, 25.0, n), rng.uniform(5.0, 40.0, n)], axis=1)  # k, t_stop
    results, hits = assert_lanes_are_the_scalar_kernel(
        OSCILLATOR, y0, p, np.full(n, 30.0), [0.0, 1.0], [False, True], rtol=1e-9, atol=1e-12
    )
    assert hits.shape[0] > 10 * n and set(results["status"]) == {0, 1}


def test_a_model_with_more_events_than_states_is_the_scalar_kernels():
    """The lanes' work rows are as long as the longer of the state and the events: a case's
    vectors took whole rows, so one state and two events gave another first step (a final state
    off in the 10th digit) and, for a case whose end is its start, a failed assignment."""
    rng = np.random.default_rng(6)
    n = 41
    p = np.stack([rng.uniform(0.1, 3.0, n), rng.uniform(0.5, 8.0, n)], axis=1)  # k, t_mark
    ends = np.full(n, 10.0)
    ends[[0, 17]] = 0.0  # nothing to fly
    results, hits = assert_lanes_are_the_scalar_kernel(
        DECAY, np.ones((n, 1)), p, ends, [0.0, 0.0], [False, False], rtol=1e-9, atol=1e-12
    )
    assert hits.shape[0] == 2 * (n - 2) and np.all(results["status"] == 0)
    expected = np.exp(-p[:, 0] * ends)
    np.testing.assert_allclose(results["final"][:, 0], expected, rtol=1e-7, atol=1e-10)


def test_failing_cases_fail_as_in_the_scalar_kernel():
    # y' = c y^2 blows up at t = 1 / (c y0); some budgets run out; some starts are not finite.
    rng = np.random.default_rng(4)
    n = 64
    c = rng.uniform(-1.0, 2.0, n)
    y0 = rng.choice([1.0, 1e60, 1e100, 1e140, 1e160], n)[:, None]
    y0[5] = np.nan
    budget = np.where(rng.uniform(size=n) < 0.3, 60, 1_000_000).astype(np.int64)
    results, _ = assert_lanes_are_the_scalar_kernel(BLOWUP, y0, c[:, None], np.full(n, 3.0), [], [], budget)
    codes = results["code"]  # none, START, OVERFLOW, COLLAPSED, EVALUATIONS
    assert {0, 1, 3, 4, 5} <= set(codes.tolist()) and codes[5] == 1


def test_the_batch_front_door_gives_the_same_outcomes_with_and_without_lanes(monkeypatch):
    from flightsim import models
    from flightsim.integrate import Settings, simulate_batch
    from flightsim.studies import flight

    cl = np.random.default_rng(5).uniform(0.3, 1.8, 600)
    y0 = np.repeat(glider.GliderInitial().vector()[:, None], cl.size, axis=1)
    settings = Settings(3600.0, 0.1, rtol=1e-8, atol=1e-8)
    options = {"names": models.columns(glider.STATES), "events": flight.events(models.get("glider").ode)}
    params = per_case(glider.GliderParams(), cl=cl)
    lanes = simulate_batch(glider.rhs, y0, params, settings, workers=1, kernel=GLIDER, **options)
    monkeypatch.setattr(compiled, "LANES_FROM", 10**9)
    scalar = simulate_batch(glider.rhs, y0, params, settings, workers=1, kernel=GLIDER, **options)
    for field in ("t_end", "final", "status", "nfev", "n_steps"):
        assert np.array_equal(getattr(lanes, field), getattr(scalar, field))
    for event in ("land_distance", "touchdown"):
        for ours, theirs in zip(lanes.first(event), scalar.first(event), strict=True):
            assert np.array_equal(ours, theirs, equal_nan=True)  # nan: no hit


def test_a_numba_that_cannot_build_the_lanes_runs_the_one_case_loop(monkeypatch):
    """The lanes build on numba's internals (`_lane_arrays`); without them, should the lanes not
    compile, or with Intel's SVML (whose vector pow and sin round otherwise), the kernel is the
    one-case loop, with the same results, not an error."""
    cl = np.linspace(0.3, 1.8, 20)
    y0, p = glider_cases(cl)
    args = (y0, p, 0.0, np.full(cl.size, 3600.0), 1e-8, 1e-8, np.inf, np.array([1.0, -1.0]))
    args += (np.array([False, True]), np.full(cl.size, 1_000_000, dtype=np.int64))
    expected = compiled.kernel(GLIDER).cases(*args)

    def missing(numba):
        raise ImportError("no numba.np.arrayobj here")

    monkeypatch.setattr(compiled, "_lane_arrays", missing)
    compiled.kernel.cache_clear()
    try:
        kernel = compiled.kernel(GLIDER)
        assert kernel.lanes is kernel.cases
        got = compiled.batch_cases(kernel, *args)
    finally:
        compiled.kernel.cache_clear()  # the other tests' kernel, lanes and all
    for ours, theirs in zip(got[:6], expected[:6], strict=True):
        assert np.array_equal(ours, theirs, equal_nan=True)

    monkeypatch.undo()
    monkeypatch.setattr(numba.config, "USING_SVML", True)  # the lanes' pow could become SVML's
    compiled.kernel.cache_clear()
    try:
        kernel = compiled.kernel(GLIDER)
        assert kernel.lanes is kernel.cases
    finally:
        monkeypatch.undo()
        compiled.kernel.cache_clear()

    def broken(*args):
        raise numba.core.errors.TypingError("a lane the compiler refuses")

    calls = []
    run = compiled._vectorised(numba, broken, lambda *args: calls.append(args) or "the loop's")
    assert run(1, 2) == "the loop's" and run(3) == "the loop's" and calls == [(1, 2), (3,)]
    assert not numba.core.config.SLP_VECTORIZE  # put back
