"""Options every command shares, each declared once, and how flags become case keys.

A command's flags become *overrides*: dotted case keys mapped to ``(value, option)``, the
option named in any error the value causes. The table of which flag sets which key is the
model's (:attr:`flightsim.models.Model.flags`), shared with the Python API; two options that
set one key are refused (:func:`merged`).
"""

from __future__ import annotations

import functools
from collections.abc import Mapping
from pathlib import Path

import click


def merged(*groups: Mapping) -> dict:
    """One dict of overrides; two options that set the same key (or a block and a key in it:
    ``--set initial={...}`` and ``--alpha0``) are a usage error, not a silent win."""
    from flightsim.cases import Override, clash

    result: dict = {}
    for group in groups:
        for key, (value, option) in group.items():
            other = clash(key, result)
            if other is not None:
                both = max(key, other, key=len)
                raise click.UsageError(
                    f"{result[other][1]} and {option} both set `{both}`; give one of them."
                )
            result[key] = Override(value, option)
    return result


def key_values(prefix: str, option: str, example: str):
    """A click callback reading ``KEY=VALUE`` items into overrides of ``prefix.KEY``.

    VALUE is read as YAML (``1e-9``, ``[1, 2]``, ``{a: 1}``); an error names ``--option KEY``.
    Giving one KEY twice is refused.
    """

    def callback(ctx, param, values: tuple[str, ...]) -> dict:
        from flightsim.cases.yamlsafe import parse_yaml
        from flightsim.errors import CaseError

        found: dict = {}
        for item in values:
            key, equals, text = item.partition("=")
            key = key.strip()
            if not equals or not key or not text.strip():
                raise click.BadParameter(f"expected KEY=VALUE, for example {example}, got {_short(item)}")
            if not all(part.strip() for part in key.split(".")):
                why = "is not a dotted key: a part between its dots is empty"
                raise click.BadParameter(f"{_short(key)} {why} (for example {example})")
            try:
                value = parse_yaml(text, source=f"{option} {key}")
            except CaseError as err:
                raise click.BadParameter(str(err)) from None
            found = merged(found, {f"{prefix}{key}": (value, f"{option} {key}")})
        return found

    return callback


class Number(click.ParamType):
    """A float option whose error echoes at most 60 characters of what was typed."""

    name = "float"

    def convert(self, value, param, ctx):
        if isinstance(value, float):
            return value
        try:
            return float(value)
        except (TypeError, ValueError):
            self.fail(f"{_short(str(value))} is not a valid float.", param, ctx)


NUMBER = Number()


def _short(text: str, limit: int = 60) -> str:
    """``text`` quoted, cut to ``limit`` characters: an error never echoes a huge input whole."""
    return repr(text) if len(text) <= limit else repr(text[:limit]) + f"... ({len(text):,} characters)"


def numbers(names: tuple[str, ...], separator: str):
    """A click callback reading ``A<sep>B<sep>C`` into ``{name: float}`` for ``names``."""
    form = separator.join(name.upper() for name in names)

    def callback(ctx, param, value: str | None):
        if value is None:
            return None
        parts = value.split(separator)
        try:
            values = [float(p) for p in parts]
        except ValueError:
            values = []
        if len(values) != len(names):
            count = {2: "two", 3: "three"}.get(len(names), str(len(names)))
            raise click.BadParameter(f"expected {form}, {count} numbers, got {_short(value)}")
        return dict(zip(names, values, strict=True))

    return callback


def set_option(example: str):
    """``--set KEY=VALUE``: any case key by its dotted path; ``example`` is one this command takes."""
    return click.option(
        "--set",
        "settings",
        multiple=True,
        callback=key_values("", "--set", example),
        metavar="KEY=VALUE",
        help="Set any case key by its dotted path, VALUE read as YAML (repeatable), "
        f"for example --set {example}.",
    )


class PathArg(click.Path):
    """``click.Path`` giving a :class:`pathlib.Path`, that refuses an empty value: pathlib reads
    ``''`` as the current folder, so an unset shell variable (``--out "$DIR"``) would write there."""

    def __init__(self, **kwargs):
        super().__init__(path_type=Path, **kwargs)

    def convert(self, value, param, ctx):
        if isinstance(value, str) and not value:
            self.fail(
                "is empty; give a path" + (" ('.' for the current folder)." if self.dir_okay else "."),
                param,
                ctx,
            )
        return super().convert(value, param, ctx)


config_option = click.option(
    "--config",
    type=PathArg(dir_okay=False),
    metavar="FILE",
    help="Case file (YAML); the command's flags override its values.",
)
out_option = click.option(
    "--out",
    type=PathArg(file_okay=False),
    metavar="DIR",
    help="Output folder [default: out/<case name>].",
)
plots_option = click.option("--no-plots", is_flag=True, help="Write no figures.")


def figure_options(command):
    """``--format``, ``--dpi`` and ``--title``, given to ``command`` as one ``rendering``
    (a :class:`flightsim.rendering.Rendering`)."""

    @click.option(
        "--format",
        "figure_format",
        type=click.Choice(["png", "svg", "pdf"]),
        default="png",
        show_default=True,
        help="File format of the figures (svg and pdf are vector graphics, for a report).",
    )
    @click.option(
        "--dpi",
        type=click.IntRange(20, 1200),
        default=110,
        show_default=True,
        help="Resolution of the figures, dots per inch (the size of a PNG; 300 for print).",
    )
    @click.option(
        "--title",
        metavar="TEXT",
        help="Title of every figure, in place of its own (a name and a date on a homework).",
    )
    @functools.wraps(command)
    def wrapper(*args, figure_format, dpi, title, **kwargs):
        from flightsim.rendering import Rendering

        try:
            rendering = Rendering(figure_format, dpi, title)
        except ValueError as err:  # click has checked the format and the dpi: the title's math text
            raise click.BadParameter(str(err), param_hint="'--title'") from None
        return command(*args, rendering=rendering, **kwargs)

    return wrapper


def cluster_options(command):
    """``--scheduler ADDRESS`` and ``--workers N``: where a large sweep or dispersion runs."""
    command = click.option(
        "--workers",
        type=click.IntRange(min=1),
        metavar="N",
        help="Run large sweeps and dispersions on a local Dask cluster of N worker processes.",
    )(command)
    return click.option(
        "--scheduler",
        metavar="ADDRESS",
        help="Send the chunks of large sweeps and dispersions to the dask.distributed scheduler at "
        "ADDRESS (tcp://host:8786). Both need pip install 'flightsim[distributed]'.",
    )(command)
