"""The hereditary integral and the contact solve, each against a second route.

* history="recursive" (internal variables, O(N·M) per step) equals the literal
  full sum of paper Eq. 14 ("full-sum") to round-off, in whole simulations;
* M = 0, and Prony terms with C_m = 0 (E∞ = E0), give the elastic answer at
  every step, whatever the scheme and the start;
* solver="active-set" (direct, paper appendix) equals solver="cg".

All on the paper's law (s̃0 = 0.35, Δs̃ = 0.035, Ω = 6.8) over two cycles of a
256-point rough profile (DESIGN.md §8).
"""

from __future__ import annotations

import numpy as np
import pytest

import viscorough as vr
from conftest import make_rough_profile, paper_material

STEPS_PER_CYCLE = 32


@pytest.fixture(scope="module")
def profile():
    return make_rough_profile(256)


def paper_law(profile, tau=0.1):
    return vr.SinusoidalSeparation.from_dimensionless(0.35, 0.035, 6.8, profile.h_rms,
                                                      tau)


def run(profile, material, steps_per_cycle=STEPS_PER_CYCLE, **options):
    return vr.simulate(profile, material, paper_law(profile), cycles=2,
                       steps_per_cycle=steps_per_cycle, keep_fields="all", **options)


def max_relative(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


# Recursive vs full-sum (two Prony terms), both schemes, both starts. With the
# direct solver the comparison is of the history alone: measured max relative
# differences P 1.7e-15, p 2.7e-14, u 8.1e-16, W 5.1e-15, hence 1e-12. cg
# iterates from round-off-different data, and its path can branch (FFTW may
# pick another plan in another process): measured from 1e-15 up to P 1e-10,
# p 1.2e-9 at tol = 1e-10, so cg is held to the tolerance level, as cg against
# active-set below (P 20 tol, fields 100 tol).
TOL = 1e-10
BOUNDS = {"active-set": dict(load=1e-12, field=1e-12),
          "cg": dict(load=20 * TOL, field=100 * TOL)}


@pytest.mark.parametrize("solver", ["cg", "active-set"])
@pytest.mark.parametrize("start", ["virgin", "relaxed"])
@pytest.mark.parametrize("scheme", ["paper", "linear"])
def test_recursion_equals_full_sum(profile, scheme, start, solver):
    material = vr.Material.prony(1e6, [4e-7, 4.5e-7], [0.02, 0.2], nu=0.5)
    options = dict(scheme=scheme, start=start, solver=solver)
    recursive = run(profile, material, history="recursive", **options)
    full_sum = run(profile, material, history="full-sum", **options)
    bound = BOUNDS[solver]
    assert max_relative(recursive.load, full_sum.load) < bound["load"]
    assert max_relative(recursive.pressure, full_sum.pressure) < bound["field"]
    assert max_relative(recursive.displacement, full_sum.displacement) < bound["field"]
    np.testing.assert_array_equal(recursive.contact_area, full_sum.contact_area)
    np.testing.assert_allclose(recursive.dissipated_work(), full_sum.dissipated_work(),
                               rtol=bound["load"])


def test_recursion_equals_full_sum_on_a_nonuniform_grid(profile):
    # Non-uniform Δt is allowed (DESIGN.md §3): the recursion must still be exact.
    # Measured on this grid: P 1.4e-15, p 4.7e-15 (active-set).
    material = paper_material()
    rng = np.random.default_rng(3)
    times = np.concatenate([[0.0], np.cumsum(rng.uniform(0.5, 1.5, 60))]) * 2e-3
    law = vr.SeparationHistory(times, profile.h_rms * (0.35 + 0.1 * np.cos(40 * times)))
    results = [
        vr.simulate(profile, material, law, solver="active-set", history=history,
                    keep_fields="all")
        for history in ("recursive", "full-sum")
    ]
    assert max_relative(results[0].load, results[1].load) < 1e-12
    assert max_relative(results[0].pressure, results[1].pressure) < 1e-12


# Elastic limits against one-shot elastic solves at each step's separation.
# Measured max relative differences: active-set P 0, p 0, u 3.5e-16; cg (warm-
# started in the stepper, cold in elastic_contact, tol 1e-10) P 3.9e-10,
# p 1.2e-9, u 2.5e-10 (largest over two versions of the cg solver);
# contact areas identical.
ELASTIC = {"active-set": 1e-12, "cg": 1e-8}
ELASTIC_MATERIALS = {
    "no-terms": vr.Material.elastic(2e6, nu=0.3),
    "zero-coefficient": vr.Material.prony(2e6, [0.0], [0.1], nu=0.3),
    "two-zero-coefficients": vr.Material.prony(2e6, [0.0, 0.0], [0.1, 1.0], nu=0.3),
}


@pytest.mark.parametrize("solver", ["cg", "active-set"])
@pytest.mark.parametrize(
    "name, scheme, start",
    [("no-terms", "paper", "virgin"), ("no-terms", "linear", "relaxed"),
     ("zero-coefficient", "paper", "relaxed"), ("zero-coefficient", "linear", "virgin"),
     ("two-zero-coefficients", "linear", "virgin"),
     ("two-zero-coefficients", "paper", "relaxed")],
)
def test_elastic_material_gives_the_elastic_answer_step_by_step(
    profile, name, scheme, start, solver
):
    result = vr.simulate(profile, ELASTIC_MATERIALS[name], paper_law(profile),
                         steps_per_cycle=16, cycles=1, scheme=scheme, start=start,
                         solver=solver, keep_fields="all")
    bound = ELASTIC[solver]
    for step, s in enumerate(result.separation):
        elastic = vr.elastic_contact(profile, E=2e6, nu=0.3, separation=s,
                                     solver=solver)
        assert result.load[step] == pytest.approx(elastic.load, rel=bound)
        assert result.contact_area[step] == elastic.contact_area
        assert max_relative(result.pressure[step], elastic.pressure) < bound
        assert max_relative(result.displacement[step], elastic.displacement) < bound
    # No hysteresis: W = 0 to the same relative accuracy (measured |W| below
    # 3e-14 of ∮|P ds|).
    scale = np.sum(np.abs(result.load[1:] * np.diff(result.separation)))
    assert np.all(np.abs(result.dissipated_work()) < bound * scale)


def test_sls_with_equal_moduli_is_elastic():
    material = vr.Material.standard_linear_solid(2e6, 2e6, 0.1, nu=0.3)
    assert material.terms == 0 and material.E_inf == material.E0 == 2e6


# cg against active-set, whole simulations. Measured max relative differences
# (both schemes): at tol 1e-10 P 1.8e-10, p 8.8e-10, W 1.8e-10; at tol 1e-8
# P 1.4e-8, p 9.2e-8, W 8.3e-9: they scale with tol; contact areas identical.
@pytest.mark.parametrize("scheme", ["paper", "linear"])
@pytest.mark.parametrize("tol", [1e-8, 1e-10])
def test_active_set_equals_cg(profile, scheme, tol):
    material = paper_material()
    cg = run(profile, material, scheme=scheme, solver="cg", tol=tol)
    direct = run(profile, material, scheme=scheme, solver="active-set", tol=tol)
    assert np.all(cg.residual <= tol) and np.all(direct.residual <= tol)
    assert max_relative(cg.load, direct.load) < 20 * tol
    assert max_relative(cg.pressure, direct.pressure) < 100 * tol
    np.testing.assert_allclose(cg.dissipated_work(), direct.dissipated_work(),
                               rtol=20 * tol)
    np.testing.assert_array_equal(cg.contact_area, direct.contact_area)
