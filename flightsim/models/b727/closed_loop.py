"""A Boeing 727 flight with its autopilot engaged, and the same loops on the linear model.

The closed loop (:mod:`~flightsim.models.b727.autopilot`) is flown twice by the one shared
runner: in the nonlinear six-degree-of-freedom equations with every limit, and on the linear
model at trim (:mod:`~flightsim.models.b727.linear`) without them. Each loop's results
(``results.autopilot.<loop>``) measure both responses alike (:mod:`flightsim.analysis.tracking`)
and say how far they part; a loop that is unstable, cannot move its surface or does not settle
is a failure of the run (exit 1), named.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from flightsim import models
from flightsim.analysis import tracking
from flightsim.errors import IntegrationError
from flightsim.integrate import Trajectory
from flightsim.models import loops as block
from flightsim.models.b727 import autopilot as ap
from flightsim.models.b727 import equations as model
from flightsim.models.b727 import linear
from flightsim.studies import flight

LONGITUDINAL = (model.U, model.ALPHA, model.Q, model.THETA)
LATERAL = (model.P, model.R, model.BETA, model.PHI)
PLANTS = {"pitch": ("elevator_rad", "theta_rad"), "bank": ("aileron_rad", "phi_rad")}
"""The plant of each PID loop that closes on a surface, input and output, for its sign."""


class Commanded:
    """The case's open-loop inputs with the autopilot's commands' switching times added."""

    def __init__(self, inputs, autopilot: ap.Autopilot):
        self.inputs, self.autopilot = inputs, autopilot

    def __call__(self, t):
        return self.inputs(t)

    def switching_times(self) -> tuple[float, ...]:
        times = set(self.inputs.switching_times())
        for name in self.autopilot.engaged:
            command = getattr(getattr(self.autopilot, name), "command", None)
            if command is not None:
                times.update(command.switching_times())
        return tuple(sorted(times))


def signs(params: model.B727Params) -> dict[str, int]:
    """Each loop's sign: that of its plant's DC gain at trim (theta per elevator is negative)."""
    a, b = linear.matrices(params)
    found = {"heading": 1, "yaw_damper": 1}
    for name, (given, wanted) in PLANTS.items():
        tf = linear.transfer_function(a, b, linear.INPUTS.index(given), linear.STATE_COLUMNS.index(wanted))
        found[name] = -1 if tf["dc_gain"] < 0 else 1
    return found


def linear_aircraft(params: model.B727Params) -> ap.Linear:
    """The aircraft at trim as ``y' = f0 + A (y - y_ref) + B u``."""
    y_ref = model.trim_state(params)
    a, b = linear.matrices(params, y_ref)
    return ap.Linear(a, b, y_ref, model.rhs(0.0, y_ref, params))


def _loop_model(closed: ap.ClosedLoop):
    """The registered model with the closed loop's states and right-hand side."""
    base = models.get("b727")
    extra = ap.controller_states(closed.autopilot)

    def initial_state(closed, initial):
        return (*model.initial_state(closed.params, initial), *(0.0,) * len(extra))

    ode = dataclasses.replace(
        base.ode, states=(*model.STATES, *extra), rhs=ap.closed_loop_rhs, initial_state=initial_state
    )
    return dataclasses.replace(base, ode=ode)


def poles(closed: ap.ClosedLoop) -> dict[str, np.ndarray]:
    """Poles of the linear closed loop, longitudinal and lateral (decoupled at trim)."""
    n = len(model.STATES) + len(ap.controller_states(closed.autopilot))
    y0 = np.concatenate([closed.linear.y_ref, np.zeros(n - len(model.STATES))])
    if closed.autopilot.heading.enabled:  # no heading error: the short way is the same for the step
        y0[model.PSI] = closed.autopilot.heading.command(0.0)
    inputs = Commanded(model.NO_INPUTS, closed.autopilot)
    jac = ap.closed_loop_rhs(0.0, y0[:, None] + np.eye(n), closed, inputs) - ap.closed_loop_rhs(
        0.0, y0[:, None], closed, inputs
    )
    slots = closed.slots
    groups = {
        "longitudinal": [*LONGITUDINAL, *slots.get("pitch", ())],
        "lateral": [
            *LATERAL,
            *((model.PSI,) if "heading" in slots else ()),
            *(k for name in ("bank", "heading", "yaw_damper") for k in slots.get(name, ())),
        ],
    }
    return {name: np.linalg.eigvals(jac[np.ix_(rows, rows)]) for name, rows in groups.items()}


def fly(case):
    """The nonlinear and the linear closed-loop flights of ``case``, the closed loops, the inputs
    and the linear closed loop's poles.

    Raises
    ------
    IntegrationError
        The nonlinear flight failed; the message names the unstable loops, if any.
    """
    p, autopilot = case.parameters, case.autopilot
    found = signs(p)
    closed = ap.ClosedLoop(p, autopilot, found)
    lin = ap.ClosedLoop(p, autopilot, found, linear_aircraft(p))
    loop_model = _loop_model(closed)
    inputs = Commanded(case.inputs, autopilot)
    found_poles = poles(lin)
    unstable = _unstable(autopilot, found_poles)
    runs = []
    for loop, words in ((closed, "in the nonlinear flight"), (lin, "in the linear closed loop")):
        try:
            runs.append(flight.fly(loop_model, loop, case.initial, case.simulation, inputs))
        except IntegrationError as err:
            if not unstable:
                raise
            raise IntegrationError(f"{'; '.join(unstable)}; {words}, {err}") from None
    return *runs, closed, lin, inputs, found_poles


def _unstable(autopilot: ap.Autopilot, found: dict) -> list[str]:
    """Sentences naming the loops whose linear closed loop has a pole in the right half-plane."""
    sentences = []
    for group, values in found.items():
        worst = values[np.argmax(values.real)]
        if worst.real <= 0.0:
            continue
        engaged = [ap.NAMES[n] for n in autopilot.engaged if (n == "pitch") == (group == "longitudinal")]
        if not engaged:
            continue
        pole = f"{worst.real:+.4g}" + (f" +- {abs(worst.imag):.4g}j" if worst.imag else "")
        sentences.append(
            f"the {' and '.join(engaged)} {'is' if len(engaged) == 1 else 'are'} unstable: "
            f"the linear closed loop has a pole at {pole} rad/s"
        )
    return sentences


def aircraft(run: Trajectory) -> Trajectory:
    """The aircraft's part of a closed-loop trajectory (its twelve states)."""
    n = len(model.STATES)
    events = {name: (times, states[:n]) for name, (times, states) in run.events.items()}
    return Trajectory(run.t, run.y[:n], run.names[:n], events, run.stats)


def sampled(run: Trajectory, closed: ap.ClosedLoop, inputs) -> dict:
    """Signals of ``run`` at its samples: commands, demands, deflections, and each surface's rate."""
    found = ap.signals(run.t, run.y, closed, inputs)
    columns = dict(
        zip(("elevator_rad", "throttle", "aileron_rad", "rudder_rad"), found.pop("controls"), strict=True)
    )
    found.pop("rates")
    for name in closed.autopilot.engaged:
        surface = ap.LOOPS[name]
        if surface is None:
            continue
        actuator = closed.actuators[name]
        v = run.y[closed.slots[name][-1]]
        found[f"{surface}_rate"] = block.servo_rate(
            actuator, found[surface.replace("_rad", "_command_rad")], v
        )
        found[f"{surface}_held"] = block.saturated(
            actuator, found[surface.replace("_rad", "_command_rad")], v
        )
    return {**columns, **found}


def _measured(name: str, run: Trajectory, found: dict) -> tuple[np.ndarray, np.ndarray]:
    response = run[ap.MEASURED[name]]
    command = found.get(ap.COMMANDS.get(name), np.zeros_like(response))
    return np.broadcast_to(command, response.shape), response


def _surface(name: str, closed, found: dict, t: np.ndarray) -> dict:
    surface = ap.LOOPS[name]
    held = found[f"{surface}_held"] != 0
    dt = np.diff(t)
    return {
        "max_deflection_rad": float(np.max(np.abs(found[surface]))),
        "max_rate_radps": float(np.max(np.abs(found[f"{surface}_rate"]))),
        "saturated_s": float(np.sum(dt[held[:-1]])),
    }


def _difference(nl: dict, lin: dict, responses) -> dict:
    def minus(key):
        a, b = nl[key], lin[key]
        if key == "peak_error" and a is not None and b is not None:
            return abs(a) - abs(b)  # the largest errors may fall at other times, of either sign
        return None if a is None or b is None else a - b

    return {
        **{key: minus(key) for key in ("overshoot_pct", "settling_time_s", "final_error", "peak_error")},
        "max_response_difference": float(np.max(np.abs(responses[0] - responses[1]))),
    }


def loop_results(case, runs, closed, found) -> tuple[dict, list[str]]:
    """``results.autopilot``: each loop measured on both flights, and the failures of broken loops."""
    (nonlinear, linear_run), (signals_nl, signals_lin) = runs, found
    results, failures = {}, []
    for name in case.autopilot.engaged:
        loop = getattr(case.autopilot, name)
        command, response = _measured(name, nonlinear, signals_nl)
        lin_command, lin_response = _measured(name, linear_run, signals_lin)
        inner = name == "bank" and case.autopilot.heading.enabled  # commanded by the heading hold
        nl = tracking.metrics(nonlinear.t, command, response, regulator=inner)
        lin = tracking.metrics(linear_run.t, lin_command, lin_response, regulator=inner)
        entry = {
            "measured": ap.MEASURED[name],
            "sign": closed.signs[name],
            "gains": _gains(loop),
            "nonlinear": nl,
            "linear": lin,
            "difference": _difference(nl, lin, (response, lin_response)),
        }
        if ap.LOOPS[name] is not None:
            actuator = getattr(loop, ap.SURFACES[name])
            entry["surface"] = {
                "name": ap.LOOPS[name],
                "limit_rad": actuator.limit_rad,
                "rate_limit_radps": actuator.rate_radps,
                "tau_s": actuator.tau_s,
            }
            nl["surface"] = _surface(name, closed, signals_nl, nonlinear.t)
            lin["surface"] = _surface(name, closed, signals_lin, linear_run.t)
            failures += _cannot_act(name, actuator)
        if nl["settling_time_s"] is None:
            failures.append(
                f"the {ap.NAMES[name]} does not settle within the run: its error is "
                f"{nl['final_error']:.4g} at t = {nonlinear.t[-1]:g} s, outside its "
                f"{tracking.BAND * 100:g} % band"
            )
        results[name] = entry
    return results, failures


def _gains(loop) -> dict:
    if isinstance(loop, ap.YawDamper):
        return {"gain": loop.gain, "washout_s": loop.washout_s}
    g = loop.gains
    return {"kp": g.kp, "ki": g.ki, "kd": g.kd, "n": g.n}


def _cannot_act(name: str, actuator: block.Actuator) -> list[str]:
    what = ap.SURFACES[name]
    for key, words, unit in (("limit_rad", "deflection limit", "rad"), ("rate_radps", "rate limit", "rad/s")):
        if getattr(actuator, key) == 0.0:
            return [
                f"the {ap.NAMES[name]} cannot move the {what}: its {words} is 0 {unit} "
                f"(autopilot.{name}.{what}.{key})"
            ]
    return []


@dataclasses.dataclass(frozen=True)
class Flown(Trajectory):
    """The aircraft's trajectory of a closed-loop flight, with what the autopilot's figures need:
    the linear closed loop's flight, the signals of both, and the loops."""

    linear: Trajectory | None = None
    signals: dict | None = None
    linear_signals: dict | None = None
    autopilot: ap.Autopilot | None = None


def study(case, results_of):
    """The flight study of ``case`` with its autopilot: ``results_of(trajectory, case)`` gives the
    flight's usual results, to which ``autopilot`` and the closed loops' poles are added."""
    from flightsim.studies import Study

    nonlinear, linear_run, closed, lin, inputs, closed_poles = fly(case)
    found = (sampled(nonlinear, closed, inputs), sampled(linear_run, lin, inputs))
    loops, failures = loop_results(case, (nonlinear, linear_run), closed, found)
    failures = _unstable(case.autopilot, closed_poles) + failures
    plane = aircraft(nonlinear)
    results = results_of(plane, case)
    results["autopilot"] = {
        **loops,
        "closed_loop_poles": {k: linear.plain_complex(v) for k, v in closed_poles.items()},
    }
    return Study(
        kind="flight",
        results=results,
        solver=nonlinear.stats.to_plain(),
        tables={"timeseries.csv": timeseries(case, plane, found, linear_run)},
        data=Flown(
            **_fields(plane),
            linear=linear_run,
            signals=found[0],
            linear_signals=found[1],
            autopilot=case.autopilot,
        ),
        failures=failures,
    )


def _fields(run: Trajectory) -> dict:
    return {f.name: getattr(run, f.name) for f in dataclasses.fields(Trajectory)}


def timeseries(case, plane: Trajectory, found, linear_run: Trajectory) -> dict:
    """``t_s``, the states, the controls as the aircraft got them, each loop's command and demand,
    and the linear closed loop's response and deflection of each loop."""
    nl, lin = found
    columns = {"t_s": plane.t, **dict(zip(plane.names, plane.y, strict=True))}
    columns.update(
        {
            k: np.broadcast_to(nl[k], plane.t.shape)
            for k in ("elevator_rad", "throttle", "aileron_rad", "rudder_rad")
        }
    )
    for key in (
        *ap.COMMANDS.values(),
        "bank_wanted_rad",
        "elevator_command_rad",
        "aileron_command_rad",
        "rudder_command_rad",
    ):
        if key in nl:
            columns[key] = np.broadcast_to(nl[key], plane.t.shape)
    for name in case.autopilot.engaged:
        columns[f"linear_{ap.MEASURED[name]}"] = linear_run[ap.MEASURED[name]]
        if ap.LOOPS[name]:
            columns[f"linear_{ap.LOOPS[name]}"] = np.broadcast_to(lin[ap.LOOPS[name]], plane.t.shape)
    return columns
