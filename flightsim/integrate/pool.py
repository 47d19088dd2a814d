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


def run_chunks(
    job: Callable,
    y0: np.ndarray,
    params,
    ends: np.ndarray,
    stops: np.ndarray,
    workers: int,
    windows: Sequence[tuple[int, int]],
    progress=None,
    method: str | None = None,
) -> Iterator[list]:
    """``job(y0, params, ends, breakpoints)`` on every chunk in ``workers`` processes.

    Each window ``(start, stop)`` of consecutive cases is cut into interleaved chunks (the
    module's docstring says why). Yields each window's ``[(cases, result), ...]``, one pair per
    chunk, ``cases`` the indices of its cases, in window order (:func:`stream_windows`: a few
    windows are queued at a time, so the workers never wait between windows and the queue
    never holds the whole batch). ``progress(fraction)`` is told the share of cases done as
    chunks finish.
    """
    from concurrent.futures import FIRST_COMPLETED, wait

    n = y0.shape[1]
    plan = []
    for start, stop in windows:
        size = stop - start
        count = max(min(size, workers), min(workers * CHUNKS_PER_WORKER, size // MIN_CHUNK_CASES))
        plan.append([np.arange(start + i, stop, count) for i in range(count)])
    with executor(workers, method) as running:
        yield from stream_windows(
            plan,
            lambda c: running.submit(job, y0[:, c], take(params, c, n), ends[c], stops[c, :-1]),
            lambda futures: wait(futures, return_when=FIRST_COMPLETED).done,
            slots=workers,
            progress=progress,
        )


def stream_windows(
    plan: Sequence[Sequence[np.ndarray]],
    submit: Callable,
    first_done: Callable,
    slots: int,
    progress=None,
    cancel: Callable = lambda futures: None,
) -> Iterator[list]:
    """Run the chunks ``plan[w]`` (arrays of case indices) of each window ``w`` and hand back
    each window's ``[(cases, result), ...]`` in window order, once it and every window before it
    are done.

    ``submit(cases)`` starts a chunk and returns its future; ``first_done(futures)`` waits for
    any of them and returns those done. Only the windows that keep ``slots`` workers busy twice
    over (two at least) are queued beyond the one handed back next: the queue holds a few
    windows' inputs and results, not the batch's. ``cancel(futures)`` is called with the
    chunks still running if the caller stops early.
    """
    pending: dict = {}

    def put(w: int) -> None:
        for k, cases in enumerate(plan[w]):
            pending[submit(cases)] = (w, k)

    def finished():
        done, n = 0, sum(c.size for chunks in plan for c in chunks)
        while pending:
            for future in first_done(list(pending)):
                w, k = pending.pop(future)
                result = future.result()
                done += plan[w][k].size
                if progress is not None:
                    progress(done / n)
                yield w, k, (plan[w][k], result)

    ahead = max(2, -(-2 * slots // max(1, min(len(chunks) for chunks in plan))))
    try:
        for w in range(min(ahead, len(plan))):
            put(w)
        for w, parts in enumerate(in_windows(finished(), [len(chunks) for chunks in plan])):
            if w + ahead < len(plan):
                put(w + ahead)
            yield parts
    finally:
        if pending:
            cancel(list(pending))


def in_windows(finished: Iterable[tuple[int, int, object]], counts: Sequence[int]) -> Iterator[list]:
    """The chunks' results, ``finished`` as ``(window, chunk, result)`` in any order, handed back
    window by window in window order: window ``w`` (``counts[w]`` chunks) as the list of its
    results in chunk order, once it and every window before it are complete. A window handed
    back is no longer held."""
    waiting: list[dict | None] = [{} for _ in counts]
    due = 0
    for w, k, result in finished:
        waiting[w][k] = result
        while due < len(counts) and len(waiting[due]) == counts[due]:
            parts, waiting[due] = waiting[due], None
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
    workers killed, rather than waited for as ``shutdown`` would."""
    processes = list((getattr(executor, "_processes", None) or {}).values())  # no public accessor
    manager = getattr(executor, "_executor_manager_thread", None)  # nor for this; shutdown forgets it
    executor.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        process.terminate()
    for process in processes:
        process.join(timeout=5)
    # The pool's manager thread now closes the pool's pipes. Left running, it races the
    # interpreter's exit: CPython's exit hook for process pools (``_python_exit``) writes to one
    # of those pipes without the lock their closing takes, and a write to a pipe closed just then
    # prints a traceback after our one-line message (seen once in 60 interrupted sweeps).
    if manager is not None:
        manager.join(timeout=5)


def _worker_setup() -> None:
    """In each worker: Ctrl-C is the parent's to handle (it stops the workers), SIGTERM kills, and
    a watchdog thread ends the worker as soon as its parent is gone, even mid-chunk."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    parent = multiprocessing.parent_process()
    if parent is not None:
        threading.Thread(target=_exit_with, args=(parent,), daemon=True).start()


def _exit_with(parent) -> None:
    parent.join()
    os._exit(1)
