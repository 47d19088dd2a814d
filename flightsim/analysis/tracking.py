"""How well a sampled response tracks its command: overshoot, rise and settling time, final error.

The measures of a step response (:mod:`flightsim.analysis.lti` gives them exactly for a linear
system) read off samples, so that a nonlinear flight and its linear model are measured alike.
The command is a schedule's samples: a command that ends where the response started (held at
the initial state, a pulse or a doublet) makes the loop a regulator, and its band is 2 % of the
largest error instead of 2 % of the step.
"""

from __future__ import annotations

import numpy as np

BAND = 0.02
"""Settling band: 2 % of the step, or of the largest error of a regulator."""


def metrics(
    t: np.ndarray, command: np.ndarray, response: np.ndarray, band: float = BAND, *, regulator: bool = False
) -> dict:
    """Tracking measures of ``response`` against ``command``, both sampled at ``t``.

    ``regulator``: measure as a regulator whatever the command does (the inner loop of a
    cascade, whose command is the outer loop's output, not a schedule).

    Returns
    -------
    dict
        ``step`` (the last command minus the initial response: a command held from the
        start, away from where the response starts, is a step at t = 0); ``t_change_s`` (the
        command's last change, from
        which the settling time counts; the start for a regulator); ``overshoot_pct`` (past
        the final command, in % of the step; None without a step); ``rise_time_s`` (10 to
        90 % of the step after its first change; None without a step or if never reached);
        ``settling_time_s`` (from ``t_change_s`` until the error stays within the band; None
        if it is outside at the end); ``peak_error`` and ``t_peak_error_s`` (the largest
        error, signed, and when);
        ``final_error`` (command minus response at the end).
    """
    t, command, response = (np.asarray(a, dtype=float) for a in (t, command, response))
    error = command - response
    changes = np.flatnonzero(np.diff(command) != 0.0)
    k0 = int(changes[-1]) + 1 if changes.size else 0
    start = int(changes[0]) + 1 if changes.size else 0
    step = 0.0 if regulator else float(command[-1] - response[0])
    if regulator:
        k0 = start = 0
    peak = int(np.argmax(np.abs(error)))
    found = {
        "step": step,
        "t_change_s": float(t[k0]),
        "overshoot_pct": None,
        "rise_time_s": None,
        "settling_time_s": None,
        "peak_error": float(error[peak]),
        "t_peak_error_s": float(t[peak]),
        "final_error": float(error[-1]),
    }
    if step != 0.0:
        past = np.sign(step) * (response[start:] - command[-1])
        found["overshoot_pct"] = float(max(0.0, past.max()) / abs(step) * 100.0)
        found["rise_time_s"] = _rise(t[start:], np.sign(step) * (response[start:] - response[0]) / abs(step))
        width = band * abs(step)
    else:
        width = band * abs(error[peak])
    outside = np.flatnonzero(np.abs(error[k0:]) > width)
    if not outside.size:
        found["settling_time_s"] = 0.0
    elif outside[-1] < error.size - k0 - 1:
        found["settling_time_s"] = float(t[k0 + outside[-1] + 1] - t[k0])
    return found


def _rise(t: np.ndarray, fraction: np.ndarray) -> float | None:
    """Time from 10 % to 90 % of the step (first crossings, linearly interpolated)."""
    times = []
    for level in (0.1, 0.9):
        above = np.flatnonzero(fraction >= level)
        if not above.size:
            return None
        k = int(above[0])
        if k == 0:
            times.append(float(t[0]))
            continue
        f0, f1 = fraction[k - 1], fraction[k]
        times.append(float(t[k - 1] + (level - f0) / (f1 - f0) * (t[k] - t[k - 1])))
    return times[1] - times[0]
