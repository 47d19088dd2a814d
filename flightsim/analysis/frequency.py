"""Frequency response and stability margins of a loop transfer function ``L(s) = num(s) / den(s)``.

:func:`margins` finds the phase and gain crossover frequencies as real roots of polynomials in
``omega``, polished by Newton's method, so the margins do not depend on a frequency grid.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


def frequency_response(num: np.ndarray, den: np.ndarray, w: np.ndarray) -> np.ndarray:
    """``L(j w)`` for polynomial coefficients in descending powers of ``s``."""
    s = 1j * np.asarray(w, dtype=float)
    return np.polyval(num, s) / np.polyval(den, s)


def _in_omega(p: np.ndarray) -> np.ndarray:
    """Coefficients of ``p(j w)`` as a polynomial in ``w`` (complex, descending powers)."""
    degree = len(p) - 1
    return np.array([c * 1j ** (degree - k) for k, c in enumerate(p)])


def _positive_real_roots(poly: np.ndarray) -> list[float]:
    """Positive real roots of real polynomial ``poly``, each polished by Newton on ``poly``."""
    poly = np.asarray(poly, dtype=float)
    if poly.size == 0 or not np.any(poly):
        return []
    poly = poly / np.max(np.abs(poly))
    # Leading coefficients below 1e-14 of the largest only put roots beyond 1e14 (relative)
    # rad/s, where nothing of the loop is left; dropping them keeps np.roots finite.
    poly = poly[np.argmax(np.abs(poly) >= 1e-14) :]
    if poly.size < 2:
        return []
    derivative = np.polyder(poly)
    found = []
    for root in np.roots(poly):
        if root.real <= 0 or abs(root.imag) > 1e-6 * max(abs(root), 1e-12):
            continue
        w = float(root.real)
        for _ in range(4):
            slope = np.polyval(derivative, w)
            if slope == 0:
                break
            step = np.polyval(poly, w) / slope
            if not math.isfinite(step) or abs(step) > 0.1 * w:
                break
            w -= step
        if w > 0 and all(abs(w - v) > 1e-9 * w for v in found):
            found.append(w)
    return sorted(found)


@dataclass(frozen=True)
class Margins:
    """Classical stability margins of a loop; ``None`` where a crossover does not exist.

    ``gain_margin_db`` is measured at the phase crossover (phase -180 deg) nearest to
    instability, ``phase_margin_deg`` at the gain crossover (``|L| = 1``) with the smallest
    margin. No phase crossover means an infinite gain margin, no gain crossover an undefined
    (infinite) phase margin; both are reported as ``None``.
    """

    gain_margin_db: float | None
    phase_crossover_radps: float | None
    phase_margin_deg: float | None
    gain_crossover_radps: float | None
    phase_crossovers_radps: list[float] = field(default_factory=list)
    gain_crossovers_radps: list[float] = field(default_factory=list)


def margins(num: np.ndarray, den: np.ndarray) -> Margins:
    """Gain and phase margins of ``L = num / den`` from the exact crossover frequencies."""
    num, den = np.asarray(num, dtype=float), np.asarray(den, dtype=float)
    n_w, d_w = _in_omega(num), _in_omega(den)
    # L(jw) = n(jw) conj(d(jw)) / |d(jw)|^2: Im L = 0 where Im[n conj(d)] = 0,
    # |L| = 1 where |n|^2 - |d|^2 = 0; both are real polynomials in w.
    cross = np.polymul(n_w, np.conj(d_w))
    phase_candidates = _positive_real_roots(cross.imag)
    magnitude = np.polysub(np.polymul(n_w, np.conj(n_w)), np.polymul(d_w, np.conj(d_w)))
    gain_candidates = _positive_real_roots(magnitude.real)

    phase_crossovers, gms = [], []
    for w in phase_candidates:
        value = frequency_response(num, den, w)
        if value.real < 0 and abs(value.imag) <= 1e-6 * abs(value):
            phase_crossovers.append(w)
            gms.append(-20.0 * math.log10(abs(value)))
    gain_crossovers, pms = [], []
    for w in gain_candidates:
        value = frequency_response(num, den, w)
        if abs(abs(value) - 1.0) <= 1e-6:
            gain_crossovers.append(w)
            pms.append(math.degrees(math.remainder(np.angle(value) + math.pi, 2 * math.pi)))
    gm = wpc = pm = wgc = None
    if gms:
        i = int(np.argmin(np.abs(gms)))
        gm, wpc = gms[i], phase_crossovers[i]
    if pms:
        i = int(np.argmin(pms))
        pm, wgc = pms[i], gain_crossovers[i]
    return Margins(gm, wpc, pm, wgc, phase_crossovers, gain_crossovers)
