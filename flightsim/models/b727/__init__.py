"""The Boeing 727 in six degrees of freedom, the source's problem 2 (SPEC §1.2).

``equations`` holds the model itself (states, parameters, controls, right-hand side, the
Euler-singularity event), ``case`` its case files, ``modes`` the natural modes at trim,
``study`` what a flight reports, ``text`` and ``figures`` how it is worded and drawn; ``cases/``
the scenarios that ship with it (the source's cases (a) and (b)).
"""

from flightsim.models import Model, Ode
from flightsim.models.b727 import equations, study, text
from flightsim.models.b727.case import B727Case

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
        "alpha0": {"initial.alpha_rad": float},
        "beta0": {"initial.beta_rad": float},
        "t_final": {"simulation.t_final": float},
        "linearize": {"linearize.enabled": bool},
        "tf": {"linearize.transfer_functions": list},
    },
    # The source's cases (a) and (b): their spans (10 s, 1500 s) come from the scenarios' files.
    scenarios={"alpha0": "b727_alpha", "beta0": "b727_beta"},
    ode=Ode(
        states=equations.STATES,
        rhs=equations.rhs,
        events=(equations.euler_singularity,),
        initial_state=equations.initial_state,
        results=study.results,
        sweep_result="final_y_ft",
        dispersion_results=("final_x_ft", "final_y_ft", "final_h_ft", "final_psi_rad"),
        result_paths=study.result_paths,
    ),
)
