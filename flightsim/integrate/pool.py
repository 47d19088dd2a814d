"""Worker processes for large batches, from the standard library's process pool.

A batch is cut into interleaved chunks (case ``i`` goes to chunk ``i % n_chunks``: neighbouring
cases of a sweep cost alike, so every chunk gets a fair share of the long ones) and the chunks
are shared among the workers. The workers are started by ``forkserver`` where the platform has
it (a clean server process that forks workers on request, safe in a multi-threaded parent such
as a notebook kernel) and by ``spawn`` elsewhere; never by a bare ``fork``. The result does not
depend on the number of workers or chunks: every case is integrated on its own steps.
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable

import numpy as np

from flightsim.integrate.params import take

PARALLEL_MIN_CASES = 2000
"""Batches smaller than this run in the calling process."""
MAX_WORKERS = 4
CHUNKS_PER_WORKER = 4
"""Chunks per worker: finer chunks report progress more often and even out the load."""


def default_workers(n: int) -> int:
    """Workers for a batch of ``n`` cases: one below :data:`PARALLEL_MIN_CASES` or inside a worker."""
    if n < PARALLEL_MIN_CASES or multiprocessing.parent_process() is not None:
        return 1
    return max(1, min(len(os.sched_getaffinity(0)), MAX_WORKERS))


def context():
    """The start method: forkserver (with the batch solver preloaded) where there is one, else spawn."""
    if "forkserver" in multiprocessing.get_all_start_methods():
        ctx = multiprocessing.get_context("forkserver")
        ctx.set_forkserver_preload(["flightsim.integrate.batch"])
        return ctx
    return multiprocessing.get_context("spawn")


def run_chunks(
    job: Callable, y0: np.ndarray, params, ends: np.ndarray, stops: np.ndarray, workers: int, progress=None
) -> list:
    """``job(y0, params, ends, breakpoints)`` on every chunk in ``workers`` processes.

    Returns ``[(cases, result), ...]``, one pair per chunk, ``cases`` the indices of its cases.
    ``progress(fraction)`` is told the share of cases done as chunks finish.
    """
    from concurrent.futures import ProcessPoolExecutor, as_completed

    n = y0.shape[1]
    count = min(n, workers * CHUNKS_PER_WORKER)
    chunks = [np.arange(i, n, count) for i in range(count)]
    with ProcessPoolExecutor(max_workers=workers, mp_context=context()) as executor:
        futures = {
            executor.submit(job, y0[:, c], take(params, c, n), ends[c], stops[c, :-1]): k
            for k, c in enumerate(chunks)
        }
        results, done = {}, 0
        for future in as_completed(futures):
            k = futures[future]
            results[k] = future.result()
            done += chunks[k].size
            if progress is not None:
                progress(done / n)
    return [(chunks[k], results[k]) for k in range(count)]
