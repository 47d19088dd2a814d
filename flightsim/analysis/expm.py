"""The matrix exponential (why not scipy's: see :func:`expm`), and powers of a one-step propagator."""

from __future__ import annotations

import math

import numpy as np

# Pade coefficients b_0 ... b_13 of degree 13 and the largest 1-norm they serve unscaled
# (Higham, "The scaling and squaring method for the matrix exponential revisited", 2005).
_PADE13 = (
    64764752532480000.0,
    32382376266240000.0,
    7771770303897600.0,
    1187353796428800.0,
    129060195264000.0,
    10559470521600.0,
    670442572800.0,
    33522128640.0,
    1323241920.0,
    40840800.0,
    960960.0,
    16380.0,
    182.0,
    1.0,
)
_THETA13 = 5.371920351148152


def expm(a: np.ndarray) -> np.ndarray:
    """The matrix exponential by scaling and squaring with the degree-13 Pade approximant.

    The same algorithm as ``scipy.linalg.expm`` (Higham 2005), in numpy: scipy's compiled
    version calls a threaded BLAS even for these 6 x 6 matrices, which on a busy two-core
    machine waits for a descheduled worker thread at every call and runs ten times slower.
    """
    norm = float(np.linalg.norm(a, 1))
    squarings = max(0, math.ceil(math.log2(norm / _THETA13))) if norm > _THETA13 else 0
    a = a / 2.0**squarings
    b = _PADE13
    ident = np.eye(a.shape[0])
    a2 = a @ a
    a4 = a2 @ a2
    a6 = a2 @ a4
    u = a @ (a6 @ (b[13] * a6 + b[11] * a4 + b[9] * a2) + b[7] * a6 + b[5] * a4 + b[3] * a2 + b[1] * ident)
    v = a6 @ (b[12] * a6 + b[10] * a4 + b[8] * a2) + b[6] * a6 + b[4] * a4 + b[2] * a2 + b[0] * ident
    r = np.linalg.solve(v - u, v + u)
    for _ in range(squarings):
        r = r @ r
    return r


def powers(f: np.ndarray, count: int) -> np.ndarray:
    """``f^0 ... f^(count-1)``, shape (count, m, m)."""
    out = np.empty((count, *f.shape))
    out[0] = np.eye(f.shape[0])
    for k in range(1, count):
        out[k] = out[k - 1] @ f
    return out


def propagate(powers: np.ndarray, z0: np.ndarray, count: int) -> np.ndarray:
    """``z_k = f^k z0`` for ``k = 0 ... count-1``, shape (count, m), given ``powers`` of ``f``.

    With ``powers = f^0 ... f^(b-1)`` the samples go in blocks of ``b``: one matrix product
    per block instead of one per step keeps long grids cheap, and every sample is still a
    product of exact one-step transition matrices.
    """
    block = powers.shape[0]
    jump = powers[-1] @ powers[1] if block > 1 else powers[0]
    starts = np.empty((math.ceil(count / block), z0.size))
    starts[0] = z0
    for j in range(1, starts.shape[0]):
        starts[j] = jump @ starts[j - 1]
    z = np.matmul(powers, starts.T).transpose(2, 0, 1).reshape(-1, z0.size)
    return z[:count]
