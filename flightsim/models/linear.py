"""Linear time-invariant systems as data: the state-space form a linear loop is written in.

The analysis of such systems (exact step responses, metrics, gaps, margins) is
:mod:`flightsim.analysis.lti`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

STABILITY_MARGIN = 1e-9
"""1/s: a pole with a real part above ``-margin(poles)`` (:func:`margin`, at least this) counts as
unstable, or as on the imaginary axis."""
ROUNDING = 100.0
"""Multiples of the machine epsilon times the largest pole's size by which rounding may move a pole
(:func:`margin`)."""


@dataclass(frozen=True)
class StateSpace:
    """``x' = a x + b u``, ``y = c x`` (SISO, strictly proper): ``a`` (n, n), ``b`` and ``c`` (n,)."""

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray

    @property
    def order(self) -> int:
        return self.a.shape[0]

    @property
    def poles(self) -> np.ndarray:
        """Eigenvalues of ``a``, sorted by decreasing real part (the least stable first)."""
        poles = np.linalg.eigvals(self.a)
        return poles[np.lexsort((-np.abs(poles.imag), -poles.real))]

    def is_stable(self, poles: np.ndarray | None = None) -> bool:
        poles = self.poles if poles is None else poles
        return bool(poles.size == 0 or np.max(poles.real) < -margin(poles))

    def dc_gain(self) -> float:
        """``G(0) = -c a^-1 b`` (the final value of the unit-step response when stable)."""
        return float(-self.c @ np.linalg.solve(self.a, self.b))

    def augmented(self) -> np.ndarray:
        """``[[a, b], [0, 0]]``: the state ``[x, u]`` with a constant input ``u``."""
        n = self.order
        m = np.zeros((n + 1, n + 1))
        m[:n, :n] = self.a
        m[:n, n] = self.b
        return m


def margin(poles: np.ndarray) -> float:
    """How close to the imaginary axis a pole of ``poles`` may come and count as on it, in 1/s:
    ``max(STABILITY_MARGIN, ROUNDING * eps * |largest pole|)``.

    The eigenvalues are computed backward stably: they are exact for a matrix within a small
    multiple of ``eps`` times its norm, at least the largest pole's size, so a pole on the axis
    (``Ki = 1e-290`` puts the integrator's there) comes out that far off it, and a pole within
    that much of the axis cannot be told from one on it. The bound is absolute, not relative
    to each pole: it grows with the fastest pole (a derivative filter at ``n = 1e9`` gives
    2.2e-5 1/s), and a slow pole well left of it (-0.155 1/s) stays stable. The floor,
    ``STABILITY_MARGIN``, counts a pole with a time constant over 1e9 s (30 years) as on the
    axis whatever the rounding. (Past about ``n = 1e11`` the source's loop is ill-conditioned
    beyond this: its slow poles are lost to rounding, not merely moved.)
    """
    largest = float(np.max(np.abs(poles))) if poles.size else 0.0
    return max(STABILITY_MARGIN, ROUNDING * np.finfo(float).eps * largest)
