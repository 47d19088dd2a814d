"""The B727 at trim and a helper to fly it from any 12-state start, shared by the b727 tests."""

from __future__ import annotations

from flightsim.integrate import Settings
from flightsim.models.b727 import equations as model
from flightsim.models.b727 import study as sixdof

P = model.B727Params()
TRIM = model.trim_state(P)


def fly(y0, t_final: float, step: float, *, rtol: float = 1e-11, atol: float = 1e-13, params=P):
    initial = model.B727Initial(**{s.column: float(v) for s, v in zip(model.STATES, y0, strict=True)})
    return sixdof.fly(params, initial, model.NO_INPUTS, Settings(t_final, step, rtol=rtol, atol=atol))


def initial_state(y0) -> model.B727Initial:
    return model.B727Initial(**{s.column: float(v) for s, v in zip(model.STATES, y0, strict=True)})
