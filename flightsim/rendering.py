"""How figures are written: the file format, the resolution and a title in place of their own.

Checked when a :class:`Rendering` is made, so that a bad ``--title`` or ``dpi`` is refused before
a run rather than when its figures are saved. :mod:`flightsim.plots` draws the figures.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import PurePath

from flightsim.schema import is_number

FORMATS = ("png", "svg", "pdf")
"""The file formats figures are written in; PNG unless ``--format`` says otherwise."""


@dataclass(frozen=True)
class Rendering:
    """How figures are written: file ``format`` (png, svg or pdf), ``dpi``, and a ``title`` that
    replaces every figure's own (``None``: keep it)."""

    format: str = "png"
    dpi: int = 110
    title: str | None = None

    def __post_init__(self):
        if self.format not in FORMATS:
            raise ValueError(f"figure format must be one of {', '.join(FORMATS)}, got {self.format!r}")
        if not is_number(self.dpi):
            raise TypeError(f"dpi must be a number of dots per inch, 20 to 1200; got {self.dpi!r}")
        if not 20 <= self.dpi <= 1200:
            raise ValueError(f"dpi must be between 20 and 1200, got {self.dpi!r}")
        if self.title is not None:
            if not isinstance(self.title, str):
                raise TypeError(f"title must be a string, got {self.title!r}")
            _check_math_text(self.title)

    def file_name(self, name: str) -> str:
        """``trajectory.png`` written as this format: ``trajectory.svg``."""
        return str(PurePath(name).with_suffix("." + self.format))


def _check_math_text(text: str) -> None:
    """A ValueError, now, for the math text of ``text`` (between $ signs) that matplotlib could
    not draw when the figure is saved."""
    from matplotlib import cbook
    from matplotlib.mathtext import MathTextParser

    if not cbook.is_math_text(text):
        return
    try:
        MathTextParser("path").parse(text)
    except ValueError as err:
        detail = str(err).strip().splitlines()[-1].split(": ", 1)[-1].split("  (at char")[0]
        if detail.startswith("Expected"):  # pyparsing's list of everything it would have taken
            detail = detail[detail.rfind("found") :]
        raise ValueError(
            f"the title {text} holds math text matplotlib cannot draw ({detail}); write \\$ for a dollar sign"
        ) from None
