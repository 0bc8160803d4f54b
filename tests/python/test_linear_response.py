"""The linear-response estimate W = pi k~ E''(omega) ds^2 (issue 16).

Truths: Westergaard's sinusoid (DESIGN.md section 8), whose mean gap
s/Delta = 1 - P + P ln P (P = p_mean / p*, p* = pi E* Delta / lambda,
E* = E / (1 - nu^2)) gives ds/dP = Delta ln P; with the load per unit length
L = lambda p* P, dL/ds = lambda p* / (Delta ln P), so

    k~ = -(1/E) dL/ds = -pi / ((1 - nu^2) ln P);

a central difference of two elastic solves; and full simulations to the
periodic steady state, which equal the estimate while the contact set holds.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import brentq

import viscorough as vr
from conftest import make_rough_profile, paper_material

TAU = 0.1  # the paper's solid's tau (s): Omega = omega tau
MEAN = 0.35  # s~0, the paper's mean gap


def westergaard_stiffness(gap_over_amplitude: float, nu: float) -> float:
    """k~ = -pi / ((1 - nu^2) ln P), P from s/Delta = 1 - P + P ln P."""
    ratio = brentq(lambda p: 1.0 - p + p * np.log(p) - gap_over_amplitude,
                   1e-300, 1.0 - 1e-15, xtol=1e-300, rtol=1e-15)
    return -np.pi / ((1.0 - nu**2) * np.log(ratio))


@pytest.mark.parametrize("points", [512, 1024])
@pytest.mark.parametrize("gap", [0.2, 0.5, 0.8])
def test_stiffness_is_westergaards(points, gap):
    # The discrete contact set snaps its edges to elements, so k~ carries an
    # error of order a/lambda that oscillates with the edge's position in its
    # element. Measured |k~/k_W - 1| * N at N = 128 to 2048 and s/Delta = 0.2,
    # 0.5, 0.8: at most 4.0 (e.g. 3.9e-3 at N = 1024, s/Delta = 0.2; 1.8e-3 at
    # N = 2048). Tolerance 5/N.
    amplitude, nu = 1e-6, 0.4
    x = np.arange(points) / points
    profile = vr.Profile(amplitude * np.cos(2.0 * np.pi * x), 1e-4)
    estimate = vr.linear_response(profile, vr.Material.elastic(1e6, nu),
                                  gap * amplitude, 1e-3 * gap * amplitude)
    expected = westergaard_stiffness(gap, nu)
    assert estimate.stiffness == pytest.approx(expected, rel=5.0 / points)


@pytest.fixture(scope="module")
def rough_profile_512():
    return make_rough_profile(512)


@pytest.fixture(scope="module")
def estimate_512(rough_profile_512):
    """The estimate at the paper's mean gap, ds~ = 0.01, on the 512-point profile."""
    return vr.linear_response(rough_profile_512, paper_material(),
                              MEAN * rough_profile_512.h_rms,
                              0.01 * rough_profile_512.h_rms)


def test_stiffness_is_a_central_difference_of_two_solves(rough_profile_512):
    # The discrete load is linear in s on one contact set, so a central
    # difference over a step that keeps the set is exact but for the two
    # solves' tolerance divided by the step: measured 2.7e-6 at a step of
    # 1e-6 h_rms, 2.8e-8 at 1e-4, 7.7e-10 at 1e-3 (tol 1e-10; 1e-2 crosses set
    # changes: -1.0e-2).
    profile = rough_profile_512
    gap, step = MEAN * profile.h_rms, 1e-3 * profile.h_rms
    estimate = vr.linear_response(profile, paper_material(), gap, step)
    solves = [vr.elastic_contact(profile, 1.0, 0.5, separation=s)
              for s in (gap - step, gap, gap + step)]
    sets = [solve.pressure > 0 for solve in solves]
    assert np.array_equal(sets[0], sets[1]) and np.array_equal(sets[2], sets[1])
    difference = -(solves[2].load - solves[0].load) / (2.0 * step)  # E = 1
    assert estimate.stiffness == pytest.approx(difference, rel=1e-8)
    assert estimate.contact_fraction == pytest.approx(np.mean(sets[1]), abs=0)


def steady_cycle(profile, amplitude, omega, steps_per_cycle):
    """W of the steady cycle (J/m) and the contact sets of its steps."""
    law = vr.SinusoidalSeparation.from_dimensionless(MEAN, amplitude, omega,
                                                     profile.h_rms, TAU)
    result = vr.simulate(profile, paper_material(), law,
                         steps_per_cycle=steps_per_cycle, cycles=None,
                         start="relaxed", keep_fields="last-cycle")
    return result.dissipated_work()[-1], result.pressure > 0


@pytest.mark.parametrize("omega", [1.0, 8.0])
def test_estimate_is_the_simulation_while_the_contact_set_holds(
        rough_profile_512, omega):
    # ds~ = 1e-4 keeps every element's contact state over the cycle (checked).
    # The simulation then differs from the estimate only by its time scheme's
    # error: the linear scheme converges (order ~2, measured 2.5e-3 -> 6.3e-4
    # at Omega = 1 and 2.5e-4 -> 1.8e-5 at Omega = 8 from 32 to 64 steps), so
    # the error at 64 steps is below the change from 32 to 64.
    profile, amplitude = rough_profile_512, 1e-4
    estimate = vr.linear_response(profile, paper_material(), MEAN * profile.h_rms,
                                  amplitude * profile.h_rms)
    expected = float(estimate.dissipated_work(omega / TAU))
    coarse, coarse_sets = steady_cycle(profile, amplitude, omega, 32)
    fine, fine_sets = steady_cycle(profile, amplitude, omega, 64)
    for sets in (coarse_sets, fine_sets):
        assert np.all(sets == sets[0])  # the contact set holds over the cycle
    assert abs(fine - expected) <= abs(coarse - fine)
    assert abs(fine - expected) < abs(coarse - expected)
    scaled = estimate.dimensionless_work(omega / TAU)
    assert scaled == pytest.approx(expected / (1e6 * profile.h_rms**2), rel=1e-14)


# W / W_lin once the contact edges move over the cycle, measured (64 steps,
# relaxed start to the steady state) on make_rough_profile(1024, hurst=0.7),
# s~0 = 0.35; "moved": the most elements whose contact state differs from the
# cycle's first step:
#
#     Omega  ds~      W/W_lin   moved
#       8    1e-4     1.0000      0
#       8    1e-3     0.9995      3
#       8    3.5e-3   0.9897     17
#       8    1e-2     0.9415     45
#       8    3.5e-2   0.7564     77
#       1    3.5e-3   1.0026      2
#      50    3.5e-3   0.9753     23
#
# (issue 16, N = 2048: 0.972, 0.952, 0.924, 0.756 at ds~ = 1e-3 to 3.5e-2.)
# The test checks the trend only: the ratio falls below 1 as ds~ grows.
def test_estimate_over_predicts_more_as_the_edges_move_more():
    profile = make_rough_profile(1024, hurst=0.7)
    omega = 8.0
    ratios = []
    for amplitude in (1e-3, 3.5e-3, 1e-2, 3.5e-2):
        work, _ = steady_cycle(profile, amplitude, omega, 64)
        estimate = vr.linear_response(profile, paper_material(),
                                      MEAN * profile.h_rms, amplitude * profile.h_rms)
        ratios.append(work / float(estimate.dissipated_work(omega / TAU)))
    assert np.all(np.diff(ratios) < 0)
    assert ratios[-1] < 0.9


def test_work_is_an_array_of_the_frequencies(estimate_512):
    material, estimate = paper_material(), estimate_512
    omega = np.array([[0.0, 10.0], [100.0, 1e4]])
    work = estimate.dissipated_work(omega)
    assert work.shape == omega.shape
    assert work[0, 0] == 0.0  # E''(0) = 0: no loss in a quasi-static cycle
    expected = (np.pi * estimate.stiffness * material.loss_modulus(omega)
                * estimate.amplitude**2)
    np.testing.assert_allclose(work, expected, rtol=1e-15)


def test_no_contact_has_no_stiffness(rough_profile_512):
    top = float(np.max(rough_profile_512.heights))
    estimate = vr.linear_response(rough_profile_512, paper_material(), 1.5 * top,
                                  0.1 * top)
    assert estimate.stiffness == 0.0 and estimate.contact_fraction == 0.0
    assert np.all(estimate.dissipated_work([1.0, 10.0]) == 0.0)


@pytest.mark.parametrize("separation, amplitude, name", [
    (0.0, 1e-8, "separation"),
    (-1e-6, 1e-8, "separation"),
    (np.nan, 1e-8, "separation"),
    ("1e-6", 1e-8, "separation"),
    (1e-6, 0.0, "amplitude"),
    (1e-6, -1e-8, "amplitude"),
    (1e-6, 1e-6, "amplitude"),
    (1e-6, 2e-6, "amplitude"),
    (1e-6, np.inf, "amplitude"),
])
def test_bad_input_names_the_parameter(rough_profile_512, separation, amplitude,
                                       name):
    with pytest.raises(ValueError, match=f"^{name} "):
        vr.linear_response(rough_profile_512, paper_material(), separation, amplitude)


def test_bad_frequency_and_types_are_refused(rough_profile_512):
    estimate = vr.linear_response(rough_profile_512, paper_material(),
                                  MEAN * rough_profile_512.h_rms, 1e-8)
    for omega in (-1.0, np.nan, [1.0, np.inf], "fast"):
        with pytest.raises(ValueError, match="^omega "):
            estimate.dissipated_work(omega)
    with pytest.raises(TypeError, match="profile"):
        vr.linear_response(rough_profile_512.heights, paper_material(), 1e-6, 1e-8)
    with pytest.raises(TypeError, match="material"):
        vr.linear_response(rough_profile_512, 1e6, 1e-6, 1e-8)


@pytest.mark.parametrize("axis", [0, 1])
def test_a_profile_extruded_into_a_square_cell_has_the_profiles_estimate(
        rough_profile_512, axis):
    # DESIGN.md section 10: the extruded profile gives the 1D problem exactly,
    # so k~ per unit lambda, W~ and W per cell (= W per length x the width) are
    # the profile's; measured 6e-14 relative (the CG's 1e-12 on both).
    material = paper_material()
    profile = rough_profile_512
    gap, amplitude = 0.35 * profile.h_rms, 1e-3 * profile.h_rms
    line = vr.linear_response(profile, material, separation=gap, amplitude=amplitude)
    surface = vr.Surface.extruded(profile, profile.length, 8, axis=axis)
    cell = vr.linear_response(surface, material, separation=gap, amplitude=amplitude)
    omega = np.array([1.0, 68.0, 1e3])
    assert cell.stiffness == pytest.approx(line.stiffness, rel=1e-11)
    assert cell.contact_fraction == line.contact_fraction
    assert cell.dimensionless_work(omega) == pytest.approx(
        line.dimensionless_work(omega), rel=1e-11)
    assert cell.dissipated_work(omega) == pytest.approx(
        line.dissipated_work(omega) * profile.length, rel=1e-11)
    # edges="moving" too: the secant of the same loads per unit lambda, whose
    # solves' tol (1e-10) is divided by the span: measured 2.9e-9 relative.
    moving = line.dimensionless_work(omega, edges="moving")
    assert moving[-1] < 0.99 * line.dimensionless_work(omega)[-1]  # edges move
    assert cell.dimensionless_work(omega, edges="moving") == pytest.approx(
        moving, rel=1e-8)
    assert cell.dissipated_work(omega, "moving") == pytest.approx(
        line.dissipated_work(omega, "moving") * profile.length, rel=1e-8)


# edges="moving": k~_moving = (P~(s0 - ds) - P~(s0 + A)) / (ds + A), A = ds
# |E*|/E0, the secant of the elastic load law P~(s) = L/E over the span the
# contact set sweeps (linear_response's module docstring).

def westergaard_load(gap_over_amplitude: float, amplitude: float, nu: float) -> float:
    """P~ = L/E = pi Delta P / (1 - nu^2) (L = lambda p* P, module docstring)."""
    if gap_over_amplitude >= 1.0:
        return 0.0  # the sinusoid no longer touches
    ratio = brentq(lambda p: 1.0 - p + p * np.log(p) - gap_over_amplitude,
                   1e-300, 1.0 - 1e-15, xtol=1e-300, rtol=1e-15)
    return np.pi * amplitude * ratio / (1.0 - nu**2)


@pytest.mark.parametrize("points", [512, 1024])
@pytest.mark.parametrize("gap, step, omega", [(0.5, 0.05, 8.0), (0.3, 0.02, 1.0),
                                              (0.2, 0.1, 8.0)])
def test_moving_stiffness_is_westergaards_secant(points, gap, step, omega):
    # The discrete load is an integral over the set, whose edge snapping to
    # elements averages out: measured |k~_moving / secant - 1| * N <= 0.067 at
    # N = 256 to 2048 over these cases (<= 0.03 at N >= 512). Tolerance 0.1/N;
    # the secant differs from k~ at s0 by 0.9 to 38 %, over 20 tolerances.
    amplitude = 1e-6
    material = paper_material()
    x = np.arange(points) / points
    profile = vr.Profile(amplitude * np.cos(2.0 * np.pi * x), 1e-4)
    estimate = vr.linear_response(profile, material, gap * amplitude, step * amplitude)
    swing = step * abs(complex(material.complex_modulus(omega / TAU))) / material.E0
    expected = (westergaard_load(gap - step, amplitude, material.nu)
                - westergaard_load(gap + swing, amplitude, material.nu)) / (
                    (step + swing) * amplitude)
    moving = float(estimate.moving_stiffness(omega / TAU))
    assert moving == pytest.approx(expected, rel=0.1 / points)
    assert abs(moving / estimate.stiffness - 1.0) > 20 * 0.1 / points


def test_moving_edges_reduce_to_the_fixed_estimate_as_ds_goes_to_zero(
        rough_profile_512):
    # Measured k~_moving / k~ - 1 at Omega = 8: -0.216, -0.073, -0.032, -0.0080
    # at ds~ = 3.5e-2, 1e-2, 3e-3, 1e-3, then 0 from 3e-4, where one contact set
    # covers the span [s0 - ds, s0 + A] (checked here by separate solves).
    profile, material, omega = rough_profile_512, paper_material(), 8.0 / TAU
    gap = MEAN * profile.h_rms
    deviations = []
    for amplitude in (3.5e-2, 1e-2, 3e-3, 1e-3, 1e-4):
        step = amplitude * profile.h_rms
        estimate = vr.linear_response(profile, material, gap, step)
        moving = float(estimate.moving_stiffness(omega))
        deviations.append(abs(moving / estimate.stiffness - 1.0))
    swing = step * abs(complex(material.complex_modulus(omega))) / material.E0
    sets = [vr.elastic_contact(profile, 1.0, 0.5, separation=s).pressure > 0
            for s in (gap - step, gap, gap + swing)]
    assert np.array_equal(sets[0], sets[1]) and np.array_equal(sets[2], sets[1])
    assert deviations[-1] == 0.0  # one set over the span: the secant is k~
    assert np.all(np.diff(deviations) < 0) and deviations[0] > 0.1
    assert float(estimate.dissipated_work(omega, edges="moving")) == float(
        estimate.dissipated_work(omega))


def test_moving_edges_match_a_held_out_simulation_at_the_papers_amplitude():
    # A profile the correction was not calibrated on (H = 0.9, seed 3, N =
    # 2048; calibration: H = 0.7, seed 1), the paper's ds~ = 0.035 at Omega = 8:
    # measured W_est / W - 1 = +0.247 fixed, +0.0015 moving
    # (bench/results/edge_correction.txt). Tolerance: 2 %, twice the worst
    # moving error on the held-out profiles at Omega = 8 (1.0 %); the fixed
    # estimate is outside it by more than 10 times.
    profile = vr.self_affine_profile(h_rms=4.5e-6, m2=4.5e-4, hurst=0.9, rolloff=4,
                                     scales=64, points_per_min_wavelength=8, seed=3)
    amplitude, omega = 0.035, 8.0
    work, _ = steady_cycle(profile, amplitude, omega, 64)
    estimate = vr.linear_response(profile, paper_material(), MEAN * profile.h_rms,
                                  amplitude * profile.h_rms)
    moving = float(estimate.dissipated_work(omega / TAU, edges="moving"))
    fixed = float(estimate.dissipated_work(omega / TAU))
    assert moving == pytest.approx(work, rel=0.02)
    assert fixed / work - 1.0 > 0.2


def test_moving_work_is_an_array_of_the_frequencies(rough_profile_512, estimate_512):
    material, estimate = paper_material(), estimate_512
    omega = np.array([[0.0, 10.0], [100.0, 10.0]])
    work = estimate.dissipated_work(omega, edges="moving")
    assert work.shape == omega.shape and work[0, 0] == 0.0
    for index in np.ndindex(omega.shape):
        assert work[index] == float(estimate.dissipated_work(omega[index], "moving"))
    assert estimate.dimensionless_work(omega, "moving") == pytest.approx(
        work / (material.E0 * rough_profile_512.h_rms**2), rel=1e-14)


def test_bad_edges_are_refused(rough_profile_512):
    estimate = vr.linear_response(rough_profile_512, paper_material(),
                                  MEAN * rough_profile_512.h_rms, 1e-8)
    for edges in ("Moving", "", None, 1):
        with pytest.raises(ValueError, match="^edges .*'fixed', 'moving'"):
            estimate.dissipated_work(1.0, edges=edges)
        with pytest.raises(ValueError, match="^edges "):
            estimate.dimensionless_work(1.0, edges)
    by_hand = vr.LinearResponse(stiffness=1.0, separation=1e-6, amplitude=1e-8,
                                contact_fraction=0.5, h_rms=1e-6,
                                material=paper_material())
    assert float(by_hand.dissipated_work(10.0)) > 0.0
    with pytest.raises(ValueError, match="^edges .*linear_response"):
        by_hand.dissipated_work(10.0, edges="moving")
