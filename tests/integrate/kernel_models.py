"""Scalar equations for the compiled kernel's tests (``simulate_batch(..., kernel=__name__)``).

Two harmonic oscillators ``x'' = -k x`` and ``u'' = -2.25 k u`` (state ``x, v, u, w``; parameters
``k``, ``t_stop``; four states, as the kernel's sums match numpy's exactly from four states):
``x = 0`` crossed in both directions, non-terminal, many times a run, and ``t = t_stop``
terminal.
"""

from __future__ import annotations

NAMES = ("k", "t_stop")
EVENTS = ("zero", "stop")


def rhs(t, y, p, dydt):
    dydt[0] = y[1]
    dydt[1] = -p[0] * y[0]
    dydt[2] = y[3]
    dydt[3] = -(2.25 * p[0]) * y[2]


def events(t, y, p, g):
    g[0] = y[0]
    g[1] = t - p[1]
