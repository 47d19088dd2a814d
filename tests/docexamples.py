"""The printed examples of the documentation: fenced blocks whose first line is ``$ flightsim ...``.

A block without a language tag whose first line starts with ``$ flightsim `` holds one or more
examples: each ``$ `` line is a command, the lines after it (up to the next ``$ `` line or the
end of the block) its printed output, stdout and stderr interleaved as a terminal shows them.
A line ``...`` stands for any run of lines (none included); a last line ``[exit N]`` gives a
non-zero exit code.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

ELLIPSIS = "..."
EXIT = re.compile(r"\[exit (\d+)\]")
FENCE = re.compile(r"^(`{3,})(.*)$")


@dataclass(frozen=True)
class Example:
    """One command of a page and what the page says it prints."""

    page: str  # the page's path relative to the repository, e.g. ``docs/glider.md``
    line: int  # the line number of the ``$`` line, from 1
    args: str  # the command line after ``$ flightsim ``
    output: tuple[str, ...]
    exit_code: int

    @property
    def id(self) -> str:
        return f"{self.page}:{self.line} flightsim {self.args}"


def fenced_blocks(text: str) -> list[tuple[int, str, list[str]]]:
    """``(line of the first content line, language tag, lines)`` of every fenced block."""
    blocks, lines, i = [], text.splitlines(), 0
    while i < len(lines):
        opening = FENCE.match(lines[i])
        if not opening:
            i += 1
            continue
        fence, tag = opening.group(1), opening.group(2).strip()
        body, j = [], i + 1
        while j < len(lines) and not lines[j].startswith(fence):
            body.append(lines[j])
            j += 1
        blocks.append((i + 2, tag, body))
        i = j + 1
    return blocks


def examples(path: Path, root: Path) -> list[Example]:
    """The examples on the page at ``path``."""
    found = []
    for first, tag, body in fenced_blocks(path.read_text(encoding="utf-8")):
        if tag or not body or not body[0].startswith("$ flightsim "):
            continue
        starts = [k for k, line in enumerate(body) if line.startswith("$ ")]
        for k, start in enumerate(starts):
            end = starts[k + 1] if k + 1 < len(starts) else len(body)
            output, code = list(body[start + 1 : end]), 0
            if output and EXIT.fullmatch(output[-1]):
                code = int(EXIT.fullmatch(output.pop()).group(1))
            args = body[start].removeprefix("$ flightsim ")
            found.append(Example(str(path.relative_to(root)), first + start, args, tuple(output), code))
    return found


def matches(expected: tuple[str, ...] | list[str], got: list[str]) -> bool:
    """Whether ``got`` is ``expected``, each ``...`` line of it standing for any run of lines."""
    if not expected:
        return not got
    head, *rest = expected
    if head == ELLIPSIS:
        return any(matches(rest, got[k:]) for k in range(len(got) + 1))
    return bool(got) and got[0] == head and matches(rest, got[1:])
