"""The ``flightsim`` command line: one module per command, shared options in :mod:`._options`.

Every module of this package whose name does not start with ``_`` is a command: it defines
``command``, a :class:`click.Command`. A command parses its flags, maps them to dotted case
keys through a table, builds the case, calls the library and prints the answer (rasterio's
``rio`` is the model). Exit codes (SPEC §2.1): 0 success, 1 an ``expect:`` check failed,
2 bad usage or input, 3 a numerical failure. numpy, scipy and matplotlib are imported inside the
commands only, so ``flightsim --help`` costs little more than importing click.
"""

from __future__ import annotations

import importlib
import pkgutil

import click

from flightsim import __version__
from flightsim.cli._run import Main


@click.group(cls=Main, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="flightsim")
def main() -> None:
    """Flight-dynamics toolkit: a command per model of the source assignment, and `run` for case files.

    Each command prints its answer and writes summary.json, CSV files and PNG plots.
    """


def _commands() -> list:
    found = []
    for module in pkgutil.iter_modules(__path__):
        if not module.name.startswith("_"):
            found.append(importlib.import_module(f"{__name__}.{module.name}").command)
    return found


for _command in _commands():
    main.add_command(_command)
