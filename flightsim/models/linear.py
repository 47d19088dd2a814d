"""Linear time-invariant systems as data: the state-space form a linear loop is written in.

The analysis of such systems (exact step responses, metrics, gaps, margins) is
:mod:`flightsim.analysis.lti`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

STABILITY_MARGIN = 1e-9
"""Poles with a real part above ``-margin(poles)`` (this times ``max(1, |largest pole|)``: :func:`margin`)
count as unstable."""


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
    """How close to the imaginary axis a pole of ``poles`` may come and count as on it:
    :data:`STABILITY_MARGIN` times ``max(1, |largest pole|)``."""
    return STABILITY_MARGIN * (max(1.0, float(np.max(np.abs(poles)))) if poles.size else 1.0)
