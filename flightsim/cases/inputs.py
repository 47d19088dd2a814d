"""How control schedules and a model's controls are written in a case file.

A schedule is a number (held constant) or a mapping with a ``kind`` and that kind's fields
(:mod:`flightsim.schedules` lists them); a model's controls (an
:class:`~flightsim.schedules.Inputs` record) are a mapping of control names to schedules, or
null for none. Readers registered here turn those forms into the records.
"""

from __future__ import annotations

from collections.abc import Mapping

from flightsim.schedules import KINDS, Constant, Inputs, Schedule
from flightsim.schema import Invalid, build, convert, describe, reads, suggest


@reads(Schedule)
def schedule(cls: type, value: object, path: tuple[str, ...]) -> Schedule:
    """A schedule from a number or a ``{kind: ...}`` mapping."""
    if isinstance(value, int | float) and not isinstance(value, bool):
        return Constant(value=convert(float, value, path))
    if not isinstance(value, Mapping):
        raise Invalid(
            path,
            f"must be a number (held constant) or a mapping with a `kind` "
            f"({', '.join(KINDS)}), got {describe(value)}",
        )
    if "kind" not in value:
        raise Invalid(path, f"needs a `kind`: one of {', '.join(KINDS)}")
    kind = value["kind"]
    if not isinstance(kind, str) or kind not in KINDS:
        hint = suggest(kind, KINDS) if isinstance(kind, str) else f"; expected one of {', '.join(KINDS)}"
        raise Invalid((*path, "kind"), f"is {describe(kind)}, not a schedule kind{hint}")
    return build(KINDS[kind], {k: v for k, v in value.items() if k != "kind"}, path)


@reads(Inputs)
def controls(cls: type, value: object, path: tuple[str, ...], aliases: Mapping[str, str] | None = None):
    """``cls`` (a model's controls) from a mapping of control names to schedules, or null.

    ``aliases`` maps other names of a control (the source's, say) to flightsim's: such a key
    is refused with the name to use.
    """
    if value is None:
        return cls()
    if not isinstance(value, Mapping):
        raise Invalid(path, f"must be a mapping of controls to schedules, got {describe(value)}")
    for key in value:
        ours = (aliases or {}).get(str(key).lower())
        if ours is not None:
            raise Invalid((*path, str(key)), f"is the source's name; flightsim calls this control `{ours}`")
    return build(cls, value, path)
