"""The Boeing 727's case files: a flight from a perturbed trim, or a sweep or dispersion of flights."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from flightsim.cases import Case, Dispersion, Expectations, FlightCase, Simulation, Sweep
from flightsim.cases.inputs import controls
from flightsim.models.b727.autopilot import LOOPS, Autopilot
from flightsim.models.b727.equations import B727Initial, B727Inputs, B727Params
from flightsim.models.b727.linear import DEFAULT_PAIRS, parse_pair
from flightsim.models.b727.trim import Trim
from flightsim.schema import Invalid, Record, param, reads

SOURCE_NAMES = {
    "delta_theta": "elevator_rad",
    "dtheta": "elevator_rad",
    "de": "elevator_rad",
    "delta_e": "elevator_rad",
    "delta_t": "throttle",
    "dt": "throttle",
    "delta_alpha": "aileron_rad",
    "da": "aileron_rad",
    "delta_a": "aileron_rad",
    "delta_r": "rudder_rad",
    "dr": "rudder_rad",
}
"""The source's names of the controls (and their usual abbreviations), answered with flightsim's."""


@reads(B727Inputs)
def _inputs(cls: type, value: object, path: tuple[str, ...]) -> B727Inputs:
    return controls(cls, value, path, aliases=SOURCE_NAMES)


@dataclass(frozen=True)
class Linearize(Record):
    """Write ``linear_model.json``: A, B and transfer functions at trim (see :mod:`~.linear`)."""

    enabled: bool = param(False, doc="write linear_model.json (`--linearize` or `--tf` on the command line)")
    transfer_functions: tuple[str, ...] = param(
        DEFAULT_PAIRS, doc="the INPUT:OUTPUT pairs, a control and a state column each"
    )

    def check(self) -> None:
        for k, pair in enumerate(self.transfer_functions):
            try:
                parse_pair(pair)
            except ValueError as err:
                raise Invalid(("transfer_functions", str(k)), str(err)) from None


@dataclass(frozen=True)
class B727Case(FlightCase, Case):
    """The Boeing 727 of SPEC §1.2: a flight from a perturbed trim with control schedules, or a
    sweep or dispersion of its parameters and initial state (the inputs the same for every case).

    The bundled case is trim with every perturbation and input zero, over 10 s (case (a)'s span).
    """

    model: Literal["b727"] = "b727"
    name: str = "b727"
    parameters: B727Params = param(factory=B727Params)
    initial: B727Initial = param(factory=B727Initial)
    inputs: B727Inputs = param(factory=B727Inputs)
    sweep: Sweep | None = None
    dispersion: Dispersion | None = None
    simulation: Simulation = param(factory=lambda: Simulation(t_final=10.0, output_step=0.05))
    expect: Expectations = param(factory=Expectations)
    linearize: Linearize = param(factory=Linearize, doc="the linear model at trim")
    trim: Trim = param(factory=Trim, doc="a commanded steady flight to start from")
    autopilot: Autopilot = param(factory=Autopilot, doc="loops flown in the six-degree-of-freedom equations")

    def check(self) -> None:
        super().check()
        u0 = self.parameters.u0_ftps
        if self.initial.u_ftps <= -u0:
            raise Invalid(
                ("initial", "u_ftps"),
                f"must be > -u0 = {-u0:g} (the forward speed U = u0 + u must be positive), "
                f"got {self.initial.u_ftps:g}",
            )
        self._check_autopilot()
        if self.trim.enabled and (self.sweep is not None or self.dispersion is not None):
            raise Invalid(
                ("trim", "enabled"),
                "cannot go with a sweep or dispersion (each case would need its own trim); "
                "run the trimmed flight alone",
            )

    def _check_autopilot(self) -> None:
        engaged = self.autopilot.engaged
        if not engaged:
            return
        first = ("autopilot", engaged[0], "enabled")
        if self.sweep is not None or self.dispersion is not None:
            raise Invalid(first, "cannot go with a sweep or dispersion yet; fly the closed loop alone")
        if self.trim.enabled:
            raise Invalid(
                first,
                "cannot go with `trim` yet: the loops close about the reference trim, not a commanded one",
            )
        for name in engaged:
            surface = LOOPS[name]
            if surface is not None and not getattr(self.inputs, surface).is_zero:
                raise Invalid(
                    ("inputs", surface),
                    f"is driven by the autopilot's {name.replace('_', ' ')} loop while it is engaged; "
                    f"give its command in autopilot.{name} instead, or disengage it",
                )
