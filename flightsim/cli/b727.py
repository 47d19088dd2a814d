"""``flightsim b727``: the Boeing 727 from a perturbed trim, and its natural modes."""

from __future__ import annotations

import click

from flightsim.cli._options import (
    NUMBER,
    cluster_options,
    config_option,
    figure_options,
    key_values,
    out_option,
    plots_option,
    set_option,
)
from flightsim.cli._run import build, reports_errors, run_case

MODEL = "b727"


@click.command(MODEL)
@click.option("--alpha0", type=NUMBER, metavar="RAD", help="Initial angle of attack [default: 0, trim].")
@click.option(
    "--beta0",
    type=NUMBER,
    metavar="RAD",
    help="Initial sideslip [default: 0]. Without --config it runs the source's case (b), over 1500 s.",
)
@click.option("--t-final", type=NUMBER, metavar="S", help="End time [default: 10 s, the span of case (a)].")
@click.option(
    "--initial",
    "initial",
    multiple=True,
    callback=key_values("initial.", "--initial", "theta_rad=0.05"),
    metavar="STATE=VALUE",
    help="Set an initial state by its column name (repeatable): u_ftps, alpha_rad, q_radps, p_radps, "
    "r_radps, beta_rad, theta_rad, phi_rad, psi_rad, x_ft, y_ft, h_ft.",
)
@click.option(
    "--input",
    "inputs",
    multiple=True,
    callback=key_values("inputs.", "--input", "elevator_rad=0.01"),
    metavar="CONTROL=SCHEDULE",
    help="Set a control (repeatable): elevator_rad, throttle, aileron_rad or rudder_rad, to a number "
    "(held) or a YAML schedule, e.g. 'rudder_rad={kind: doublet, amplitude: 0.02, start: 1, duration: 2}'.",
)
@click.option(
    "--linearize",
    is_flag=True,
    help="Also write linear_model.json: A (12 x 12), B (12 x 4) and transfer functions at trim.",
)
@click.option(
    "--tf",
    "pairs",
    multiple=True,
    metavar="INPUT:OUTPUT",
    help="A transfer function to write (repeatable; implies --linearize), e.g. elevator_rad:theta_rad "
    "[default: elevator_rad:theta_rad and aileron_rad:phi_rad].",
)
@click.option(
    "--autopilot",
    type=click.Choice(("pitch", "heading")),  # flightsim.models.b727.AUTOPILOTS, without numpy
    help="Engage an autopilot in the 6-DOF equations: pitch (pitch-attitude hold) or heading (heading "
    "hold over a bank hold). Without --config or --beta0 it runs its bundled scenario.",
)
@click.option(
    "--theta-command",
    type=NUMBER,
    metavar="RAD",
    help="Pitch-attitude command of the pitch hold, held from t = 0 (implies --autopilot pitch).",
)
@config_option
@set_option("simulation.rtol=1e-10")
@out_option
@plots_option
@figure_options
@cluster_options
@reports_errors
def command(
    alpha0,
    beta0,
    t_final,
    initial,
    inputs,
    linearize,
    pairs,
    autopilot,
    theta_command,
    config,
    settings,
    out,
    no_plots,
    rendering,
    scheduler,
    workers,
):
    """Boeing 727 in six degrees of freedom: a flight from a perturbed trim, and its natural modes."""
    flags = {
        "alpha0": alpha0,
        "beta0": beta0,
        "t_final": t_final,
        "linearize": linearize or bool(pairs),
        "tf": list(pairs) or None,
        "autopilot": autopilot,
        "theta_command": theta_command,
    }
    built = build(MODEL, flags, config, initial, inputs, settings)
    run_case(built, config, out, not no_plots, rendering, scheduler, workers)


command.model = MODEL
