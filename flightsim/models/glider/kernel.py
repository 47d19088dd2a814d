"""The glider's equations for the compiled kernel (``simulation.kernel: compiled``).

The same right-hand side and events as :mod:`~flightsim.models.glider.equations`, written for
one case in plain scalar Python so that numba compiles them
(:mod:`flightsim.integrate.compiled`): ``y`` is one case's state, ``p`` its parameters as floats
in the order of :class:`~flightsim.models.glider.equations.GliderParams`' fields, and the results
go into the array given last. The arithmetic is that of :func:`equations.rhs` term by term, so a
compiled flight evaluates the very derivatives of its ``solve_ivp`` run
(``tests/models/glider/test_kernel.py`` holds the two to each other).
"""

from __future__ import annotations

import dataclasses
import math

from flightsim.models.glider.equations import VH, VX, GliderParams, H, X

NAMES = tuple(f.name for f in dataclasses.fields(GliderParams))
"""What each entry of ``p`` is: the parameters' fields."""
CL, CD0, K_INDUCED, K_AERO, G, LAND = (
    NAMES.index(name) for name in ("cl", "cd0", "k_induced", "k_aero_per_ft", "g_ftps2", "land_distance_ft")
)

EVENTS = ("land_distance", "touchdown")
"""The events :func:`events` evaluates, in the order of the model's ``Ode.events``."""


def rhs(t, y, p, dydt):
    """:func:`equations.rhs` of one case, into ``dydt``."""
    vx, vh = y[VX], y[VH]
    cl = p[CL]
    cd = p[CD0] + p[K_INDUCED] * (cl * cl)
    k_v = p[K_AERO] * math.sqrt(vx * vx + vh * vh)
    dydt[VX] = k_v * (-cd * vx - cl * vh)
    dydt[VH] = k_v * (cl * vx - cd * vh) - p[G]
    dydt[H] = vh
    dydt[X] = vx


def events(t, y, p, g):
    """:func:`equations.land_distance` and :func:`equations.touchdown` of one case, into ``g``."""
    g[0] = y[X] - p[LAND]
    g[1] = y[H]
