"""Work dissipated per cycle, W = ∮ P d(−s) ≥ 0 (DESIGN.md §5, §8).

Truths: the second law (W ≥ 0 in the periodic steady state, and over the
first cycle from the relaxed state, which has the least free energy at s0);
the elastic limits Ω → 0 (relaxed, E0) and Ω → ∞ (glassy, E∞), where W → 0 as
the loss modulus does, W ∝ Ω and W ∝ 1/Ω; the bell in between; and, for a
small amplitude Δs, linear response about the relaxed state,

    W̃ ≈ π Δs̃² K̃ E''(Ω)/E0,   K̃ = −dP̃/ds̃ elastic (E0) at s̃0,

exact as Δs → 0, whose maximum for the paper's solid is at Ω = E∞/E0 = 10.
"""

from __future__ import annotations

import numpy as np
import pytest

import viscorough as vr
from conftest import make_rough_profile, paper_material

MEAN, AMPLITUDE, TAU = 0.35, 0.035, 0.1  # s̃0, Δs̃, τ (s)
OMEGAS = (1e-3, 1e-2, 1e-1, 1.0, 3.0, 10.0, 30.0, 100.0, 1e3)


@pytest.fixture(scope="module")
def profile():
    return make_rough_profile(256)


def steady_run(profile, omega, amplitude=AMPLITUDE, steps_per_cycle=32):
    law = vr.SinusoidalSeparation.from_dimensionless(MEAN, amplitude, omega,
                                                     profile.h_rms, TAU)
    return vr.simulate(profile, paper_material(), law, steps_per_cycle=steps_per_cycle,
                       cycles=None, start="relaxed")


@pytest.fixture(scope="module")
def sweep(profile):
    """W̃ per cycle (relaxed start, until steady) for each Ω."""
    scale = paper_material().E0 * profile.h_rms**2
    return {omega: steady_run(profile, omega).dissipated_work() / scale
            for omega in OMEGAS}


def test_sign_convention_and_trapezoid(profile):
    # W = ∮ P d(−s) = −∫ P ds/dt dt by the trapezoid rule in t over the stored
    # steps of each cycle, ds/dt = −Δs ω cos(ωt) exact; "separation": the
    # trapezoid rule in s. Both recomputed here from the arrays; loading (s
    # falling) must lie above unloading in the P–s plane, so that W > 0.
    result = steady_run(profile, 6.8)
    part = result.last_cycle()
    load, separation, times = result.load[part], result.separation[part], result.time[part]
    law = result.law
    integrand = load * law.amplitude * law.omega * np.cos(law.omega * times)
    by_hand = np.sum(0.5 * (integrand[1:] + integrand[:-1]) * np.diff(times))
    assert result.dissipated_work()[-1] == pytest.approx(by_hand, rel=1e-13)
    in_separation = -np.sum(0.5 * (load[1:] + load[:-1]) * np.diff(separation))
    assert result.dissipated_work("separation")[-1] == pytest.approx(in_separation,
                                                                     rel=1e-14)
    assert by_hand > 0 and in_separation > 0
    falling = np.diff(separation) < 0
    middle_load = 0.5 * (load[1:] + load[:-1])
    middle_gap = 0.5 * (separation[1:] + separation[:-1])
    # At equal s the loading branch carries more load (compare by interpolation).
    order = np.argsort(middle_gap[~falling])
    unloading = np.interp(middle_gap[falling], middle_gap[~falling][order],
                          middle_load[~falling][order])
    assert np.all(middle_load[falling] >= unloading)


def test_work_is_non_negative(sweep):
    for omega, work in sweep.items():
        assert work[-1] > 0, omega  # periodic steady state
        assert work[0] > 0, omega  # first cycle from the relaxed state


def test_work_vanishes_in_both_elastic_limits(sweep):
    # Measured W̃: 1.27e-4 (Ω = 1e-3), 1.27e-3 (1e-2), 8.54e-2 (100), 8.63e-3
    # (1e3), against a maximum of 0.498 (Ω = 10): ratios 2.6e-4 and 1.7e-2.
    peak = max(work[-1] for work in sweep.values())
    assert sweep[1e-3][-1] < 1e-3 * peak
    assert sweep[1e3][-1] < 3e-2 * peak
    # ... and at the rate of the loss modulus: slopes +1 and −1 in log–log.
    # Measured 1.0009 and −0.9956.
    low = np.log10(sweep[1e-2][-1] / sweep[1e-3][-1])
    high = np.log10(sweep[1e3][-1] / sweep[1e2][-1])
    assert low == pytest.approx(1.0, abs=0.02)
    assert high == pytest.approx(-1.0, abs=0.02)


def test_work_is_a_bell(sweep):
    # Rises up to the maximum, falls after it; the maximum is at Ω = 10 on
    # this grid (measured W̃ 0.324, 0.498, 0.265 at Ω = 3, 10, 30).
    works = np.array([sweep[omega][-1] for omega in OMEGAS])
    peak = int(np.argmax(works))
    assert OMEGAS[peak] == 10.0
    assert np.all(np.diff(works[: peak + 1]) > 0)
    assert np.all(np.diff(works[peak:]) < 0)


def loss_prediction(profile, amplitude, omega):
    material = paper_material()

    def load(mean_gap):  # P̃ of the relaxed (E0) elastic contact
        solution = vr.elastic_contact(profile, E=material.E0, nu=material.nu,
                                      separation=mean_gap * profile.h_rms)
        return solution.load / (material.E0 * profile.h_rms)

    stiffness = (load(MEAN - amplitude) - load(MEAN + amplitude)) / (2 * amplitude)
    loss = np.imag(material.complex_modulus(omega / TAU)) / material.E0
    return np.pi * amplitude**2 * stiffness * loss


# Measured W̃/prediction at Δs̃ = 0.035, 0.0175, 0.00875 (32 steps per cycle):
#   Ω = 0.01: 0.982, 0.985, 0.988;   Ω = 1: 0.966, 0.982, 0.990;
#   Ω = 10:   0.768, 0.870, 0.922;   Ω = 100: 0.666, 0.815, 0.891.
# The error falls about linearly with the amplitude (ratios 0.55-0.60 per
# halving); at Ω = 0.01 the remaining 1.2 % is the time step (0.3 % at 64).
def test_small_amplitude_work_is_the_linear_response(profile):
    scale = paper_material().E0 * profile.h_rms**2
    errors = {}
    for amplitude in (0.0175, 0.00875):
        for omega in (0.01, 1.0, 10.0, 100.0):
            work = steady_run(profile, omega, amplitude).dissipated_work()[-1] / scale
            errors[amplitude, omega] = abs(work / loss_prediction(profile, amplitude,
                                                                  omega) - 1)
    for omega in (0.01, 1.0, 10.0, 100.0):
        assert errors[0.00875, omega] < 0.15
    for omega in (10.0, 100.0):
        assert errors[0.00875, omega] < 0.7 * errors[0.0175, omega]
