"""The Boeing 727 in six degrees of freedom, the source's problem 2 (SPEC §1.2).

``equations`` holds the model itself (states, parameters, controls, right-hand side, the
Euler-singularity event), ``case`` its case files, ``modes`` the natural modes at trim,
``study`` what a flight reports, ``text`` and ``figures`` how it is worded and drawn; ``cases/``
the scenarios that ship with it (the source's cases (a) and (b)).
"""

from flightsim.models import LEAVE, Model, Ode, number
from flightsim.models.b727 import equations, study, text
from flightsim.models.b727.case import B727Case

AUTOPILOTS = ("pitch", "heading")
"""The bundled autopilot modes of ``--autopilot``: the pitch hold, or the heading hold with the
bank hold under it."""


def _engages(mode: str | None):
    """The flag's value engages the loop when it is ``mode`` (any value for None)."""

    def engaged(value) -> object:
        return True if mode is None or value == mode else LEAVE

    return engaged


def _stiff(value: str) -> str:
    """The closed loops are stiff (a derivative filter at -100 rad/s, servos at -20 rad/s), which
    holds RK45 to steps of 0.03 s; LSODA switches to a stiff method and is 20 times faster.

    Raises
    ------
    ValueError
        ``value`` is not one of :data:`AUTOPILOTS` (the command line's choice refuses it first).
    """
    if value not in AUTOPILOTS:
        raise ValueError(f"`autopilot` must be one of {', '.join(map(repr, AUTOPILOTS))}, got {value!r}")
    return "LSODA"


MODEL = Model(
    name="b727",
    title="Boeing 727",
    case=B727Case,
    words=text.words,
    figures="flightsim.models.b727.figures:figures",
    study=study.study,
    result_paths=study.own_result_paths,
    linearize=study.linearize,
    flags={
        "alpha0": {"initial.alpha_rad": number},
        "beta0": {"initial.beta_rad": number},
        "t_final": {"simulation.t_final": number},
        "linearize": {"linearize.enabled": bool},
        "tf": {"linearize.transfer_functions": list},
        "autopilot": {
            "autopilot.pitch.enabled": _engages("pitch"),
            "autopilot.bank.enabled": _engages("heading"),
            "autopilot.heading.enabled": _engages("heading"),
            "simulation.method": _stiff,
        },
        "theta_command": {"autopilot.pitch.command": number, "autopilot.pitch.enabled": _engages(None)},
    },
    # The source's cases (a) and (b): their spans (10 s, 1500 s) come from the scenarios' files;
    # listed last, they win over the autopilot's own scenarios (--beta0 0.1 --autopilot heading).
    scenarios={
        "autopilot": {"pitch": "b727_pitch_hold", "heading": "b727_heading_hold"},
        "theta_command": "b727_pitch_hold",
        "alpha0": "b727_alpha",
        "beta0": "b727_beta",
    },
    ode=Ode(
        states=equations.STATES,
        rhs=equations.rhs,
        events=(equations.euler_singularity,),
        initial_state=equations.initial_state,
        results=study.results,
        sweep_result="final_y_ft",
        dispersion_results=("final_x_ft", "final_y_ft", "final_h_ft", "final_psi_rad"),
        result_paths=study.result_paths,
        kernel="flightsim.models.b727.kernel",
    ),
)
