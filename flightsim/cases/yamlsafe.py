"""Read a YAML case file strictly: ``yaml.safe_load`` semantics with the YAML 1.1 traps closed.

What this adds to ``safe_load``:

* ``1e-8`` is a float (PyYAML's YAML 1.1 resolver wants a dot and reads it as a string);
* a duplicate key is an error, not a silent overwrite;
* explicit tags (``!!python/object``, ``!!binary``, ``!custom`` ...) are errors;
* aliases may not expand beyond :data:`MAX_NODES` nodes ("billion laughs") nor refer to
  themselves;
* empty files, files that are not UTF-8 text, text with control characters (NUL, ESC, ...; tab
  and newlines are fine) and files larger than :data:`MAX_BYTES` are errors; at most
  ``MAX_BYTES + 1`` bytes are ever read, so ``/dev/zero`` or a pipe that never ends is refused
  at once.

Every error is a :class:`~flightsim.errors.CaseError` whose message names the file.
"""

from __future__ import annotations

import re
from pathlib import Path

import yaml

from flightsim.errors import CaseError

MAX_BYTES = 1_000_000
MAX_NODES = 100_000

_STANDARD_TAGS = {
    f"tag:yaml.org,2002:{name}"
    for name in ("str", "int", "float", "bool", "null", "seq", "map", "merge", "timestamp")
}

# YAML 1.1 floats, plus the exponent-only form `1e-8` that PyYAML reads as a string.
_FLOAT = re.compile(
    r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
    |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
    |\.[0-9][0-9_]*(?:[eE][-+]?[0-9]+)?
    |[-+]?\.(?:inf|Inf|INF)
    |\.(?:nan|NaN|NAN))$""",
    re.X,
)


# Characters YAML does not allow in a stream (C0 controls but tab and newlines, DEL, C1, the
# surrogates, U+FFFE and U+FFFF): PyYAML's reader raises on them outside its own error types.
_CONTROL = re.compile(r"[\x00-\x08\x0b\x0c\x0e-\x1f\x7f-\x84\x86-\x9f\ud800-\udfff\ufffe\uffff]")


class _Loader(yaml.SafeLoader):
    """SafeLoader with the exponent-only float form resolved as a float."""


_Loader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT, list("-+0123456789."))


def _bad(source: str | Path, message: str) -> CaseError:
    """The CaseError of ``source`` (a file, or an option's value): ``source: message``."""
    return CaseError(message, file=str(source))


def read_yaml(path: str | Path) -> object:
    """Return the document in ``path`` as plain Python data (dict, list, str, float, ...).

    Raises
    ------
    CaseError
        The file cannot be read, is not valid YAML, is empty, or uses a forbidden construct.
    """
    path = Path(path)
    try:
        with path.open("rb") as handle:
            raw = handle.read(MAX_BYTES + 1)
    except IsADirectoryError:
        raise _bad(path, "is a folder, expected a YAML case file.") from None
    except OSError as err:
        raise _bad(path, f"cannot be read ({err.strerror or err}).") from err
    if len(raw) > MAX_BYTES:
        raise _bad(path, f"is over {MAX_BYTES:,} bytes; a case file may be {MAX_BYTES:,} at most.")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as err:
        raise _bad(path, f"is not UTF-8 text (byte {err.start}).") from err
    return parse_yaml(text, source=str(path))


def parse_yaml(text: str, source: str = "<string>") -> object:
    """Parse one YAML document from ``text``; ``source`` names it in error messages."""
    bad = _CONTROL.search(text)
    if bad:
        line = text.count("\n", 0, bad.start()) + 1
        raise _bad(
            source, f"holds the control character {bad.group()!r} (line {line}); a case file is plain text."
        )
    loader = _Loader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            raise _bad(source, "is empty, expected a mapping of case keys.")
        _check_nodes(node, source)
        return loader.construct_document(node)
    except yaml.MarkedYAMLError as err:
        mark = err.problem_mark or err.context_mark
        where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark else ""
        problem = err.problem or err.context or "unreadable"
        raise _bad(source, f"is not valid YAML: {problem}{where}.") from None
    except yaml.YAMLError as err:
        raise _bad(source, f"is not valid YAML: {err}.") from None
    except RecursionError:
        raise _bad(source, "is nested too deeply to be a case file.") from None
    except CaseError:
        raise
    except (ValueError, OverflowError) as err:
        # A scalar the resolver accepts but Python cannot convert: an integer of over 4,300
        # digits, a timestamp such as 2024-13-40.
        reason = "an integer of over 4,300 digits" if "digits" in str(err) else str(err)[:60]
        raise _bad(source, f"holds a value that cannot be read ({reason}).") from None
    finally:
        loader.dispose()


def _check_nodes(root: yaml.Node, source: str) -> None:
    """Refuse tags, duplicate keys, recursive aliases and alias expansion past MAX_NODES."""
    sizes: dict[int, int] = {}
    open_nodes: set[int] = set()

    def line(node: yaml.Node) -> int:
        return node.start_mark.line + 1

    def expanded_size(node: yaml.Node, path: str) -> int:
        key = id(node)
        if key in sizes:
            return sizes[key]
        if key in open_nodes:
            raise _bad(source, f"`{path}` refers to itself through an alias (line {line(node)}).")
        if node.tag not in _STANDARD_TAGS:
            raise _bad(
                source,
                f"`{path or '<top level>'}` carries the YAML tag "
                f"{node.tag.replace('tag:yaml.org,2002:', '!!')} "
                f"(line {line(node)}); tags are not allowed in case files.",
            )
        open_nodes.add(key)
        size = 1
        if isinstance(node, yaml.MappingNode):
            seen: dict[object, int] = {}
            for key_node, value_node in node.value:
                name = key_node.value if isinstance(key_node, yaml.ScalarNode) else "?"
                child = f"{path}.{name}" if path else str(name)
                if isinstance(key_node, yaml.ScalarNode) and key_node.tag != "tag:yaml.org,2002:merge":
                    if name in seen:
                        raise _bad(
                            source, f"duplicate key `{child}` (lines {seen[name]} and {line(key_node)})."
                        )
                    seen[name] = line(key_node)
                size += expanded_size(key_node, child) + expanded_size(value_node, child)
        elif isinstance(node, yaml.SequenceNode):
            for index, item in enumerate(node.value):
                size += expanded_size(item, f"{path}.{index}" if path else str(index))
        open_nodes.discard(key)
        if size > MAX_NODES:
            raise _bad(
                source,
                f"`{path or '<top level>'}` holds more than {MAX_NODES:,} nodes (an alias counted "
                "as what it expands to); a case file is far smaller.",
            )
        sizes[key] = size
        return size

    expanded_size(root, "")


def key_lines(path: str | Path) -> dict[str, int]:
    """The line (from 1) of every mapping key in the YAML file at ``path``, by dotted key.

    ``expect.t_touchdown_s`` is the line of the key ``t_touchdown_s`` under ``expect``, so
    a report can point at the line of a check. A file that cannot be read or parsed gives {}
    (:func:`read_yaml` is the one that says why).
    """
    try:
        node = yaml.compose(Path(path).read_text(encoding="utf-8"), Loader=_Loader)
    except (OSError, UnicodeDecodeError, yaml.YAMLError, RecursionError):
        return {}
    lines: dict[str, int] = {}
    stack = [(node, "")]
    while stack and len(lines) <= MAX_NODES:  # aliases cannot make this walk run away
        node, prefix = stack.pop()
        if isinstance(node, yaml.MappingNode):
            for key_node, value_node in node.value:
                if isinstance(key_node, yaml.ScalarNode):
                    dotted = f"{prefix}.{key_node.value}" if prefix else str(key_node.value)
                    lines.setdefault(dotted, key_node.start_mark.line + 1)
                    stack.append((value_node, dotted))
    return lines
