"""Lee–Radok: viscoelastic indentation with a contact area that never shrinks.

While every point that has touched stays in contact (s decreasing), the
viscoelastic solution is p(x,t) = ∫ E_R(t − t′) dp₁(x, s(t′)), p₁ the elastic
pressure at unit modulus (DESIGN.md §8). Hence the contact area is the elastic
one at s(t) and the load is P(t) = ∫ E_R(t − t′) dP₁(s(t′)), including the jump
E_R(t) P₁(s(0)) of a virgin start. E_R comes from Material.relaxation_modulus,
itself checked first against the analytic SLS modulus and against the creep
function it must invert.

Tolerances come from a study with 40, 80, 160, 320 steps over the ramp and
reference grids of 200, 400, 800, 1600 elastic solves (largest errors quoted).
"""

from __future__ import annotations

import numpy as np
import pytest

import viscorough as vr
from conftest import make_rough_profile, paper_material

RAMP_TIME = 0.1  # s: 10 relaxation times τ_R = τ E0/E∞ of the paper's solid
REFERENCE_STEPS = 800
MATERIALS = {
    "paper-sls": paper_material(),
    # Two Prony terms: E∞ = 6.67 MPa, relaxation rates 194.8 and 8.56 1/s.
    "prony-2": vr.Material.prony(1e6, [4e-7, 4.5e-7], [0.02, 0.2], nu=0.5),
}
GAUSS_NODES, GAUSS_WEIGHTS = np.polynomial.legendre.leggauss(4)


# --- the relaxation modulus ----------------------------------------------------


def test_relaxation_modulus_is_the_analytic_sls_modulus():
    # E_R(t) = E0 + (E∞ − E0) exp(−t/τ_R), τ_R = τ E0/E∞ (DESIGN.md §1).
    # Measured max relative difference 3.3e-16.
    material = paper_material()
    t = np.linspace(0.0, 1.0, 1001)
    tau_relax = 0.1 * 1e6 / 1e7
    exact = 1e6 + (1e7 - 1e6) * np.exp(-t / tau_relax)
    np.testing.assert_allclose(material.relaxation_modulus(t), exact, rtol=1e-13)


@pytest.mark.parametrize("name", MATERIALS)
def test_relaxation_modulus_inverts_the_creep_function(name):
    # In Laplace space s² Ê_R(s) Ĵ(s) = 1 (E_R and J are inverse under
    # Stieltjes convolution); measured |s² Ê_R Ĵ − 1| <= 1.1e-15.
    material = MATERIALS[name]
    amplitudes, rates = material.relaxation_spectrum()
    coefficients = np.asarray(material.creep_coefficients)
    times = np.asarray(material.times)
    for s in (0.1, 3.0, 50.0, 1e3):
        relaxation_hat = material.E0 / s + np.sum(amplitudes / (s + rates))
        creep_hat = 1.0 / (material.E0 * s) - np.sum(coefficients / (s + 1.0 / times))
        assert s * s * relaxation_hat * creep_hat == pytest.approx(1.0, abs=1e-13)
    # The ends: E_R(0) = E∞ = 1/J(0), E_R(∞) = E0.
    assert material.relaxation_modulus(0.0) == pytest.approx(material.E_inf, rel=1e-13)
    assert material.relaxation_modulus(1e3) == pytest.approx(material.E0, rel=1e-13)
    # E(ω) from the relaxation spectrum equals complex_modulus (from J);
    # measured 2.0e-15.
    omega = np.logspace(-2, 4, 13)[:, None]
    from_relaxation = material.E0 + np.sum(
        amplitudes * 1j * omega / (1j * omega + rates), axis=1
    )
    np.testing.assert_allclose(from_relaxation, material.complex_modulus(omega[:, 0]),
                               rtol=1e-13)


# --- the ramp --------------------------------------------------------------------


@pytest.fixture(scope="module")
def ramp():
    """Rough profile, s from 1.2 h_rms down to 0.35 h_rms, and P₁ on a fine grid."""
    profile = make_rough_profile(256)
    law = vr.SeparationHistory(
        [0.0, RAMP_TIME], [1.2 * profile.h_rms, 0.35 * profile.h_rms]
    )
    fine_times = np.linspace(0.0, RAMP_TIME, REFERENCE_STEPS + 1)
    unit_loads = np.array([
        vr.elastic_contact(profile, E=1.0, nu=0.5, separation=s).load
        for s in law(fine_times)
    ])
    return profile, law, fine_times, unit_loads


def lee_radok_load(material, fine_times, unit_loads, t):
    """P(t) = E_R(t) P₁(0) + Σ_j (ΔP₁_j/Δt_j) ∫_{t_j}^{t_j+1} E_R(t − t′) dt′.

    P₁ linear between the fine times (second order in their spacing), each
    integral by 4-point Gauss–Legendre (exact to ~(Δt/τ_R)^8); t a fine time.
    """
    j = int(np.argmin(np.abs(fine_times - t)))
    lower, upper = fine_times[:j], fine_times[1 : j + 1]
    middle, half = (lower + upper) / 2, (upper - lower) / 2
    nodes = middle[:, None] + half[:, None] * GAUSS_NODES
    integrals = (material.relaxation_modulus(t - nodes) @ GAUSS_WEIGHTS) * half
    rates = np.diff(unit_loads[: j + 1]) / np.diff(fine_times[: j + 1])
    return material.relaxation_modulus(t) * unit_loads[0] + np.sum(rates * integrals)


# Measured max relative load error at t = T/4, T/2, 3T/4, T with 160 steps
# (reference of 800 elastic solves; its own error, against 1600, <= 2.5e-6):
#   paper-sls: paper 5.2e-3, linear 5.4e-5;  prony-2: paper 6.7e-3, linear 2.1e-5.
# With 80 steps: paper 1.0e-2 / 1.4e-2, linear 1.7e-4 / 1.2e-4.
LOAD_TOLERANCE = {"paper": 1.5e-2, "linear": 2e-4}


@pytest.mark.parametrize("solver", ["cg", "active-set"])
@pytest.mark.parametrize("scheme", ["paper", "linear"])
@pytest.mark.parametrize("name", MATERIALS)
def test_ramp_load_is_the_lee_radok_load(ramp, name, scheme, solver):
    profile, law, fine_times, unit_loads = ramp
    material = MATERIALS[name]
    times = np.linspace(0.0, RAMP_TIME, 161)
    result = vr.simulate(profile, material, law, times=times, scheme=scheme,
                         solver=solver)
    # Lee–Radok's premise: the contact area never shrinks on this ramp.
    assert np.all(np.diff(result.contact_area) >= 0)
    for t in (0.25, 0.5, 0.75, 1.0):
        t = t * RAMP_TIME
        step = int(np.argmin(np.abs(times - t)))
        exact = lee_radok_load(material, fine_times, unit_loads, t)
        assert result.load[step] == pytest.approx(exact, rel=LOAD_TOLERANCE[scheme])


@pytest.mark.parametrize("scheme", ["paper", "linear"])
def test_ramp_contact_area_is_the_elastic_one(ramp, scheme):
    # The time-discrete solution has u = G * p₁ exactly on a growing contact set,
    # so the contact set is the elastic one at every step whatever Δt: measured
    # identical element counts at every step, for 20 to 320 steps, both schemes
    # and both materials. One element of slack for a node at round-off pressure.
    profile, law, _, _ = ramp
    times = np.linspace(0.0, RAMP_TIME, 41)
    result = vr.simulate(profile, MATERIALS["prony-2"], law, times=times, scheme=scheme)
    for s, area in zip(result.separation, result.contact_area):
        elastic = vr.elastic_contact(profile, E=1.0, nu=0.5, separation=s)
        assert abs(area - elastic.contact_area) <= profile.spacing
    assert np.ptp(result.contact_area) > 20 * profile.spacing  # the area did grow


# --- a step and hold ---------------------------------------------------------------


# Measured max relative error over the hold (0.05 s = 5 τ_R), 25/50/100/200 steps:
#   paper 1.0e-1, 5.0e-2, 2.5e-2, 1.2e-2;  linear 3.3e-3, 8.3e-4, 2.1e-4, 5.2e-5.
HOLD_TOLERANCE = {"paper": 5e-2, "linear": 1e-3}


@pytest.mark.parametrize("scheme", ["paper", "linear"])
def test_step_and_hold_relaxes_as_the_relaxation_modulus(scheme):
    # Virgin start: s jumps to s0 at t = 0 and stays; the contact set is fixed,
    # so P(t) = E_R(t) P₁(s0), and P(0) = E∞ P₁(s0) exactly (glassy jump).
    profile = make_rough_profile(256)
    material = paper_material()
    s0 = 0.6 * profile.h_rms
    unit_load = vr.elastic_contact(profile, E=1.0, nu=0.5, separation=s0).load
    times = np.linspace(0.0, 0.05, 101)
    law = vr.SeparationHistory([0.0, 0.05], [s0, s0])
    result = vr.simulate(profile, material, law, times=times, scheme=scheme)
    exact = material.relaxation_modulus(times) * unit_load
    # Measured 2.2e-16 at t = 0 (both solves see the same problem up to scale).
    assert result.load[0] == pytest.approx(exact[0], rel=1e-9)
    np.testing.assert_allclose(result.load, exact, rtol=HOLD_TOLERANCE[scheme])
    assert np.ptp(result.contact_area) == 0
