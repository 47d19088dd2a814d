"""The Boeing 727's answers: what one flight reports, and flights for scripts and tests.

One flight, any sweep and any dispersion are the flight study's (:mod:`flightsim.studies.flight`);
this module reads the results of one flight off its trajectory: the final state, the natural
modes at trim (:mod:`~flightsim.models.b727.modes`), the extremes and the largest excursions.
"""

from __future__ import annotations

import numpy as np

from flightsim import models
from flightsim.integrate import BatchTrajectory, Settings, Trajectory
from flightsim.models.b727 import equations as model
from flightsim.models.b727 import linear
from flightsim.models.b727 import modes as modal
from flightsim.models.b727 import trim as trimming
from flightsim.schema import Invalid
from flightsim.studies import flight


def _model():
    return models.get("b727")


def fly(
    params: model.B727Params,
    initial: model.B727Initial,
    inputs: model.B727Inputs,
    settings: Settings,
    *,
    sample: bool = True,
) -> Trajectory:
    """Integrate from ``initial`` to ``settings.t_final``, restarting at every input switch.

    Raises
    ------
    IntegrationError
        |theta| reached 89 deg (the Euler angles are singular at 90 deg), or the runner failed.
    """
    return flight.fly(_model(), params, initial, settings, inputs, sample=sample)


def fly_batch(params, initial, inputs, settings: Settings, varied, progress=None) -> BatchTrajectory:
    """One flight per index of the ``varied`` arrays (``(section, field)`` to values), as one batch.

    ``section`` is ``parameters`` or ``initial``; the inputs are the same for every case.

    Raises
    ------
    IntegrationError
        A case failed or pitched to the Euler singularity; the message names its values.
    """
    return flight.fly_batch(_model(), params, initial, settings, varied, inputs, progress)


def linearize(case, pairs=None, solution=None) -> dict:
    """``linear_model.json`` of ``case`` (its parameters; ``pairs``, else those of its ``linearize``
    section), about its commanded trim when ``trim.enabled``, else about the reference
    condition: :func:`flightsim.models.b727.linear.linear_model`."""
    if pairs is None:
        pairs = case.linearize.transfer_functions
    if solution is None and case.trim.enabled:
        solution = trimming.solve(case.parameters, case.trim)
    reference = None if solution is None else (solution.state, solution.controls)
    return linear.linear_model(case.parameters, tuple(pairs), reference)


def study(case, progress=None):
    """The flight study of ``case``: from its commanded trim when ``trim.enabled``, with
    ``linear_model.json`` when ``linearize.enabled``."""
    solution = None
    if case.autopilot.engaged:
        from flightsim.models.b727 import closed_loop

        found = closed_loop.study(case, results)
    elif case.trim.enabled:
        solution = trimming.solve(case.parameters, case.trim)
        found = flight.run(_model(), trimming.trimmed(case, solution), progress)
        found.results["commanded_trim"] = solution.to_plain(case.trim)
    else:
        found = flight.run(_model(), case, progress)
    if case.linearize.enabled:
        try:
            document = linearize(case, solution=solution)
        except ValueError as err:
            raise Invalid(("linearize", "transfer_functions"), str(err)) from None
        found.documents["linear_model.json"] = document
        found.results["linear_model"] = {
            "file": "linear_model.json",
            "transfer_functions": document["transfer_functions"],
        }
    return found


def results(trajectory: Trajectory, case) -> dict:
    """The ``results`` of one flight (SPEC §2.3 and more)."""
    p = case.parameters
    return {
        "final": {"t_s": float(trajectory.t[-1]), **trajectory.final},
        "modes": [m.to_plain() for m in modal.natural_modes(p, _operating_point(case))],
        "extremes": extremes(trajectory),
        "largest_excursions": largest(trajectory, p),
        "trim": {"u0_ftps": p.u0_ftps, "h0_ft": p.h0_ft, "weight_lb": p.weight_lb},
        "neutral_states": [model.STATES[i].column for i in modal.NEUTRAL_STATES],
    }


def _operating_point(case):
    """The state the modes are taken at: the commanded steady flight, or None for the trim."""
    return trimming.solve(case.parameters, case.trim).state if case.trim.enabled else None


EXCURSIONS = (
    "u_ftps",
    "alpha_rad",
    "q_radps",
    "theta_rad",
    "beta_rad",
    "p_radps",
    "r_radps",
    "phi_rad",
    "psi_rad",
    "y_ft",
    "h_ft",
)
"""The states whose largest deviation from trim a flight reports."""


def largest(trajectory: Trajectory, p) -> dict[str, dict[str, float]]:
    """Each state's largest deviation from trim (signed) and when, over the samples."""
    found = {}
    for name in EXCURSIONS:
        deviation = trajectory[name] - (p.h0_ft if name == "h_ft" else 0.0)
        i = int(abs(deviation).argmax())
        found[name] = {"deviation": float(deviation[i]), "t_s": float(trajectory.t[i])}
    return found


def extremes(run: Trajectory) -> dict[str, dict[str, float]]:
    """Smallest and largest sample of each state, and when: ``{column: {min, t_min_s, max, t_max_s}}``."""
    found = {}
    for name in run.names:
        values = run[name]
        low, high = int(np.argmin(values)), int(np.argmax(values))
        found[name] = {
            "min": float(values[low]),
            "t_min_s": float(run.t[low]),
            "max": float(values[high]),
            "t_max_s": float(run.t[high]),
        }
    return found


# -- result paths (flightsim check: an `expect:` path judged without flying) --------------------
def mode_paths(p) -> list[str]:
    """The paths of ``results.modes``, by name and by index: the modes at trim are known from
    the parameters alone (an eigen-decomposition, no flight)."""
    from flightsim.cases.expect import leaf_paths

    paths = []
    for i, mode in enumerate(m.to_plain() for m in modal.natural_modes(p)):
        for leaf in leaf_paths(mode):
            paths += [f"modes.{mode['name']}.{leaf}", f"modes.{i}.{leaf}"]
    return paths


def own_result_paths(case) -> tuple[str, ...] | None:
    """The paths of what :func:`study` answers: the flight study's, with the commanded trim and
    the linear model when the case asks for them."""
    from flightsim.studies import paths

    ensemble = case.sweep is not None or case.dispersion is not None
    base = paths.ensemble_paths(_model().ode, case) if ensemble else result_paths(case)
    if base is None:
        return None
    extra = ("commanded_trim.**",) if case.trim.enabled else ()
    if case.autopilot.engaged:
        extra += ("autopilot.**",)
    if case.linearize.enabled:
        extra += ("linear_model.file", "linear_model.transfer_functions.**")
    return (*base, *extra)


def result_paths(case) -> tuple[str, ...]:
    """The paths of one flight's :func:`results`; modes by name or index."""
    columns = [s.column for s in model.STATES]
    return (
        *("final.t_s", *(f"final.{c}" for c in columns)),
        *mode_paths(case.parameters),
        *(f"extremes.{c}.{key}" for c in columns for key in ("min", "t_min_s", "max", "t_max_s")),
        *(f"largest_excursions.{name}.{key}" for name in EXCURSIONS for key in ("deviation", "t_s")),
        *("trim.u0_ftps", "trim.h0_ft", "trim.weight_lb"),
        "neutral_states.*",
    )
