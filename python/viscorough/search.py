"""The maximum of a bell-shaped W~(Omega) and where it occurs: bracket, then locate.

Two stages, both in x = log10 Omega:

1. Bracket: W~ on a coarse grid (``points_per_decade`` per decade from
   omega_min to omega_max, plus any values already known); the largest value
   with a smaller one on each side brackets the maximum. If the largest sits
   at an end of the grid, the grid is extended outwards, one step at a time,
   up to ``extend`` steps; if it still sits at the end, the end is returned
   and flagged (``peak_at_edge``): W~_max is then only a lower bound.
2. Locate, inside the bracket, by one of two methods:

   * "parabolic" (the default): successive parabolic interpolation through the
     bracketing triple, which starts from values already known, safeguarded by
     golden-section steps where the parabola is not concave or peaks outside
     the bracket. It stops when the parabola's vertex lies within
     tolerance / 2 of the best point evaluated. On a smooth bell this takes one
     to four evaluations where the bounded Brent search takes five to eight,
     and each W~ costs a simulation to the periodic steady state.
   * "brent": a bounded Brent search (scipy.optimize.minimize_scalar(
     method="bounded"), i.e. fminbound), which does not use the known interior
     point, to an absolute tolerance ``tolerance`` on x.

Stated tolerance. fminbound stops when the point it returns is within
2 (sqrt(eps) |x| + tolerance / 3) of both ends of its final bracket, so for a
function unimodal in the bracket log10 Omega_max is within ``tolerance`` of the
true maximiser. The parabolic stop is a convergence test, not a bracket: the
vertex of a parabola through three values near the peak is in error by the
cubic term of the Taylor series, so log10 Omega_max is within tolerance / 2
plus that error (measured on analytic bells: within 0.006 decades at
tolerance 0.01 and 0.05). It matches the solver's own resolution: a W~ in
error by steady_tol = 1e-3 relative moves the vertex of a bell with
|W''| / W = 4.5 per decade^2 by about 0.015 decades. Either way W~_max, the
largest value evaluated, is below the true maximum by at most
|d2W/dx2| dx^2 / 2 for a distance dx to the maximiser, plus the error of each
evaluation itself.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Dict, Iterable, Optional

import numpy as np
from scipy.optimize import minimize_scalar

__all__ = ["Peak", "find_peak", "coarse_grid", "SearchBudgetError", "METHODS"]

METHODS = ("parabolic", "brent")


class SearchBudgetError(RuntimeError):
    """The search needed more evaluations than allowed."""


@dataclass(frozen=True)
class Peak:
    """The result of :func:`find_peak`.

    omega: Omega at the largest value found; value: that value (W~_max).
    omegas, values: every evaluation made or given, in the order made.
    peak_at_edge: the maximum was at an end of the (extended) grid, not
    bracketed.
    search_converged: the bounded search met its tolerance.
    evaluations: how many times the function was called.
    """

    omega: float
    value: float
    peak_at_edge: bool
    search_converged: bool
    tolerance: float
    omegas: np.ndarray
    values: np.ndarray
    evaluations: int


def coarse_grid(omega_min: float, omega_max: float,
                points_per_decade: int) -> np.ndarray:
    """Log-spaced Omega from omega_min to omega_max, both included, with at
    least points_per_decade points per decade."""
    if not (0 < omega_min < omega_max):
        raise ValueError(
            f"need 0 < omega_min < omega_max, got {omega_min}, {omega_max}")
    if int(points_per_decade) < 1:
        raise ValueError(f"points_per_decade must be >= 1, got {points_per_decade}")
    decades = math.log10(omega_max / omega_min)
    # A range a hair over a whole number of steps (46.42 for 10^(5/3)) does not
    # get an extra point: 1 % of a step is tolerated.
    count = max(2, int(math.ceil(decades * points_per_decade - 0.01)) + 1)
    return np.logspace(math.log10(omega_min), math.log10(omega_max), count)


class _Evaluations:
    """The function, called at most once per Omega, with a budget."""

    def __init__(self, function: Callable[[float], float], known, budget: int):
        self.function = function
        self.table: Dict[float, float] = {}
        self.order = []
        self.calls = 0
        self.budget = budget
        for omega, value in (known.items() if hasattr(known, "items") else known):
            self._record(float(omega), float(value))

    def _record(self, omega: float, value: float) -> None:
        if not math.isfinite(value):
            raise ValueError(f"the function gave {value} at Omega = {omega}")
        if omega not in self.table:
            self.order.append(omega)
        self.table[omega] = value

    def __call__(self, omega: float) -> float:
        omega = float(omega)
        if omega not in self.table:
            if self.calls >= self.budget:
                raise SearchBudgetError(
                    f"the search needed more than max_evaluations={self.budget} "
                    "evaluations"
                )
            self.calls += 1
            self._record(omega, float(self.function(omega)))
        return self.table[omega]

    def near(self, omega: float, distance: float) -> bool:
        """A value is known within `distance` decades of omega."""
        x = math.log10(omega)
        return any(abs(math.log10(known) - x) <= distance for known in self.table)

    def sorted(self):
        omegas = np.array(sorted(self.table))
        return omegas, np.array([self.table[omega] for omega in omegas])


_GOLDEN = (3.0 - math.sqrt(5.0)) / 2.0


def _vertex(a: float, b: float, c: float, fa: float, fb: float, fc: float) -> float:
    """x of the extremum of the parabola through (a, fa), (b, fb), (c, fc); NaN
    where it is not a maximum (the three points are not concave)."""
    p = (b - a) * (fb - fc)
    q = (b - c) * (fb - fa)
    denominator = p - q
    if not denominator > 0.0:  # fb above the chord: a maximum inside (a, c)
        return float("nan")
    return b - 0.5 * ((b - a) * p - (b - c) * q) / denominator


def _parabolic(evaluations: _Evaluations, a: float, b: float, c: float,
               tolerance: float) -> bool:
    """Successive parabolic interpolation for the maximum in the bracket a < b < c
    (f(b) >= f(a), f(c)), in x = log10 Omega, safeguarded by golden-section
    steps. Stops when the vertex of the parabola through the bracket lies within
    tolerance / 2 of the best point evaluated. Returns True when it stopped so.
    """
    f = lambda x: evaluations(10.0**x)  # noqa: E731
    fa, fb, fc = f(a), f(b), f(c)
    while True:
        vertex = _vertex(a, b, c, fa, fb, fc)
        if not (a < vertex < c):
            # Not concave, or a vertex outside: golden section of the longer side.
            vertex = b + _GOLDEN * ((c - b) if c - b > b - a else (a - b))
        elif abs(vertex - b) <= tolerance / 2:
            return True
        # Never closer than tolerance / 4 to a point already evaluated: the
        # values carry the solver's noise, and a step smaller than the
        # tolerance cannot move the answer by more than it.
        for end in (a, c):
            if abs(vertex - end) < tolerance / 4:
                vertex = end + math.copysign(tolerance / 4, b - end)
        if abs(vertex - b) < tolerance / 4:
            vertex = b + math.copysign(tolerance / 4, vertex - b)
        if not (a < vertex < c):
            return True  # the bracket is narrower than the tolerance
        value = f(vertex)
        if value > fb:
            if vertex < b:
                c, fc = b, fb
            else:
                a, fa = b, fb
            b, fb = vertex, value
        elif vertex < b:
            a, fa = vertex, value
        else:
            c, fc = vertex, value


def find_peak(
    function: Callable[[float], float],
    omega_min: float,
    omega_max: float,
    points_per_decade: int = 3,
    tolerance: float = 0.01,
    known: Optional[Iterable] = None,
    max_evaluations: int = 40,
    extend: int = 3,
    method: str = "parabolic",
) -> Peak:
    """The maximum of function(Omega) > 0 and the Omega where it occurs.

    known: {Omega: value} (or pairs) already computed, e.g. W~ on the study's
    Omega list: used for bracketing, never recomputed, and a coarse-grid point
    within a quarter of a grid step of a known one is skipped. tolerance: on
    log10 Omega (see the module docstring). max_evaluations: new calls of
    `function` allowed in all; when the locating stage runs out of them it stops
    with search_converged=False (the bracketing itself raises SearchBudgetError).
    method: "parabolic" or "brent", the locating stage (module docstring).
    """
    if not (tolerance > 0):
        raise ValueError(f"tolerance must be > 0 (decades of Omega), got {tolerance}")
    if method not in METHODS:
        raise ValueError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    evaluations = _Evaluations(function, known or {}, int(max_evaluations))
    grid = coarse_grid(omega_min, omega_max, points_per_decade)
    step = math.log10(grid[1] / grid[0])
    for omega in grid:
        if not evaluations.near(omega, step / 4):
            evaluations(omega)

    # Bracket. Only points inside [omega_min, omega_max] (and the extensions)
    # take part: known values far outside the search range do not widen it.
    low, high = math.log10(grid[0]), math.log10(grid[-1])
    peak_at_edge = False
    for _ in range(extend + 1):
        omegas, values = evaluations.sorted()
        inside = (np.log10(omegas) >= low - 1e-12) & (np.log10(omegas) <= high + 1e-12)
        omegas, values = omegas[inside], values[inside]
        best = int(np.argmax(values))
        if 0 < best < omegas.size - 1:
            break
        if _ == extend:
            peak_at_edge = True
            break
        if best == 0:
            low -= step
            evaluations(10.0**low)
        else:
            high += step
            evaluations(10.0**high)

    search_converged = True
    if not peak_at_edge:
        left, right = math.log10(omegas[best - 1]), math.log10(omegas[best + 1])
        remaining = evaluations.budget - evaluations.calls
        try:
            if remaining < 2:
                raise SearchBudgetError("budget used up by the bracketing")
            if method == "parabolic":
                search_converged = _parabolic(evaluations, left,
                                              math.log10(omegas[best]), right,
                                              tolerance)
            else:
                result = minimize_scalar(
                    lambda x: -evaluations(10.0**x), bounds=(left, right),
                    method="bounded",
                    options={"xatol": tolerance, "maxiter": remaining - 1},
                )
                search_converged = bool(result.success)
        except SearchBudgetError:
            search_converged = False

    # The largest value evaluated in the search range (extensions included).
    omegas, values = evaluations.sorted()
    inside = (np.log10(omegas) >= low - 1e-12) & (np.log10(omegas) <= high + 1e-12)
    omegas, values = omegas[inside], values[inside]
    best = int(np.argmax(values))
    table = evaluations.table
    return Peak(
        omega=float(omegas[best]),
        value=float(values[best]),
        peak_at_edge=peak_at_edge,
        search_converged=search_converged,
        tolerance=float(tolerance),
        omegas=np.array(evaluations.order),
        values=np.array([table[omega] for omega in evaluations.order]),
        evaluations=evaluations.calls,
    )
