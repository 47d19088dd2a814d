"""The Boeing 727's case files: a flight from a perturbed trim, or a sweep or dispersion of flights."""

from __future__ import annotations

import json
import stat
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from flightsim.cases import Case, Dispersion, Expectations, FlightCase, Simulation, Sweep
from flightsim.cases.inputs import controls
from flightsim.models import loops
from flightsim.models.b727.autopilot import LOOPS, Autopilot
from flightsim.models.b727.equations import B727Initial, B727Inputs, B727Params
from flightsim.models.b727.linear import DEFAULT_PAIRS, parse_pair
from flightsim.models.b727.trim import Trim
from flightsim.schema import Invalid, Record, build, describe, param, reads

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


TUNED_PLANTS = {"pitch": ("elevator_rad", "theta_rad"), "bank": ("aileron_rad", "phi_rad")}
"""The plant ``tune-pid`` must have tuned a loop's gains on: the loop's surface and state."""
MAX_SUMMARY_BYTES = 10_000_000


@reads(loops.Pid, with_default=True)
def _gains(cls: type, value: object, path: tuple[str, ...], default: object = None) -> loops.Pid:
    """A loop's gains as written (keys left out keep the loop's defaults), or ``{from: SUMMARY}``:
    the tuned gains of a ``tune-pid`` run (its ``summary.json``, a path relative to the working
    directory), ``derivative`` beside."""
    base = default if isinstance(default, cls) else None
    if not isinstance(value, Mapping) or "from" not in value:
        return build(cls, value, path, base=base)
    extra = sorted(set(map(str, value)) - {"from", "derivative"})
    if extra:
        raise Invalid((*path, extra[0]), "cannot go with `from` (the gains are the tune-pid run's)")
    source = value["from"]
    if not isinstance(source, str):
        raise Invalid((*path, "from"), f"must be the path of a tune-pid summary.json, got {describe(source)}")
    tuned = _tuned(Path(source), (*path, "from"), path[-2] if len(path) >= 2 else "")
    derivative = {"derivative": value["derivative"]} if "derivative" in value else {}
    return build(cls, {**tuned, **derivative}, path, base=base)


def _tuned(file: Path, path: tuple[str, ...], loop: str) -> dict:
    """The gains ``results.tuned.gains`` of a tune-pid ``summary.json``, on the loop's own plant."""
    try:
        regular = stat.S_ISREG(file.stat().st_mode)  # a FIFO would block, /dev/zero never end
        raw = None
        if regular:
            with file.open("rb") as handle:
                raw = handle.read(MAX_SUMMARY_BYTES + 1)
    except OSError as err:
        raise Invalid(path, f"cannot read {file}: {err.strerror or err}") from None
    if raw is None:
        raise Invalid(path, f"names {file}, which is not a file (a tune-pid summary.json)")
    if len(raw) > MAX_SUMMARY_BYTES:
        raise Invalid(path, f"names {file}, over {MAX_SUMMARY_BYTES:,} bytes: not a tune-pid summary.json")
    try:
        summary = json.loads(raw.decode("utf-8"))
    except (ValueError, UnicodeDecodeError):
        raise Invalid(path, f"names {file}, which is not JSON (a tune-pid summary.json)") from None
    results = summary.get("results") if isinstance(summary, Mapping) else None
    if not isinstance(results, Mapping) or not isinstance(results.get("plant"), Mapping):
        raise Invalid(path, f"names {file}, which is not the summary.json of a tune-pid run")
    plant = results["plant"]
    given, wanted = TUNED_PLANTS.get(loop, (None, None))
    if loop in TUNED_PLANTS and (plant.get("model"), plant.get("input"), plant.get("output")) != (
        "b727",
        given,
        wanted,
    ):
        on = f"{plant.get('output')} / {plant.get('input')} of {plant.get('model') or 'a polynomial plant'}"
        raise Invalid(
            path,
            f"names gains tuned on {on}; the {loop} hold needs them tuned on "
            f"plant: {{model: b727, input: {given}, output: {wanted}}}",
        )
    gains = (results.get("tuned") or results.get("initial") or {}).get("gains")
    if not isinstance(gains, Mapping):
        raise Invalid(path, f"names {file}, which holds no gains")
    return {key: gains[key] for key in ("kp", "ki", "kd", "n") if key in gains}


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
        if self.trim.enabled and self.trim.u_ftps <= -u0:  # trim.solve's own check, before the run
            raise Invalid(("trim", "u_ftps"), f"must be > -u0 = {-u0:g}, got {self.trim.u_ftps:g}")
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
