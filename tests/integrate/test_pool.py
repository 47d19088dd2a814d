"""Worker processes: every start method gives the batch's answer to the last bit, and what cannot
be shipped to a worker runs in this process."""

from __future__ import annotations

import multiprocessing
import sys
import time

import numpy as np
import pytest

from flightsim import models
from flightsim.integrate import Settings, per_case, pool, simulate_batch, take
from flightsim.integrate.batch import Chunk
from flightsim.models.glider import equations as glider
from flightsim.studies import flight

NAMES = models.columns(glider.STATES)
EVENTS = flight.events(models.get("glider").ode)
SETTINGS = Settings(3600.0, 0.1)


def batch_arguments(n=40):
    cl = np.linspace(0.4, 1.6, n)
    y0 = np.repeat(glider.GliderInitial().vector()[:, None], n, axis=1)
    return y0, per_case(glider.GliderParams(), cl=cl)


@pytest.mark.parametrize(
    "method", [m for m in ("fork", "forkserver", "spawn") if m in multiprocessing.get_all_start_methods()]
)
def test_every_start_method_gives_the_in_process_answer_bit_for_bit(method):
    y0, params = batch_arguments()
    alone = simulate_batch(glider.rhs, y0, params, SETTINGS, names=NAMES, events=EVENTS, workers=1)
    job = Chunk(glider.rhs, SETTINGS, NAMES, EVENTS, 0.0)
    ends = np.full(y0.shape[1], SETTINGS.t_final)
    stops = ends[:, None]
    done = []
    cuts = [(0, 15), (15, 40)]
    n = y0.shape[1]
    windows = [
        pool.Window(a, y0[:, a:b], take(params, np.arange(a, b), n), ends[a:b], stops[a:b]) for a, b in cuts
    ]
    handed = list(pool.run_chunks(job, iter(windows), n, 2, progress=done.append, method=method))
    assert [window.start for window, _ in handed] == [0, 15]
    parts = []
    for (start, stop), (_, window) in zip(cuts, handed, strict=True):
        assert sorted(np.concatenate([cases for cases, _ in window]).tolist()) == list(range(stop - start))
        parts += [(start + cases, part) for cases, part in window]
    for cases, part in parts:
        np.testing.assert_array_equal(part.final, alone.final[:, cases])
        np.testing.assert_array_equal(part.nfev, alone.nfev[cases])
    assert done == sorted(done) and done[-1] == 1.0


def test_a_single_threaded_process_forks_and_a_threaded_one_does_not(monkeypatch):
    if "fork" not in multiprocessing.get_all_start_methods():
        pytest.skip("no fork on this platform")
    monkeypatch.setattr(pool.threading, "active_count", lambda: 1)
    assert pool.start_method() == "fork"
    monkeypatch.setattr(pool.threading, "active_count", lambda: 3)  # a notebook kernel has several
    assert pool.start_method() in ("forkserver", "spawn")


def main_rhs(t, y, p):
    return glider.rhs(t, y, p)


def test_what_a_spawned_worker_cannot_import_stays_in_this_process(monkeypatch):
    # As if defined in a notebook cell or a script: a function of __main__.
    monkeypatch.setattr(main_rhs, "__module__", "__main__")
    monkeypatch.setattr(sys.modules["__main__"], "main_rhs", main_rhs, raising=False)
    job = Chunk(main_rhs, SETTINGS, NAMES, EVENTS, 0.0)
    assert not pool.shippable(job, method="forkserver")
    assert pool.shippable(job, method="fork")
    assert not pool.shippable(Chunk(lambda t, y, p: y, SETTINGS, NAMES, EVENTS, 0.0), method="fork")
    assert pool.shippable(Chunk(glider.rhs, SETTINGS, NAMES, EVENTS, 0.0), method="spawn")


def _slow_close(close):
    def slow(self):
        time.sleep(0.5)
        close(self)

    return slow


def test_a_stopped_pool_has_closed_its_pipes_before_stop_returns(monkeypatch):
    # Interrupted, the pool's manager thread closes its wakeup pipe while the interpreter's exit
    # hook (concurrent.futures.process._python_exit) may write to it: EBADF and a traceback after
    # the one-line message (tests/cli/test_main.py). Here the closing is slowed down so that the
    # race cannot be missed: _stop must wait for it.
    from concurrent.futures import process

    monkeypatch.setattr(process._ThreadWakeup, "close", _slow_close(process._ThreadWakeup.close))
    with pytest.raises(KeyboardInterrupt), pool.executor(2, method="fork") as running:
        running.submit(time.sleep, 30)
        time.sleep(0.5)
        manager, wakeup = running._executor_manager_thread, running._executor_manager_thread_wakeup
        raise KeyboardInterrupt
    assert not manager.is_alive()
    assert wakeup._closed


def test_windows_are_handed_back_in_order_once_complete_and_not_before():
    # Window 0 has two chunks, window 1 three, window 2 one; they finish out of order.
    counts = [2, 3, 1]
    finished = iter([(1, 1, "d"), (0, 1, "b"), (2, 0, "f"), (0, 0, "a"), (1, 0, "c"), (1, 2, "e")])
    seen = []

    def watched():
        for done in finished:
            seen.append(done[:2])
            yield done

    handed = pool.in_windows(watched(), counts)
    assert next(handed) == ["a", "b"] and seen == [(1, 1), (0, 1), (2, 0), (0, 0)]  # as soon as complete
    assert list(handed) == [["c", "d", "e"], ["f"]]


def test_only_a_few_windows_are_asked_for_and_queued_at_a_time_and_an_early_stop_cancels_the_rest():
    from concurrent.futures import Future

    asked, submitted, cancelled = [], [], []

    def windows():  # 6 windows of 2 cases, one chunk a case
        for w in range(6):
            asked.append(w)
            yield w

    def submit(window, cases):
        submitted.append(2 * window + int(cases[0]))
        future = Future()
        future.set_result(f"case {2 * window + int(cases[0])}")
        return future

    def first_done(futures):
        return futures[:1]  # one at a time, the oldest first

    def cut(window):
        return [np.array([0]), np.array([1])]

    handed = pool.stream_windows(windows(), cut, submit, first_done, slots=2, n=12, cancel=cancelled.extend)
    window, parts = next(handed)
    assert window == 0 and [r for _, r in parts] == ["case 0", "case 1"]
    # Two windows were asked for and queued (2 slots, 2 chunks a window); window 2 as window 0
    # was handed back, and no other.
    assert asked == [0, 1, 2] and submitted == [0, 1, 2, 3, 4, 5]
    next(handed)
    assert asked == [0, 1, 2, 3] and submitted == [0, 1, 2, 3, 4, 5, 6, 7]
    handed.close()
    assert len(cancelled) == 4  # windows 2 and 3, still queued, are cancelled


def _spool_and_wait(folder: str) -> None:
    from pathlib import Path

    from flightsim.output import SpooledTable

    table = SpooledTable()
    table.append({"x": np.arange(3.0)})
    (Path(folder) / "spooled").write_text(str(table.folder))
    time.sleep(120)


def _mark_started(folder: str) -> None:
    from pathlib import Path

    (Path(folder) / "second").write_text("started")


def test_a_worker_stopped_mid_job_leaves_no_temporary_files_and_starts_no_other_job(tmp_path):
    """Ctrl-C kills the workers; a killed worker cannot remove the folder its job spooled a table
    to (`flightsim run --jobs 2`, interrupted, left one every time): the pool removes it. The job
    queued behind it never starts (a worker that unwound on SIGTERM took it, and stopped late)."""
    from pathlib import Path

    flag = tmp_path / "spooled"
    with pytest.raises(KeyboardInterrupt), pool.executor(1) as running:
        running.submit(_spool_and_wait, str(tmp_path))
        running.submit(_mark_started, str(tmp_path))
        for _ in range(600):
            if flag.exists() and flag.read_text():
                break
            time.sleep(0.05)
        raise KeyboardInterrupt
    spooled = Path(flag.read_text())
    assert spooled.name.startswith("flightsim-table-") and not spooled.exists()
    assert not (tmp_path / "second").exists()
