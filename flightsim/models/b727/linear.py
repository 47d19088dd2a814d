"""The Boeing 727 linearised at its reference: ``x' = A x + B u``, and transfer functions from it.

``A = d(rhs)/dy`` (12 x 12) is the Jacobian of the modes (:func:`flightsim.models.b727.modes.jacobian`);
``B = d(rhs)/du`` (12 x 4) is taken the same way, by complex step over the four controls: exact to
rounding, with no step size to choose. Both are evaluated at the reference, the trim with every
perturbation and control zero.

At that reference the longitudinal states (u, alpha, q, theta; elevator and throttle) and the
lateral ones (p, r, beta, phi; aileron and rudder) decouple exactly: every coupling term is a
product with sin(phi) or tan(theta), zero at phi = theta = 0. Heading and position feed nothing
(:mod:`~flightsim.models.b727.modes`).

A transfer function ``output / input`` is computed on the states that lie both downstream of the
input and upstream of the output in the graph of A's nonzero entries: the others are
structurally uncontrollable or unobservable, so the transfer function is the same without them,
and the neutral integrators (psi, x, y, h) that do not reach the output cancel exactly instead of
leaving near-cancelling pole-zero pairs. On those n states, ``den(s) = det(sI - A)`` and, for a
single input b and output c, ``num(s) = det(sI - A + b c) - det(sI - A)`` (the matrix determinant
lemma). The leading numerator coefficient is the first nonzero Markov parameter ``c A^(r-1) b``
(r the relative degree), whose structural zeros are exact in floating point; the cancelled
leading terms above it are dropped, and a coefficient below 1e-12 of the largest, what rounding
leaves of an exact cancellation (throttle to u has a zero at s = 0), is written as zero.
"""

from __future__ import annotations

import numpy as np

from flightsim.models.b727 import equations as model
from flightsim.models.b727.modes import STEP, jacobian

ROUNDING = 1e-12
"""Numerator coefficients below this, relative to the largest, are rounding of an exact zero."""
INPUTS = tuple(model.B727Inputs.__dataclass_fields__)
"""The controls, in the order of B's columns (the timeseries' column names)."""
STATE_COLUMNS = tuple(s.column for s in model.STATES)
DEFAULT_PAIRS = ("elevator_rad:theta_rad", "aileron_rad:phi_rad")
SUBSYSTEMS = {
    "longitudinal": {
        "states": ("u_ftps", "alpha_rad", "q_radps", "theta_rad"),
        "inputs": ("elevator_rad", "throttle"),
    },
    "lateral": {
        "states": ("p_radps", "r_radps", "beta_rad", "phi_rad"),
        "inputs": ("aileron_rad", "rudder_rad"),
    },
}
"""The decoupled subsystems at the reference (heading and position ride on them)."""


class _Perturbed:
    """Controls ``i h e_j``: column j of the batch perturbs control j alone."""

    def __call__(self, t):
        return tuple(1j * STEP * np.eye(len(INPUTS)))


def control_jacobian(params: model.B727Params, y: np.ndarray | None = None) -> np.ndarray:
    """d(rhs)/du at ``y`` (default: trim) with zero controls, shape ``(12, 4)``, by complex step."""
    y = model.trim_state(params) if y is None else np.asarray(y, dtype=float)
    batch = np.repeat(y[:, None], len(INPUTS), axis=1).astype(complex)
    return model.rhs(0.0, batch, params, _Perturbed()).imag / STEP


def matrices(params: model.B727Params, y: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """``(A, B)`` at the state ``y`` (default: the trim), shapes ``(12, 12)`` and ``(12, 4)``.

    The controls enter the right-hand side linearly, so neither depends on the controls' values.
    """
    return jacobian(params, y), control_jacobian(params, y)


def _reach(adjacency: np.ndarray, start: np.ndarray) -> np.ndarray:
    """States reachable from ``start`` along ``adjacency[i, j]`` (an edge from j to i)."""
    found = start.copy()
    while True:
        grown = found | (adjacency[:, found].any(axis=1))
        if (grown == found).all():
            return found
        found = grown


def transfer_function(a: np.ndarray, b: np.ndarray, j: int, i: int) -> dict:
    """``y_i(s) / u_j(s)`` of ``x' = a x + b u``: numerator, denominator, poles, zeros, DC gain.

    Raises
    ------
    ValueError
        The output does not depend on the input at all (the transfer function is zero).
    """
    edges = a != 0.0
    downstream = _reach(edges, b[:, j] != 0.0)
    upstream = _reach(edges.T, np.arange(a.shape[0]) == i)
    keep = np.flatnonzero(downstream & upstream)
    if i not in keep:
        raise ValueError("the output does not depend on the input at this reference")
    sub, bj = a[np.ix_(keep, keep)], b[keep, j]
    c = (keep == i).astype(float)
    n = keep.size
    markov, power, r = 0.0, bj, 0
    while markov == 0.0 and r < n:
        markov, power, r = float(c @ power), sub @ power, r + 1
    den = np.poly(sub)
    num = np.poly(sub - np.outer(bj, c)) - den
    num = num[r:]
    num[0] = markov
    # what is left of a coefficient that cancels exactly (a zero at s = 0, say) is rounding
    num[np.abs(num) <= ROUNDING * np.max(np.abs(num))] = 0.0
    poles = np.linalg.eigvals(sub)
    zeros = np.roots(num) if num.size > 1 else np.array([])
    return {
        "states": [STATE_COLUMNS[k] for k in keep],
        "numerator": num.tolist(),
        "denominator": den.tolist(),
        "poles": plain_complex(poles),
        "zeros": plain_complex(zeros),
        "dc_gain": None if den[-1] == 0.0 else float(num[-1] / den[-1]),
    }


def plain_complex(values: np.ndarray) -> list[dict]:
    """``[{re, im}, ...]`` of ``values`` for JSON, largest real part first, then positive imaginary."""
    order = np.lexsort((-values.imag, -values.real))
    return [{"re": float(v.real), "im": float(v.imag)} for v in values[order]]


def parse_pair(pair: str) -> tuple[str, str]:
    """``"elevator_rad:theta_rad"`` as ``(input, output)``; ValueError says what is wrong."""
    given, sep, wanted = pair.partition(":")
    if not sep:
        raise ValueError(f"must be INPUT:OUTPUT, for example elevator_rad:theta_rad, got {pair!r}")
    if given not in INPUTS:
        raise ValueError(f"names the input {given!r}; the inputs are {', '.join(INPUTS)}")
    if wanted not in STATE_COLUMNS:
        raise ValueError(
            f"names the output {wanted!r}; the outputs are the states {', '.join(STATE_COLUMNS)}"
        )
    return given, wanted


def linear_model(params: model.B727Params, pairs=DEFAULT_PAIRS, reference=None) -> dict:
    """``linear_model.json``: states, inputs, A, B, the subsystems and the requested transfer functions.

    ``reference`` is ``(state, controls)`` of a trimmed flight (:mod:`~.trim`); default: the trim
    with every perturbation and control zero.
    """
    y, u = (model.trim_state(params), (0.0,) * len(INPUTS)) if reference is None else reference
    a, b = matrices(params, y)
    index = {name: k for k, name in enumerate(STATE_COLUMNS)}
    functions = []
    for pair in pairs:
        given, wanted = parse_pair(pair)
        try:
            found = transfer_function(a, b, INPUTS.index(given), index[wanted])
        except ValueError as err:
            raise ValueError(f"{pair}: {err}") from None
        functions.append({"input": given, "output": wanted, **found})
    subsystems = {}
    for name, parts in SUBSYSTEMS.items():
        rows = [index[s] for s in parts["states"]]
        others = [k for k in range(len(STATE_COLUMNS)) if k not in rows]
        columns = [INPUTS.index(u) for u in parts["inputs"]]
        subsystems[name] = {
            **{k: list(v) for k, v in parts.items()},
            "A": a[np.ix_(rows, rows)].tolist(),
            "B": b[np.ix_(rows, columns)].tolist(),
            "decoupled": bool((a[np.ix_(rows, others)] == 0).all())
            and bool((np.delete(b[rows], columns, axis=1) == 0).all()),
        }
    return {
        "reference": {
            "state": dict(zip(STATE_COLUMNS, np.asarray(y, dtype=float).tolist(), strict=True)),
            "inputs": dict(zip(INPUTS, map(float, u), strict=True)),
        },
        "states": list(STATE_COLUMNS),
        "inputs": list(INPUTS),
        "A": a.tolist(),
        "B": b.tolist(),
        "subsystems": subsystems,
        "transfer_functions": functions,
    }
