"""``flightsim glider``: one flight of the glider, or its CL sweep."""

from __future__ import annotations

import click

from flightsim.cli._options import (
    NUMBER,
    cluster_options,
    config_option,
    figure_options,
    numbers,
    out_option,
    plots_option,
    set_option,
)
from flightsim.cli._run import build, reports_errors, run_case

MODEL = "glider"


@click.command(MODEL)
@click.option("--cl", type=NUMBER, help="Lift coefficient (one flight) [default: 0.9].")
@click.option(
    "--sweep-cl",
    callback=numbers(("start", "stop", "step"), ":"),
    metavar="START:STOP:STEP",
    help="Sweep CL over a range (stop included): best CL and the CL interval reaching land.",
)
@config_option
@set_option("simulation.rtol=1e-10")
@out_option
@plots_option
@figure_options
@cluster_options
@reports_errors
def command(cl, sweep_cl, config, settings, out, no_plots, rendering, scheduler, workers):
    """Can the glider fly from the 2000 ft mountain to the land 20,000 ft away?"""
    if cl is not None and sweep_cl is not None:
        raise click.UsageError("--cl and --sweep-cl exclude each other: one flight, or a sweep.")
    built = build(MODEL, {"cl": cl, "sweep_cl": sweep_cl}, config, settings)
    run_case(built, config, out, not no_plots, rendering, scheduler, workers)


command.model = MODEL
