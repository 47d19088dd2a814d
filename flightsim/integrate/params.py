"""Parameters with one value per case: how a batch carries a sweep's or a dispersion's values.

A parameter record (a frozen dataclass) whose float fields hold arrays of shape ``(n_cases,)``
broadcasts against states of shape ``(n_states, n_cases)`` in a vectorised right-hand side.
:func:`per_case` builds such a record; :func:`take` picks the cases a solver still runs.
"""

from __future__ import annotations

import copy
import dataclasses

import numpy as np


def per_case(params, **values):
    """A copy of frozen ``params`` whose named fields hold arrays, one value per case.

    Right-hand sides broadcast such fields against states of shape ``(n_states, n_cases)``.
    Every value is checked by building the scalar record at the smallest and largest value.
    """
    arrays = {name: np.asarray(v, dtype=float) for name, v in values.items()}
    for name, array in arrays.items():
        for value in (array.min(), array.max()):
            dataclasses.replace(params, **{name: float(value)})
    vector = copy.copy(params)
    for name, array in arrays.items():
        object.__setattr__(vector, name, array)
    return vector


def take(params, cases, n_cases: int, squeeze: bool = False):
    """``params`` for the subset ``cases`` of a batch of ``n_cases``.

    Every field holding an array of one value per case (see :func:`per_case`), in nested records
    and tuples of records too, is indexed by ``cases``; with ``squeeze`` (a single case) it
    becomes a plain float. Records without such fields come back unchanged.
    """
    if isinstance(params, np.ndarray) and params.ndim >= 1 and params.shape[0] == n_cases:
        return float(params[cases][0]) if squeeze else params[cases]
    if isinstance(params, tuple):
        parts = tuple(take(part, cases, n_cases, squeeze) for part in params)
        return params if all(a is b for a, b in zip(parts, params, strict=True)) else parts
    if not dataclasses.is_dataclass(params) or isinstance(params, type):
        return params
    changed = {}
    for f in dataclasses.fields(params):
        value = getattr(params, f.name)
        if isinstance(value, np.ndarray) and value.ndim >= 1 and value.shape[0] == n_cases:
            picked = value[cases]
            changed[f.name] = float(picked[0]) if squeeze else picked
        elif dataclasses.is_dataclass(value):
            sub = take(value, cases, n_cases, squeeze)
            if sub is not value:
                changed[f.name] = sub
    if not changed:
        return params
    subset = copy.copy(params)
    for name, value in changed.items():
        object.__setattr__(subset, name, value)
    return subset
