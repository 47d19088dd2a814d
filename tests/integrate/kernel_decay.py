"""``y' = -k y`` with more events than states, for the compiled kernel's tests: ``y`` crossing
one half (``t = ln 2 / k``) and ``t`` reaching a parameter's time, neither terminal."""

from __future__ import annotations

NAMES = ("k", "t_mark")
EVENTS = ("half", "mark")


def rhs(t, y, p, dydt):
    dydt[0] = -p[0] * y[0]


def events(t, y, p, g):
    g[0] = y[0] - 0.5
    g[1] = t - p[1]
