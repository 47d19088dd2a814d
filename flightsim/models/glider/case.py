"""The glider's case files: one flight, a sweep (of CL alone: the CL study) or a dispersion."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Literal

from flightsim.cases import Case, Dispersion, Expectations, FlightCase, Simulation, Sweep
from flightsim.models.glider.equations import GliderInitial, GliderParams
from flightsim.schema import Invalid, param


@dataclass(frozen=True)
class GliderCase(FlightCase, Case):
    """The glider of SPEC §1.1: one flight, a sweep (CL: the best range) or a dispersion."""

    ENSEMBLE_RESULTS: ClassVar[tuple[str, ...]] = (
        "x_touchdown_ft",
        "t_touchdown_s",
        "t_at_land_distance_s",
        "reaches_land",
        "x_final_ft",
    )

    model: Literal["glider"] = "glider"
    name: str = "glider"
    parameters: GliderParams = param(factory=GliderParams)
    initial: GliderInitial = param(factory=GliderInitial)
    sweep: Sweep | None = None
    dispersion: Dispersion | None = None
    simulation: Simulation = param(factory=lambda: Simulation(t_final=3600.0, output_step=0.1))
    expect: Expectations = param(factory=Expectations)

    def check(self) -> None:
        super().check()
        if self.initial.x_ft >= self.parameters.land_distance_ft:
            raise Invalid(
                ("initial", "x_ft"),
                f"must be short of the land ({self.parameters.land_distance_ft:g} ft), "
                f"got {self.initial.x_ft:g}",
            )

    @property
    def is_cl_sweep(self) -> bool:
        """A sweep of ``parameters.cl`` alone: the glider's own CL study."""
        return (
            self.sweep is not None
            and len(self.sweep.axes) == 1
            and (self.resolve(self.sweep.keys[0], ("sweep",)) == ("parameters", "cl"))
        )
