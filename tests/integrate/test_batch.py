"""The batch path of the runner: every case as accurate as its own single-case run."""

from __future__ import annotations

import dataclasses
import functools
import re

import numpy as np
import pytest

from flightsim import models
from flightsim.errors import IntegrationError
from flightsim.integrate import Settings, per_case, simulate, simulate_batch, take
from flightsim.models.glider import equations as model
from flightsim.models.glider import study as glide
from flightsim.studies import flight
from tests.references import ref

NAMES = models.columns(model.STATES)
EVENTS = flight.events(models.get("glider").ode)
P = model.GliderParams()
Y0 = model.GliderInitial()
SETTINGS = Settings(3600.0, 0.1)


def glider_batch(cl, y0=None, rhs=model.rhs, **kwargs):
    cl = np.asarray(cl, dtype=float)
    y0 = np.repeat(Y0.vector()[:, None], cl.size, axis=1) if y0 is None else y0
    return simulate_batch(rhs, y0, per_case(P, cl=cl), SETTINGS, names=NAMES, events=EVENTS, **kwargs)


def single(cl, y0=None, settings=SETTINGS):
    initial = Y0 if y0 is None else model.GliderInitial(*y0)
    return glide.fly(dataclasses.replace(P, cl=float(cl)), initial, settings, sample=False)


def test_every_case_matches_its_single_run_within_tolerance():
    rng = np.random.default_rng(7)
    cl = rng.uniform(0.2, 2.5, 25)
    y0 = np.vstack(
        [rng.uniform(20, 80, 25), rng.uniform(-5, 5, 25), rng.uniform(500, 3000, 25), np.zeros(25)]
    )
    batch = glider_batch(cl, y0)
    t_down, y_down = batch.first("touchdown")
    t_land, _ = batch.first("land_distance")
    for i in range(cl.size):
        run = single(cl[i], y0[:, i])
        t_ref, y_ref = run.first("touchdown")
        land = run.first("land_distance")
        # The same algorithm: most cases take the very same steps; where rounding flips one
        # accept/reject decision the two runs differ by their global error, a small multiple
        # of the tolerance (the same allowance the runner's exact-solution tests make).
        tolerance = SETTINGS.atol + SETTINGS.rtol * np.abs(y_ref)
        assert abs(t_down[i] - t_ref) <= 100 * SETTINGS.rtol * t_ref
        assert np.all(np.abs(y_down[:, i] - y_ref) <= 100 * tolerance)
        if land is None:
            assert np.isnan(t_land[i])
        else:
            assert abs(t_land[i] - land[0]) <= 100 * SETTINGS.rtol * land[0]
        assert batch.status[i] == 1
    assert np.mean(batch.n_steps == [single(c, y).stats.n_steps for c, y in zip(cl, y0.T, strict=True)]) > 0.8


def test_cases_with_very_different_end_times():
    ends = np.array([5.0, 60.0, 3600.0, 0.5])
    batch = glider_batch([0.9] * 4, t_final=ends)
    assert list(batch.status) == [0, 0, 1, 0]
    for i in (0, 1, 3):
        run = single(0.9, settings=dataclasses.replace(SETTINGS, t_final=float(ends[i])))
        assert batch.t_end[i] == ends[i]
        assert batch.final[:, i] == pytest.approx(run.y[:, -1], rel=1e-12, abs=1e-12)
    # The long case's touchdown is not cut short nor lengthened by the others.
    assert batch.t_end[2] == pytest.approx(single(0.9).t[-1], rel=1e-12)


def test_a_batch_of_one():
    batch = glider_batch([0.9])
    run = single(0.9)
    assert batch.t_end[0] == pytest.approx(run.t[-1], rel=1e-13)
    assert batch.n_steps[0] == run.stats.n_steps and batch.nfev[0] == run.stats.nfev


def test_events_that_never_fire_are_nan_not_garbage():
    batch = glider_batch([0.1, 0.9])
    t_land, y_land = batch.first("land_distance")
    assert np.isnan(t_land[0]) and np.isnan(y_land[:, 0]).all()
    assert t_land[1] == ref("glider.flight.t_at_land_distance_s").approx()
    assert (batch.events["land_distance"].case == 1).all()


def test_a_failing_case_leaves_the_others_alone():
    def sometimes_nan(t, y, p):
        dy = model.rhs(t, y, p)
        return np.where(p.cl > 1.0, np.nan, dy)

    cl = np.array([0.5, 1.5, 0.9])
    batch = simulate_batch(
        sometimes_nan,
        np.repeat(Y0.vector()[:, None], 3, axis=1),
        per_case(P, cl=cl),
        SETTINGS,
        names=NAMES,
        events=EVENTS,
    )
    assert list(batch.status) == [1, -1, 1]
    assert "not finite" in batch.messages[1]
    assert batch.t_end[2] == pytest.approx(single(0.9).t[-1], rel=1e-12)
    with pytest.raises(IntegrationError, match=r"cl = 1\.5: the integration failed at t = 0 s"):
        batch.raise_failures(lambda i: f"cl = {cl[i]:g}")


def step_input(t, y, p):
    """dx/dt = u(t), dv/dt = x, with u jumping from 0 to p.amplitude at p.start."""
    u = np.where(t >= p.start, p.amplitude, 0.0)
    return np.stack([u + 0 * y[0], y[0]])


@dataclasses.dataclass(frozen=True)
class StepParams:
    start: float
    amplitude: float


def test_per_case_breakpoints_match_single_runs_split_at_the_same_times():
    starts = np.array([0.3, 1.0, 2.5, 10.0])  # the last one never switches within t_final
    p = StepParams(start=starts, amplitude=np.array([1.0, -2.0, 0.5, 3.0]))
    settings = Settings(5.0, 0.1, rtol=1e-10, atol=1e-12)
    batch = simulate_batch(
        step_input, np.zeros((2, 4)), p, settings, names=["x", "v"], breakpoints=starts[:, None]
    )
    for i in range(4):
        p_i = take(p, np.array([i]), 4, squeeze=True)
        run = simulate(step_input, [0.0, 0.0], p_i, settings, names=["x", "v"], breakpoints=[starts[i]])
        assert batch.final[:, i] == pytest.approx(run.y[:, -1], rel=1e-12, abs=1e-13)
        ramp = max(5.0 - starts[i], 0.0)
        assert batch.final[0, i] == pytest.approx(p_i.amplitude * ramp, abs=1e-9)
        assert batch.final[1, i] == pytest.approx(p_i.amplitude * ramp**2 / 2, abs=1e-9)


@pytest.mark.parametrize("method", ["RK45", "RK23"])  # the batch stepper; case by case
def test_a_switch_at_t_final_is_met_from_the_left_as_the_single_flight_meets_it(method):
    # The value after the switch holds at t_final alone: the cases are those that never switch,
    # and each is its single flight (tests/integrate/test_single.py), the switch at its own end.
    ends = np.array([3.0, 5.0, 4.0])
    p = StepParams(start=np.array([3.0, 5.0, 10.0]), amplitude=np.array([1.0, -2.0, 0.5]))
    settings = Settings(5.0, 0.1, rtol=1e-10, atol=1e-12, method=method)
    batch = simulate_batch(
        step_input, np.zeros((2, 3)), p, settings, names=["x", "v"], t_final=ends,
        breakpoints=p.start[:, None], workers=1,
    )  # fmt: skip
    never = simulate_batch(
        step_input, np.zeros((2, 3)), StepParams(start=np.full(3, 10.0), amplitude=p.amplitude), settings,
        names=["x", "v"], t_final=ends, breakpoints=np.full((3, 1), 10.0), workers=1,
    )  # fmt: skip
    np.testing.assert_array_equal(batch.nfev, never.nfev)
    np.testing.assert_array_equal(batch.final, never.final)
    for i in range(3):
        p_i = take(p, np.array([i]), 3, squeeze=True)
        one = dataclasses.replace(settings, t_final=float(ends[i]))
        run = simulate(step_input, [0.0, 0.0], p_i, one, names=["x", "v"], breakpoints=[p_i.start])
        assert run.stats.nfev == batch.nfev[i]


def test_workers_do_not_change_the_answer():
    cl = np.linspace(0.3, 1.8, 40)
    one = glider_batch(cl, workers=1)
    two = glider_batch(cl, workers=2)
    assert np.array_equal(one.t_end, two.t_end) and np.array_equal(one.final, two.final)
    for name in one.events:
        assert np.array_equal(one.first(name)[0], two.first(name)[0], equal_nan=True)
    assert np.array_equal(one.nfev, two.nfev)


def test_other_methods_run_case_by_case():
    settings = dataclasses.replace(SETTINGS, method="DOP853")
    cl = np.array([0.5, 1.2])
    batch = simulate_batch(
        model.rhs,
        np.repeat(Y0.vector()[:, None], 2, axis=1),
        per_case(P, cl=cl),
        settings,
        names=NAMES,
        events=EVENTS,
    )
    for i, c in enumerate(cl):
        run = single(c, settings=settings)
        assert batch.t_end[i] == run.t[-1] and batch.nfev[i] == run.stats.nfev
    assert batch.method == "DOP853"


def test_error_norm_is_per_case_so_one_case_cannot_hide_among_many():
    def decay(t, y, p):
        return -p * y

    # 2,500 slow cases and one fast one, the fast one last.
    rates = np.append(np.full(2500, 0.1), 5.0)
    settings = Settings(2.0, 0.1, rtol=1e-6, atol=1e-12)
    batch = simulate_batch(decay, np.ones((1, rates.size)), rates, settings, names=["y"], workers=1)
    exact = np.exp(-rates * 2.0)
    ours = abs(batch.final[0, -1] - exact[-1]) / exact[-1]
    run = simulate(decay, [1.0], 5.0, settings, names=["y"], sample=False)
    assert batch.final[0, -1] == pytest.approx(run.y[0, -1], rel=1e-12)  # exactly its single run

    # solve_ivp on the stacked system measures one RMS error over all cases: the fast case's
    # error is divided by sqrt(2501) = 50 and its accuracy is lost.
    from scipy.integrate import solve_ivp

    stacked = solve_ivp(lambda t, y: -rates * y, (0, 2), np.ones(rates.size), rtol=1e-6, atol=1e-12)
    theirs = abs(stacked.y[-1, -1] - exact[-1]) / exact[-1]
    assert ours < 1e-5 < theirs


def test_b727_batch_with_switching_inputs_matches_single_runs():
    from flightsim.models.b727 import equations as b727
    from flightsim.models.b727 import study as sixdof
    from flightsim.schedules import Doublet

    params, initial = b727.B727Params(), b727.B727Initial()
    inputs = b727.B727Inputs(
        elevator_rad=Doublet(amplitude=0.01, start=1.0, duration=2.0),
        rudder_rad=Doublet(amplitude=-0.02, start=2.5, duration=1.5),
    )
    settings = Settings(20.0, 0.1)
    varied = {
        ("initial", "alpha_rad"): np.array([0.0, 0.05, -0.02, 0.1]),
        ("initial", "beta_rad"): np.array([0.0, 0.0, 0.03, -0.1]),
        ("parameters", "u0_ftps"): np.array([832.0, 800.0, 832.0, 850.0]),
    }
    batch = sixdof.fly_batch(params, initial, inputs, settings, varied)
    for i in range(4):
        p_i = dataclasses.replace(params, u0_ftps=float(varied[("parameters", "u0_ftps")][i]))
        start = dataclasses.replace(
            initial,
            alpha_rad=float(varied[("initial", "alpha_rad")][i]),
            beta_rad=float(varied[("initial", "beta_rad")][i]),
        )
        run = sixdof.fly(p_i, start, inputs, settings, sample=False)
        tolerance = settings.atol + settings.rtol * np.abs(run.y[:, -1])
        assert np.all(np.abs(batch.final[:, i] - run.y[:, -1]) <= 100 * tolerance), i
    assert batch.final[b727.H, 0] != params.h0_ft  # the doublet moved the nominal case


def test_b727_batch_of_mirror_cases_is_mirrored():
    from flightsim.models.b727 import equations as b727
    from flightsim.models.b727 import study as sixdof

    beta = np.array([0.05, -0.05])
    batch = sixdof.fly_batch(
        b727.B727Params(),
        b727.B727Initial(),
        b727.B727Inputs(),
        Settings(60.0, 0.1),
        {("initial", "beta_rad"): beta},
    )
    flips = [
        b727.STATES.index(s)
        for s in b727.STATES
        if s.column in ("y_ft", "psi_rad", "p_radps", "r_radps", "phi_rad", "beta_rad")
    ]
    keeps = [i for i in range(len(b727.STATES)) if i not in flips]
    assert batch.final[flips, 0] == pytest.approx(-batch.final[flips, 1], rel=1e-9, abs=1e-12)
    assert batch.final[keeps, 0] == pytest.approx(batch.final[keeps, 1], rel=1e-12, abs=1e-12)


def test_chunks_of_the_batch_do_not_change_the_answer_to_the_last_bit(monkeypatch):
    # The batch runs in chunks of CHUNK_CASES in one process; how it is cut (and with how many
    # BLAS threads) changes no bit of any case: each case is integrated on its own steps.
    from flightsim.integrate import batch as runner
    from flightsim.integrate.threads import blas_threads

    cl = np.linspace(0.3, 1.8, 90)
    whole = glider_batch(cl, workers=1)
    monkeypatch.setattr(runner, "CHUNK_CASES", 16)
    told = []
    cut = glider_batch(cl, workers=1, progress=told.append)
    for field in ("t_end", "final", "status", "nfev", "n_steps"):
        np.testing.assert_array_equal(getattr(cut, field), getattr(whole, field))
    for name in whole.events:
        a, b = whole.events[name], cut.events[name]
        order_a, order_b = np.lexsort((a.t, a.case)), np.lexsort((b.t, b.case))  # hits come in step order
        np.testing.assert_array_equal(a.case[order_a], b.case[order_b])
        np.testing.assert_array_equal(a.t[order_a], b.t[order_b])
        np.testing.assert_array_equal(a.y[:, order_a], b.y[:, order_b])
    assert told == sorted(told) and 0 < told[-1] <= 1
    assert cut.messages == whole.messages
    assert all(n >= 1 for n in blas_threads())  # the BLAS threads are given back afterwards


def test_roots_settled_at_every_crossing_or_at_the_end_are_the_same_to_the_last_bit(monkeypatch):
    # The batch notes each step's crossings and finds their roots later, many steps' at once
    # (Batch.settle); settling after every step that has one (the threshold at 1) must give
    # the same events, ends and final states, in the same order.
    from flightsim.integrate import rk45

    rng = np.random.default_rng(3)
    cl = rng.uniform(0.3, 1.8, 60)
    late = glider_batch(cl, workers=1)
    monkeypatch.setattr(rk45, "PENDING_CROSSINGS", 1)
    settled, settle = [], rk45.Batch.settle
    monkeypatch.setattr(rk45.Batch, "settle", lambda self: settled.append(1) or settle(self))
    early = glider_batch(cl, workers=1)
    assert len(settled) > 50  # settled over and over, not once at the end
    for field in ("t_end", "final", "status", "nfev", "n_steps"):
        np.testing.assert_array_equal(getattr(early, field), getattr(late, field))
    for name in late.events:
        a, b = late.events[name], early.events[name]
        np.testing.assert_array_equal(a.case, b.case)
        np.testing.assert_array_equal(a.t, b.t)
        np.testing.assert_array_equal(a.y, b.y)
    assert np.all(late.status == 1) and np.isfinite(late.t_end).all()


def test_a_case_stopped_by_its_event_keeps_its_end_when_the_last_case_overflows():
    # The overflow guard retires the last case still running; the touchdown the other case
    # crossed earlier, still waiting for its root, must be settled then, not lost.
    def blows_up_for_high_cl(t, y, p):  # the second case climbs as e^(t/2): beyond 1e150 at t = 675 s
        return np.where(p.cl > 1.0, 0.5 * y, model.rhs(t, y, p))

    batch = glider_batch([0.5, 1.5], rhs=blows_up_for_high_cl, workers=1)
    assert list(batch.status) == [1, -1]
    overflow = r"the integration failed at t = 6\d\d\.?\d* s: .* grew beyond 1e\+150 \(overflow\)\."
    assert re.fullmatch(overflow, batch.messages[1])
    reference = single(0.5)
    assert batch.t_end[0] == pytest.approx(reference.t[-1], rel=1e-12)
    assert batch.first("touchdown")[0][0] == batch.t_end[0]


def test_a_large_batch_is_cut_into_chunks_of_equal_size(monkeypatch):
    # 90 cases in chunks of at most 16 are six of 15, not five of 16 and a last one of 10: a
    # small last chunk pays the stepper's cost per step for few cases.
    from flightsim.integrate import batch as runner

    sizes = []
    real = runner._rk45

    def counted(rhs, y0, *args):
        sizes.append(y0.shape[1])
        return real(rhs, y0, *args)

    monkeypatch.setattr(runner, "CHUNK_CASES", 16)
    monkeypatch.setattr(runner, "_rk45", counted)
    glider_batch(np.linspace(0.3, 1.8, 90), workers=1)
    assert sizes == [15] * 6


def _clocked_batch(monkeypatch, clock, n=90):
    """A batch of ``n`` glider cases in chunks of 15, a limit of 1 s, and ``clock(chunks, calls)``
    as its wall clock (the chunks started so far, the right-hand side's calls); returns the CLs,
    the smallest CL of each call (which chunks were flown) and the batch."""
    from flightsim.integrate import batch as runner

    evaluations, chunks = [], []
    real = runner._rk45

    def chunk(*args):
        chunks.append(args[1].shape[1])
        return real(*args)

    def rhs(t, y, p):
        evaluations.append(float(np.min(p.cl)))
        return model.rhs(t, y, p)

    class Clock:
        @staticmethod
        def perf_counter():
            return clock(len(chunks), len(evaluations))

    monkeypatch.setattr(runner, "CHUNK_CASES", 16)
    monkeypatch.setattr(runner, "_rk45", chunk)
    monkeypatch.setattr(runner, "time", Clock)
    cl = np.linspace(0.3, 1.8, n)  # six chunks of 15
    settings = dataclasses.replace(SETTINGS, max_wall_time_s=1.0)
    y0 = np.repeat(Y0.vector()[:, None], n, axis=1)
    out = simulate_batch(rhs, y0, per_case(P, cl=cl), settings, names=NAMES, events=EVENTS, workers=1)
    return cl, evaluations, chunks, out


def test_once_a_chunk_overruns_the_wall_clock_limit_the_chunks_after_it_do_not_start(monkeypatch):
    """Each chunk ran out a limit of its own: a batch of 16 chunks ran 16 limits before it failed.
    The clock passes the limit while the first chunk steps: its running cases fail, and the chunks
    after it fail unstarted (their right-hand side is never called)."""
    cl, evaluations, chunks, out = _clocked_batch(monkeypatch, lambda _, calls: 0.0 if calls < 30 else 1e9)
    assert chunks == [15] and min(evaluations) == cl[0] and max(evaluations) < cl[15]
    assert np.all(out.status == -1)
    why = "ran longer than 1 s of wall time (simulation.max_wall_time_s)."
    assert all(m.endswith(why) for m in out.messages[:15])
    assert list(out.messages[15:]) == [f"not run: an earlier chunk of its batch {why}"] * 75


def test_chunks_each_within_the_wall_clock_limit_pass_however_long_the_batch(monkeypatch):
    """Whether a case overruns its limit must not depend on how a batch is cut (a worker's share,
    a window run whole): chunks of 0.9 s each, against a limit of 1 s, pass in a 5.4 s batch."""
    _, _, chunks, out = _clocked_batch(monkeypatch, lambda started, _: 0.9 * started)
    assert chunks == [15] * 6 and np.all(out.status >= 0) and not any(out.messages)


def test_blas_runs_on_one_thread_while_the_batch_steps(monkeypatch):
    from flightsim.integrate.threads import blas_threads

    seen = []

    def rhs(t, y, p):
        seen.append(blas_threads())
        return model.rhs(t, y, p)

    before = blas_threads()
    simulate_batch(rhs, Y0.vector()[:, None], P, SETTINGS, names=NAMES, events=EVENTS, workers=1)
    assert seen and all(n == 1 for counts in seen for n in counts)
    assert blas_threads() == before


def _same_batches(a, b):
    for field in ("t_end", "final", "status", "nfev", "n_steps"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field))
    assert a.messages == b.messages
    for name in a.events:
        x, y = a.events[name], b.events[name]
        order_x, order_y = np.lexsort((x.t, x.case)), np.lexsort((y.t, y.case))
        np.testing.assert_array_equal(x.case[order_x], y.case[order_y])
        np.testing.assert_array_equal(x.t[order_x], y.t[order_y])
        np.testing.assert_array_equal(x.y[:, order_x], y.y[:, order_y])


def test_a_right_hand_side_bound_to_its_cases_gives_the_same_batch_to_the_last_bit():
    """The batch binds a right-hand side with ``bind`` to the running cases' parameters (anew
    each time they change) and calls the bound one at every stage; the answer is the plain one's."""
    bound_to = []

    def plain(t, y, p):
        return model.rhs(t, y, p)

    def counted(t, y, p):
        return model.rhs(t, y, p)

    def bind(p):
        bound_to.append(np.size(p.cl))
        return model.rhs.bind(p)

    counted.bind = bind
    cl = np.linspace(0.3, 1.8, 40)
    _same_batches(glider_batch(cl, rhs=counted), glider_batch(cl, rhs=plain))
    assert bound_to[0] == 40 and 1 in bound_to  # all cases first; the last one left alone at the end
    assert len(bound_to) < 3 * 40  # once a change of the running set, not once a step


def test_a_wrapper_of_a_bound_right_hand_side_is_not_skipped():
    """functools.wraps copies ``bind`` onto the wrapper; the batch must call the wrapper itself."""

    @functools.wraps(model.rhs)
    def windy(t, y, p):
        dydt = model.rhs(t, y, p)
        dydt[0] -= 5.0  # a head wind's drag, say
        return dydt

    assert hasattr(windy, "bind")  # what the batch is told to ignore
    cl = np.linspace(0.6, 1.2, 5)
    unwrapped = glider_batch(cl, rhs=lambda t, y, p: windy(t, y, p))
    _same_batches(glider_batch(cl, rhs=windy), unwrapped)
    assert np.all(unwrapped.final[3] < glider_batch(cl).final[3] - 1000)  # the wind is felt


@pytest.mark.parametrize("t_final", [np.array([-1.0, 5.0]), np.array([5.0, np.nan])])
def test_an_end_before_the_start_is_refused(t_final):
    with pytest.raises(
        ValueError, match="`t_final` must be a time at or after `t0` = 0: a batch runs forward"
    ):
        glider_batch([0.9, 1.1], t_final=t_final)


@pytest.mark.parametrize("workers", [1, 2])
def test_a_batch_handed_back_in_windows_is_the_whole_batch_to_the_last_bit(workers):
    # simulate_windows takes and hands back consecutive windows of cases, in order, each
    # numbering its cases (and their event hits) from 0; in this process or in worker
    # processes, put back together they are the batch run whole.
    from flightsim.integrate import simulate_windows

    rng = np.random.default_rng(11)
    cl = rng.uniform(0.3, 1.8, 50)
    y0 = np.repeat(Y0.vector()[:, None], cl.size, axis=1)
    whole = glider_batch(cl, workers=1)
    told = []
    given = ((y0[:, a : a + 12], per_case(P, cl=cl[a : a + 12])) for a in range(0, 50, 12))
    windows = list(
        simulate_windows(
            model.rhs,
            given,
            cl.size,
            SETTINGS,
            names=NAMES,
            events=EVENTS,
            workers=workers,
            progress=told.append,
        )
    )
    assert [start for start, _ in windows] == [0, 12, 24, 36, 48]
    assert [part.n_cases for _, part in windows] == [12, 12, 12, 12, 2]
    for start, part in windows:
        cases = np.arange(start, start + part.n_cases)
        alone = glider_batch(cl[cases], workers=1)
        _same_batches(part, alone)
    assert told == sorted(told) and 48 / 50 <= told[-1] <= 1  # the last report: in the last window
    walls = [part.stats()["wall_time_s"] for _, part in windows]
    assert walls == sorted(walls)  # each window's wall time runs from the start of the batch
    from flightsim.integrate import combined_stats

    joined = combined_stats([part.stats() for _, part in windows])
    assert {k: v for k, v in joined.items() if k != "wall_time_s"} == {
        k: v for k, v in whole.stats().items() if k != "wall_time_s"
    }


def test_a_failed_case_in_a_later_window_is_named_by_its_place_in_the_whole_batch():
    # fly_batches raises at the first window with a failed case, naming that case's values, not
    # its place in the window.
    glider = models.get("glider")
    cl = np.full(30, 0.9)
    cl[17] = 1.7  # this case's state grows without bound (blows_up): it fails
    varied = {("parameters", "cl"): cl}

    def blows_up(t, y, p):
        return np.where(p.cl > 1.5, 0.5 * y, model.rhs(t, y, p))

    odd = dataclasses.replace(glider, ode=dataclasses.replace(glider.ode, rhs=blows_up))
    asked = []

    def cases(start, stop):
        asked.append((start, stop))
        return {key: v[start:stop] for key, v in varied.items()}

    windows = flight.fly_batches(odd, P, Y0, SETTINGS, cases, cl.size, window=8)
    start, first, values = next(windows)
    assert start == 0 and first.n_cases == 8 and list(values) == [("parameters", "cl")]
    np.testing.assert_array_equal(values[("parameters", "cl")], cl[:8])
    assert next(windows)[0] == 8
    assert asked[:2] == [(0, 8), (8, 16)]  # each window's values asked for as it is run
    with pytest.raises(IntegrationError, match=r"^the flight with cl = 1.7 failed: .*overflow"):
        next(windows)  # cases 16 to 23: case 17 failed
