"""The point-mass glider of the source's problem 1 (SPEC §1.1): can it reach the land?

``equations`` holds the model itself (states, parameters, right-hand side, events), ``case``
its case files, ``study`` the answers it reads off a flight and the CL study, ``text`` and
``figures`` how they are worded and drawn; ``cases/`` the scenarios that ship with it.
"""

from flightsim.models import Model, Ode, number
from flightsim.models.glider import equations, study, text
from flightsim.models.glider.case import GliderCase

MODEL = Model(
    name="glider",
    title="glider",
    case=GliderCase,
    words=text.words,
    figures="flightsim.models.glider.figures:figures",
    study=study.study,
    result_paths=study.own_result_paths,
    flags={
        "cl": {"parameters.cl": number, "sweep": lambda _: None},  # one flight, even from a sweep's file
        "sweep_cl": {"sweep": lambda axis: {"cl": axis}},
    },
    scenarios={"sweep_cl": "glider_cl_sweep"},
    ode=Ode(
        states=equations.STATES,
        rhs=equations.rhs,
        events=(equations.land_distance, equations.touchdown),
        results=study.results,
        batch_results=study.batch_results,
        timeseries=study.timeseries,
        sweep_result="x_touchdown_ft",
        dispersion_results=("reaches_land", "x_touchdown_ft", "t_touchdown_s"),
        result_paths=study.result_paths,
        batch_result_kinds=study.BATCH_RESULT_KINDS,
        limits=study.limits,
        kernel="flightsim.models.glider.kernel",
        result_names=text.RESULTS,
    ),
)
