"""Worker processes for large batches, from the standard library's process pool.

A batch is cut into interleaved chunks (case ``i`` goes to chunk ``i % n_chunks``: neighbouring
cases of a sweep cost alike, so every chunk gets a fair share of the long ones) and the chunks
are shared among the workers. The result does not depend on the number of workers or chunks:
every case is integrated on its own steps.

How the workers start (:func:`context`): ``fork`` only where the platform has it and this
process runs a single thread (a script: fork is then safe, and the cheapest); otherwise
``forkserver`` where there is one (a clean server process that forks workers on request, safe
in a multi-threaded parent such as a notebook kernel), else ``spawn``. Workers started those two
ways import what they run, so a batch whose right-hand side or events are defined in
``__main__`` (a notebook cell, a script) runs in this process instead (:func:`shippable`).
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import pickle
import threading
from collections.abc import Callable, Iterable, Iterator, Sequence
from typing import NamedTuple

import numpy as np

from flightsim.integrate.params import take

PARALLEL_MIN_CASES = 2000
"""Batches smaller than this run in the calling process."""
MAX_WORKERS = 4
CHUNKS_PER_WORKER = 4
"""Chunks per worker: finer chunks report progress more often and even out the load."""
MIN_CHUNK_CASES = 4096
"""Fewest cases a chunk is cut to (one chunk a worker below that): the batch's Python overhead per
step is shared by its cases, so 10,000 cases in 8 chunks cost twice what they cost in 2
(measured with benchmarks/bench_batch.py on 2026-12-16)."""


def default_workers(n: int) -> int:
    """Workers for a batch of ``n`` cases: one below :data:`PARALLEL_MIN_CASES` or inside a worker."""
    if n < PARALLEL_MIN_CASES or multiprocessing.parent_process() is not None:
        return 1
    return max(1, min(len(os.sched_getaffinity(0)), MAX_WORKERS))


def start_method() -> str:
    """``fork`` in a single-threaded process that can fork, else ``forkserver``, else ``spawn``."""
    methods = multiprocessing.get_all_start_methods()
    if "fork" in methods and threading.active_count() == 1:
        return "fork"
    return "forkserver" if "forkserver" in methods else "spawn"


def context(method: str | None = None):
    """The multiprocessing context for ``method`` (default :func:`start_method`)."""
    method = method or start_method()
    ctx = multiprocessing.get_context(method)
    if method == "forkserver":
        ctx.set_forkserver_preload(["flightsim.integrate.batch"])
    return ctx


def shippable(*objects, method: str | None = None) -> bool:
    """Whether a worker started by ``method`` can rebuild ``objects`` (sent to it pickled).

    Objects that do not pickle (a lambda, a local function) cannot go; a function of
    ``__main__`` goes to a forked worker, which has the same ``__main__``, but not to a spawned
    one, which imports each function by its module (pickle names it by module and name, so the
    pickled bytes say so).
    """
    try:
        data = pickle.dumps(objects)
    except (pickle.PicklingError, AttributeError, TypeError):
        return False
    return (method or start_method()) == "fork" or b"__main__" not in data


class Window(NamedTuple):
    """The inputs of a window of consecutive cases of a batch: ``start`` is its first case's
    index in the batch; ``y0`` (n_states, m), ``params`` (fields of ``m`` values or one),
    ``ends`` (m,) and ``stops`` (m, k + 1) are its own, numbered from 0."""

    start: int
    y0: np.ndarray
    params: object
    ends: np.ndarray
    stops: np.ndarray

    @property
    def size(self) -> int:
        return self.y0.shape[1]

    def chunk(self, cases: np.ndarray) -> tuple:
        """The arguments of ``job(y0, params, ends, breakpoints)`` for the window's ``cases``."""
        params = take(self.params, cases, self.size)
        return self.y0[:, cases], params, self.ends[cases], self.stops[cases, :-1]


def run_chunks(
    job: Callable,
    windows: Iterable[Window],
    n: int,
    workers: int,
    progress=None,
    method: str | None = None,
) -> Iterator[tuple[Window, list]]:
    """``job(y0, params, ends, breakpoints)`` on every chunk of the ``windows`` (``n`` cases in
    all) in ``workers`` processes.

    Each window is cut into interleaved chunks (the module's docstring says why). Yields each
    window with its ``[(cases, result), ...]``, one pair per chunk, ``cases`` the indices of its
    cases in the window, in window order (:func:`stream_windows`: windows are asked for and
    queued a few at a time, so the workers never wait between windows and neither the queue nor
    this process holds the whole batch). ``progress(fraction)`` is told the share of cases done
    as chunks finish.
    """
    from concurrent.futures import FIRST_COMPLETED, wait

    def cut(window: Window) -> list[np.ndarray]:
        size = window.size
        count = max(min(size, workers), min(workers * CHUNKS_PER_WORKER, size // MIN_CHUNK_CASES))
        return [np.arange(i, size, count) for i in range(count)]

    with executor(workers, method) as running:
        yield from stream_windows(
            windows,
            cut,
            lambda window, cases: running.submit(job, *window.chunk(cases)),
            lambda futures: wait(futures, return_when=FIRST_COMPLETED).done,
            slots=workers,
            n=n,
            progress=progress,
        )


def stream_windows(
    windows: Iterable[Window],
    cut: Callable,
    submit: Callable,
    first_done: Callable,
    slots: int,
    n: int,
    progress=None,
    cancel: Callable = lambda futures: None,
) -> Iterator[tuple[Window, list]]:
    """Run the chunks of each of the ``windows`` and hand back each window with its
    ``[(cases, result), ...]`` in window order, once it and every window before it are done.

    ``cut(window)`` gives a window's chunks (arrays of its case indices), ``submit(window,
    cases)`` starts one and returns its future, and ``first_done(futures)`` waits for any of
    them and returns those done. A window is asked of ``windows`` only when it is queued, and
    only the windows that keep ``slots`` workers busy twice over (two at least) are queued
    beyond the one handed back next: the queue holds a few windows' inputs and results, not the
    batch's. ``cancel(futures)`` is called with the chunks still queued if the caller stops
    early.
    """
    pending: dict = {}
    source = iter(windows)
    queued: list = []  # (window, its chunks) by window number; None once handed back
    counts: list[int] = []

    def put() -> None:
        window = next(source, None)
        if window is not None:
            chunks = cut(window)
            queued.append((window, chunks))
            counts.append(len(chunks))
            for k, cases in enumerate(chunks):
                pending[submit(window, cases)] = (len(queued) - 1, k)

    def finished():
        done = 0
        while pending:
            for future in first_done(list(pending)):
                w, k = pending.pop(future)
                result = future.result()
                cases = queued[w][1][k]
                done += cases.size
                if progress is not None:
                    progress(done / n)
                yield w, k, (cases, result)

    try:
        put()
        ahead = max(2, -(-2 * slots // max(1, counts[0]))) if counts else 0
        for _ in range(ahead - 1):
            put()
        for w, parts in enumerate(in_windows(finished(), counts)):
            put()
            window, queued[w] = queued[w][0], None
            yield window, parts
    finally:
        if pending:
            cancel(list(pending))


def in_windows(finished: Iterable[tuple[int, int, object]], counts: Sequence[int]) -> Iterator[list]:
    """The chunks' results, ``finished`` as ``(window, chunk, result)`` in any order, handed back
    window by window in window order: window ``w`` (``counts[w]`` chunks; ``counts`` may grow
    as windows are queued) as the list of its results in chunk order, once it and every window
    before it are complete. A window handed back is no longer held."""
    waiting: dict[int, dict] = {}
    due = 0
    for w, k, result in finished:
        waiting.setdefault(w, {})[k] = result
        while due < len(counts) and len(waiting.get(due, ())) == counts[due]:
            parts = waiting.pop(due)
            yield [parts[k] for k in sorted(parts)]
            due += 1


@contextlib.contextmanager
def executor(workers: int, method: str | None = None):
    """A process pool of ``workers`` (started by ``method``) that dies with its user.

    On leaving the block normally the pool is shut down as usual; on any exception (Ctrl-C,
    SIGTERM, a failed chunk, a generator closed early) its queued work is dropped and its
    workers are killed at once rather than waited for.
    """
    from concurrent.futures import ProcessPoolExecutor

    pool = ProcessPoolExecutor(max_workers=workers, mp_context=context(method), initializer=_worker_setup)
    try:
        yield pool
    except BaseException:
        _stop(pool)
        raise
    pool.shutdown()


def _stop(executor) -> None:
    """Stop a pool at once (Ctrl-C, SIGTERM, a failed chunk): queued chunks are dropped and the
    workers killed, rather than waited for as ``shutdown`` would, and the tables they were
    spooling to disk removed (a killed worker cannot: :func:`flightsim.output.remove_spools`).
    A second Ctrl-C meanwhile waits until the workers are gone (it would leave them running)."""
    from flightsim.output import remove_spools, signals_held

    with signals_held():
        processes = list((getattr(executor, "_processes", None) or {}).values())  # no public accessor
        manager = getattr(executor, "_executor_manager_thread", None)  # nor this; shutdown forgets it
        executor.shutdown(wait=False, cancel_futures=True)
        for process in processes:
            process.terminate()
        for process in processes:
            process.join(timeout=5)
            if process.is_alive():  # SIGTERM kills a worker (_worker_setup); this one did not die
                process.kill()
                process.join(timeout=5)
        remove_spools(process.pid for process in processes)
        # The pool's manager thread now closes the pool's pipes. Left running, it races the
        # interpreter's exit: CPython's exit hook for process pools (``_python_exit``) writes to
        # one of those pipes without the lock their closing takes, and a write to a pipe closed
        # just then prints a traceback after our one-line message (seen once in 60 interrupted
        # sweeps).
        if manager is not None:
            manager.join(timeout=5)


def _worker_setup() -> None:
    """In each worker: Ctrl-C is the parent's to handle (it stops the workers), SIGTERM kills (at
    once: a worker that unwound would take the next queued job first), and a watchdog thread
    ends the worker as soon as its parent is gone, even mid-chunk."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    parent = multiprocessing.parent_process()
    if parent is not None:
        threading.Thread(target=_exit_with, args=(parent,), daemon=True).start()


def _exit_with(parent) -> None:
    parent.join()
    os._exit(1)
