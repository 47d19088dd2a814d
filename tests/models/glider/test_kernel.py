"""The glider's scalar equations for the compiled kernel are its equations, to the last bit.

Run as plain Python (no numba needed): the scalar right-hand side and events of
flightsim/models/glider/kernel.py against the vectorised ones of equations.py, on random states
and parameters, and the parameter order against the record's fields.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from flightsim import models
from flightsim.models.glider import equations, kernel


def random_case(rng):
    p = equations.GliderParams(
        cl=rng.uniform(0.1, 3.0),
        cd0=rng.uniform(0.0, 0.1),
        k_induced=rng.uniform(0.0, 0.1),
        k_aero_per_ft=rng.uniform(1e-3, 0.05),
        g_ftps2=rng.uniform(9.0, 40.0),
        land_distance_ft=rng.uniform(1e3, 1e5),
    )
    y = rng.normal(size=4) * np.array([60.0, 20.0, 2000.0, 1e4])
    return p, y


@pytest.mark.parametrize("seed", range(20))
def test_the_scalar_rhs_and_events_are_the_models_to_the_last_bit(seed):
    p, y = random_case(np.random.default_rng(seed))
    values = np.array([getattr(p, f.name) for f in dataclasses.fields(p)])
    dydt, g = np.empty(4), np.empty(2)
    kernel.rhs(0.0, y, values, dydt)
    kernel.events(0.0, y, values, g)
    np.testing.assert_array_equal(dydt, equations.rhs(0.0, y, p))
    np.testing.assert_array_equal(g, [equations.land_distance(0.0, y, p), equations.touchdown(0.0, y, p)])


def test_the_kernel_names_the_models_events_in_order():
    ode = models.get("glider").ode
    assert tuple(f.__name__ for f in ode.events) == kernel.EVENTS
    assert ode.kernel == kernel.__name__
