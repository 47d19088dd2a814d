"""Input schedules: a control held constant or switched on a timetable (SPEC §1.2).

A schedule is a pure function of time with the times where it switches; :class:`Inputs` is
the base of a model's record of controls, one schedule a field. In a case file a schedule is
either a number (held constant) or a mapping with a ``kind`` (read by
:mod:`flightsim.cases.inputs`)::

    elevator_rad: 0.01                                                   # constant
    elevator_rad: {kind: step, amplitude: 0.01, start: 1}                # 0, then 0.01 from t = 1 s
    elevator_rad: {kind: pulse, amplitude: 0.01, start: 1, duration: 2}  # 0.01 for 1 <= t < 3
    elevator_rad: {kind: doublet, amplitude: 0.01, start: 1, duration: 2}
                  # +0.01 for 1 <= t < 2, -0.01 for 2 <= t < 3, then 0
    elevator_rad: {kind: table, points: [[0, 0], [1, 0.02], [4, 0.02], [5, 0]]}
                  # linear between the points, held at the end values outside them

Values switch on at their switching time (the schedules are right-continuous). The runner
restarts the solver at every switching time (:meth:`Schedule.switching_times`) and, at the end
of each stretch, evaluates the right-hand side from the left, so that no solver stage ever sees
a value across a jump, not even the last stage of a step that ends on it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from flightsim.schema import Invalid, Record, param

MAX_TABLE_POINTS = 1000


class Schedule(Record):
    """Base of the schedule kinds: ``schedule(t)`` and ``switching_times()``."""

    kind: ClassVar[str]
    piecewise_constant = False  # not annotated: a class attribute, not a field of the record
    """Constant between its switching times: a kind says so (a table does not: it ramps)."""

    def __call__(self, t):
        """The input at time(s) ``t`` (a float or an array of any shape; same shape back)."""
        raise NotImplementedError

    def switching_times(self) -> tuple[float, ...]:
        """Times where the value jumps or its slope changes (the runner restarts there)."""
        return ()

    @property
    def is_zero(self) -> bool:
        return False

    def largest(self) -> tuple[tuple[str, ...], float]:
        """The value of largest magnitude the schedule takes, and the key (within it) that sets it:
        its ``amplitude``, for every kind that has one (a step, a pulse, a doublet)."""
        return ("amplitude",), self.amplitude

    def describe(self, unit: str = "") -> str:
        """A few words for the printed answer, e.g. ``doublet +-0.01 rad from 1 s over 2 s``."""
        raise NotImplementedError

    def to_plain(self) -> object:
        fields = {name: getattr(self, name) for name in self.__dataclass_fields__}
        if "points" in fields:
            fields["points"] = [list(point) for point in fields["points"]]
        return {"kind": self.kind, **fields}


def _unit(unit: str) -> str:
    return f" {unit}" if unit else ""


def _grid(t):
    return np.asarray(t, dtype=float)


@dataclass(frozen=True, kw_only=True)
class Constant(Schedule):
    """Held at ``value`` for all time (a number in a case file)."""

    kind: ClassVar[str] = "constant"
    piecewise_constant = True
    value: float = param(0.0, doc="the value")

    def __call__(self, t):
        if np.ndim(t) == 0:
            return self.value
        return np.full(np.shape(t), self.value)

    @property
    def is_zero(self) -> bool:
        return self.value == 0.0

    def largest(self) -> tuple[tuple[str, ...], float]:
        return (), self.value

    def to_plain(self) -> object:
        return self.value

    def describe(self, unit: str = "") -> str:
        return f"held at {self.value:g}{_unit(unit)}"


@dataclass(frozen=True, kw_only=True)
class Step(Schedule):
    """0 before ``start``, ``amplitude`` from ``start`` on."""

    kind: ClassVar[str] = "step"
    piecewise_constant = True
    amplitude: float = param(doc="value after the step")
    start: float = param(0.0, ge=0.0, unit="s", doc="time of the step")

    def __call__(self, t):
        return np.where(_grid(t) >= self.start, self.amplitude, 0.0)

    def switching_times(self) -> tuple[float, ...]:
        return (self.start,)

    def describe(self, unit: str = "") -> str:
        return f"step to {self.amplitude:g}{_unit(unit)} at {self.start:g} s"


@dataclass(frozen=True, kw_only=True)
class Pulse(Schedule):
    """``amplitude`` for ``start <= t < start + duration``, 0 otherwise."""

    kind: ClassVar[str] = "pulse"
    piecewise_constant = True
    amplitude: float = param(doc="value during the pulse")
    start: float = param(0.0, ge=0.0, unit="s", doc="time the pulse begins")
    duration: float = param(gt=0.0, unit="s", doc="length of the pulse")

    def __call__(self, t):
        t = _grid(t)
        return np.where((t >= self.start) & (t < self.start + self.duration), self.amplitude, 0.0)

    def switching_times(self) -> tuple[float, ...]:
        return (self.start, self.start + self.duration)

    def describe(self, unit: str = "") -> str:
        return f"pulse of {self.amplitude:g}{_unit(unit)} from {self.start:g} s for {self.duration:g} s"


@dataclass(frozen=True, kw_only=True)
class Doublet(Schedule):
    """``+amplitude`` for the first half of ``duration`` from ``start``, ``-amplitude`` for the second."""

    kind: ClassVar[str] = "doublet"
    piecewise_constant = True
    amplitude: float = param(doc="value of the first half (the second half is its negative)")
    start: float = param(0.0, ge=0.0, unit="s", doc="time the doublet begins")
    duration: float = param(gt=0.0, unit="s", doc="length of both halves together")

    def __call__(self, t):
        t = _grid(t)
        middle, end = self.start + 0.5 * self.duration, self.start + self.duration
        first = (t >= self.start) & (t < middle)
        second = (t >= middle) & (t < end)
        return np.where(first, self.amplitude, 0.0) - np.where(second, self.amplitude, 0.0)

    def switching_times(self) -> tuple[float, ...]:
        return (self.start, self.start + 0.5 * self.duration, self.start + self.duration)

    def describe(self, unit: str = "") -> str:
        return f"doublet +-{self.amplitude:g}{_unit(unit)} from {self.start:g} s over {self.duration:g} s"


@dataclass(frozen=True, kw_only=True)
class Table(Schedule):
    """Linear interpolation between ``(t, value)`` points, held at the end values outside them."""

    kind: ClassVar[str] = "table"
    points: tuple[tuple[float, ...], ...] = param(doc="[[t, value], ...], t strictly increasing, in s")

    def check(self) -> None:
        if len(self.points) < 2:
            raise Invalid("points", f"needs at least 2 points [t, value], got {len(self.points)}")
        if len(self.points) > MAX_TABLE_POINTS:
            raise Invalid(
                "points",
                f"holds {len(self.points):,} points; at most {MAX_TABLE_POINTS:,} "
                "(the solver restarts at each)",
            )
        for i, point in enumerate(self.points):
            if len(point) != 2:
                raise Invalid(("points", str(i)), f"must be a pair [t, value], got {len(point)} numbers")
        times = [point[0] for point in self.points]
        if times[0] < 0:
            raise Invalid(("points", "0"), f"starts at t = {times[0]:g} s; times must be >= 0")
        for i in range(1, len(times)):
            if times[i] <= times[i - 1]:
                raise Invalid(
                    ("points", str(i)),
                    f"has t = {times[i]:g} s after t = {times[i - 1]:g} s; times must be strictly increasing",
                )

    def __post_init__(self) -> None:
        super().__post_init__()
        table = np.array(self.points, dtype=float)
        object.__setattr__(self, "_times", table[:, 0])
        object.__setattr__(self, "_values", table[:, 1])

    def __call__(self, t):
        return np.interp(_grid(t), self._times, self._values)

    def switching_times(self) -> tuple[float, ...]:
        return tuple(point[0] for point in self.points)

    def largest(self) -> tuple[tuple[str, ...], float]:
        k = int(np.argmax(np.abs(self._values)))
        return ("points", str(k)), float(self._values[k])

    def describe(self, unit: str = "") -> str:
        low, high = min(self._values), max(self._values)
        return (
            f"table of {len(self.points)} points from {self._times[0]:g} s to {self._times[-1]:g} s, "
            f"between {low:g} and {high:g}{_unit(unit)}"
        )


KINDS: dict[str, type[Schedule]] = {k.kind: k for k in (Constant, Step, Pulse, Doublet, Table)}


class Inputs(Record):
    """Base of a model's controls: a frozen record whose every field is a :class:`Schedule`.

    Called with a time (or an array of times) it returns the controls' values in field order;
    when every control is held constant that tuple is computed once, not on every call.
    """

    def __post_init__(self) -> None:
        super().__post_init__()
        held = all(isinstance(s, Constant) for s in self.schedules.values())
        values = tuple(s.value for s in self.schedules.values()) if held else None
        object.__setattr__(self, "_held", values)

    def __call__(self, t):
        """Every control at time(s) ``t``, in field order."""
        if self._held is not None:
            return self._held
        return tuple(s(t) for s in self.schedules.values())

    @property
    def schedules(self) -> dict[str, Schedule]:
        """Each control's schedule, by field name (the timeseries column of the control)."""
        return {name: getattr(self, name) for name in self.__dataclass_fields__}

    @property
    def piecewise_constant(self) -> bool:
        """Whether every control is constant between the switching times (none is a table)."""
        return all(s.piecewise_constant for s in self.schedules.values())

    def held_from(self, t: float) -> tuple[float, ...]:
        """Every control's value from ``t`` until the next switching time, in field order.

        Raises
        ------
        ValueError
            A control is not constant between its switching times (:attr:`piecewise_constant`).
        """
        if not self.piecewise_constant:
            raise ValueError("a control ramps between its switching times (a table)")
        return tuple(float(value) for value in self(float(t)))

    def history(self, t: np.ndarray) -> dict[str, np.ndarray]:
        """Each control sampled at the times ``t``, keyed by its name (the timeseries columns)."""
        return {name: np.broadcast_to(s(t), np.shape(t)) for name, s in self.schedules.items()}

    def switching_times(self) -> tuple[float, ...]:
        """Every time at which some control switches, sorted."""
        return tuple(sorted({t for s in self.schedules.values() for t in s.switching_times()}))

    @property
    def is_zero(self) -> bool:
        return all(s.is_zero for s in self.schedules.values())
