"""Contact of rigid periodic surfaces (2D grids, 3D contact): the truths of
DESIGN.md section 10, each against an independent answer.

* Extruded line profiles, along x and along y, give the 1D answers (the line
  solver on the same profile) to the solver tolerance: Westergaard (also
  against its closed form), a rough profile elastically, and W~ over a
  viscoelastic cycle. Load per cell = load per length x width.
* The wavy surface h = D cos(2 pi x / Lx) cos(2 pi y / Ly) (Johnson, Greenwood
  & Higginson, Int. J. Mech. Sci. 27 (1985) 383): complete contact gives
  p = p_mean + p_d cos cos exactly, and at small load each asperity follows
  Hertz.
* The 1D truths on a rough surface: Lee-Radok (a ramp, and creep under a
  held load), recursion = full sum, active set = cg, the time order, scale
  invariance, M = 0 gives the elastic answer; bad input raises.

Tolerances: measured here (quoted where they are used). cg solves to tol =
1e-10 (the default) and iterates along data-dependent paths, so where two
routes reach one discrete problem by cg, loads are held to 20 tol and fields
to 100 tol (as tests/python/test_history.py); the direct active-set solver
and pure rescalings are held to round-off.
"""

from __future__ import annotations

import sys

import numpy as np
import pytest
from scipy.optimize import brentq

import viscorough as vr
from conftest import observed_order, paper_material, smooth_nonuniform_grid

TOL = 1e-10  # the default contact tolerance
CG_BOUNDS = dict(load=20 * TOL, field=100 * TOL)
DIRECT_BOUNDS = dict(load=1e-12, field=1e-12)

# The wavy and Westergaard surfaces: lambda, D, E, nu (nu != 0.5 exercises 1 - nu^2).
LENGTH = 1e-4
AMPLITUDE = 1e-6
MODULUS = 1e6
NU = 0.3
E_STAR = MODULUS / (1.0 - NU**2)

WIDTH_FACTOR = 0.37  # the extruded cell's width across the profile, in profile lengths
N_ACROSS = 8  # points across an extruded profile (the fewest a Surface takes)


def max_relative(a, b) -> float:
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / np.max(np.abs(b)))


def element_area(surface: vr.Surface) -> float:
    return surface.spacing[0] * surface.spacing[1]


def along_x(field: np.ndarray, axis: int) -> np.ndarray:
    """A field of a surface extruded along `axis`, as (..., n_profile, n_across)."""
    return field if axis == 0 else np.swapaxes(field, -1, -2)


def small_surface(points: int) -> vr.Surface:
    """A seeded self-affine square surface of points x points (16, 24 or 32)."""
    scales = points // 8  # points = points_per_min_wavelength * rolloff * scales
    return vr.self_affine_surface(4.5e-6, 9e-4, 0.6, rolloff=2, scales=scales,
                                  points_per_min_wavelength=4, seed=2)


def paper_law(geometry, tau: float = 0.1) -> vr.SinusoidalSeparation:
    return vr.SinusoidalSeparation.from_dimensionless(0.35, 0.035, 6.8,
                                                      geometry.h_rms, tau)


# ============================================================ extruded profiles
# Westergaard (see tests/python/test_elastic.py): h = D cos(2 pi x / lambda),
# p* = pi E* D / lambda, P = p_mean / p*: s / D = 1 - P + P ln P and the
# contact half-width a_h has sin^2(pi a_h / lambda) = P.

WESTERGAARD_P_STAR = np.pi * E_STAR * AMPLITUDE / LENGTH


def westergaard_mean_gap(load_ratio: float) -> float:
    return AMPLITUDE * (1.0 - load_ratio + load_ratio * np.log(load_ratio))


def westergaard_load_ratio(mean_gap: float) -> float:
    return brentq(lambda P: westergaard_mean_gap(P) - mean_gap, 1e-300, 1.0,
                  xtol=1e-300, rtol=1e-15)


@pytest.fixture(scope="module")
def westergaard_profile() -> vr.Profile:
    n_points = 256
    return vr.Profile(AMPLITUDE * np.cos(2.0 * np.pi * np.arange(n_points) / n_points),
                      LENGTH)


def assert_same_elastic_answer(line, surface_solution, width, axis, bounds=CG_BOUNDS):
    """A surface's elastic solution equals the line's, extruded over `width`."""
    assert surface_solution.load == pytest.approx(line.load * width, rel=bounds["load"])
    assert surface_solution.separation == pytest.approx(line.separation,
                                                        rel=bounds["load"])
    assert surface_solution.contact_area == pytest.approx(line.contact_area * width,
                                                          rel=1e-12)
    assert surface_solution.contact_fraction == pytest.approx(line.contact_fraction,
                                                              rel=1e-12)
    for name in ("pressure", "displacement", "gap"):
        field = along_x(getattr(surface_solution, name), axis)
        expected = getattr(line, name)[:, None]
        assert field.shape == (expected.shape[0], N_ACROSS)
        scale = np.max(np.abs(expected))
        assert np.max(np.abs(field - expected)) <= bounds["field"] * scale


# Measured, extruded (256 x 8 and 8 x 256) against the line (N = 256), cg at
# tol 1e-10: loads within 5.1e-14, pressures within 8.1e-11 of the maximum,
# contact areas identical; mean gaps under load control within 1.5e-14.
@pytest.mark.parametrize("axis", [0, 1])
def test_extruded_westergaard_equals_the_line_answer(westergaard_profile, axis):
    profile = westergaard_profile
    width = WIDTH_FACTOR * profile.length
    surface = vr.Surface.extruded(profile, width, N_ACROSS, axis=axis)
    for gap_fraction in (0.1, 0.5, 0.9):
        separation = gap_fraction * AMPLITUDE
        line = vr.elastic_contact(profile, E=MODULUS, nu=NU, separation=separation)
        extruded = vr.elastic_contact(surface, E=MODULUS, nu=NU, separation=separation)
        assert_same_elastic_answer(line, extruded, width, axis)
        line = vr.elastic_contact(profile, E=MODULUS, nu=NU, load=line.load)
        extruded = vr.elastic_contact(surface, E=MODULUS, nu=NU, load=line.load * width)
        assert extruded.load == pytest.approx(line.load * width, rel=1e-12)
        assert_same_elastic_answer(line, extruded, width, axis)


# Against the closed form, extruded at N = 256 along either axis, measured:
# max |P/P_exact - 1| = 1.6e-4 over s/D in {0.1, 0.3, 0.5, 0.7, 0.9}
# (tests/python/test_elastic.py measured up to 4.6e-4 over 19 separations at
# N = 256 in 1D); max |s - s_exact| / D = 2.6e-5 at P in {0.02, 0.2, 0.5, 0.8};
# half-width within 0.33 element.
@pytest.mark.parametrize("axis", [0, 1])
def test_extruded_westergaard_against_the_closed_form(westergaard_profile, axis):
    profile = westergaard_profile
    width = WIDTH_FACTOR * profile.length
    surface = vr.Surface.extruded(profile, width, N_ACROSS, axis=axis)
    mean_pressure_per_p_star = 1.0 / (profile.length * width * WESTERGAARD_P_STAR)
    for gap_fraction in (0.1, 0.3, 0.5, 0.7, 0.9):
        sol = vr.elastic_contact(surface, E=MODULUS, nu=NU,
                                 separation=gap_fraction * AMPLITUDE)
        load_ratio = sol.load * mean_pressure_per_p_star
        exact = westergaard_load_ratio(gap_fraction * AMPLITUDE)
        assert load_ratio == pytest.approx(exact, rel=5e-4)
        half_width = profile.length / np.pi * np.arcsin(np.sqrt(load_ratio))
        assert abs(sol.contact_area / width / 2 - half_width) <= profile.spacing
    for load_ratio in (0.02, 0.2, 0.5, 0.8):
        sol = vr.elastic_contact(surface, E=MODULUS, nu=NU,
                                 load=load_ratio / mean_pressure_per_p_star)
        assert abs(sol.separation - westergaard_mean_gap(load_ratio)) < 5e-5 * AMPLITUDE


@pytest.fixture(scope="module")
def rough_line() -> vr.Profile:
    """The package's self-affine profile, N = 8 x 4 x 8 = 256 points."""
    return vr.self_affine_profile(4.5e-6, 4.5e-4, 0.6, rolloff=4, scales=8,
                                  points_per_min_wavelength=8, seed=3)


# Measured (256 x 8 and 8 x 256 against the line, cg): loads within 1.3e-10,
# contact areas identical (contact fractions 0.45, 0.30, 0.19).
@pytest.mark.parametrize("axis", [0, 1])
def test_extruded_rough_profile_equals_the_line_answer(rough_line, axis):
    width = WIDTH_FACTOR * rough_line.length
    surface = vr.Surface.extruded(rough_line, width, N_ACROSS, axis=axis)
    for gap in (0.3, 0.5, 0.8):
        separation = gap * rough_line.h_rms
        line = vr.elastic_contact(rough_line, E=MODULUS, nu=NU, separation=separation)
        extruded = vr.elastic_contact(surface, E=MODULUS, nu=NU, separation=separation)
        assert line.contact_fraction > 0.1  # a rough contact, many patches
        assert_same_elastic_answer(line, extruded, width, axis)


@pytest.fixture(scope="module")
def viscoelastic_line(rough_line):
    law = paper_law(rough_line)
    result = vr.simulate(rough_line, paper_material(), law, cycles=2,
                         steps_per_cycle=16, keep_fields="last-cycle")
    return law, result


# Measured over two cycles of the paper's law (16 steps per cycle, virgin
# start), extruded along either axis against the line: P~ 4.5e-11, W~ 1.2e-11
# (relative), a~ identical, pressures 3.0e-9 of the maximum.
@pytest.mark.parametrize("axis", [0, 1])
def test_extruded_viscoelastic_cycle_gives_the_line_work(rough_line, viscoelastic_line,
                                                         axis):
    law, line = viscoelastic_line
    width = WIDTH_FACTOR * rough_line.length
    surface = vr.Surface.extruded(rough_line, width, N_ACROSS, axis=axis)
    result = vr.simulate(surface, paper_material(), law, cycles=2, steps_per_cycle=16,
                         keep_fields="last-cycle")
    # lambda = the profile's length: Lx along x (the default), Ly along y.
    reduced = vr.dimensionless(result, length=None if axis == 0 else rough_line.length)
    reference = vr.dimensionless(line)
    assert max_relative(reduced.load, reference.load) < CG_BOUNDS["load"]
    assert max_relative(reduced.dissipated_work, reference.dissipated_work) < (
        CG_BOUNDS["load"])
    np.testing.assert_array_equal(reduced.contact_fraction, reference.contact_fraction)
    # The dimensional results per cell: width x the line's.
    assert max_relative(result.load, line.load * width) < CG_BOUNDS["load"]
    assert max_relative(result.dissipated_work(), line.dissipated_work() * width) < (
        CG_BOUNDS["load"])
    assert result.pressure.shape == (line.pressure.shape[0],) + surface.shape
    pressure = along_x(result.pressure, axis)
    assert np.max(np.abs(pressure - line.pressure[:, :, None])) <= (
        CG_BOUNDS["field"] * np.max(line.pressure))
    assert reference.dissipated_work[-1] > 0.1  # a viscoelastic loop, not a line


# ================================================================ wavy surface
# h = D cos(2 pi x / Lx) cos(2 pi y / Ly) has one Fourier pair, |q| =
# 2 pi sqrt(1/Lx^2 + 1/Ly^2): full contact needs u = h, i.e. p - p_mean =
# E* |q| / 2 h (u_q = 2 p_q / (E* |q|)), so p = p_mean + p* cos cos with
# p* = E* D |q| / 2 = sqrt(2) pi E* D / lambda on a square cell (JGH 1985).
# On the grid the kernel carries sinc(q_x a / 2) sinc(q_y b / 2) = sinc(pi /
# nx) sinc(pi / ny): the discrete amplitude is p_d = p* / (sinc sinc), and the
# discrete contact is complete once p_mean >= p_d max(-cos cos) (= p_d on
# even grids, which sample the troughs).


def wavy_surface(nx: int, ny: int, size=(LENGTH, LENGTH)) -> vr.Surface:
    x = np.arange(nx) / nx
    y = np.arange(ny) / ny
    return vr.Surface(
        AMPLITUDE * np.cos(2 * np.pi * x)[:, None] * np.cos(2 * np.pi * y)[None, :],
        size)


def wavy_amplitudes(surface: vr.Surface) -> tuple:
    """(p*, p_d): the continuous and the discrete full-contact amplitudes (Pa)."""
    (lx, ly), (nx, ny) = surface.size, surface.shape
    p_star = E_STAR * AMPLITUDE * np.pi * np.hypot(1.0 / lx, 1.0 / ly)
    # numpy's sinc(t) is sin(pi t) / (pi t): sinc(1 / n) is sinc(pi / n) above.
    return p_star, p_star / (np.sinc(1.0 / nx) * np.sinc(1.0 / ny))


WAVY_GRIDS = {  # (nx, ny, Lx / lambda, Ly / lambda)
    "16x16": (16, 16, 1.0, 1.0),
    "64x64": (64, 64, 1.0, 1.0),
    "32x24-rectangle": (32, 24, 1.0, 1.5),
    "15x15-odd": (15, 15, 1.0, 1.0),
    "24x17-odd": (24, 17, 1.3, 1.0),
}


def wavy_of(name: str) -> vr.Surface:
    nx, ny, lx, ly = WAVY_GRIDS[name]
    return wavy_surface(nx, ny, (lx * LENGTH, ly * LENGTH))


def test_wavy_discrete_amplitude_at_64_points():
    # DESIGN.md section 10 quotes p_d = 1.0008 p* at n = 64.
    p_star, p_discrete = wavy_amplitudes(wavy_of("64x64"))
    assert p_star == pytest.approx(np.sqrt(2) * np.pi * E_STAR * AMPLITUDE / LENGTH,
                                   rel=1e-14)
    assert p_discrete / p_star == pytest.approx(1.0008, abs=5e-5)


# Measured max |p - (p_mean + p_d cos cos)| / p* over p_mean / p_d in
# {1.0001, 1.5, 3}: cg 1.2e-14 (64 x 64), <= 6.3e-15 on the others (one
# iteration); active set <= 2.3e-14 (1.0e-13 at 64 x 64, which is left out
# for its dense cost). Mean gap |s| <= 1e-17 D
# (cg) and 2.2e-16 D (active set): full contact closes the gap, s = <h> = 0.
@pytest.mark.parametrize("name, solver", [
    (name, solver) for name in WAVY_GRIDS for solver in ("cg", "active-set")
    if not (name == "64x64" and solver == "active-set")  # dense: 20 s here
])
def test_wavy_complete_contact_pressure_is_exact(name, solver):
    surface = wavy_of(name)
    p_star, p_discrete = wavy_amplitudes(surface)
    shape = surface.heights / AMPLITUDE  # cos cos, mean zero on these grids
    lx, ly = surface.size
    for factor in (1.0001, 1.5, 3.0):
        mean_pressure = factor * p_discrete
        sol = vr.elastic_contact(surface, E=MODULUS, nu=NU,
                                 load=mean_pressure * lx * ly, solver=solver)
        assert np.all(sol.pressure > 0)
        assert sol.contact_area == pytest.approx(lx * ly, rel=1e-12)
        exact = mean_pressure + p_discrete * shape
        assert np.max(np.abs(sol.pressure - exact)) < 1e-10 * p_star
        assert abs(sol.separation) < 1e-12 * AMPLITUDE
        assert np.max(np.abs(sol.gap)) < 1e-12 * AMPLITUDE


# Just below: measured, the contact opens at exactly the two troughs that the
# even grids sample, (nx/2, 0) and (0, ny/2), both at 0.999 p* and at
# 0.9999 p_d (p_d / p* = 1.013 at 16 x 16, 1.0008 at 64 x 64, 1.0045 at 32 x 24).
@pytest.mark.parametrize("name", ["16x16", "64x64", "32x24-rectangle"])
def test_wavy_contact_is_not_complete_just_below_the_threshold(name):
    surface = wavy_of(name)
    p_star, p_discrete = wavy_amplitudes(surface)
    nx, ny = surface.shape
    lx, ly = surface.size
    troughs = np.zeros(surface.shape, dtype=bool)
    troughs[nx // 2, 0] = troughs[0, ny // 2] = True
    for mean_pressure in (0.999 * p_star, 0.9999 * p_discrete):
        assert mean_pressure < p_discrete
        sol = vr.elastic_contact(surface, E=MODULUS, nu=NU,
                                 load=mean_pressure * lx * ly)
        np.testing.assert_array_equal(sol.pressure <= 0, troughs)


# --- Hertz at small load ------------------------------------------------------
# The + peaks of cos cos are at (0, 0) and (lambda/2, lambda/2) (cos pi cos pi =
# 1): two asperities per cell, each with h ~ D (1 - q^2 r^2 / 2 + q^4 r^4 / 16
# + (cos 4 theta terms)), q = 2 pi / lambda, i.e. R = 1 / (D q^2) =
# lambda^2 / (4 pi^2 D). Hertz (load P1 = P / 2 per asperity): a^3 = 3 P1 R /
# (4 E*), area per asperity pi a^2. The next axisymmetric term of cos cos makes
# the asperity blunter: Sneddon's punch integral, P1 = 2 E* int_0^a r^2 f'(r) /
# sqrt(a^2 - r^2) dr with f = D (q^2 r^2 / 2 - q^4 r^4 / 16), gives P1 =
# (4/3) E* a^3 / R (1 - (q a)^2 / 5), hence A = A_Hertz (1 + (2/15) (q a)^2)
# to first order; the cos 4 theta part changes the area at second order only,
# and the other asperities' field at order (a / lambda)^3.
#
# Measured, 8 loads p_mean = (0.01 .. 0.02) p* (a / lambda = 0.07 .. 0.095),
# area A / A_Hertz - 1: mean 4.9e-2 (n = 64), 4.4e-2 (128), 4.2e-2 (256),
# 4.0e-2 (512): the Hertz asymptote plus the blunting term, which predicts
# 3.2e-2 .. 4.8e-2 here. Against the corrected area, mean / max |A / A_c - 1|:
#   n = 64: 1.1e-2 / 7.4e-2;  128: 5.6e-3 / 2.3e-2;  256: 4.0e-3 / 8.2e-3;
#   512: 2.4e-3 / 3.8e-3 (a / element from 6 to 48: the count of whole
# elements is quantised, hence the loads averaged). At 5x smaller loads
# (a / lambda = 0.044) the excess over Hertz falls to 1.2e-2 (n = 512), the
# corrected error to 4.0e-3.

HERTZ_LOADS = np.geomspace(0.01, 0.02, 8)  # p_mean / p*


def hertz_area_errors(n_points: int) -> tuple:
    """(A / A_Hertz - 1, A / A_corrected - 1) at the HERTZ_LOADS on n x n."""
    surface = wavy_surface(n_points, n_points)
    p_star, _ = wavy_amplitudes(surface)
    radius = LENGTH**2 / (4 * np.pi**2 * AMPLITUDE)
    wavenumber = 2 * np.pi / LENGTH
    hertz, corrected = [], []
    for load_ratio in HERTZ_LOADS:
        load = load_ratio * p_star * LENGTH**2
        sol = vr.elastic_contact(surface, E=MODULUS, nu=NU, load=load)
        contact_radius = (3 * (load / 2) * radius / (4 * E_STAR)) ** (1 / 3)
        area = 2 * np.pi * contact_radius**2
        hertz.append(sol.contact_area / area - 1)
        blunting = 1 + 2 / 15 * (wavenumber * contact_radius) ** 2
        corrected.append(sol.contact_area / (area * blunting) - 1)
    return np.asarray(hertz), np.asarray(corrected)


def test_wavy_small_load_follows_hertz():
    errors = {n: hertz_area_errors(n) for n in (64, 128, 256)}
    hertz, corrected = errors[256]
    assert np.max(np.abs(corrected)) < 1.5e-2
    assert abs(np.mean(corrected)) < 8e-3
    # Hertz itself: the area exceeds it by about the blunting term (measured
    # 3.0e-2 to 5.6e-2 at n = 256).
    assert np.all(hertz > 0) and np.max(hertz) < 7e-2
    # Refinement: the largest error falls by > 2 per halving of the element
    # (measured 3.2 and 2.8), the mean towards 0 (measured 1.1e-2, 5.6e-3, 4.0e-3).
    largest = [np.max(np.abs(errors[n][1])) for n in (64, 128, 256)]
    assert largest[0] > 2 * largest[1] > 4 * largest[2]
    means = [abs(np.mean(errors[n][1])) for n in (64, 128, 256)]
    assert means[0] > means[1] > means[2]


def test_wavy_small_load_has_two_equal_asperities_per_cell():
    n_points = 128
    surface = wavy_surface(n_points, n_points)
    p_star, _ = wavy_amplitudes(surface)
    sol = vr.elastic_contact(surface, E=MODULUS, nu=NU,
                             load=HERTZ_LOADS[0] * p_star * LENGTH**2)
    contact = sol.pressure > 0
    # The cell maps onto itself under (x, y) -> (x + lambda/2, y + lambda/2):
    # the two asperities carry the same field (measured 5.3e-14 of the maximum;
    # held to the solver tolerance). 293 contact elements each.
    shifted = np.roll(sol.pressure, (n_points // 2, n_points // 2), axis=(0, 1))
    assert np.max(np.abs(shifted - sol.pressure)) < 1e-8 * sol.pressure.max()
    # Every contact element lies near one of the two + peaks, half near each.
    i, j = np.nonzero(contact)

    def offsets(k, centre):  # periodic distance in elements, in [-n/2, n/2)
        return (k - centre + n_points // 2) % n_points - n_points // 2

    near_origin = np.hypot(offsets(i, 0), offsets(j, 0)) < n_points / 8
    near_centre = np.hypot(offsets(i, n_points // 2), offsets(j, n_points // 2)) < (
        n_points / 8)
    assert np.all(near_origin ^ near_centre)
    assert np.count_nonzero(near_origin) == np.count_nonzero(near_centre) > 100


# ==================================================== Lee-Radok on a surface
# While the contact area never shrinks (s decreasing), p(x, t) = int E_R(t -
# t') dp1(x, s(t')), p1 the elastic pressure at unit modulus (DESIGN.md
# section 8, as tests/python/test_lee_radok.py): the contact area is the
# elastic one at s(t) and P(t) = int E_R(t - t') dP1(s(t')).

RAMP_TIME = 0.1  # s: 10 relaxation times tau E0/E_inf of the paper's solid
REFERENCE_STEPS = 100
LEE_RADOK_MATERIALS = {
    "paper-sls": paper_material(),
    "prony-2": vr.Material.prony(1e6, [4e-7, 4.5e-7], [0.02, 0.2], nu=0.5),
}
GAUSS_NODES, GAUSS_WEIGHTS = np.polynomial.legendre.leggauss(4)


@pytest.fixture(scope="module")
def rough_surface() -> vr.Surface:
    """64 x 64 (points_per_min_wavelength 4 x rolloff 4 x scales 4)."""
    return vr.self_affine_surface(4.5e-6, 9e-4, 0.6, rolloff=4, scales=4,
                                  points_per_min_wavelength=4, seed=1)


@pytest.fixture(scope="module")
def ramp(rough_surface):
    """s from 1.2 h_rms to 0.35 h_rms (contact fraction 0.08 to 0.42), and P1 on
    a fine grid of elastic solves."""
    law = vr.SeparationHistory([0.0, RAMP_TIME],
                               [1.2 * rough_surface.h_rms, 0.35 * rough_surface.h_rms])
    fine_times = np.linspace(0.0, RAMP_TIME, REFERENCE_STEPS + 1)
    unit_loads = np.array([
        vr.elastic_contact(rough_surface, E=1.0, nu=0.5, separation=s).load
        for s in law(fine_times)
    ])
    return law, fine_times, unit_loads


def lee_radok_load(material, fine_times, unit_loads, t) -> float:
    """P(t) = E_R(t) P1(0) + sum_j (dP1_j / dt_j) int_{t_j}^{t_j+1} E_R(t - t') dt'.

    P1 linear between the fine times, each integral by 4-point Gauss-Legendre;
    t one of the fine times.
    """
    j = int(np.argmin(np.abs(fine_times - t)))
    lower, upper = fine_times[:j], fine_times[1 : j + 1]
    middle, half = (lower + upper) / 2, (upper - lower) / 2
    nodes = middle[:, None] + half[:, None] * GAUSS_NODES
    integrals = (material.relaxation_modulus(t - nodes) @ GAUSS_WEIGHTS) * half
    rates = np.diff(unit_loads[: j + 1]) / np.diff(fine_times[: j + 1])
    return material.relaxation_modulus(t) * unit_loads[0] + np.sum(rates * integrals)


# Measured max relative load error at t = T/4, T/2, 3T/4, T against a
# reference of 400 elastic solves (the 100 used here differ from it by <= 1.3e-4):
#   paper-sls: paper 2.4e-2 (40 steps), 1.2e-2 (80); linear 1.7e-3, 4.2e-4;
#   prony-2:   paper 2.0e-2,            1.0e-2;      linear 9.9e-4, 2.5e-4;
# first and second order in dt, as in 1D. Against the 100-solve reference at
# 80 steps: paper 1.2e-2 / 1.0e-2, linear 3.6e-4 / 1.9e-4.
RAMP_STEPS = 80
LOAD_TOLERANCE = {"paper": 2e-2, "linear": 1e-3}


@pytest.mark.parametrize("scheme", ["paper", "linear"])
@pytest.mark.parametrize("name", LEE_RADOK_MATERIALS)
def test_ramp_load_is_the_lee_radok_load(rough_surface, ramp, name, scheme):
    law, fine_times, unit_loads = ramp
    material = LEE_RADOK_MATERIALS[name]
    times = np.linspace(0.0, RAMP_TIME, RAMP_STEPS + 1)
    result = vr.simulate(rough_surface, material, law, times=times, scheme=scheme)
    assert np.all(np.diff(result.contact_area) >= 0)  # Lee-Radok's premise
    for fraction in (0.25, 0.5, 0.75, 1.0):
        t = fraction * RAMP_TIME
        step = int(np.argmin(np.abs(times - t)))
        exact = lee_radok_load(material, fine_times, unit_loads, t)
        assert result.load[step] == pytest.approx(exact, rel=LOAD_TOLERANCE[scheme])


# Measured: identical element counts at every step (20 to 160 steps, both
# schemes and materials); the area grows by 1368 elements over the ramp.
@pytest.mark.parametrize("scheme", ["paper", "linear"])
def test_ramp_contact_area_is_the_elastic_one(rough_surface, ramp, scheme):
    law, _, _ = ramp
    times = np.linspace(0.0, RAMP_TIME, 21)
    result = vr.simulate(rough_surface, LEE_RADOK_MATERIALS["prony-2"], law,
                         times=times, scheme=scheme)
    for s, area in zip(result.separation, result.contact_area):
        elastic = vr.elastic_contact(rough_surface, E=1.0, nu=0.5, separation=s)
        assert area == elastic.contact_area
    assert np.ptp(result.contact_area) > 1000 * element_area(rough_surface)


# Creep under a load P held from t = 0 (virgin start): the contact only grows,
# so s(t) and A(t) are the unit-modulus elastic values at the load
# int J(t - t') dP(t') = J(t) P (tests/python/test_load_control.py). Exact for
# the time-discrete schemes while their discrete relaxation stays positive.
# Measured max |s / s_elastic - 1| at 11 times over 0.5 s (5 tau), 50 and 200
# steps, both schemes: 1.1e-11; areas identical; the contact fraction grows
# from 0.038 to 0.31.
@pytest.mark.parametrize("steps", [50, 200])
@pytest.mark.parametrize("scheme", ["paper", "linear"])
def test_creep_under_a_held_load(rough_surface, scheme, steps):
    material = paper_material()
    load = vr.elastic_contact(rough_surface, E=material.E0, nu=material.nu,
                              separation=0.5 * rough_surface.h_rms).load
    times = np.linspace(0.0, 0.5, steps + 1)
    result = vr.simulate(rough_surface, material,
                         vr.LoadHistory([0.0, 0.5], [load, load]), times=times,
                         scheme=scheme)
    for k in range(0, steps + 1, steps // 10):
        creep_load = float(material.creep(times[k])) * load
        elastic = vr.elastic_contact(rough_surface, E=1.0, nu=material.nu,
                                     load=creep_load)
        assert result.separation[k] == pytest.approx(elastic.separation, rel=1e-9)
        assert result.contact_area[k] == elastic.contact_area
    assert result.separation[0] > 2 * result.separation[-1]  # it did creep
    assert result.contact_area[-1] > 5 * result.contact_area[0]


# ============================================= history, solvers, order, scaling


def cycles_run(surface, material, **options):
    return vr.simulate(surface, material, paper_law(surface), cycles=2,
                       steps_per_cycle=16, keep_fields="all", **options)


# Recursive against full sum, two Prony terms, 24 x 24 (contact fraction 0.35
# to 0.43), two cycles of 16 steps. Measured max relative differences, both
# solvers, schemes and starts: P 1.5e-15, p 1.1e-14, u 5.3e-16, W 2.0e-15. cg
# is held to its tolerance all the same (its path may branch, test_history).
@pytest.mark.parametrize("solver", ["cg", "active-set"])
@pytest.mark.parametrize("start", ["virgin", "relaxed"])
@pytest.mark.parametrize("scheme", ["paper", "linear"])
def test_recursion_equals_full_sum(scheme, start, solver):
    surface = small_surface(24)
    material = LEE_RADOK_MATERIALS["prony-2"]
    options = dict(scheme=scheme, start=start, solver=solver)
    recursive = cycles_run(surface, material, history="recursive", **options)
    full_sum = cycles_run(surface, material, history="full-sum", **options)
    bounds = DIRECT_BOUNDS if solver == "active-set" else CG_BOUNDS
    assert max_relative(recursive.load, full_sum.load) < bounds["load"]
    assert max_relative(recursive.pressure, full_sum.pressure) < bounds["field"]
    assert max_relative(recursive.displacement, full_sum.displacement) < bounds["field"]
    np.testing.assert_array_equal(recursive.contact_area, full_sum.contact_area)
    np.testing.assert_allclose(recursive.dissipated_work(), full_sum.dissipated_work(),
                               rtol=bounds["load"])
    assert recursive.pressure.shape == (33,) + surface.shape


# cg against the direct active set (the paper's reference), whole simulations.
# Measured max relative differences (tol 1e-10, both schemes): 16 x 16: P
# 1.8e-11, p 3.2e-10, W 4.1e-12; 24 x 24: P 1.0e-11, p 2.7e-10, W 2.7e-12;
# contact areas identical (contact fractions 0.31 to 0.48).
@pytest.mark.parametrize("scheme", ["paper", "linear"])
@pytest.mark.parametrize("points", [16, 24])
def test_active_set_equals_cg(points, scheme):
    surface = small_surface(points)
    material = paper_material()
    cg = cycles_run(surface, material, scheme=scheme, solver="cg")
    direct = cycles_run(surface, material, scheme=scheme, solver="active-set")
    assert np.all(cg.residual <= TOL) and np.all(direct.residual <= TOL)
    assert max_relative(cg.load, direct.load) < CG_BOUNDS["load"]
    assert max_relative(cg.pressure, direct.pressure) < CG_BOUNDS["field"]
    np.testing.assert_allclose(cg.dissipated_work(), direct.dissipated_work(),
                               rtol=CG_BOUNDS["load"])
    np.testing.assert_array_equal(cg.contact_area, direct.contact_area)


# One elastic solve, both solvers, both controls on 24 x 24 (contact fractions
# 0.44, 0.30, 0.14). Measured: loads within 4.8e-11, mean gaps within 3.7e-12,
# pressures within 6.2e-10 of the maximum; contact areas identical.
@pytest.mark.parametrize("gap", [0.3, 0.6, 1.0])
def test_active_set_equals_cg_elastic(gap):
    surface = small_surface(24)
    separation = gap * surface.h_rms
    cg = vr.elastic_contact(surface, E=MODULUS, nu=NU, separation=separation)
    direct = vr.elastic_contact(surface, E=MODULUS, nu=NU, separation=separation,
                                solver="active-set")
    assert direct.load == pytest.approx(cg.load, rel=CG_BOUNDS["load"])
    assert max_relative(direct.pressure, cg.pressure) < CG_BOUNDS["field"]
    assert direct.contact_area == cg.contact_area
    cg = vr.elastic_contact(surface, E=MODULUS, nu=NU, load=cg.load)
    direct = vr.elastic_contact(surface, E=MODULUS, nu=NU, load=cg.load,
                                solver="active-set")
    assert direct.separation == pytest.approx(cg.separation, rel=CG_BOUNDS["load"])
    assert max_relative(direct.pressure, cg.pressure) < CG_BOUNDS["field"]
    assert direct.contact_area == cg.contact_area


# Elastic limit: no Prony term (M = 0). Measured against one-shot elastic
# solves at each step's separation, one cycle of 16 steps: active set (24 x 24)
# P, p identical, u 4.1e-16; cg (32 x 32; warm-started in the stepper, cold in
# elastic_contact) P 1.4e-11, p 8.1e-10, u 3.5e-10; areas identical; W = 0.
@pytest.mark.parametrize("solver, points", [("cg", 32), ("active-set", 24)])
@pytest.mark.parametrize("scheme, start", [("paper", "virgin"), ("linear", "relaxed")])
def test_elastic_material_gives_the_elastic_answer_step_by_step(solver, points, scheme,
                                                                start):
    surface = small_surface(points)
    material = vr.Material.elastic(2e6, nu=0.3)
    assert material.terms == 0
    result = vr.simulate(surface, material, paper_law(surface), steps_per_cycle=16,
                         cycles=1, scheme=scheme, start=start, solver=solver,
                         keep_fields="all")
    bounds = DIRECT_BOUNDS if solver == "active-set" else CG_BOUNDS
    for step, s in enumerate(result.separation):
        elastic = vr.elastic_contact(surface, E=2e6, nu=0.3, separation=s,
                                     solver=solver)
        assert result.load[step] == pytest.approx(elastic.load, rel=bounds["load"])
        assert result.contact_area[step] == elastic.contact_area
        assert max_relative(result.pressure[step], elastic.pressure) < bounds["field"]
        assert max_relative(result.displacement[step], elastic.displacement) < (
            bounds["field"])
    np.testing.assert_array_equal(result.dissipated_work(), [0.0])


# W of the first cycle (relaxed start) on 32 x 32 against 2048 steps per cycle.
# Measured relative errors at 32 / 64 / 128 steps:
#   paper:  1.0e-1, 4.9e-2, 2.4e-2: orders 1.05, 1.06
#   linear: 1.2e-3, 2.9e-4, 7.4e-5: orders 2.05, 1.97
@pytest.mark.parametrize("scheme, order", [("paper", 1.0), ("linear", 2.0)])
def test_order_of_dissipated_work_per_cycle(scheme, order):
    surface = small_surface(32)
    law = paper_law(surface)

    def work(steps_per_cycle):
        result = vr.simulate(surface, paper_material(), law, cycles=1,
                             steps_per_cycle=steps_per_cycle, scheme=scheme,
                             start="relaxed")
        return result.dissipated_work()[0]

    reference = work(2048)
    errors = [abs(work(n) - reference) / reference for n in (32, 64, 128)]
    assert observed_order(errors) == pytest.approx(order, abs=0.15)


# P at the end of a ramp on the non-uniform grid, 32 x 32, against 4096 uniform
# steps. Measured relative errors at 32 / 64 / 128 / 256 steps:
#   paper:  1.6e-2, 8.1e-3, 4.0e-3, 1.9e-3: orders 1.01, 1.03, 1.07
#   linear: 1.9e-4, 3.2e-5, 1.3e-5, 2.9e-6: orders 2.53, 1.33, 2.14 (contacts
# appear along the ramp), mean 2.00.
@pytest.mark.parametrize("scheme, order, slack", [("paper", 1.0, 0.15),
                                                  ("linear", 2.0, 0.3)])
def test_order_on_a_nonuniform_grid(scheme, order, slack):
    surface = small_surface(32)
    duration = 0.1
    law = vr.SeparationHistory([0.0, duration],
                               [1.2 * surface.h_rms, 0.35 * surface.h_rms])
    material = paper_material()
    reference = vr.simulate(surface, material, law, scheme=scheme,
                            times=np.linspace(0.0, duration, 4097)).load[-1]
    errors = []
    for steps in (32, 64, 128, 256):
        times = smooth_nonuniform_grid(steps, duration)
        load = vr.simulate(surface, material, law, times=times, scheme=scheme).load[-1]
        errors.append(abs(load - reference) / reference)
    assert observed_order(errors) == pytest.approx(order, abs=slack)


def dimensionless_run(surface, material, solver):
    law = vr.SinusoidalSeparation.from_dimensionless(
        0.35, 0.035, 6.8, h_rms=surface.h_rms, tau=material.times[0])
    result = vr.simulate(surface, material, law, steps_per_cycle=32, cycles=2,
                         keep_fields="last-cycle", solver=solver)
    return result, vr.dimensionless(result)


@pytest.fixture(scope="module")
def scaling_base():
    surface = small_surface(24)
    return surface, {solver: dimensionless_run(surface, paper_material(), solver)
                     for solver in ("active-set", "cg")}


# Scale invariance (DESIGN.md sections 5, 10): heights x c, both periods x c',
# tau x c'', moduli x k leave P~, a~, W~ unchanged. Measured max differences
# against the unscaled run (24 x 24 and 32 x 32, both solvers): P~ 5.6e-16
# (relative), a~ 5.6e-17, W~ 4.0e-16, u~ 8.5e-16, p lambda / h 1.4e-14 of its
# maximum: round-off, for cg too (held to its tolerance all the same).
@pytest.mark.parametrize("solver", ["active-set", "cg"])
@pytest.mark.parametrize(
    "height_factor, length_factor, tau, modulus_factor",
    [(3.7, 1.0, 0.1, 1.0), (1.0, 0.29, 0.1, 1.0), (0.013, 41.0, 0.1, 1.0),
     (1.0, 1.0, 0.37, 1.0), (2.3, 0.61, 0.1, 7.1)],
)
def test_dimensionless_results_do_not_depend_on_scales(
    scaling_base, height_factor, length_factor, tau, modulus_factor, solver
):
    surface, base = scaling_base
    result0, reference = base[solver]
    bounds = DIRECT_BOUNDS if solver == "active-set" else CG_BOUNDS
    material = paper_material(E0=1e6 * modulus_factor, E_inf=1e7 * modulus_factor,
                              tau=tau)
    result, scaled = dimensionless_run(surface.scaled(height_factor, length_factor),
                                       material, solver)
    assert max_relative(scaled.load, reference.load) < bounds["load"]
    assert np.max(np.abs(scaled.contact_fraction - reference.contact_fraction)) < 1e-12
    assert max_relative(scaled.dissipated_work, reference.dissipated_work) < (
        bounds["load"])
    assert max_relative(scaled.displacement, reference.displacement) < bounds["field"]
    np.testing.assert_allclose(scaled.time, reference.time, rtol=1e-13)
    np.testing.assert_allclose(scaled.separation, reference.separation, rtol=1e-13)
    np.testing.assert_allclose(scaled.x, reference.x, rtol=1e-13)
    np.testing.assert_allclose(scaled.y, reference.y, rtol=1e-13)
    # p~ = p/E0 scales with the slopes h/lambda; p lambda/(E0 h_rms) does not.
    np.testing.assert_allclose(
        scaled.pressure * length_factor / height_factor, reference.pressure,
        rtol=0, atol=bounds["field"] * np.max(reference.pressure))
    # The dimensional results did scale: P per cell ~ E h lambda, W ~ E h^2 lambda.
    assert result.load.max() == pytest.approx(
        result0.load.max() * height_factor * length_factor * modulus_factor, rel=1e-12)
    assert result.dissipated_work()[-1] == pytest.approx(
        result0.dissipated_work()[-1] * height_factor**2 * length_factor
        * modulus_factor, rel=1e-12)


# ===================================================================== bad input


@pytest.fixture(scope="module")
def surface16() -> vr.Surface:
    return small_surface(16)


@pytest.mark.parametrize("separation", [0.0, -1e-6, np.nan, np.inf])
def test_elastic_separation_must_be_positive(surface16, separation):
    with pytest.raises(ValueError, match=r"^separation must be > 0"):
        vr.elastic_contact(surface16, E=1e6, separation=separation)


@pytest.mark.parametrize("load", [0.0, -1.0, np.nan, np.inf])
def test_elastic_load_must_be_positive(surface16, load):
    with pytest.raises(ValueError, match=r"^load must be > 0 \(N per cell\)"):
        vr.elastic_contact(surface16, E=1e6, load=load)


def test_elastic_needs_exactly_one_of_separation_and_load(surface16):
    with pytest.raises(ValueError, match=r"exactly one of separation or load"):
        vr.elastic_contact(surface16, E=1e6)
    with pytest.raises(ValueError, match=r"exactly one of separation or load"):
        vr.elastic_contact(surface16, E=1e6, separation=1e-6, load=1.0)


@pytest.mark.parametrize("E", [0.0, -1e6, np.nan, "stiff"])
def test_elastic_modulus_must_be_positive(surface16, E):
    with pytest.raises(ValueError, match=r"^E must be "):
        vr.elastic_contact(surface16, E=E, separation=1e-6)


@pytest.mark.parametrize("nu", [0.6, -1.0, np.nan])
def test_elastic_nu_must_lie_in_range(surface16, nu):
    with pytest.raises(ValueError, match=r"^nu must lie in \(-1, 0\.5\]"):
        vr.elastic_contact(surface16, E=1e6, nu=nu, separation=1e-6)


def test_elastic_unknown_setting_and_solver(surface16):
    with pytest.raises(TypeError, match=r"unknown setting 'steps_per_cycle'"):
        vr.elastic_contact(surface16, E=1e6, separation=1e-6, steps_per_cycle=16)
    with pytest.raises(ValueError, match=r"^solver must be one of 'cg', 'active-set'"):
        vr.elastic_contact(surface16, E=1e6, separation=1e-6, solver="direct")


@pytest.mark.parametrize("geometry", [
    np.ones((16, 16)), [[0.0, 1.0], [1.0, 0.0]], None, 1e-6,
])
def test_a_geometry_that_is_not_a_profile_or_surface_is_refused(geometry):
    law = vr.SinusoidalSeparation(mean=1e-6, amplitude=1e-7, omega=1.0)
    message = r"^profile must be a viscorough\.Profile or viscorough\.Surface, got "
    with pytest.raises(TypeError, match=message):
        vr.elastic_contact(geometry, E=1e6, separation=1e-6)
    with pytest.raises(TypeError, match=message):
        vr.simulate(geometry, paper_material(), law, cycles=1)


def test_simulate_refuses_wrong_material_and_law_types(surface16):
    law = paper_law(surface16)
    with pytest.raises(TypeError, match=r"^material must be a viscorough\.Material"):
        vr.simulate(surface16, 1e6, law, cycles=1)
    with pytest.raises(TypeError, match=r"^law must be a SinusoidalSeparation"):
        vr.simulate(surface16, paper_material(), lambda t: 1e-6, cycles=1)


@pytest.mark.parametrize(
    "option, value",
    [("scheme", "implicit"), ("solver", "lu"), ("history", "full"), ("start", "cold"),
     ("keep_fields", "some")],
)
def test_simulate_unknown_option_strings(surface16, option, value):
    with pytest.raises(ValueError, match=rf"^{option} must be one of "):
        vr.simulate(surface16, paper_material(), paper_law(surface16), cycles=1,
                    **{option: value})


@pytest.mark.parametrize("steps", [3, 0, 4.5])
def test_simulate_steps_per_cycle_at_least_four(surface16, steps):
    with pytest.raises(ValueError, match=r"steps_per_cycle must be an integer >= 4"):
        vr.simulate(surface16, paper_material(), paper_law(surface16),
                    steps_per_cycle=steps, cycles=1)


def test_simulate_refuses_paper_steps_over_the_limit(surface16):
    # 4 steps per cycle of the paper's law: dt = 0.23 tau > 0.118 tau.
    with pytest.raises(ValueError, match=r"^scheme='paper': step 1 .* steps_per_cycle "
                       r">= 8"):
        vr.simulate(surface16, paper_material(), paper_law(surface16),
                    steps_per_cycle=4, cycles=1, scheme="paper")


def test_simulate_refuses_times_outside_a_history(surface16):
    history = vr.LoadHistory([0.0, 1.0], [1e-3, 2e-3])
    with pytest.raises(ValueError, match=r"times must lie in \[0\.0, 1\.0\]"):
        vr.simulate(surface16, paper_material(), history, times=[0.0, 0.5, 1.5])


@pytest.mark.parametrize("tol", [0.0, 1.0, np.nan])
def test_simulate_tolerance_in_range(surface16, tol):
    with pytest.raises(ValueError, match=r"^tol must lie in \(0, 1\)"):
        vr.simulate(surface16, paper_material(), paper_law(surface16), cycles=1,
                    tol=tol)


@pytest.mark.parametrize("solver", ["cg", "active-set"])
def test_iteration_cap_raises_convergence_error(surface16, solver):
    with pytest.raises(vr.ConvergenceError) as caught:
        vr.simulate(surface16, paper_material(), paper_law(surface16), cycles=1,
                    steps_per_cycle=8, solver=solver, max_iterations=1)
    assert caught.value.residual > TOL
    with pytest.raises(vr.ConvergenceError):
        vr.elastic_contact(surface16, E=1e6, separation=0.35 * surface16.h_rms,
                           solver=solver, max_iterations=1)


def test_dimensionless_length_must_be_positive(surface16):
    result = vr.simulate(surface16, paper_material(), paper_law(surface16), cycles=1,
                         steps_per_cycle=8)
    for length in (0.0, -1.0):
        with pytest.raises(ValueError, match=r"length must be > 0"):
            vr.dimensionless(result, length=length)


# ---------------------------------------------------------------------------
# The cascadic start of cold surface solves (simulate._cascadic_start): the
# same solution as a cold start, to the solve's tolerance. Lowered to 128^2
# here (the default is 256^2 and more), and on lines to 2^14 points (the
# default is 2^18), so that the tests stay quick.

SIMULATE = sys.modules["viscorough.simulate"]


@pytest.fixture
def cascade_from_128(monkeypatch):
    monkeypatch.setattr(SIMULATE, "CASCADE_MIN_ELEMENTS", 128 * 128)


def cascade_surface(points=128):
    return vr.self_affine_surface(4.5e-6, 4.5e-4, 0.6, rolloff=4, scales=8,
                                  points_per_min_wavelength=points // 32, seed=1)


@pytest.mark.parametrize("control", ["separation", "load"])
@pytest.mark.parametrize("body", [None, vr.Layer(2e-3, base="bonded")])
def test_cascadic_start_gives_the_cold_solution(cascade_from_128, monkeypatch,
                                                control, body):
    surface = cascade_surface()
    value = ({"separation": 0.35 * surface.h_rms} if control == "separation"
             else {"load": 0.9})
    started = vr.elastic_contact(surface, 1e6, 0.5, body=body, **value)
    monkeypatch.setattr(SIMULATE, "CASCADE_MIN_ELEMENTS", 10**12)
    cold = vr.elastic_contact(surface, 1e6, 0.5, body=body, **value)
    # 128^2 -> 64^2 -> 32^2: two coarse solves; the cold one has none.
    assert len(started.coarse_iterations) == 2 and cold.coarse_iterations == ()
    # Both stop at the scaled residual 1e-10. Measured at 512^2 and 1024^2: the
    # loads 7e-11 and 1.7e-10 apart, the pressures 1.3e-8 and 3.3e-8 of their
    # largest value; here the bounds 1e-8 and 1e-6.
    assert started.load == pytest.approx(cold.load, rel=1e-8)
    assert started.separation == pytest.approx(cold.separation, rel=1e-8)
    difference = np.max(np.abs(started.pressure - cold.pressure))
    assert difference <= 1e-6 * np.max(cold.pressure)


@pytest.mark.parametrize("control", ["separation", "load"])
def test_elastic_solution_records_the_solve(cascade_from_128, monkeypatch, control):
    surface = cascade_surface()
    value = ({"separation": 0.35 * surface.h_rms} if control == "separation"
             else {"load": 0.9})
    started = vr.elastic_contact(surface, 1e6, 0.5, **value)
    monkeypatch.setattr(SIMULATE, "CASCADE_MIN_ELEMENTS", 10**12)
    cold = vr.elastic_contact(surface, 1e6, 0.5, **value)
    for solution in (started, cold):
        kinds = (solution.cg_steps, solution.expansion_steps,
                 solution.proportioning_steps)
        assert sum(kinds) == solution.iterations and min(kinds) >= 0
        assert solution.residual <= 1e-10 < solution.initial_residual
    # Measured: from p = 0 (separation) or a uniform p (load) 0.53 and 1.0,
    # from the prolonged coarse solution 9.1e-2 and 9.8e-2.
    assert started.initial_residual < 0.5 * cold.initial_residual
    small = vr.self_affine_surface(4.5e-6, 4.5e-4, 0.6, rolloff=4, scales=2,
                                   points_per_min_wavelength=4, seed=1)
    small_value = ({"separation": 0.35 * small.h_rms} if control == "separation"
                   else {"load": 0.9})
    active_set = vr.elastic_contact(small, 1e6, 0.5, solver="active-set", **small_value)
    assert active_set.iterations > 0
    assert (active_set.initial_residual, active_set.cg_steps,
            active_set.expansion_steps, active_set.proportioning_steps) == (0.0, 0, 0, 0)


@pytest.mark.parametrize("control", ["separation", "load"])
def test_cascadic_start_on_a_line_gives_the_cold_solution(monkeypatch, control):
    monkeypatch.setattr(SIMULATE, "LINE_CASCADE_MIN_POINTS", 2**14)
    # The paper's statistics at 8 points per smallest wavelength, N = 2^14.
    profile = vr.self_affine_profile(4.5e-6, 4.5e-4, 0.6, rolloff=4, scales=512,
                                     points_per_min_wavelength=8, seed=3)
    assert profile.heights.size == 2**14
    value = ({"separation": 0.35 * profile.h_rms} if control == "separation"
             else {"load": 100.0})
    started = vr.elastic_contact(profile, 1e6, 0.5, **value)
    monkeypatch.setattr(SIMULATE, "LINE_CASCADE_MIN_POINTS", 10**12)
    cold = vr.elastic_contact(profile, 1e6, 0.5, **value)
    # 2^13, 2^12 and 2^11 points: three coarse solves.
    assert len(started.coarse_iterations) == 3 and cold.coarse_iterations == ()
    # The same bounds as on surfaces, from the same tolerance 1e-10. Measured
    # here: loads 2.8e-11 and 3e-16 apart, separations 0 and 3e-13, pressures
    # 2.8e-8 and 5.4e-8 of their largest value (separation, load control); at
    # 2^18 to 2^22 the loads within 1.4e-10.
    assert started.load == pytest.approx(cold.load, rel=1e-8)
    assert started.separation == pytest.approx(cold.separation, rel=1e-8)
    difference = np.max(np.abs(started.pressure - cold.pressure))
    assert difference <= 1e-6 * np.max(cold.pressure)


def test_no_cascade_on_short_or_odd_lines(monkeypatch):
    monkeypatch.setattr(SIMULATE, "LINE_CASCADE_MIN_POINTS", 2**12)
    short = vr.self_affine_profile(4.5e-6, 4.5e-4, 0.6, rolloff=4, scales=64,
                                   points_per_min_wavelength=8, seed=3)  # 2^11
    assert vr.elastic_contact(short, 1e6, 0.5,
                              separation=0.35 * short.h_rms).coarse_iterations == ()
    line = vr.self_affine_profile(4.5e-6, 4.5e-4, 0.6, rolloff=4, scales=128,
                                  points_per_min_wavelength=8, seed=3)
    odd = vr.Profile(line.heights[:-1], length=line.length * (1 - 1 / line.heights.size))
    assert vr.elastic_contact(odd, 1e6, 0.5,
                              separation=0.35 * odd.h_rms).coarse_iterations == ()


def test_no_cascade_below_the_size_on_odd_sides_or_lines(cascade_from_128):
    small = vr.self_affine_surface(4.5e-6, 4.5e-4, 0.6, rolloff=4, scales=4,
                                   points_per_min_wavelength=4, seed=1)  # 64^2
    assert vr.elastic_contact(small, 1e6, 0.5,
                              separation=0.35 * small.h_rms).coarse_iterations == ()
    odd = vr.Surface(cascade_surface().heights[:, :127], size=(1.0e-2, 0.99e-2))
    assert vr.elastic_contact(odd, 1e6, 0.5,
                              separation=0.35 * odd.h_rms).coarse_iterations == ()
    line = cascade_surface().profile(0)
    assert vr.elastic_contact(line, 1e6, 0.5,
                              separation=0.35 * line.h_rms).coarse_iterations == ()
    active_set = vr.elastic_contact(cascade_surface(), 1e6, 0.5, solver="active-set",
                                    separation=0.35 * cascade_surface().h_rms)
    assert active_set.coarse_iterations == ()
