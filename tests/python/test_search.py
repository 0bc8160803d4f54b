"""The W~_max search: analytic bells, and the solver's W~(Omega) on a dense grid."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import viscorough as vr
from viscorough.search import SearchBudgetError, coarse_grid, find_peak
from viscorough.study import Study

TINY = Path(__file__).parent / "data" / "tiny_study.toml"


def bell(omega0: float, a: float = 1.3):
    """f = Omega^a / (1 + (Omega/omega0)^(2a)): maximum exactly at omega0,
    value omega0^a / 2, and in x = log10 Omega, f''(x*) = -f(x*) (a ln 10)^2 / 2."""
    return lambda omega: omega**a / (1.0 + (omega / omega0) ** (2 * a))


def test_coarse_grid():
    grid = coarse_grid(1.0, 100.0, 3)
    np.testing.assert_allclose(grid, np.logspace(0, 2, 7))
    assert coarse_grid(2.0, 20.0, 2).size == 3
    with pytest.raises(ValueError):
        coarse_grid(10.0, 1.0, 3)


@pytest.mark.parametrize("method", ["parabolic", "brent"])
@pytest.mark.parametrize("omega0", [0.37, 1.0, 6.8, 7.9, 41.0])
@pytest.mark.parametrize("tolerance", [0.05, 0.01, 0.001])
def test_analytic_bell(omega0, tolerance, method):
    a = 1.3
    peak = find_peak(bell(omega0, a), 0.1, 100.0, points_per_decade=3,
                     tolerance=tolerance, method=method)
    assert peak.search_converged and not peak.peak_at_edge
    # The stated tolerance on log10 Omega ...
    assert abs(math.log10(peak.omega / omega0)) <= tolerance
    # ... and the value within |f''| tol^2 / 2 of the true maximum (from below).
    true = omega0**a / 2
    curvature = true * (a * math.log(10)) ** 2 / 2
    assert true - curvature * tolerance**2 / 2 <= peak.value <= true * (1 + 1e-15)
    assert peak.evaluations == peak.omegas.size
    assert peak.value == peak.values.max()


def test_known_values_are_reused():
    calls = []

    def function(omega):
        calls.append(omega)
        return bell(6.8)(omega)

    grid = coarse_grid(1.0, 46.42, 3)
    known = {omega: bell(6.8)(omega) for omega in grid}
    peak = find_peak(function, 1.0, 46.42, 3, 0.01, known=known)
    assert not set(calls) & set(grid)
    assert peak.evaluations == len(calls) > 0
    assert abs(math.log10(peak.omega / 6.8)) <= 0.01


def test_maximum_outside_the_range():
    # Just beyond the top: found by extending the grid.
    peak = find_peak(bell(150.0), 1.0, 100.0, points_per_decade=3, tolerance=0.01)
    assert not peak.peak_at_edge and abs(math.log10(peak.omega / 150.0)) <= 0.01
    # Far beyond: the edge is returned and flagged.
    peak = find_peak(bell(1e5), 1.0, 100.0, points_per_decade=3, tolerance=0.01,
                     extend=2)
    assert peak.peak_at_edge
    assert peak.omega == pytest.approx(10 ** (2 + 2 / 3))


def test_budget():
    peak = find_peak(bell(6.8), 0.1, 100.0, 3, 1e-6, max_evaluations=12,
                     method="brent")
    assert not peak.search_converged and peak.evaluations <= 12
    # Parabolic interpolation converges faster: it needs a tighter tolerance
    # (or a smaller budget) to run out.
    peak = find_peak(bell(6.8), 0.1, 100.0, 3, 1e-12, max_evaluations=11)
    assert not peak.search_converged and peak.evaluations <= 11
    with pytest.raises(SearchBudgetError):
        find_peak(bell(6.8), 0.1, 100.0, 3, 0.01, max_evaluations=5)
    with pytest.raises(ValueError, match="method must be one of parabolic, brent"):
        find_peak(bell(6.8), 0.1, 100.0, method="golden")


def test_parabolic_needs_fewer_evaluations_than_brent():
    """The point of the parabolic default: it starts from the known triple.
    Measured on these bells: 1 to 4 evaluations after the grid, against 5 to 8."""
    for omega0 in (0.37, 6.8, 7.9, 41.0):
        grid = coarse_grid(0.1, 100.0, 3)
        known = {omega: bell(omega0)(omega) for omega in grid}
        counts = {method: find_peak(bell(omega0), 0.1, 100.0, 3, 0.01, known=known,
                                    method=method).evaluations
                  for method in ("parabolic", "brent")}
        assert counts["parabolic"] < counts["brent"], (omega0, counts)


def test_solver_peak_agrees_with_a_dense_grid():
    """W~(Omega) of one tiny case: the search against a dense Omega grid.

    Truth: the dense grid's maximum, which is within |W''| (d/2)^2 / 2 below the
    true maximum (d its spacing in log10 Omega), as the search is within
    |W''| tol^2 / 2; W'' is estimated from the grid. Each evaluation also
    carries the steady-state error, below a few steady_tol relative.
    """
    study = Study.from_toml(TINY)
    profile = study.make_profile(0, 0)
    material = study.material.build()

    def work(omega):
        law = vr.SinusoidalSeparation.from_dimensionless(
            study.law.s0, study.law.ds, omega, profile.h_rms, study.material.tau)
        result = vr.simulate(profile, material, law, cycles=None,
                             options=study.solver)
        return result.dissipated_work()[-1] / (material.E0 * profile.h_rms**2)

    tolerance = 0.02
    peak = find_peak(work, 2.0, 20.0, points_per_decade=2, tolerance=tolerance)
    assert peak.search_converged and not peak.peak_at_edge

    # A dense grid of its own (not centred on the search's answer): 4 to 16.
    x = np.linspace(math.log10(4.0), math.log10(16.0), 31)
    spacing = x[1] - x[0]
    dense = np.array([work(10.0**value) for value in x])
    best = int(np.argmax(dense))
    assert 0 < best < x.size - 1, "the dense grid must bracket the maximum"
    curvature = abs(dense[best + 1] - 2 * dense[best] + dense[best - 1]) / spacing**2
    noise = 5 * study.solver.steady_tol * dense[best]
    bound = curvature * max(tolerance, spacing / 2) ** 2 / 2 + noise
    assert abs(peak.value - dense.max()) <= bound
    assert abs(math.log10(peak.omega) - x[best]) <= tolerance + spacing
