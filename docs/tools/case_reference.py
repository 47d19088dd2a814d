"""The generated reference of every case-file key, from the records' ``param`` metadata.

:func:`render` turns ``(model_name, case_class)`` pairs into Markdown: one table a section, a
row a key, with its type (from :func:`typing.get_type_hints`), default (the field's default,
or the value the enclosing section's default holds), unit, bounds and description (the
``metadata`` that :func:`flightsim.schema.param` attaches). A dataclass whose fields all carry
that metadata is a section of its own; a type with a reader (``flightsim.schema.reader_of``) is written in
its own form (a schedule, a polynomial, ...) and gets a short name linking to the prose
section of ``docs/case-files.md`` that explains the form.

``python docs/tools/case_reference.py`` rewrites the generated block of ``docs/case-files.md``;
``--check`` only says whether it is up to date (exit 1 if not).
"""

from __future__ import annotations

import dataclasses
import sys
import types
import typing
from collections.abc import Iterable
from pathlib import Path
from typing import Any, Literal, Union

from flightsim.schema import reader_of

BEGIN = "<!-- BEGIN GENERATED CASE REFERENCE -->"
END = "<!-- END GENERATED CASE REFERENCE -->"
PAGE = Path(__file__).resolve().parents[1] / "case-files.md"

# Types written in their own form: the short name in the table, and the prose section
# (an anchor of docs/case-files.md) that explains the form. Unlisted ones: their class name.
FORMS: dict[str, tuple[str, str]] = {
    "Schedule": ("schedule", "#input-schedules"),
    "Polynomial": ("polynomial", "#polynomials"),
    "Sweep": ("sweep", "#sweep"),
    "Dispersion": ("dispersion", "#dispersion"),
    "Expectations": ("checks", "#expect"),
}
_BOUNDS = {"gt": ">", "ge": ">=", "lt": "<", "le": "<="}
_NAMES = {bool: "boolean", int: "integer", float: "number", str: "string"}


def render(case_types: Iterable[tuple[str, type]]) -> str:
    """The reference of every key of the given case classes, as Markdown."""
    parts = []
    for model, cls in case_types:
        parts.append(f"### `model: {model}`\n")
        parts.extend(_sections(cls, (), None))
    return "\n".join(parts)


def _sections(cls: type, path: tuple[str, ...], instance: object, meta: dict | None = None) -> list[str]:
    """The table of ``cls`` at dotted ``path``, then those of its nested sections; ``meta`` is
    the metadata of the field holding the section (its description and unit)."""
    hints = typing.get_type_hints(cls)
    rows, nested = [], []
    for f in dataclasses.fields(cls):
        if not f.init:
            continue
        kind = hints[f.name]
        default = _default(f, instance)
        if not path and _selects_model(kind):
            default = dataclasses.MISSING  # `model`: the one key a case file must give
        section = _section_type(kind)
        info = _metadata(cls, f.name)
        if section is not None:
            nested.extend(_sections(section, (*path, f.name), default, info))
            continue
        rows.append(
            "| `{}` | {} | {} | {} | {} | {} |".format(
                f.name,
                _type(kind),
                _value(default),
                info.get("unit", ""),
                ", ".join(f"{_BOUNDS[b]} {v:g}" for b, v in info.get("bounds", {}).items()),
                _doc(kind, info, top=not path),
            )
        )
    table = []
    if rows:
        about = (meta or {}).get("doc", "")
        if about and (meta or {}).get("unit"):
            about += f" (in {meta['unit']})"
        table = [
            f"#### `{'.'.join(path)}`\n" if path else "#### top level\n",
            *([f"{about[0].upper()}{about[1:]}.\n"] if about else []),
            "| key | type | default | unit | bounds | description |",
            "|---|---|---|---|---|---|",
            *rows,
            "",
        ]
    return ["\n".join(table), *nested] if table else nested


def _metadata(cls: type, name: str) -> dict:
    """``param``'s metadata of field ``name``, from the nearest class that declares it with some
    (a subclass may redeclare a field only to change its default)."""
    for base in cls.__mro__:
        f = getattr(base, "__dataclass_fields__", {}).get(name)
        if f is not None and "doc" in f.metadata:
            return dict(f.metadata)
    return {}


def _default(f: dataclasses.Field, instance: object) -> object:
    if instance is not None:
        return getattr(instance, f.name)
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:
        return f.default_factory()
    return dataclasses.MISSING


def _section_type(kind: Any) -> type | None:
    """The record class of a section: a dataclass whose init fields all come from ``param``."""
    if not (isinstance(kind, type) and dataclasses.is_dataclass(kind)):
        return None
    init = [f for f in dataclasses.fields(kind) if f.init]
    if init and all("doc" in f.metadata for f in init):
        return kind
    return None


def _type(kind: Any) -> str:
    origin = typing.get_origin(kind)
    if origin in (Union, types.UnionType):
        args = typing.get_args(kind)
        text = " or ".join(_type(a) for a in args if a is not type(None))
        return text + (" or null" if type(None) in args else "")
    if origin is Literal:
        return " or ".join(f"`{c}`" for c in typing.get_args(kind))
    if origin is tuple:
        item = typing.get_args(kind)[0]
        return f"list of {_type(item)}"
    if origin is dict:
        return "mapping"
    if isinstance(kind, type) and reader_of(kind) is not None:
        name, anchor = FORMS.get(kind.__name__, (kind.__name__.lower(), ""))
        return f"[{name}]({anchor})" if anchor else name
    return _NAMES.get(kind, getattr(kind, "__name__", str(kind)))


def _selects_model(kind: Any) -> bool:
    """A top-level key of one literal value: ``model``."""
    return typing.get_origin(kind) is Literal and len(typing.get_args(kind)) == 1


def _doc(kind: Any, meta: dict, top: bool) -> str:
    doc = meta.get("doc", "")
    if not doc and top and _selects_model(kind):
        return "required: selects the model"
    return doc.replace("|", "\\|")


def _value(value: object) -> str:
    """A default as it would be written in YAML (empty when the key has none and is required)."""
    if value is dataclasses.MISSING:
        return "(required)"
    from flightsim.schema import to_plain

    plain = to_plain(value)
    if isinstance(plain, dict) and plain.get("kind") == "constant":
        plain = plain["value"]  # a held schedule is written as its number
    text = _yaml(plain)
    return f"`{text}`".replace("|", "\\|")


def _yaml(plain: object) -> str:
    if plain is None:
        return "null"
    if isinstance(plain, bool):
        return "true" if plain else "false"
    if isinstance(plain, float):
        return f"{plain:g}"
    if isinstance(plain, str):
        return plain if plain else "''"
    if isinstance(plain, list | tuple):
        return "[" + ", ".join(_yaml(v) for v in plain) + "]"
    if isinstance(plain, dict):
        return "{" + ", ".join(f"{k}: {_yaml(v)}" for k, v in plain.items()) + "}"
    return str(plain)


def replace_block(page: str, generated: str) -> str:
    """``page`` with the text between the markers replaced by ``generated``."""
    head, begin, rest = page.partition(BEGIN)
    _, end, tail = rest.partition(END)
    if not begin or not end:
        raise ValueError(f"the page lacks the markers {BEGIN} ... {END}")
    return f"{head}{BEGIN}\n\n{generated.rstrip()}\n\n{END}{tail}"


def main(argv: list[str] | None = None) -> int:
    """Rewrite the generated block of ``docs/case-files.md`` (``--check``: only compare)."""
    from flightsim import models

    args = sys.argv[1:] if argv is None else argv
    text = PAGE.read_text(encoding="utf-8")
    updated = replace_block(text, render((name, m.case) for name, m in models.all_models().items()))
    if "--check" in args:
        if updated != text:
            print(f"{PAGE} is out of date; run python docs/tools/case_reference.py", file=sys.stderr)
            return 1
        return 0
    if updated != text:
        PAGE.write_text(updated, encoding="utf-8")
        print(f"rewrote the case reference in {PAGE}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
