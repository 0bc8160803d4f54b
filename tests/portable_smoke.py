"""Smoke check of an installed viscorough, for builds run where pytest is not.

CI runs it under `qemu-x86_64 -cpu Nehalem` (the default build must run on an
old x86-64-v2 CPU) and from an sdist installed in a fresh virtual environment.
Each check compares against an independent truth (DESIGN.md section 8):
Westergaard's mean gap for an elastic sinusoid, and the active-set solver
against the CG in a short viscoelastic run. Exits non-zero on any failure.

    python tests/portable_smoke.py
"""

import sys

import numpy as np

import viscorough as vr

AMPLITUDE = 1e-6  # m
LENGTH = 1e-3  # m
MODULUS = 1e6  # Pa
NU = 0.3
N_POINTS = 256
# Westergaard at N = 256, s = Delta/2: the element discretisation puts the mean
# gap 3.0e-5 Delta from the closed form (measured; it falls as the grid is
# refined, tests/python/test_elastic.py). Rounding on another target moves it
# by about 1e-12.
WESTERGAARD_TOL = 1e-4
# Two solvers of one step problem, each to tol 1e-10 of the complementarity
# residual: loads agree to a few 1e-10 relative.
SOLVER_TOL = 1e-8


def westergaard_check() -> float:
    x = np.arange(N_POINTS) / N_POINTS
    profile = vr.Profile(AMPLITUDE * np.cos(2.0 * np.pi * x), LENGTH)
    separation = 0.5 * AMPLITUDE
    sol = vr.elastic_contact(profile, E=MODULUS, nu=NU, separation=separation)
    p_star = np.pi * MODULUS / (1.0 - NU**2) * AMPLITUDE / LENGTH
    load_ratio = sol.load / (LENGTH * p_star)
    closed_form = 1.0 - load_ratio + load_ratio * np.log(load_ratio)
    return abs(separation / AMPLITUDE - closed_form)


def solver_check() -> tuple:
    profile = vr.self_affine_profile(h_rms=1e-6, m2=1e-3, hurst=0.8, rolloff=2,
                                     scales=8, points_per_min_wavelength=8, seed=3)
    material = vr.Material.standard_linear_solid(E0=1e6, E_inf=1e7, tau=0.1, nu=0.5)
    law = vr.SinusoidalSeparation.from_dimensionless(0.35, 0.035, 6.8,
                                                     h_rms=profile.h_rms, tau=0.1)
    runs = [vr.simulate(profile, material, law, steps_per_cycle=16, cycles=2,
                        solver=solver) for solver in ("cg", "active-set")]
    loads = [run.load for run in runs]
    difference = float(np.max(np.abs(loads[0] - loads[1])) / np.max(np.abs(loads[1])))
    return difference, float(runs[0].dissipated_work()[-1])


def main() -> int:
    failures = []
    gap_error = westergaard_check()
    print(f"Westergaard mean gap error {gap_error:.2e} (tolerance {WESTERGAARD_TOL})")
    if not gap_error < WESTERGAARD_TOL:
        failures.append("Westergaard")
    difference, work = solver_check()
    print(f"CG against active set: load difference {difference:.2e} "
          f"(tolerance {SOLVER_TOL}); W of cycle 2 = {work:.4e} J/m")
    if not difference < SOLVER_TOL:
        failures.append("CG against active set")
    if not (np.isfinite(work) and work > 0):
        failures.append("dissipated work not finite and > 0")
    print(f"viscorough {vr.__version__}: " + ("FAILED " + ", ".join(failures)
                                              if failures else "smoke check passed"))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
