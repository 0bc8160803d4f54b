"""Linear viscoelastic materials: Prony creep functions (paper Eq. 2)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from . import _core, checks

__all__ = ["Material"]


@dataclass(frozen=True)
class Material:
    """Creep function J(t) = 1/E0 - sum_m C_m exp(-t / tau_m) and Poisson ratio nu.

    Build it with :meth:`standard_linear_solid`, :meth:`prony` or
    :meth:`elastic`. SI units: E0 in Pa, creep_coefficients in 1/Pa, times in s.
    A value out of its range raises viscorough.checks.ParameterError (a
    ValueError naming it); a rule between parameters, a plain ValueError.
    """

    E0: float
    creep_coefficients: tuple = ()
    times: tuple = ()
    nu: float = 0.5

    def __post_init__(self):
        coefficients = tuple(float(c) for c in np.atleast_1d(self.creep_coefficients))
        times = tuple(float(t) for t in np.atleast_1d(self.times))
        object.__setattr__(self, "creep_coefficients", coefficients)
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "E0", checks.positive("E0", self.E0, " (Pa)"))
        nu = checks.number("nu", self.nu, "in (-1, 0.5]")
        if not (-1.0 < nu <= 0.5):
            raise checks.ParameterError("nu", f"must lie in (-1, 0.5], got {nu}")
        object.__setattr__(self, "nu", nu)
        if len(coefficients) != len(times):
            raise ValueError(
                "creep_coefficients and times must have the same length, got "
                f"{len(coefficients)} and {len(times)}"
            )
        for c in coefficients:
            checks.nonnegative("creep_coefficients", c)
        for t in times:
            checks.positive("times", t, " (s)")
        if sum(coefficients) >= 1.0 / self.E0:
            raise ValueError(
                "sum of creep_coefficients must be < 1/E0 = "
                f"{1.0 / self.E0:.6g} 1/Pa (E_inf finite), got {sum(coefficients):.6g}"
            )

    @classmethod
    def standard_linear_solid(
        cls, E0: float, E_inf: float, tau: float, nu: float = 0.5
    ) -> "Material":
        """The paper's one-relaxation-time solid: C_1 = 1/E0 - 1/E_inf, tau_1 = tau."""
        E0 = checks.positive("E0", E0, " (Pa)")  # before 1/E0 below
        # A rule between E_inf and E0: a plain ValueError, naming both.
        if not (np.isfinite(checks.number("E_inf", E_inf)) and E_inf >= E0):
            raise ValueError(f"E_inf must be finite and >= E0 = {E0} Pa, got {E_inf}")
        tau = checks.positive("tau", tau, " (s)")
        coefficient = 1.0 / E0 - 1.0 / E_inf
        if coefficient == 0.0:
            return cls(E0=E0, nu=nu)
        return cls(E0=E0, creep_coefficients=(coefficient,), times=(tau,), nu=nu)

    @classmethod
    def prony(
        cls,
        E0: float,
        creep_coefficients: Sequence[float],
        times: Sequence[float],
        nu: float = 0.5,
    ) -> "Material":
        """Any number of Prony terms (none: elastic with modulus E0)."""
        return cls(E0=E0, creep_coefficients=creep_coefficients, times=times, nu=nu)

    @classmethod
    def elastic(cls, E: float, nu: float = 0.5) -> "Material":
        """A purely elastic solid of Young's modulus E."""
        return cls(E0=checks.positive("E", E, " (Pa)"), nu=nu)

    @property
    def E_inf(self) -> float:
        """Glassy modulus 1/J(0) (Pa)."""
        return 1.0 / (1.0 / self.E0 - sum(self.creep_coefficients))

    @property
    def terms(self) -> int:
        return len(self.times)

    def creep(self, t) -> np.ndarray:
        """J(t) (1/Pa) for t >= 0."""
        t = np.asarray(t, dtype=float)
        value = np.full_like(t, 1.0 / self.E0)
        for c, tau in zip(self.creep_coefficients, self.times):
            value = value - c * np.exp(-t / tau)
        return value

    def complex_modulus(self, omega) -> np.ndarray:
        """E(omega) = 1 / (i omega J(omega)) (Pa)."""
        iw = 1j * np.asarray(omega, dtype=float)
        compliance = np.full_like(iw, 1.0 / self.E0)
        for c, tau in zip(self.creep_coefficients, self.times):
            compliance = compliance - c * iw * tau / (1.0 + iw * tau)
        return 1.0 / compliance

    def relaxation_spectrum(self) -> tuple[np.ndarray, np.ndarray]:
        """(E_k, beta_k) with E_R(t) = E0 + sum_k E_k exp(-beta_k t).

        From s E(s) = prod(s + a_m) / Q(s), a_m = 1/tau_m, by partial fractions;
        the relaxation rates beta_k are minus the roots of Q.
        """
        if self.terms == 0:
            return np.zeros(0), np.zeros(0)
        rates = 1.0 / np.asarray(self.times)
        numerator = np.poly(-rates)
        q = numerator / self.E0
        for m, c in enumerate(self.creep_coefficients):
            others = np.poly(-np.delete(rates, m))
            q = q - c * np.polymul([1.0, 0.0], others)
        roots = np.roots(q)
        beta = -np.real(roots)
        dq = np.polyder(q)
        amplitudes = -np.polyval(numerator, -beta) / (beta * np.polyval(dq, -beta))
        return np.real(amplitudes), beta

    def relaxation_modulus(self, t) -> np.ndarray:
        """E_R(t) (Pa): the stress after a unit strain step."""
        t = np.asarray(t, dtype=float)
        amplitudes, beta = self.relaxation_spectrum()
        value = np.full_like(t, self.E0)
        for e, b in zip(amplitudes, beta):
            value = value + e * np.exp(-b * t)
        return value

    def to_core(self) -> "_core.Material":
        return _core.Material(
            self.E0, list(self.creep_coefficients), list(self.times), self.nu
        )
