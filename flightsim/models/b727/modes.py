"""Natural modes of the B727 at trim: Jacobian, eigenvalues, and names from the eigenvectors.

The Jacobian is taken by complex-step differentiation, ``J[:, j] = Im f(y0 + i h e_j) / h`` with
h = 1e-30: no difference of nearly equal numbers, so it is exact to rounding (about 1e-16
relative), far inside the 1e-8 asked for. All twelve columns come from one call of the
vectorized right-hand side, the perturbed states side by side as twelve "cases".

Heading psi and the positions x, y, h feed none of the other equations (psi feeds only the
positions, by the structure of the equations, whatever the coefficients): the Jacobian is block
triangular and its (psi, x, y, h) block strictly triangular, so each adds an eigenvalue that is
exactly zero. Those are neutral integrators (a new heading or position is as good as the old
one), not motions of the aircraft about its flight path. The other eigenvalues are those of the
eight coupled states u, alpha, q, theta, beta, p, r, phi alone, and the modes come from them.

Each mode is named from its **participation factors** ``|w_k v_k| / sum |w_j v_j|`` (``v`` the
right, ``w`` the left eigenvector): the share of each state in the mode, dimensionless and
independent of the states' units and scaling, unlike raw eigenvector entries (which would
weigh ft/s against rad). The rules:

* longitudinal (u, alpha, q, theta hold most of it) or lateral-directional;
* longitudinal: **phugoid** where speed and pitch attitude (u, theta) dominate, **short
  period** where angle of attack and pitch rate (alpha, q) do;
* lateral: **Dutch roll** where sideslip and yaw rate (beta, r) dominate, **roll
  subsidence** where roll rate p does, **spiral** where bank angle phi does; an oscillatory
  mode dominated by p and phi is a coupled **roll-spiral** oscillation.

Two modes given one name (two real roots of an overdamped short period, say) get ``_1``,
``_2`` suffixes, the faster first.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from flightsim.models.b727 import equations as model

STEP = 1e-30
NEUTRAL = 1e-12
"""Eigenvalue parts below this, relative to the Jacobian's norm, are taken as zero."""
MODE_STATES = (model.U, model.ALPHA, model.Q, model.THETA, model.BETA, model.P, model.R, model.PHI)
"""The states whose Jacobian gives the modes, longitudinal first."""
NEUTRAL_STATES = (model.PSI, model.X, model.Y, model.H)
"""States that feed none of :data:`MODE_STATES`: each adds a zero eigenvalue."""
_COLUMNS = tuple(model.STATES[i].column for i in MODE_STATES)


def jacobian(params: model.B727Params, y: np.ndarray | None = None) -> np.ndarray:
    """d(rhs)/dy at ``y`` (default: trim) with no control input, shape ``(12, 12)``.

    Complex step: one call of the right-hand side on twelve complex-perturbed copies of ``y``.
    """
    y = model.trim_state(params) if y is None else np.asarray(y, dtype=float)
    n = y.size
    perturbed = y[:, None] + 1j * STEP * np.eye(n)
    return model.rhs(0.0, perturbed, params).imag / STEP


@dataclass(frozen=True)
class Mode:
    """One natural mode: an eigenvalue (the one with Im >= 0 of a complex pair) and its content."""

    name: str
    eigenvalue: complex
    participation: dict[str, float]
    group: str  # "longitudinal" | "lateral"

    @property
    def oscillatory(self) -> bool:
        return self.eigenvalue.imag > 0.0

    @property
    def stable(self) -> bool:
        return self.eigenvalue.real < 0.0

    @property
    def wn_radps(self) -> float:
        """Natural frequency |lambda| (for a real root, its magnitude)."""
        return abs(self.eigenvalue)

    @property
    def zeta(self) -> float | None:
        """Damping ratio -Re(lambda)/|lambda|: 1 for a stable real root, -1 for an unstable one.

        None for a zero eigenvalue (a neutral mode: it neither oscillates nor decays nor grows).
        """
        if self.eigenvalue == 0:
            return None
        return -self.eigenvalue.real / abs(self.eigenvalue)

    @property
    def period_s(self) -> float | None:
        """Period of the damped oscillation 2 pi / Im(lambda); None for a real root."""
        return 2.0 * math.pi / self.eigenvalue.imag if self.oscillatory else None

    @property
    def t_half_s(self) -> float | None:
        """Time to half amplitude ln 2 / -Re(lambda) (None if the mode does not decay)."""
        return math.log(2.0) / -self.eigenvalue.real if self.eigenvalue.real < 0 else None

    @property
    def t_double_s(self) -> float | None:
        """Time to double amplitude ln 2 / Re(lambda) (None if the mode does not grow)."""
        return math.log(2.0) / self.eigenvalue.real if self.eigenvalue.real > 0 else None

    @classmethod
    def from_plain(cls, entry: dict) -> Mode:
        """The mode of an entry of ``results.modes``."""
        eigenvalue = complex(entry["eigenvalue_re"], entry["eigenvalue_im"])
        return cls(entry["name"], eigenvalue, entry["participation"], entry["group"])

    def to_plain(self) -> dict:
        """The entry of ``results.modes`` (SPEC §2.3)."""
        entry = {
            "name": self.name,
            "eigenvalue_re": self.eigenvalue.real,
            "eigenvalue_im": self.eigenvalue.imag,
            "wn_radps": self.wn_radps,
            "zeta": self.zeta,
            "period_s": self.period_s,
        }
        if self.t_double_s is not None:
            entry["t_double_s"] = self.t_double_s
        else:
            entry["t_half_s"] = self.t_half_s
        entry.update(
            group=self.group,
            oscillatory=self.oscillatory,
            stable=self.stable,
            participation=self.participation,
        )
        return entry


def participation(matrix: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues of ``matrix`` and participation factors ``P[k, i]`` of state k in mode i.

    Each column of ``P`` sums to 1.
    """
    values, left, right = scipy.linalg.eig(matrix, left=True, right=True)
    # scipy returns left eigenvectors with w^H A = lambda w^H, so w.conj() is the row vector.
    products = np.abs(left.conj() * right)
    totals = products.sum(axis=0)
    # A defective eigenvalue (a Jordan block) has w^H v = 0: fall back on the right eigenvector.
    degenerate = totals <= 1e-12 * products.max(initial=0.0)
    products[:, degenerate] = np.abs(right[:, degenerate]) ** 2
    return values, products / products.sum(axis=0)


def _name(shares: dict[str, float], oscillatory: bool) -> tuple[str, str]:
    longitudinal = sum(shares[c] for c in ("u_ftps", "alpha_rad", "q_radps", "theta_rad"))
    if longitudinal > 0.5:
        speed = shares["u_ftps"] + shares["theta_rad"]
        incidence = shares["alpha_rad"] + shares["q_radps"]
        return ("phugoid" if speed > incidence else "short_period"), "longitudinal"
    directional = shares["beta_rad"] + shares["r_radps"]
    roll, bank = shares["p_radps"], shares["phi_rad"]
    if directional >= max(roll, bank):
        return "dutch_roll", "lateral"
    if oscillatory:
        return "roll_spiral", "lateral"
    return ("roll_subsidence" if roll > bank else "spiral"), "lateral"


def natural_modes(params: model.B727Params, y: np.ndarray | None = None) -> list[Mode]:
    """The modes at the state ``y`` (default: trim), longitudinal first, each named from its
    participation factors."""
    full = jacobian(params, y)
    matrix = full[np.ix_(MODE_STATES, MODE_STATES)]
    values, shares = participation(matrix)
    # Parts within rounding of zero are zero: a neutral or undamped mode, not a 1e18 s half time.
    tiny = NEUTRAL * max(1.0, float(np.linalg.norm(matrix, ord=np.inf)))
    values = np.where(np.abs(values.real) <= tiny, 0.0, values.real) + 1j * np.where(
        np.abs(values.imag) <= tiny, 0.0, values.imag
    )
    modes = []
    for i in np.flatnonzero(values.imag >= 0.0):
        content = {c: float(s) for c, s in zip(_COLUMNS, shares[:, i], strict=True)}
        name, group = _name(content, bool(values[i].imag > 0.0))
        modes.append(Mode(name, complex(values[i]), content, group))
    modes.sort(key=lambda m: (m.group != "longitudinal", -abs(m.eigenvalue)))
    counts = {name: [m.name for m in modes].count(name) for name in {m.name for m in modes}}
    seen: dict[str, int] = {}
    named = []
    for mode in modes:
        if counts[mode.name] > 1:
            seen[mode.name] = seen.get(mode.name, 0) + 1
            mode = Mode(f"{mode.name}_{seen[mode.name]}", mode.eigenvalue, mode.participation, mode.group)
        named.append(mode)
    return named
