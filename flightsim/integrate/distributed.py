"""Large batches on a ``dask.distributed`` cluster: an existing scheduler, or a local one.

Inside :func:`cluster` every batch of at least
:data:`~flightsim.integrate.pool.PARALLEL_MIN_CASES` cases that
:func:`~flightsim.integrate.batch.simulate_batch` would share among local worker processes is
cut into consecutive chunks of :data:`DASK_CHUNK_CASES` cases and sent to the cluster's
workers instead; each worker runs its chunk in one process (the batch RK45 in cache-sized
pieces). The answer does not change, to the last bit, with the number of workers or the
chunk size: every case is integrated on its own steps, and a dispersion's draws depend on the
seed and the draw's number alone (:meth:`flightsim.cases.Dispersion.draws`). The workers need
the same flightsim, numpy and scipy as this process (``pip install "flightsim[distributed]"``
on every machine), and the same numba for a batch through the compiled kernel.

This module is the only one that imports Dask, and it is imported only when a scheduler or a
number of workers is asked for (``--scheduler ADDRESS``, ``--workers N``).
"""

from __future__ import annotations

import contextlib
import logging
import numbers
from collections.abc import Iterator

import numpy as np

from flightsim.errors import WorkerMismatch
from flightsim.integrate import batch, pool

DASK_CHUNK_CASES = 16_384
"""Most cases a task sent to a Dask worker holds."""
MIN_TASK_CASES = 4096
"""Fewest cases a task holds (unless the batch has fewer): below that the batch RK45's cost per
case rises (:data:`flightsim.integrate.batch.CHUNK_CASES`)."""


def chunk_cases(n: int, threads: int) -> int:
    """Cases a task of an ``n``-case batch holds on a cluster of ``threads`` worker threads.

    Two tasks a thread at least, so that no worker waits on one large last task (20,000 draws
    in tasks of 16,384 kept one of two workers idle most of the run); from
    :data:`MIN_TASK_CASES` to :data:`DASK_CHUNK_CASES`.
    """
    share = -(-n // (2 * max(threads, 1)))
    return max(MIN_TASK_CASES, min(DASK_CHUNK_CASES, share))


SHARED = ("flightsim", "numpy", "scipy")
"""The packages every worker must have in this process's versions: they make the answer."""
COMPILED = ("numba",)
"""What the compiled kernel's answer depends on as well: asked of the workers before the first
batch that runs through it."""


def local_versions(names: tuple[str, ...] = SHARED) -> dict[str, str]:
    """The versions of the packages ``names`` in this process, as :func:`check_workers` asks them."""
    return {name: _asker(name)(name) for name in names}


def _asker(name: str):
    """How package ``name``'s version is asked: from its metadata for :data:`SHARED` (a function
    every Python can unpickle, so a worker without flightsim can answer), else by importing it
    (:func:`imported_version`, once the workers' flightsim is known to be this one)."""
    from importlib import metadata

    return metadata.version if name in SHARED else imported_version


def imported_version(name: str) -> str:
    """The ``__version__`` of package ``name``, imported: an install that does not import has none."""
    import importlib

    return importlib.import_module(name).__version__


def check_workers(client, names: tuple[str, ...] = SHARED) -> None:
    """Refuse a cluster whose workers would not give this process's answer to the last bit.

    Each worker is asked the version of each package of ``names`` (:func:`_asker` says how);
    workers that join later are not asked.

    Raises
    ------
    WorkerMismatch
        Naming the first worker and package that differ.
    """
    for name, version in local_versions(names).items():
        theirs = client.run(_asker(name), name, on_error="return")
        for worker, their_version in sorted(theirs.items()):
            if their_version != version:
                has = f"no {name}" if isinstance(their_version, BaseException) else f"{name} {their_version}"
                raise WorkerMismatch(
                    f"the Dask worker {worker} has {has}, this process {name} {version}; every worker needs "
                    f"this process's {', '.join(names)} to give its answer."
                )


class DaskChunks:
    """Runs a batch's chunks on the workers of ``client`` (what :func:`pool.run_chunks` does locally)."""

    def __init__(self, client):
        self.client = client
        self.kernel_checked = False

    def __call__(self, job, windows, n: int, progress=None) -> Iterator[tuple]:
        """As :func:`pool.run_chunks`: each window cut into consecutive tasks of
        :func:`chunk_cases` cases, a few windows in flight at a time (:func:`pool.stream_windows`);
        a task handed back is forgotten by the cluster."""
        from dask.distributed import wait

        if job.kernel is not None and not self.kernel_checked:
            check_workers(self.client, COMPILED)  # a worker without numba would fail every chunk
            self.kernel_checked = True
        threads = sum(self.client.nthreads().values())
        size = chunk_cases(n, threads)
        return pool.stream_windows(
            windows,
            lambda window: [np.arange(a, min(a + size, window.size)) for a in range(0, window.size, size)],
            lambda window, cases: self.client.submit(job, *window.chunk(cases), pure=False),
            lambda futures: wait(futures, return_when="FIRST_COMPLETED").done,
            slots=threads,
            n=n,
            progress=progress,
            cancel=self.client.cancel,
        )


@contextlib.contextmanager
def cluster(scheduler: str | None = None, workers: int | None = None) -> Iterator[object]:
    """Send large batches to the scheduler at ``scheduler``, or to ``workers`` local workers.

    ``scheduler`` is an address such as ``tcp://10.0.0.5:8786``; without it a local cluster of
    ``workers`` single-threaded worker processes is started, and stopped on leaving. Yields the
    ``dask.distributed.Client``.

    Raises
    ------
    ImportError
        Dask is not installed; the message says how to install it.
    ValueError
        ``scheduler`` is not an address (no port, an unknown scheme), or ``workers`` < 1.
    OSError
        No scheduler answers at ``scheduler`` within 15 s.
    WorkerMismatch
        A worker of the scheduler's lacks this process's flightsim, numpy or scipy version
        (:func:`check_workers`).
    TypeError
        Both are given, ``scheduler`` is not a string, or ``workers`` not a whole number.
    """
    if scheduler is not None and workers is not None:
        raise TypeError("`scheduler` and `workers` exclude each other: an existing cluster, or a local one")
    if scheduler is not None and not isinstance(scheduler, str):
        raise TypeError(f"`scheduler` is an address such as 'tcp://10.0.0.5:8786', got {scheduler!r}")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, numbers.Integral)):
        raise TypeError(f"`workers` is a number of worker processes, a whole number, got {workers!r}")
    if workers is not None and workers < 1:
        raise ValueError(f"`workers` must be >= 1, got {workers}")
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        raise ImportError(
            "--scheduler and --workers need Dask: pip install 'flightsim[distributed]'."
        ) from None

    local = None
    if scheduler is None:
        local = LocalCluster(
            n_workers=workers or 1,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            silence_logs=logging.ERROR,
        )
        client = Client(local)
    else:
        try:
            client = Client(scheduler, timeout="15s")
        except (ValueError, TypeError) as err:  # Dask's words for a malformed address: no port, an
            # unknown scheme (ValueError), a scheme that needs more than an address, as tls:// (TypeError)
            raise ValueError(
                f"not the address of a Dask scheduler ({err}); one reads like tcp://10.0.0.5:8786"
            ) from None
        try:
            check_workers(client)
        except BaseException:
            client.close()
            raise
    token = batch.EXECUTOR.set(DaskChunks(client))
    try:
        yield client
    finally:
        batch.EXECUTOR.reset(token)
        client.close()
        if local is not None:
            local.close()
