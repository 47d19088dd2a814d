"""The pace guard: a case that cannot reach its end within the evaluation budget stops early.

A stiff case (a drag so large that the speed relaxes in a millisecond) or one whose step has
collapsed crawls: an explicit method's steps are held to its stability limit, thousands of
times smaller than the accuracy needs, and the run would only stop at
:data:`~flightsim.limits.MAX_EVALUATIONS` or at its wall-clock limit, minutes later. Both
drivers (:mod:`~flightsim.integrate.single`, :mod:`~flightsim.integrate.batch`) measure each
case's pace over windows of :data:`WINDOW` evaluations: from the second window on, a case whose
evaluations so far, plus those its last window's pace needs to reach its end time, exceed
:data:`SLACK` times the budget is stopped at once, with :func:`runaway` saying so. The last
window alone sets the pace, so an early transient of small steps does not count against a
case, and a case needing fewer than two windows (every shipped case: at most about ten
thousand evaluations) is never judged.

Its end time is ``t_final``: a terminal event may end a case sooner, which the guard cannot
foresee; a case that only an event would end within the budget needs a ``t_final`` near it.
"""

from __future__ import annotations

from flightsim.limits import MAX_EVALUATIONS

WINDOW = 50_000
"""Evaluations over which a case's pace is measured (1 % of the budget)."""

SLACK = 1.5
"""How far over the budget a case's need must be to stop it early: a case whose steps are held
to ``simulation.max_step`` needs up to the whole budget (the largest ``t_final / max_step``
allowed), and its pace, measured on stage times, may read a little high. A case needing
between one and 1.5 budgets still stops at the budget itself."""

EXPLICIT = ("RK45", "RK23", "DOP853")
"""Methods whose steps a stiff case holds to its stability limit."""


def needed(nfev: int, window: int, advanced: float, t: float, t_end: float) -> float:
    """Evaluations to reach ``t_end`` from ``t`` after ``nfev``, at ``window`` per ``advanced`` s."""
    if t >= t_end:
        return float(nfev)
    return nfev + window * (t_end - t) / advanced if advanced > 0 else float("inf")


def runaway(nfev: int, window: int, advanced: float, t: float, t_end: float, method: str) -> str | None:
    """Why the case ran away, or None while its pace reaches ``t_end`` within the budget."""
    need = needed(nfev, window, advanced, t, t_end)
    if need <= SLACK * MAX_EVALUATIONS:
        return None
    hint = " (stiff? simulation.method: Radau or LSODA takes such a case in far fewer steps)"
    hint = hint if method in EXPLICIT else ""
    if advanced <= 0:
        return f"the last {window:,} evaluations did not advance t: the step size collapsed{hint}"
    return (
        f"the last {window:,} evaluations advanced t by {advanced:.3g} s, a pace at which reaching "
        f"t_final = {t_end:g} s takes about {need:.2g} evaluations, over the {MAX_EVALUATIONS:,} "
        f"a case may take{hint}"
    )
