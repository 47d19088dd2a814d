"""Figures: the drawing primitives every model uses, and the figures of sweeps and dispersions.

Figures are :class:`matplotlib.figure.Figure` objects built without pyplot and saved by the
caller, so importing flightsim never touches the user's backend or pyplot's figure list. The
core is :func:`panels`: N stacked axes, each drawing named series with unit labels; a model's
own figures (``flightsim/models/<name>/figures.py``) only choose what goes on which panel and
what to mark. :func:`figures` gives the figures of any study.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import ScalarFormatter

from flightsim.rendering import Rendering

SEA = "#4a90c2"
LAND = "#8c6d46"
ROCK = "#9a9a9a"
MARK = "#c0392b"


@dataclass(frozen=True)
class Series:
    """One line: y against the panel's x, with a legend label and matplotlib style keywords."""

    y: np.ndarray
    label: str | None = None
    x: np.ndarray | None = None
    style: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Panel:
    """One axes: its series, y label (with unit) and optional marked instants ``(x, text)``."""

    series: Sequence[Series]
    ylabel: str
    marks: Sequence[tuple[float, str]] = ()


MARK_STYLES = ("--", "-.", ":", (0, (5, 1, 1, 1, 1, 1)))
"""Line styles of the marked instants of one panel, in order: each its own, told apart in the legend."""

MARGINS_IN = {"left": 1.05, "right": 0.3, "bottom": 0.6, "top": 0.6, "gap": 0.3}
"""Figure margins in inches: room for 7-digit tick labels, an axis label and a title."""


class Thousands(ScalarFormatter):
    """Plain tick labels, never an offset or a ``1e6`` multiplier, with thousands separators from
    1,000 up as the answers write numbers (``5,000``, ``25,000``, ``-492,443``); smaller numbers
    as matplotlib writes them."""

    def __init__(self):
        super().__init__(useOffset=False, useMathText=False)
        self.set_scientific(False)

    def __call__(self, x, pos=None) -> str:
        text = super().__call__(x, pos)
        if abs(x) < 1e3:
            return text
        whole, dot, fraction = text.partition(".")
        return re.sub(r"(\d)(?=(\d{3})+$)", r"\1,", whole) + dot + fraction


def tidy(figure: Figure) -> Figure:
    """The rules every figure keeps: linear axes get :class:`Thousands` tick labels."""
    for ax in figure.axes:
        for axis, scale in ((ax.xaxis, ax.get_xscale()), (ax.yaxis, ax.get_yscale())):
            if scale == "linear":
                axis.set_major_formatter(Thousands())
    return figure


def render(draw: Callable[[], Figure], rendering: Rendering | None = None) -> Figure:
    """Draw a figure, keep the rules of :func:`tidy`, and set ``rendering.title`` if given."""
    rendering = rendering or Rendering()
    figure = tidy(draw())
    if rendering.title is not None:
        retitle(figure, rendering.title)
    figure.set_dpi(rendering.dpi)
    return figure


def retitle(figure: Figure, title: str) -> None:
    """Replace the figure's title: its suptitle if it has one, else its first axes' title."""
    if figure._suptitle is not None:
        figure.suptitle(title)
    else:
        figure.axes[0].set_title(title)


LEGEND_ROW_IN = 0.19
"""Height of one row of a legend at font size 8, in inches."""


def figure_with_axes(
    width: float,
    height: float,
    rows: int = 1,
    *,
    sharex: bool = True,
    gap: float | None = None,
    legend_rows: int = 0,
    right: float | None = None,
) -> tuple[Figure, list]:
    """A figure of ``rows`` stacked axes with fixed margins in inches.

    Fixed margins rather than matplotlib's constrained layout, which costs some 60 ms a figure:
    every figure here is a column of panels with its legend inside the axes, or below them in
    ``legend_rows`` rows (see :func:`legend_below`), the figure that much taller, or to their
    right in a ``right`` margin of that many inches.
    """
    m = {**MARGINS_IN, **({} if gap is None else {"gap": gap}), **({} if right is None else {"right": right})}
    below = LEGEND_ROW_IN * legend_rows + (0.2 if legend_rows else 0.0)
    m["bottom"] += below
    height += below
    figure = Figure(figsize=(width, height))
    axes = figure.subplots(rows, 1, sharex=sharex, squeeze=False)[:, 0]
    axes_height = (height - m["bottom"] - m["top"] - m["gap"] * (rows - 1)) / rows
    figure.subplots_adjust(
        left=m["left"] / width,
        right=1 - m["right"] / width,
        bottom=m["bottom"] / height,
        top=1 - m["top"] / height,
        hspace=m["gap"] / axes_height,
    )
    return figure, list(axes)


def legend_below(figure: Figure, ax, columns: int = 1) -> None:
    """One legend of every axes' labelled artists, held by ``ax``, under the bottom x axis label
    where it covers no data (room made by :func:`figure_with_axes`'s ``legend_rows``)."""
    handles, labels = [], []
    for each in figure.axes:
        for handle, text in zip(*each.get_legend_handles_labels(), strict=True):
            if text not in labels:  # a curve drawn on two panels is named once
                handles.append(handle)
                labels.append(text)
    ax.legend(
        handles,
        labels,
        loc="lower center",
        bbox_to_anchor=(0.5, 0.1 / figure.get_figheight()),
        bbox_transform=figure.transFigure,
        ncols=columns,
        fontsize=8,
        frameon=False,
    )


def panels(
    x: np.ndarray,
    rows: Sequence[Panel],
    *,
    xlabel: str,
    title: str,
    width: float = 8.0,
    height: float | None = None,
    legend_rows: int = 0,
    sharex: bool = True,
) -> Figure:
    """A figure of ``len(rows)`` stacked panels sharing ``x`` (and its axis, unless ``sharex``
    is False: then each panel has its own x limits and x label).

    Each panel has its legend inside, or, with ``legend_rows``, room for one legend below
    (:func:`legend_below`).
    """
    figure, axes = figure_with_axes(
        width,
        height or 1.2 + 2.5 * len(rows),
        len(rows),
        legend_rows=legend_rows,
        sharex=sharex,
        gap=None if sharex else MARGINS_IN["gap"] + 0.45,
    )
    for ax, row in zip(axes, rows, strict=True):
        for s in row.series:
            ax.plot(x if s.x is None else s.x, s.y, label=s.label, **s.style)
        for (at, text), style in zip(row.marks, MARK_STYLES, strict=False):
            # In the legend, not written along the line: a rotated label sits on the curves.
            ax.axvline(at, color=MARK, linewidth=0.9, label=text, linestyle=style)
        ax.set_ylabel(row.ylabel)
        ax.grid(True, alpha=0.4)
        if (any(s.label for s in row.series) or row.marks) and not legend_rows:
            ax.legend(fontsize=8, loc="best")
    for ax in axes if not sharex else axes[-1:]:
        ax.set_xlabel(xlabel)
    figure.suptitle(title)
    return figure


_UNITS = {
    "ft": "ft",
    "s": "s",
    "ftps": "ft/s",
    "rad": "rad",
    "radps": "rad/s",
    "deg": "deg",
    "pct": "%",
    "db": "dB",
    "lb": "lb",
}


def label(name: str, states=()) -> str:
    """Axis label of a column name, in words with its symbol and unit.

    A name that is (or ends in) the column of one of ``states`` (a model's named results and
    states, :func:`_states`) takes its label: ``x_touchdown_ft`` -> ``touchdown range x [ft]``,
    ``final_y_ft`` -> ``final lateral displacement y [ft]``, ``initial.h_ft`` -> ``initial
    altitude h [ft]``. Any other is spelt out from the name, its suffix read as the unit
    (``x_touchdown_ft`` -> ``x touchdown [ft]``): a name a model should add to its table.
    """
    name = name.replace(".", "_")
    for state in states:
        if name == state.column or name.endswith("_" + state.column):
            prefix = name.removesuffix(state.column).replace("_", " ")
            return f"{prefix}{state.printed} [{state.unit}]"
    stem, _, suffix = name.rpartition("_")
    if stem and suffix in _UNITS:
        return f"{stem.replace('_', ' ')} [{_UNITS[suffix]}]"
    return f"{name.replace('_', ' ')} [-]"


def sweep_line(
    x: np.ndarray, y: np.ndarray, *, xname: str, yname: str, marks=(), title: str, states=()
) -> Figure:
    """A swept result against the swept value; ``marks`` are ``(y, text)`` horizontal references."""
    figure, (ax,) = figure_with_axes(8.0, 4.6)
    ax.plot(x, y, color="C0", marker="." if x.size <= 60 else None)
    for at, text in marks:
        ax.axhline(at, color=LAND, linestyle=":", label=text)
    ax.set_xlabel(label(xname, states))
    ax.set_ylabel(label(yname, states))
    ax.grid(True, alpha=0.4)
    if marks:
        ax.legend(fontsize=8)
    ax.set_title(title)
    return figure


def sweep_heatmap(
    x: np.ndarray,
    y: np.ndarray,
    z: np.ndarray,
    *,
    xname: str,
    yname: str,
    zname: str,
    title: str,
    states=(),
    limit: tuple[float, str] | None = None,
    nominal: tuple[float, float] | None = None,
) -> Figure:
    """A result over a grid of two swept values (``z`` of shape ``(len(x), len(y))``).

    ``limit`` ``(value, text)`` is drawn as the contour where the result equals it (the
    question the grid answers: where does the land come within reach?), ``nominal`` as a
    marker at the case's own values (none if either is NaN: the case has no value of its own).
    """
    figure = Figure(figsize=(8.0, 6.2), layout="constrained")
    ax = figure.subplots()
    mesh = ax.pcolormesh(x, y, z.T, shading="nearest", cmap="viridis")
    figure.colorbar(mesh, ax=ax, label=label(zname, states))
    if limit is not None and np.nanmin(z) < limit[0] < np.nanmax(z):
        ax.contour(x, y, z.T, levels=[limit[0]], colors="black", linewidths=1.8)
        ax.plot([], [], color="black", linewidth=1.8, label=limit[1])  # the contour's legend entry
    if nominal is not None and np.all(np.isfinite(nominal)):
        ax.plot(*nominal, "X", color=MARK, markersize=9, linestyle="none", label="the case's own values")
    ax.set_xlabel(label(xname, states))
    ax.set_ylabel(label(yname, states))
    if ax.get_legend_handles_labels()[1]:
        ax.legend(fontsize=8, loc="lower center", bbox_to_anchor=(0.5, 1.0), ncols=2, frameon=False)
        ax.set_title(title, pad=26)
    else:
        ax.set_title(title)
    return figure


def histograms(
    columns: dict[str, np.ndarray], *, title: str, bins: int = 40, states=(), limits=None
) -> Figure:
    """One histogram per result, with its 5th, 50th and 95th percentiles drawn, and the value
    it is judged against where ``limits`` (result name to ``(value, text)``) gives one."""
    # Each panel has its own x label: a wider gap between them.
    figure, axes = figure_with_axes(
        8.0, 1.2 + 3.0 * len(columns), len(columns), sharex=False, gap=0.75, right=1.9
    )
    for ax, (name, values) in zip(axes, columns.items(), strict=True):
        valid = values[~np.isnan(values)]
        ax.hist(valid, bins=bins, color="C0", alpha=0.8)
        unit = label(name, states).rpartition(" [")[2].rstrip("]")
        unit = "" if unit == "-" else " " + unit
        if valid.size:
            marks = np.percentile(valid, (5, 50, 95))
            for p, at, text, style in zip((5, 50, 95), marks, _alike(marks), (":", "--", ":"), strict=True):
                text = f"p{p} = {text}{unit}".replace("-", "\N{MINUS SIGN}")
                ax.axvline(at, color=MARK, linestyle=style, linewidth=1.0, label=text)
            if name in (limits or {}):
                value, text = limits[name]
                ax.axvline(value, color=LAND, linewidth=2.0, label=text)
            ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
        ax.set_xlabel(label(name, states))
        ax.set_ylabel("number of draws [-]")
        ax.grid(True, alpha=0.4)
    figure.suptitle(title)
    return figure


def _alike(values: np.ndarray) -> list[str]:
    """``values`` written with the same decimals, enough for three digits of their spread
    (``481.8``, ``513.8``, ``543.9``: not ``481.794`` beside ``543.85``); six significant
    digits each where they do not differ."""
    spread = float(np.ptp(values))
    if not (np.isfinite(spread) and spread > 0):
        return [f"{v:,.6g}" for v in values]
    decimals = min(6, max(0, 2 - math.floor(math.log10(spread))))
    return [f"{v:,.{decimals}f}" for v in values]


def state_panel(run, states, group: Sequence[str], *, marks: Sequence[tuple[float, str]] = ()) -> Panel:
    """One panel of the named state columns of ``run`` (they share a unit), labelled from ``states``."""
    by_column = {s.column: s for s in states}
    members = [by_column[c] for c in group]
    if len(members) == 1:
        return Panel([Series(run[group[0]])], members[0].axis_label, marks)
    units = {m.unit for m in members}
    if len(units) != 1:  # pragma: no cover - a figure's mistake, not a user's
        raise ValueError(f"one panel, one unit: {group} have {sorted(units)}")
    series = [Series(run[c], m.printed) for c, m in zip(group, members, strict=True)]
    symbols = ", ".join(m.glyph or m.symbol for m in members)
    return Panel(series, f"{symbols} [{units.pop()}]", marks)


def figures(case, study) -> dict:
    """File name to a function drawing the figure, for every figure of ``study``."""
    from flightsim import models

    if study.kind == "sweep":
        return {f"{study.data.shown[0]}_sweep.png": lambda: sweep_figure(case, study)}
    if study.kind == "dispersion":
        numeric = [r for r in study.data.shown if study.data.columns[r].dtype != bool]
        return {"dispersion.png": lambda: dispersion_figure(case, study, numeric)} if numeric else {}
    model = models.get(case.model)
    if model.figures is None:
        return {"states_vs_time.png": lambda: flight_figure(model, case, study.data)}
    draw = model.figures
    if isinstance(draw, str):  # "module:function", imported when a run draws (matplotlib is heavy)
        import importlib

        module, _, name = draw.partition(":")
        draw = getattr(importlib.import_module(module), name)
    return draw(case, study)


def flight_figure(model, case, run) -> Figure:
    """Every state of a flight against time, one panel per unit (the states' order kept)."""
    units = list(dict.fromkeys(s.unit for s in model.ode.states))
    rows = [
        state_panel(run, model.ode.states, [s.column for s in model.ode.states if s.unit == u]) for u in units
    ]
    return panels(run.t, rows, xlabel="time t [s]", title=f"{model.title}, {case.name}: states against time")


def _words(name: str, states) -> str:
    """A column name in words, without its unit: ``final_y_ft`` -> ``final lateral displacement y``."""
    return label(name, states).rpartition(" [")[0]


def _states(case) -> tuple:
    """The model's named results and states, then its parameters as states would be named (``cl``
    as ``lift coefficient CL [-]``, from the field's unit and description): what a result and a
    swept key are labelled by."""
    import dataclasses

    from flightsim import models

    ode = models.get(case.model).ode
    named = [] if ode is None else [*ode.result_names, *ode.states]  # a result's own name first
    parameters = getattr(case, "parameters", None)
    for f in dataclasses.fields(parameters) if dataclasses.is_dataclass(parameters) else ():
        doc = re.split(r"\s*[(;,]", f.metadata.get("doc", ""))[0].strip()
        if doc:
            named.append(models.State(f.name, f.metadata.get("unit") or "-", doc))
    return tuple(named)


def _model_title(case) -> str:
    from flightsim import models

    title = models.get(case.model).title
    return title[:1].upper() + title[1:]


def sweep_figure(case, study) -> Figure:
    """A swept result against one swept key, or a heat map over a grid of two."""
    data = study.data
    (result,) = data.shown
    keys = list(data.varied)
    states = _states(case)
    values = np.asarray(data.columns[result], dtype=float)
    heading = f"{_model_title(case)}: {_words(result, states)}"
    if len(keys) == 1:
        return sweep_line(
            data.axes[0],
            values,
            xname=keys[0],
            yname=result,
            title=f"{heading} against {_words(keys[0], states)}",
            states=states,
            marks=[_limits(case)[result]] if result in _limits(case) else (),
        )
    x, y = data.axes
    return sweep_heatmap(
        x,
        y,
        values.reshape(x.size, y.size),
        xname=keys[0],
        yname=keys[1],
        zname=result,
        title=f"{heading} over {_words(keys[0], states)} and {_words(keys[1], states)}",
        states=states,
        limit=_limits(case).get(result),
        nominal=tuple(_nominal(case, k) for k in keys),
    )


def dispersion_figure(case, study, numeric) -> Figure:
    """Histograms of the numeric results of a dispersion."""
    data = study.data
    states = _states(case)
    drawn = ", ".join(_words(k, states) for k in data.varied)
    n = study.results["n_cases"]
    shares = [
        f"P({_words(r, states)}) = {np.mean(data.columns[r]):.3f} ({int(np.sum(data.columns[r])):,} of {n:,})"
        for r in data.shown
        if data.columns[r].dtype == bool
    ]
    return histograms(
        {r: np.asarray(data.columns[r], dtype=float) for r in numeric},
        title="\n".join([f"{_model_title(case)}: {n:,} draw{'s' * (n != 1)} of {drawn}", *shares]),
        states=states,
        limits=_limits(case),
    )


def _limits(case) -> dict:
    from flightsim import models

    ode = models.get(case.model).ode
    return {} if ode is None or ode.limits is None else ode.limits(case)


def _nominal(case, key: str) -> float:
    """The case's own value of a swept key (``h_ft``, ``cl`` or ``section.field``); NaN where it
    has none of its own (a B727's null ``initial.h_ft``, the trim altitude)."""
    section, _, name = key.rpartition(".")
    for part in (section,) if section else ("initial", "parameters", "inputs", "simulation"):
        record = getattr(case, part, None)
        if record is not None and hasattr(record, name):
            value = getattr(record, name)
            return float("nan") if value is None else float(value)
    return float("nan")
