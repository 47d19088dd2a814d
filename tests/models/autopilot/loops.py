"""The source's plant and specification, gains of every kind, and python-control's reference loops.

Shared by the autopilot and lti tests: python-control (a test-only dependency) is the
independent reference for poles, step metrics and margins.
"""

from __future__ import annotations

import control as ct
import numpy as np

from flightsim.models.autopilot.equations import Gains, Plant, Specification

PLANT = Plant()
SPEC = Specification()
START = Gains(50.0, 10.0, 5.0, 100.0)
K_DC = 3.0 / 50.0  # the plant's DC gain, 3 / (10 * 5)


# Gains of every kind: the source's, PI, PD, P only, ID only, slow, near the tuned optimum.
GAINS = [
    START,
    Gains(20.0, 5.0, 1.0, 100.0),
    Gains(10.0, 0.0, 0.0, 100.0),
    Gains(5.0, 11.9851, 4.3389, 100.0),
    Gains(0.0, 11.46, 2.0, 100.0),
    Gains(8.0, 2.0, 0.0, 100.0),
    Gains(30.0, 0.0, 3.0, 20.0),
]


IDS = ["source", "pid", "p", "original_ki_kd", "id", "pi", "pd_n20"]


def reference_loop(g: Gains, plant_num=(3.0,), plant_den=None):
    """python-control's closed loop for gains ``g``, built from the textbook formulas."""
    s = ct.tf("s")
    plant_den = np.polymul([1, 10], [1, 2, 5]) if plant_den is None else plant_den
    plant = ct.tf(list(plant_num), list(plant_den))
    c = g.kp + (g.ki / s if g.ki else 0) + (g.kd * g.n * s / (s + g.n) if g.kd else 0)
    loop = c * plant
    return loop, ct.feedback(loop, 1)
