"""Load control: a prescribed P(t), the mean gap s(t) an output.

* Round trip: the P(t) of a separation-controlled run, prescribed through
  LoadHistory on the same time grid, gives back that run's s(t) (the step
  problems are the same, solved for the other unknown).
* Creep under a constant load (virgin start): the contact set only grows, so
  by Lee–Radok the mean gap is the elastic one at the compliance J(t),
  s(t) = s_elastic(E = 1/J(t), P). The time-discrete schemes satisfy this
  exactly as long as their discrete relaxation stays positive (for the paper's
  scheme J(Δt) < 2 J(0); Δt < 0.118 τ for the paper's solid), since the load
  sums the creep weights of one increment only: a test at any such Δt.
"""

from __future__ import annotations

import numpy as np
import pytest

import viscorough as vr
from conftest import make_rough_profile, paper_material


@pytest.fixture(scope="module")
def profile():
    return make_rough_profile(256)


# Measured max differences of the round trip (both schemes, both starts):
#   cg, tol 1e-10: s 1.4e-10 (relative), p 1.3e-8 (of max p), areas equal;
#   cg, tol 1e-8:  s 1.1e-8,             p 1.9e-6;  tol 1e-12: s 7.1e-13, p 1.8e-10;
#   active-set (direct, any tol): s 7.8e-16, p 6.3e-14.
# Loads are reproduced to 6.7e-16. The pressure, a secondary output of cg's
# load-controlled solve, carries about 200 tol.
TOL = 1e-10
BOUNDS = {"cg": dict(separation=20 * TOL, field=2000 * TOL),
          "active-set": dict(separation=1e-12, field=1e-12)}


@pytest.mark.parametrize("solver", ["cg", "active-set"])
@pytest.mark.parametrize("start", ["virgin", "relaxed"])
@pytest.mark.parametrize("scheme", ["paper", "linear"])
def test_prescribed_load_reproduces_the_separation(profile, scheme, start, solver):
    law = vr.SinusoidalSeparation.from_dimensionless(0.35, 0.035, 6.8, profile.h_rms,
                                                     0.1)
    times = np.linspace(0.0, 2.0 * law.period, 65)
    options = dict(times=times, scheme=scheme, start=start, solver=solver, tol=TOL,
                   keep_fields="all")
    controlled = vr.simulate(profile, paper_material(), law, **options)
    replay = vr.simulate(profile, paper_material(),
                         vr.LoadHistory(times, controlled.load), **options)
    bound = BOUNDS[solver]
    np.testing.assert_allclose(replay.load, controlled.load, rtol=1e-13)
    np.testing.assert_allclose(replay.separation, controlled.separation,
                               rtol=bound["separation"])
    np.testing.assert_array_equal(replay.contact_area, controlled.contact_area)
    np.testing.assert_allclose(replay.pressure, controlled.pressure, rtol=0,
                               atol=bound["field"] * controlled.pressure.max())


def test_load_controlled_steps_record_where_they_started(profile):
    law = vr.SinusoidalSeparation.from_dimensionless(0.35, 0.035, 6.8, profile.h_rms,
                                                     0.1)
    times = np.linspace(0.0, 2.0 * law.period, 65)
    controlled = vr.simulate(profile, paper_material(), law, times=times, tol=TOL)
    replay = vr.simulate(profile, paper_material(),
                         vr.LoadHistory(times, controlled.load), times=times, tol=TOL)
    kinds = (replay.cg_steps, replay.expansion_steps, replay.proportioning_steps)
    np.testing.assert_array_equal(sum(kinds), replay.iterations)
    solved = replay.iterations > 0
    assert solved.sum() > times.size // 2
    assert np.all(replay.initial_residual[solved] > TOL)
    # A warm start that already solves the step records the residual it passed.
    assert np.all(replay.initial_residual[~solved] <= TOL)
    assert np.all(replay.residual <= TOL)


# Measured max relative difference of s(t) from s_elastic(1/J(t)) over 0.5 s
# (5 τ): 25 to 200 steps, both schemes: <= 1.0e-10 (tol 1e-10); areas equal.
# (Paper scheme at 25 steps, Δt = 0.2 τ > 0.118 τ: 5.0e-3 and 12 elements off,
# as expected once its discrete relaxation goes negative.)
@pytest.mark.parametrize("steps", [50, 200])
@pytest.mark.parametrize("scheme", ["paper", "linear"])
def test_creep_under_constant_load(profile, scheme, steps):
    material = paper_material()
    load = vr.elastic_contact(profile, E=material.E0, nu=material.nu,
                              separation=0.5 * profile.h_rms).load
    times = np.linspace(0.0, 0.5, steps + 1)
    result = vr.simulate(profile, material, vr.LoadHistory([0.0, 0.5], [load, load]),
                         times=times, scheme=scheme)
    for k in range(0, steps + 1, steps // 10):
        elastic = vr.elastic_contact(profile, E=1.0 / material.creep(times[k]),
                                     nu=material.nu, load=load)
        assert result.separation[k] == pytest.approx(elastic.separation, rel=1e-9)
        assert result.contact_area[k] == elastic.contact_area
    # It did creep: from the glassy towards the rubbery mean gap.
    assert result.separation[0] > 2 * result.separation[-1]
