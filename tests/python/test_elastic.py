"""Elastic contact of a sinusoid against Westergaard's solution (DESIGN.md §8).

h(x) = Δ cos(2πx/λ) on a half-plane of modulus E*, p* = π E* Δ / λ, P = p̄/p*:

* half-width a_h of the contact:  sin²(π a_h / λ) = P;
* mean gap:                       s/Δ = 1 − P + P ln P;
* pressure (Johnson, Contact Mechanics, Eq. 13.8):
      p(x) = 2 p̄ cos(πx/λ) / sin²(πa_h/λ) · sqrt(sin²(πa_h/λ) − sin²(πx/λ))
           = 2 p* cos(πx/λ) sqrt(P − sin²(πx/λ))   for |x| < a_h.

The closed forms are checked first against each other, independently of the
code (quadrature and a fine numpy FFT), then both solvers against them under
separation and load control. Tolerances come from a study over N = 256, 512,
1024, 2048 and 19 separations s/Δ in [0.05, 0.95] (largest errors quoted).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq

import viscorough as vr
from conftest import make_rough_profile

LENGTH = 1e-4  # λ (m)
AMPLITUDE = 1e-6  # Δ (m)
MODULUS = 1e6  # E (Pa)
NU = 0.3  # not 0.5, so that the factor 1 − ν² is exercised
E_STAR = MODULUS / (1.0 - NU**2)
P_STAR = np.pi * E_STAR * AMPLITUDE / LENGTH  # full-contact mean pressure (Pa)
N_POINTS = 1024
SOLVERS = ("cg", "active-set")
GAP_FRACTIONS = (0.1, 0.3, 0.5, 0.7, 0.9)  # s/Δ

def westergaard_profile(n_points: int) -> vr.Profile:
    x = np.arange(n_points) / n_points
    return vr.Profile(AMPLITUDE * np.cos(2.0 * np.pi * x), LENGTH)


def westergaard_mean_gap(load_ratio: float) -> float:
    """s (m) for P = p̄/p* in (0, 1]."""
    return AMPLITUDE * (1.0 - load_ratio + load_ratio * np.log(load_ratio))


def westergaard_load_ratio(mean_gap: float) -> float:
    """P = p̄/p* for 0 < s < Δ (inverse of westergaard_mean_gap, monotonic)."""
    return brentq(lambda P: westergaard_mean_gap(P) - mean_gap, 1e-300, 1.0,
                  xtol=1e-300, rtol=1e-15)


def westergaard_half_width(load_ratio: float) -> float:
    return LENGTH / np.pi * np.arcsin(np.sqrt(load_ratio))


def westergaard_pressure(x, load_ratio: float) -> np.ndarray:
    """p(x) (Pa), x measured from the crest of the sinusoid."""
    psi = np.pi * np.asarray(x, dtype=float) / LENGTH
    inside = load_ratio - np.sin(psi) ** 2
    root = np.sqrt(np.clip(inside, 0.0, None))
    return np.where(inside > 0, 2.0 * P_STAR * np.abs(np.cos(psi)) * root, 0.0)


def centred(profile: vr.Profile) -> np.ndarray:
    """Sample positions in [-λ/2, λ/2), measured from the crest at x = 0."""
    x = profile.x
    return np.where(x < profile.length / 2, x, x - profile.length)


def relative_rms(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.sqrt(np.mean((a - b) ** 2) / np.mean(b**2)))


# --- the closed forms, checked without the code under test ------------------


@pytest.mark.parametrize("load_ratio", [0.05, 0.4, 0.9])
def test_closed_form_pressure_has_mean_p_bar(load_ratio):
    # (1/λ) ∫ p dx = p̄ = P p*: the 2 p̄ / sin² prefactor is right.
    half_width = westergaard_half_width(load_ratio)
    integral, _ = quad(westergaard_pressure, -half_width, half_width,
                       args=(load_ratio,), epsabs=0, epsrel=1e-12)
    assert integral / LENGTH == pytest.approx(load_ratio * P_STAR, rel=1e-9)


@pytest.mark.parametrize("load_ratio", [0.05, 0.4, 0.9])
def test_closed_form_pressure_closes_the_gap_at_the_mean_gap_relation(load_ratio):
    # u = G * p with the continuous half-plane kernel û = 2 p̂ / (E* |q|),
    # evaluated by numpy on 2^16 points: inside the contact s = h − u must be
    # constant and equal to Δ(1 − P + P ln P). Measured max |s − s_exact| over
    # |x| < 0.95 a_h: 4.9e-6 Δ (2^12 points), 8.6e-7 Δ (2^14), 9.4e-8 Δ (2^16).
    n = 2**16
    x = (np.arange(n) / n - 0.5) * LENGTH
    pressure = westergaard_pressure(x, load_ratio)
    q = 2.0 * np.pi * np.fft.rfftfreq(n, d=LENGTH / n)
    multiplier = np.zeros_like(q)
    multiplier[1:] = 2.0 / (E_STAR * q[1:])
    u = np.fft.irfft(np.fft.rfft(pressure) * multiplier, n)
    heights = AMPLITUDE * np.cos(2.0 * np.pi * x / LENGTH)
    inside = np.abs(x) < 0.95 * westergaard_half_width(load_ratio)
    mean_gap = heights[inside] - u[inside]
    error = np.abs(mean_gap - westergaard_mean_gap(load_ratio)) / AMPLITUDE
    assert error.max() < 1e-6


# --- the solvers under separation control ------------------------------------


@pytest.fixture(scope="module")
def profile():
    return westergaard_profile(N_POINTS)


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("gap_fraction", GAP_FRACTIONS)
def test_separation_control_load_half_width_and_pressure(profile, solver, gap_fraction):
    mean_gap = gap_fraction * AMPLITUDE
    load_ratio = westergaard_load_ratio(mean_gap)
    sol = vr.elastic_contact(profile, E=MODULUS, nu=NU, separation=mean_gap,
                             solver=solver)
    computed_ratio = sol.load / LENGTH / P_STAR

    # Load against the mean-gap relation. Measured max |ΔP/P|: 4.6e-4 (N=256),
    # 1.9e-4 (512), 5.3e-5 (1024), 9.7e-6 (2048); same for both solvers.
    assert computed_ratio == pytest.approx(load_ratio, rel=2e-4)

    # p̄ against the half-width: A/2 vs (λ/π) arcsin sqrt(P). The discrete area
    # counts whole elements; measured |A/2 − a_h| <= 0.60 a for every N.
    half_width = westergaard_half_width(computed_ratio)
    assert abs(sol.contact_area / 2 - half_width) <= 1.0 * profile.spacing

    # Pressure distribution. Measured at N=1024: relative rms error <= 4.3e-3
    # (N=512: 1.3e-2, 2048: 2.7e-3; dominated by the square-root edges), and
    # max error for |x| < 0.8 a_h <= 2.5e-4 p_max (512: 2.0e-3, 2048: 2.0e-4).
    x = centred(profile)
    exact = westergaard_pressure(x, load_ratio)
    assert relative_rms(sol.pressure, exact) < 1e-2
    interior = np.abs(x) < 0.8 * westergaard_half_width(load_ratio)
    assert np.max(np.abs(sol.pressure - exact)[interior]) < 1e-3 * exact.max()

    # Outputs agree with each other: load from the pressure, gap complementary.
    assert sol.load == pytest.approx(profile.spacing * sol.pressure.sum(), rel=1e-12)
    assert sol.separation == mean_gap
    assert np.all(sol.pressure >= 0)
    assert np.min(sol.gap) > -1e-9 * AMPLITUDE
    assert np.max(np.abs(sol.gap[sol.pressure > 0])) < 1e-8 * AMPLITUDE


# --- the solvers under load control ------------------------------------------


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("load_ratio", [0.02, 0.2, 0.5, 0.8])
def test_load_control_mean_gap_half_width_and_pressure(profile, load_ratio, solver):
    load = load_ratio * P_STAR * LENGTH
    sol = vr.elastic_contact(profile, E=MODULUS, nu=NU, load=load, solver=solver)
    assert sol.load == pytest.approx(load, rel=1e-12)

    # Mean gap against s/Δ = 1 − P + P ln P. Measured max |Δs|/Δ at these loads,
    # both solvers: 2.6e-5 (N=256), 5.3e-6 (512), 2.0e-6 (1024), 5.0e-7 (2048).
    assert abs(sol.separation - westergaard_mean_gap(load_ratio)) < 1e-5 * AMPLITUDE

    # Half-width and pressure: same measured errors as under separation control.
    assert abs(sol.contact_area / 2 - westergaard_half_width(load_ratio)) <= (
        1.0 * profile.spacing
    )
    exact = westergaard_pressure(centred(profile), load_ratio)
    assert relative_rms(sol.pressure, exact) < 1e-2


@pytest.mark.parametrize("load_ratio", [0.2, 0.8])
def test_active_set_load_control_equals_cg(load_ratio):
    # Two algorithms, one discrete problem (N = 64). Measured: mean gaps within
    # 1.2e-9 (relative), pressures within 2.6e-9 of the maximum (tol 1e-10; the
    # pressure of cg's load-control iteration carries up to ~200 tol, see
    # test_load_control). Before the fix in the working tree the active-set
    # solver cycled to max_iterations here (right-hand side h − s_old).
    profile = westergaard_profile(64)
    load = load_ratio * P_STAR * LENGTH
    cg = vr.elastic_contact(profile, E=MODULUS, nu=NU, load=load)
    direct = vr.elastic_contact(profile, E=MODULUS, nu=NU, load=load,
                                solver="active-set", max_iterations=50)
    assert direct.iterations <= 10
    assert direct.separation == pytest.approx(cg.separation, rel=1e-8)
    np.testing.assert_allclose(direct.pressure, cg.pressure, rtol=0,
                               atol=1e-7 * cg.pressure.max())


def test_mean_gap_error_converges_at_second_order():
    # The discretisation error itself must fall with N, about as a^2. Measured
    # sum over the three loads of |Δs|/Δ: 1.9e-5 (N=256), 1.6e-6 (1024), a
    # ratio of 12 (order 1.8); 16 would be exactly second order.
    errors = []
    for n_points in (256, 1024):
        profile = westergaard_profile(n_points)
        total = 0.0
        for load_ratio in (0.2, 0.5, 0.8):
            sol = vr.elastic_contact(profile, E=MODULUS, nu=NU,
                                     load=load_ratio * P_STAR * LENGTH)
            total += abs(sol.separation - westergaard_mean_gap(load_ratio))
        errors.append(total)
    assert errors[0] / errors[1] > 6.0


# --- cg near first contact ---------------------------------------------------


def test_cg_equals_active_set_near_first_contact():
    # One- and two-node contact sets, where a projected CG is most fragile (the
    # solver skeleton of 06ffa7f stopped on a 0/0 step at 10 of these 801
    # separations, when the gap of a one-node set came out exactly 0 while other
    # nodes interpenetrated). The direct solver is the reference; measured:
    # identical contact areas, max relative load difference 2.2e-9 at tol =
    # 1e-10 (seed 1: 1.5e-9).
    profile = make_rough_profile(256)
    separations = np.linspace(0.35 * profile.h_rms, profile.heights.max(), 801)
    for s in separations[separations > 1.2 * profile.h_rms]:
        cg = vr.elastic_contact(profile, E=1.0, nu=0.5, separation=s)
        direct = vr.elastic_contact(profile, E=1.0, nu=0.5, separation=s,
                                    solver="active-set")
        assert cg.contact_area == direct.contact_area
        assert cg.load == pytest.approx(direct.load, rel=2e-8, abs=1e-300)
