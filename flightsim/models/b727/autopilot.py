"""Autopilots flown in the Boeing 727's own six-degree-of-freedom equations.

Four loops, any of them engaged by a case's ``autopilot:`` section, each built of the blocks of
:mod:`flightsim.models.loops` (PID with a derivative filter, a servo with deflection and rate
limits, anti-windup by conditional integration):

* **pitch-attitude hold**: theta command -> elevator, ``de = sign C(s) (theta_c - theta)``;
* **bank-angle hold** (a wing leveler at ``phi_c = 0``): phi command -> aileron;
* **heading hold**: psi command -> bank command, an outer loop around the bank hold, the bank
  command limited to ``bank_limit_rad``; it turns the short way (:func:`short_way`);
* **yaw damper**: yaw rate through a washout -> rudder, ``dr = gain s tau/(s tau + 1) r``, so
  that it damps the Dutch roll and leaves a steady turn's yaw rate alone.

A loop's ``sign`` is that of its plant's DC gain in the linear model at trim
(:mod:`~flightsim.models.b727.linear`): theta per elevator is negative (trailing edge down
pitches the nose down), so the pitch hold closes with ``sign = -1`` and positive gains, as
``tune-pid`` does. The yaw damper's sign is +1: rudder per yaw rate is negative in r', so a
positive gain opposes the yaw rate.

The controller's states join the aircraft's in one state vector that the shared runner
integrates: :func:`closed_loop_rhs` is the right-hand side, :func:`signals` the commands,
demands and deflections of any state, sampled or not. The same function with the aircraft's
equations replaced by the linear model at trim, and the limits removed, is the linear closed
loop the results compare with.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flightsim.models import State
from flightsim.models import loops as block
from flightsim.models.b727 import equations as model
from flightsim.schedules import Constant, Schedule
from flightsim.schema import Invalid, Record, param

PITCH_GAINS = block.Pid(kp=1.11357970389538, ki=0.08362270238743133, kd=0.07304370828954883, n=100.0)
"""``flightsim tune-pid`` on ``plant: {model: b727, input: elevator_rad, output: theta_rad}``, the
source's specification (the best compromise: the specification cannot be met, see docs/autopilot.md)."""
BANK_GAINS = block.Pid(kp=5.6340819986078925, ki=0.02583828421556855, kd=2.622594098993264, n=100.0)
"""``flightsim tune-pid`` on ``plant: {model: b727, input: aileron_rad, output: phi_rad}``, the
source's specification (the best compromise, a relative gap of 25 %)."""
HEADING_GAINS = block.Pid(kp=1.5, ki=0.0, kd=0.0)
"""Bank per heading error: the heading follows in about U / (g kp) = 17 s, five times slower than
the bank hold, so the two loops stay apart."""


@dataclass(frozen=True)
class PitchHold(Record):
    """Pitch-attitude hold: theta command -> elevator."""

    enabled: bool = param(False, doc="engage the loop")
    command: Schedule = param(
        factory=Constant, unit="rad", doc="pitch-attitude command theta_c, a schedule like an input's"
    )
    gains: block.Pid = param(factory=lambda: PITCH_GAINS, doc="PID gains (the tuned ones by default)")
    elevator: block.Actuator = param(factory=block.Actuator, doc="the elevator's servo and its limits")

    def check(self) -> None:
        key, value = self.command.largest()
        if abs(value) > model.ANGLE_LIMIT_RAD:
            raise Invalid(
                ("command", *key),
                f"must be within +-{model.ANGLE_LIMIT_RAD:.5f} rad (85 deg), got {value:g} "
                f"({math.degrees(value):.2f} deg): the pitch hold would fly theta to it, and the Euler "
                "angles are singular at +-90 deg",
            )


@dataclass(frozen=True)
class BankHold(Record):
    """Bank-angle hold, a wing leveler at zero command: phi command -> aileron."""

    enabled: bool = param(False, doc="engage the loop")
    command: Schedule = param(
        factory=Constant, unit="rad", doc="bank-angle command phi_c (the heading hold's, when engaged)"
    )
    gains: block.Pid = param(factory=lambda: BANK_GAINS, doc="PID gains (the tuned ones by default)")
    aileron: block.Actuator = param(factory=block.Actuator, doc="the aileron's servo and its limits")


@dataclass(frozen=True)
class HeadingHold(Record):
    """Heading hold: psi command -> bank command, the outer loop of the bank hold."""

    enabled: bool = param(False, doc="engage the loop (needs the bank hold)")
    command: Schedule = param(factory=Constant, unit="rad", doc="heading command psi_c")
    gains: block.Pid = param(factory=lambda: HEADING_GAINS, doc="PID gains, rad of bank per rad of heading")
    bank_limit_rad: float = param(math.radians(25.0), gt=0.0, unit="rad", doc="largest bank it commands")


@dataclass(frozen=True)
class YawDamper(Record):
    """Yaw damper: yaw rate through a washout -> rudder."""

    enabled: bool = param(False, doc="engage the loop")
    gain: float = param(1.0, ge=0.0, unit="rad/(rad/s)", doc="rudder per washed-out yaw rate")
    washout_s: float = param(3.0, gt=0.0, unit="s", doc="washout time constant")
    rudder: block.Actuator = param(factory=block.Actuator, doc="the rudder's servo and its limits")


LOOPS = {"pitch": "elevator_rad", "bank": "aileron_rad", "heading": None, "yaw_damper": "rudder_rad"}
"""Each loop and the surface it drives (the heading hold drives the bank hold's command)."""
NAMES = {"pitch": "pitch hold", "bank": "bank hold", "heading": "heading hold", "yaw_damper": "yaw damper"}
MEASURED = {"pitch": "theta_rad", "bank": "phi_rad", "heading": "psi_rad", "yaw_damper": "r_radps"}
COMMANDS = {"pitch": "theta_command_rad", "bank": "phi_command_rad", "heading": "psi_command_rad"}
"""The timeseries column of each loop's command; the yaw damper's is zero yaw rate."""
SURFACES = {"pitch": "elevator", "bank": "aileron", "yaw_damper": "rudder"}
"""The key of each loop's actuator in its section (the heading hold has none)."""


@dataclass(frozen=True)
class Autopilot(Record):
    """The loops an autopilot may engage; none by default."""

    pitch: PitchHold = param(factory=PitchHold, doc="pitch-attitude hold")
    bank: BankHold = param(factory=BankHold, doc="bank-angle hold / wing leveler")
    heading: HeadingHold = param(factory=HeadingHold, doc="heading hold (around the bank hold)")
    yaw_damper: YawDamper = param(factory=YawDamper, doc="yaw damper")

    def check(self) -> None:
        if self.heading.enabled and not self.bank.enabled:
            raise Invalid(
                ("heading", "enabled"),
                "needs the bank hold (autopilot.bank.enabled: true): it commands its bank",
            )
        if self.heading.enabled and not self.bank.command.is_zero:
            raise Invalid(
                ("bank", "command"), "is the heading hold's while it is engaged; leave it out or disengage it"
            )

    @property
    def engaged(self) -> tuple[str, ...]:
        return tuple(name for name in LOOPS if getattr(self, name).enabled)


def layout(autopilot: Autopilot) -> dict[str, tuple[State, ...]]:
    """The controller's states of each engaged loop, in the order they follow the aircraft's."""
    found = {}
    for name in autopilot.engaged:
        words = NAMES[name]
        if name == "yaw_damper":
            states = [State("yaw_damper_washout_radps", "rad/s", f"{words} washout state x_w", "autopilot")]
        else:
            states = [
                State(f"{name}_integral_rad_s", "rad s", f"{words} error integral x_i", "autopilot"),
                State(f"{name}_filter_rad", "rad", f"{words} filtered error x_f", "autopilot"),
            ]
        if LOOPS[name]:
            states.append(State(f"{LOOPS[name]}_servo", "rad", f"{words} servo position v", "autopilot"))
        found[name] = tuple(states)
    return found


def controller_states(autopilot: Autopilot) -> tuple[State, ...]:
    """The controller's states, after the aircraft's, for the engaged loops."""
    return tuple(s for states in layout(autopilot).values() for s in states)


@dataclass(frozen=True)
class Linear:
    """The aircraft as ``y' = f0 + A (y - y_ref) + B u`` at its reference (:mod:`~.linear`)."""

    a: np.ndarray
    b: np.ndarray
    y_ref: np.ndarray
    f0: np.ndarray

    def rhs(self, y, controls):
        shape = (-1,) + (1,) * (y.ndim - 1)
        u = np.array(np.broadcast_arrays(*controls))
        return self.f0.reshape(shape) + self.a @ (y - self.y_ref.reshape(shape)) + self.b @ u


@dataclass(frozen=True)
class ClosedLoop:
    """What :func:`closed_loop_rhs` is given: the aircraft, the autopilot, and each loop's sign.

    ``linear`` set: the linear closed loop (the linear aircraft, no limits).
    """

    params: model.B727Params
    autopilot: Autopilot
    signs: dict
    linear: Linear | None = None

    def __post_init__(self):
        slots, k = {}, len(model.STATES)
        for name, states in layout(self.autopilot).items():
            slots[name] = tuple(range(k, k + len(states)))
            k += len(states)
        actuators = {}
        for name, key in SURFACES.items():
            a = getattr(getattr(self.autopilot, name), key)
            if self.linear is not None:  # the same servo without limits
                a = block.Actuator(limit_rad=np.inf, rate_radps=np.inf, tau_s=a.tau_s)
            actuators[name] = a
        object.__setattr__(self, "slots", slots)
        object.__setattr__(self, "actuators", actuators)  # each loop's, as this closed loop flies it


def _pid(g, e, measured, sign, y, slots, actuator, limit=np.inf):
    """One PID loop on the error ``e``: its output ``u = sign C e``, what it moves (the surface's
    deflection, or ``u`` within ``limit`` without an actuator), and its states' derivatives."""
    x_i, x_f = y[slots[0]], y[slots[1]]
    d = block.derivative_input(g, e, measured)
    u = sign * block.pid_output(g, e, x_i, x_f, d)
    if actuator is None:
        held = np.where(u > limit, 1.0, 0.0) - np.where(u < -limit, 1.0, 0.0)
        moved, servo = np.clip(u, -limit, limit), []
    else:
        v = y[slots[2]]
        held = block.saturated(actuator, u, v)
        moved, servo = block.deflection(actuator, v), [block.servo_rate(actuator, u, v)]
    rates = [block.integrator_rate(e, sign * e, held), block.filter_rate(g, d, x_f), *servo]
    return u, moved, rates


def short_way(psi_c, psi):
    """The heading command as the hold flies it: ``psi_c`` moved by whole turns to within pi of
    ``psi``, so that it turns the short way (a command of 3.2 rad from psi = 0 is 3.2 - 2 pi).
    The nonlinear and the linear loop fly it alike, and their command columns hold it."""
    return psi_c - 2.0 * np.pi * np.round((psi_c - psi) / (2.0 * np.pi))


def signals(t, y, closed: ClosedLoop, inputs) -> dict:
    """Commands, demands, deflections and the controller's state derivatives at ``(t, y)``.

    ``y`` is the closed loop's state, shape ``(n,)``, or ``(n, m)`` with ``t`` of shape ``(m,)``
    (samples). Keys: ``<measured>_command_rad`` of each loop's command, ``<surface>_command_rad``
    of the loop's demand before the servo, ``controls`` (elevator, throttle, aileron, rudder as
    the aircraft gets them) and ``rates`` (the controller's derivatives, in state order).
    """
    ap, slots, linear = closed.autopilot, closed.slots, closed.linear is not None
    de, dT, da, dr = (np.broadcast_to(np.asarray(c, dtype=float), np.shape(t)) for c in inputs(t))
    found, rates = {}, {}
    if ap.pitch.enabled:
        command = ap.pitch.command(t)
        e = command - y[model.THETA]
        u, de, rates["pitch"] = _pid(
            ap.pitch.gains,
            e,
            y[model.THETA],
            closed.signs["pitch"],
            y,
            slots["pitch"],
            closed.actuators["pitch"],
        )
        found.update(theta_command_rad=command, elevator_command_rad=u)
    if ap.bank.enabled:
        command = ap.bank.command(t)
        if ap.heading.enabled:
            hh = ap.heading
            psi_c = short_way(hh.command(t), y[model.PSI])
            e = psi_c - y[model.PSI]
            limit = np.inf if linear else hh.bank_limit_rad
            wanted, command, rates["heading"] = _pid(
                hh.gains, e, y[model.PSI], 1.0, y, slots["heading"], None, limit
            )
            found.update(psi_command_rad=psi_c, bank_wanted_rad=wanted)
        e = command - y[model.PHI]
        u, da, rates["bank"] = _pid(
            ap.bank.gains, e, y[model.PHI], closed.signs["bank"], y, slots["bank"], closed.actuators["bank"]
        )
        found.update(phi_command_rad=command, aileron_command_rad=u)
    if ap.yaw_damper.enabled:
        yd = ap.yaw_damper
        x_w, v = y[slots["yaw_damper"][0]], y[slots["yaw_damper"][1]]
        u = yd.gain * (y[model.R] - x_w)
        actuator = closed.actuators["yaw_damper"]
        dr = block.deflection(actuator, v)
        rates["yaw_damper"] = [
            block.washout_rate(yd.washout_s, y[model.R], x_w),
            block.servo_rate(actuator, u, v),
        ]
        found.update(rudder_command_rad=u)
    found["controls"] = (de, dT, da, dr)
    found["rates"] = [r for name in slots for r in rates[name]]
    return found


def closed_loop_rhs(t, y, closed: ClosedLoop, inputs) -> np.ndarray:
    """The closed loop's ``y'``: the aircraft's (nonlinear, or linear at trim) and the controller's."""
    found = signals(t, y, closed, inputs)
    aircraft = y[: len(model.STATES)]
    if closed.linear is None:
        dy = model.rhs(t, aircraft, closed.params, model.Held(found["controls"]))
    else:
        dy = closed.linear.rhs(aircraft, found["controls"])
    return np.concatenate([dy, np.array(np.broadcast_arrays(*found["rates"]))])
