"""``y' = c y^2`` for the compiled kernel's tests: it reaches infinity at ``t = 1 / (c y0)``."""

from __future__ import annotations

NAMES = ("c",)


def rhs(t, y, p, dydt):
    dydt[0] = p[0] * y[0] * y[0]
