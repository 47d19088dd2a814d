"""Validated, frozen dataclasses built from plain mappings, each error naming its dotted key.

A case section is a frozen dataclass deriving from :class:`Record`, its fields declared with
:func:`param` (bounds, unit, one-line doc). :func:`build` turns a mapping read from YAML into
such a record: it checks types from the annotations (a bool is not a number, numbers are
finite), refuses unknown keys with the nearest valid one as a hint, fills missing keys from the
field's default, and reports the first problem as an :class:`Invalid` carrying the key path.
Bounds and cross-field checks live on the record itself, so a record built in Python is
checked exactly like one read from a file.

A type whose YAML form is not a mapping of its fields (a schedule written as a number, a
polynomial as a list of factors) gets a reader: a function ``reader(cls, value, path)`` registered
with :func:`reads` by the case-file layer, so that the records themselves stay plain data.
Case-file types of that layer may instead define ``from_yaml(value, path)`` themselves.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import numbers
import types
import typing
from collections.abc import Callable, Mapping
from dataclasses import MISSING, fields
from typing import Any, Literal, Union, get_args, get_origin

from flightsim.errors import CaseError

_BOUNDS = {"gt": ">", "ge": ">=", "lt": "<", "le": "<="}

Reader = Callable[[type, object, tuple[str, ...]], Any]
READERS: dict[type, Reader] = {}
WANTS_DEFAULT: set[Reader] = set()
"""Readers of the types whose YAML form is not a mapping of their fields (see :func:`reads`)."""


def reads(kind: type, *, with_default: bool = False) -> Callable[[Reader], Reader]:
    """Register the decorated ``reader(cls, value, path)`` as the way ``kind`` and its subclasses are read.

    ``cls`` is the annotated type being read (``kind`` or a subclass), ``value`` the data read
    from YAML and ``path`` its key path; the reader returns an instance or raises
    :class:`Invalid`. With ``with_default`` it is called ``reader(cls, value, path, default)``,
    ``default`` the field's default (the record that keys missing from ``value`` come from).
    """

    def register(reader: Reader) -> Reader:
        READERS[kind] = reader
        if with_default:
            WANTS_DEFAULT.add(reader)
        return reader

    return register


def reader_of(kind: Any) -> Reader | None:
    """The reader of ``kind`` (registered, or its ``from_yaml``), or None for a plain record."""
    if isinstance(kind, type):
        for base in kind.__mro__:
            if base in READERS:
                return READERS[base]
        if hasattr(kind, "from_yaml"):
            return lambda cls, value, path: cls.from_yaml(value, path)
    return None


class Invalid(CaseError):
    """A value is wrong: ``path`` is the dotted key (a tuple of parts), ``text`` what is wrong."""

    def __init__(self, path: tuple[str, ...] | str, text: str):
        self.path = (path,) if isinstance(path, str) else tuple(path)
        self.text = text
        key = ".".join(self.path)
        super().__init__(f"`{key}` {text}" if self.path else text, key=key or None)

    def under(self, *prefix: str) -> Invalid:
        """The same error one level deeper in the tree."""
        return Invalid((*prefix, *self.path), self.text)


def param(
    default: Any = MISSING,
    *,
    factory: Any = MISSING,
    unit: str = "",
    doc: str = "",
    gt: float | None = None,
    ge: float | None = None,
    lt: float | None = None,
    le: float | None = None,
) -> Any:
    """A dataclass field with bounds, a unit and a one-line description."""
    bounds = {name: value for name, value in zip(_BOUNDS, (gt, ge, lt, le), strict=True) if value is not None}
    return dataclasses.field(
        default=default,
        default_factory=factory,
        metadata={"unit": unit, "doc": doc, "bounds": bounds},
    )


class Record:
    """Base of the case sections: checks each field's bounds, then :meth:`check`."""

    def __post_init__(self) -> None:
        for f in fields(self):  # type: ignore[arg-type]
            value = getattr(self, f.name)
            for name, limit in f.metadata.get("bounds", {}).items():
                if value is not None and not _within(value, name, limit):
                    raise Invalid(f.name, f"must be {_BOUNDS[name]} {limit:g}, got {value:g}")
        self.check()

    def check(self) -> None:
        """Cross-field checks; raise :class:`Invalid` with the key path relative to this record."""


def _within(value: float, bound: str, limit: float) -> bool:
    return {
        "gt": value > limit,
        "ge": value >= limit,
        "lt": value < limit,
        "le": value <= limit,
    }[bound]


def build(cls: type, data: object, path: tuple[str, ...] = (), base: object = None) -> Any:
    """Build record class ``cls`` from mapping ``data``.

    Keys missing from ``data`` take their value from ``base`` (an instance of ``cls``) when
    given, else from the field's default.

    Raises
    ------
    Invalid
        With the full key path of the first problem.
    """
    if not isinstance(data, Mapping):
        raise Invalid(path, f"must be a mapping of keys, got {describe(data)}")
    known = {f.name: f for f in fields(cls)}
    for key in data:
        if not isinstance(key, str):
            raise Invalid(path, f"has the key {key!r}; keys must be strings")
        if key not in known:
            raise Invalid((*path, key), f"is not a known key{suggest(key, known, path)}")
    hints = typing.get_type_hints(cls)
    values = {}
    for name, f in known.items():
        if not f.init:
            continue
        if name in data:
            default = _default(f) if base is None else getattr(base, name)
            values[name] = convert(hints[name], data[name], (*path, name), default)
        elif base is not None:
            values[name] = getattr(base, name)
        elif f.default is MISSING and f.default_factory is MISSING:
            raise Invalid((*path, name), "is missing")
    try:
        return cls(**values)
    except Invalid as err:
        raise err.under(*path) from None


def _default(f: dataclasses.Field) -> object:
    if f.default is not MISSING:
        return f.default
    if f.default_factory is not MISSING:
        return f.default_factory()
    return None


def convert(kind: Any, value: object, path: tuple[str, ...], default: object = None) -> Any:
    """Check ``value`` against annotation ``kind`` and return it in that type."""
    origin = get_origin(kind)
    if origin in (Union, types.UnionType):
        options = [a for a in get_args(kind) if a is not type(None)]
        if value is None and len(options) < len(get_args(kind)):
            return None
        errors = []
        for option in options:
            try:
                return convert(option, value, path, default)
            except Invalid as err:
                errors.append(err)
        if len(errors) == 1:
            raise errors[0]
        raise Invalid(path, f"must be {expected(kind)}, got {describe(value)}")
    reader = reader_of(kind)
    if reader is not None:
        return reader(kind, value, path, default) if reader in WANTS_DEFAULT else reader(kind, value, path)
    if isinstance(value, str) and type(value) is not str:
        value = str(value)  # numpy's strings (np.str_) as Python's
    if origin is Literal:
        choices = get_args(kind)
        if type(value) is type(choices[0]) and value in choices:  # the type first: an array has no truth
            return value
        hint = suggest(value, choices) if isinstance(value, str) else ""
        raise Invalid(path, f"must be {expected(kind)}, got {describe(value)}{hint}")
    if origin is tuple:
        if not isinstance(value, list | tuple):
            raise Invalid(path, f"must be a list, got {describe(value)}")
        item = get_args(kind)[0]
        return tuple(convert(item, v, (*path, str(i))) for i, v in enumerate(value))
    if origin is dict:
        if not isinstance(value, Mapping):
            raise Invalid(path, f"must be a mapping, got {describe(value)}")
        key_kind, item = get_args(kind)
        return {convert(key_kind, k, path): convert(item, v, (*path, str(k))) for k, v in value.items()}
    if isinstance(kind, type) and dataclasses.is_dataclass(kind):
        return build(kind, value, path, base=default if isinstance(default, kind) else None)
    if kind is bool:
        if is_bool(value):
            return bool(value)
    elif kind is int:
        if isinstance(value, numbers.Integral) and is_number(value):
            return int(value)
        if is_number(value) and _whole(value):
            return int(value)
    elif kind is float:
        if is_number(value):
            try:
                number = float(value)
            except OverflowError:
                raise Invalid(path, f"must be a finite number, got {describe(value)}") from None
            if not math.isfinite(number):
                raise Invalid(path, f"must be a finite number, got {value}")
            return number
    elif kind is str:
        if isinstance(value, str):
            return value
    elif kind is Any:
        return value
    else:  # pragma: no cover - a schema mistake, not a user's
        raise TypeError(f"unsupported annotation {kind!r} at {'.'.join(path)}")
    raise Invalid(path, f"must be {expected(kind)}, got {describe(value)}")


def is_number(value: object) -> bool:
    """Whether ``value`` is a real number, Python's or numpy's: not a bool, nor one of numpy's
    time spans (which numpy counts among its integers), nor an array."""
    return (
        isinstance(value, numbers.Real)
        and not isinstance(value, bool)
        and _numpy_kind(value) in (None, "i", "u", "f")
    )


def is_bool(value: object) -> bool:
    """Whether ``value`` is True or False, Python's or numpy's (not an array of them)."""
    return isinstance(value, bool) or _numpy_kind(value) == "b"


def _numpy_kind(value: object) -> str | None:
    """The kind letter of a numpy scalar's dtype (``b``ool, ``i``nt, ``u``int, ``f``loat, ...);
    None for anything else, an array among them (numpy is not imported to tell)."""
    kind = type(value)
    if kind.__module__ != "numpy" or kind.__name__ == "ndarray":
        return None
    return getattr(getattr(value, "dtype", None), "kind", None)


def _whole(value) -> bool:
    """Whether the number ``value`` is a whole one (and finite)."""
    try:
        number = float(value)
    except OverflowError:  # a Fraction beyond the floats
        return False
    return math.isfinite(number) and number.is_integer()


def expected(kind: Any) -> str:
    """How an annotation reads in an error message."""
    origin = get_origin(kind)
    if origin in (Union, types.UnionType):
        parts = [expected(a) for a in get_args(kind) if a is not type(None)]
        return " or ".join(parts) + (" or null" if type(None) in get_args(kind) else "")
    if origin is Literal:
        return "one of " + ", ".join(repr(c) for c in get_args(kind))
    if origin is tuple:
        return "a list"
    if origin is dict or (isinstance(kind, type) and dataclasses.is_dataclass(kind)):
        return "a mapping"
    return {
        bool: "true or false",
        int: "a whole number",
        float: "a number",
        str: "a string",
    }.get(kind, getattr(kind, "__name__", str(kind)))


SHORT = 60
"""Characters of a value an error message echoes at most."""


def describe(value: object) -> str:
    """A short, user-facing description of a value read from YAML (at most :data:`SHORT` of it)."""
    if value is None:
        return "null"
    if is_bool(value):
        return "true" if value else "false"
    if isinstance(value, str):
        if len(value) > SHORT:
            return f"the string {value[:SHORT]!r}... ({len(value):,} characters)"
        return f"the string {value!r}"
    if isinstance(value, int) and value.bit_length() > 4 * SHORT:
        return f"an integer of about {round(value.bit_length() * math.log10(2)):,} digits"
    if is_number(value):
        return str(value)  # numpy's numbers too, without numpy's repr (np.float64(1.0))
    if isinstance(value, Mapping):
        return "a mapping"
    if isinstance(value, list | tuple):
        return "a list"
    return f"a {type(value).__name__}"


def suggest(word: str, options: typing.Iterable[object], path: tuple[str, ...] = ()) -> str:
    """'; did you mean `x`?' for the nearest option, else the list of options (under ``path``)."""
    names = [str(o) for o in options]
    close = difflib.get_close_matches(str(word), names, n=1, cutoff=0.6)
    prefix = "".join(f"{p}." for p in path)
    if close:
        return f"; did you mean `{prefix}{close[0]}`?"
    return "; expected one of " + ", ".join(f"`{n}`" for n in names)


def sentence(text: str) -> str:
    """``text`` ending in a full stop (unless it ends in other punctuation already)."""
    return text if text.endswith((".", "?", "!")) else text + "."


def to_plain(record: object) -> Any:
    """Nested plain data (dicts, lists, numbers, strings) for JSON."""
    if hasattr(record, "to_plain"):
        return record.to_plain()
    if dataclasses.is_dataclass(record) and not isinstance(record, type):
        return {f.name: to_plain(getattr(record, f.name)) for f in fields(record)}
    if isinstance(record, Mapping):
        return {str(k): to_plain(v) for k, v in record.items()}
    if isinstance(record, list | tuple):
        return [to_plain(v) for v in record]
    return record
