"""The PID pitch autopilot of the source's problem 3 (SPEC §1.3): tune the gains to the specification.

``equations`` holds the model (plant, controller, loop, reference model), ``case`` its case
files, ``pid`` the evaluation and the tuner, ``study`` a tune-pid run, ``text`` and ``figures``
how it is worded and drawn. It is not an ODE model: its loop is linear and analysed exactly
(:mod:`flightsim.analysis.lti`).
"""

from flightsim.models import Model
from flightsim.models.autopilot import study, text
from flightsim.models.autopilot.case import AutopilotCase

MODEL = Model(
    name="autopilot",
    title="pitch autopilot",
    case=AutopilotCase,
    words=text.words,
    figures="flightsim.models.autopilot.figures:figures",
    study=study.study,
    result_paths=study.result_paths,
    flags={
        "gains": {f"controller.{k}": (lambda g, k=k: g[k]) for k in ("kp", "ki", "kd")},
        "no_tune": {"tuning.enabled": lambda _: False},
    },
)
