"""Scale invariance on a half-plane (DESIGN.md §5, §8).

With s̃ = s/h_rms, t̃ = t/τ and Ω = ωτ held fixed, P̃ = P/(E0 h_rms), ã = A/λ and
W̃ = W/(E0 h_rms²) depend on the shape of the profile only: scaling the heights
by c, the period by c′, τ by c″ or both moduli by k leaves them unchanged
(linearity, and a kernel homogeneous of degree −1 in q). Factors are not
powers of two, so that nothing is exact by accident of binary arithmetic.
"""

from __future__ import annotations

import numpy as np
import pytest

import viscorough as vr
from conftest import make_rough_profile, paper_material

LAW = dict(s0=0.35, ds=0.035, Omega=6.8)


@pytest.fixture(scope="module")
def profile():
    return make_rough_profile(256)


def dimensionless_run(profile, material, solver):
    law = vr.SinusoidalSeparation.from_dimensionless(
        **LAW, h_rms=profile.h_rms, tau=material.times[0]
    )
    result = vr.simulate(profile, material, law, steps_per_cycle=32, cycles=2,
                         keep_fields="last-cycle", solver=solver)
    return result, vr.dimensionless(result)


@pytest.fixture(scope="module")
def base(profile):
    return {solver: dimensionless_run(profile, paper_material(), solver)
            for solver in ("active-set", "cg")}


# Measured max differences against the unscaled run, over these cases, with
# the direct solver: P̃ 5.3e-16 (relative), ã 1.1e-16, W̃ 7.4e-16 (relative),
# ũ 8.0e-16 (relative), p λ/h 3.6e-14 of its maximum: round-off, hence 1e-12.
# cg measured the same (P̃ 4.2e-16, p λ/h 3.3e-14), but it sees round-off-
# different data and its path may branch: it is held to its tolerance
# (tol = 1e-10; P̃ 20 tol, fields 100 tol, as in test_history).
BOUNDS = {"active-set": dict(load=1e-12, field=1e-12),
          "cg": dict(load=2e-9, field=1e-8)}


@pytest.mark.parametrize("solver", ["active-set", "cg"])
@pytest.mark.parametrize(
    "height_factor, length_factor, tau, modulus_factor",
    [(3.7, 1.0, 0.1, 1.0), (1.0, 0.29, 0.1, 1.0), (0.013, 41.0, 0.1, 1.0),
     (1.0, 1.0, 0.37, 1.0), (2.3, 0.61, 0.1, 7.1)],
)
def test_dimensionless_results_do_not_depend_on_scales(
    profile, base, height_factor, length_factor, tau, modulus_factor, solver
):
    result0, reference = base[solver]
    bound = BOUNDS[solver]
    scaled_profile = profile.scaled(height_factor, length_factor)
    material = paper_material(E0=1e6 * modulus_factor, E_inf=1e7 * modulus_factor,
                              tau=tau)
    result, scaled = dimensionless_run(scaled_profile, material, solver)

    def relative(a, b):
        return np.max(np.abs(a - b)) / np.max(np.abs(b))

    assert relative(scaled.load, reference.load) < bound["load"]
    assert np.max(np.abs(scaled.contact_fraction - reference.contact_fraction)) < 1e-12
    assert relative(scaled.dissipated_work, reference.dissipated_work) < bound["load"]
    assert relative(scaled.displacement, reference.displacement) < bound["field"]
    np.testing.assert_allclose(scaled.time, reference.time, rtol=1e-13)
    np.testing.assert_allclose(scaled.separation, reference.separation, rtol=1e-13)
    # p̃ = p/E0 itself scales with the slopes h/λ; p λ/(E0 h_rms) does not.
    np.testing.assert_allclose(
        scaled.pressure * length_factor / height_factor, reference.pressure,
        rtol=0, atol=bound["field"] * np.max(reference.pressure),
    )
    # The dimensional results did scale (the check above is not vacuous).
    assert result.load.max() == pytest.approx(
        result0.load.max() * height_factor * modulus_factor, rel=1e-12
    )
    assert result.dissipated_work()[-1] == pytest.approx(
        result0.dissipated_work()[-1] * height_factor**2 * modulus_factor, rel=1e-12
    )
