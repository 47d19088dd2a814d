"""``flightsim tune-pid``: tune the pitch autopilot's PID gains to the specification."""

from __future__ import annotations

import click

from flightsim.cli._options import (
    config_option,
    figure_options,
    numbers,
    out_option,
    plots_option,
    set_option,
)
from flightsim.cli._run import build, reports_errors, run_case

MODEL = "autopilot"


@click.command("tune-pid")
@click.option(
    "--gains",
    callback=numbers(("kp", "ki", "kd"), ","),
    metavar="KP,KI,KD",
    help="Starting gains (the 'initial' column) [default: the case's, 50,10,5].",
)
@click.option("--no-tune", is_flag=True, help="Evaluate the starting gains against the specification only.")
@config_option
@set_option("specification.tau_s=0.5")
@out_option
@plots_option
@figure_options
@reports_errors
def command(gains, no_tune, config, settings, out, no_plots, rendering):
    """Tune the pitch autopilot's PID gains to the specification and report both sets of gains.

    Exit 0 when the tuned (or, with --no-tune, the evaluated) gains meet the specification,
    1 when they cannot.
    """
    built = build(MODEL, {"gains": gains, "no_tune": no_tune}, config, settings)
    run_case(built, config, out, not no_plots, rendering)


command.model = MODEL
