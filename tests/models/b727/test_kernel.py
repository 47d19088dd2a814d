"""The B727's scalar equations for the compiled kernel are its equations, to rounding.

Run as plain Python (no numba needed): the scalar right-hand side and event of
flightsim/models/b727/kernel.py against the vectorised ones of equations.py, on random states
and held controls, and the order of ``p`` against the records' fields. The derivatives of the
rates and angles agree to the last bit; the trajectory's, through tan(alpha) and tan(beta), to
an ulp, where numpy's vectorised tan rounds otherwise than the C library's (which ``math`` and
numba use).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from flightsim import models
from flightsim.models.b727 import equations, kernel
from flightsim.schedules import Constant

CONTROLS = ("elevator_rad", "throttle", "aileron_rad", "rudder_rad")


def random_case(rng):
    scale = np.array([30.0, 0.2, 0.05, 0.1, 0.05, 0.2, 0.5, 1.0, 3.0, 1e5, 1e4, 500.0])
    y = rng.normal(size=12) * scale
    y[equations.H] += 27_000.0
    params = equations.B727Params(
        **{f.name: f.default * rng.uniform(0.5, 1.5) for f in dataclasses.fields(equations.B727Params)}
    )
    held = {name: Constant(value=float(v)) for name, v in zip(CONTROLS, rng.normal(0, 0.05, 4), strict=True)}
    return y, params, equations.B727Inputs(**held)


@pytest.mark.parametrize("seed", range(50))
def test_the_scalar_rhs_and_event_are_the_models(seed):
    y, params, inputs = random_case(np.random.default_rng(seed))
    p = np.array([getattr(params, f.name) for f in dataclasses.fields(params)] + list(inputs.held_from(0.0)))
    dydt, g = np.empty(12), np.empty(1)
    kernel.rhs(0.0, y, p, dydt)
    kernel.events(0.0, y, p, g)
    theirs = equations.rhs(0.0, y, params, inputs)
    rates_and_angles = slice(0, equations.X)
    np.testing.assert_array_equal(dydt[rates_and_angles], theirs[rates_and_angles])
    speed = params.u0_ftps + y[equations.U]
    np.testing.assert_allclose(dydt[equations.X :], theirs[equations.X :], rtol=0, atol=4 * speed * 2.3e-16)
    assert g[0] == equations.euler_singularity(0.0, y, params)


def test_p_is_the_parameters_then_the_controls_in_field_order():
    fields = [f.name for f in dataclasses.fields(equations.B727Params)]
    assert (*fields, *CONTROLS) == kernel.NAMES
    assert [f.name for f in dataclasses.fields(equations.B727Inputs)] == list(CONTROLS)
    assert kernel.U0 == 0 and len(fields) == kernel.DE
    assert math.cos(equations.THETA_STOP_RAD) == kernel.COS_STOP


def test_the_kernel_names_the_models_event():
    ode = models.get("b727").ode
    assert tuple(f.__name__ for f in ode.events) == kernel.EVENTS
    assert ode.kernel == kernel.__name__
