"""One BLAS thread while the batch RK45 steps: the stage sums stay where they are computed.

The batch stepper's stage sums are small matrix products (:func:`flightsim.integrate.rk45.attempt`),
kept as BLAS products so that every case's arithmetic is the very arithmetic of its own
``solve_ivp`` run (scipy forms the same sums with ``np.dot``). Above a few thousand elements
OpenBLAS spreads such a product over threads; next to worker processes that already occupy
every core the threads over-subscribe them, and the cost per case rises with the batch.
:func:`one_blas_thread` pins the OpenBLAS libraries loaded in this process (numpy's and scipy's)
to one thread while a batch runs, and restores their setting after: what ``threadpoolctl``
does, through the same entry points, without the dependency. A BLAS it does not know is left
alone. The number of threads does not change a result: each element of a product is summed in
the same order whatever the thread that computes it.
"""

from __future__ import annotations

import contextlib
import ctypes
from collections.abc import Callable, Iterator

_PREFIXES = ("openblas", "scipy_openblas", "openblas64_")  # the names OpenBLAS builds export
_SUFFIXES = ("", "64_")


def _openblas() -> list[tuple[Callable, Callable]]:
    """``(get, set)`` of the number of threads of every OpenBLAS library this process has loaded."""
    found, seen = [], set()
    try:
        with open("/proc/self/maps") as maps:
            paths = {line.split()[-1] for line in maps if "blas" in line.lower() and ".so" in line}
    except OSError:  # not Linux: leave the BLAS alone
        return []
    for path in sorted(paths):
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for prefix in _PREFIXES:
            for suffix in _SUFFIXES:
                get = getattr(lib, f"{prefix}_get_num_threads{suffix}", None)
                put = getattr(lib, f"{prefix}_set_num_threads{suffix}", None)
                if get is not None and put is not None and path not in seen:
                    seen.add(path)
                    get.restype, put.argtypes = ctypes.c_int, [ctypes.c_int]
                    found.append((get, put))
    return found


@contextlib.contextmanager
def one_blas_thread() -> Iterator[None]:
    """Pin the loaded OpenBLAS libraries to one thread inside the block; restore them after."""
    libraries = _openblas()
    before = [get() for get, _ in libraries]
    for _, put in libraries:
        put(1)
    try:
        yield
    finally:
        for (_, put), count in zip(libraries, before, strict=True):
            put(count)


def blas_threads() -> list[int]:
    """The number of threads of every loaded OpenBLAS library (for tests and benchmarks)."""
    return [get() for get, _ in _openblas()]
