"""Edge-motion corrections to the linear-response estimate W = pi k~ E'' ds^2
(issue 16), measured against full simulations.

The fixed-set estimate over-predicts once the contact edges move. Candidates,
each an effective k~ in place of the set's k~0 at s0 (P~(s) = elastic load per
unit modulus; R = |E*(omega)|/E0; A = R ds, the amplitude of the elastic cycle
whose pressure swing is the viscoelastic one's):

  fixed      k~0
  shift      k~ of the contact set at s0 + A/2 (the fit a previous helper made)
  secant     (P~(s0 - A) - P~(s0 + A)) / (2A)  (= the mean of k~ over +-A)
  opening    (P~(s0) - P~(s0 + A)) / A
  halves     ((P~(s0 - ds) - P~(s0)) / ds + (P~(s0) - P~(s0 + A)) / A) / 2
  halves_df  the same two halves as the first harmonic (describing function)
             of P~ over s0 + A sin(theta) (opening half) and s0 + ds
             sin(theta) (closing half), Gauss-Legendre in theta
  moving     (P~(s0 - ds) - P~(s0 + A)) / (ds + A), the mean of k~ over the
             span C(s0 - ds) .. C(s0 + A) (shipped: LinearResponse's
             edges="moving"; checked here against the same secant by hand)

Why "halves": while the gap opens, a point leaves the contact when its pressure
p0 + swing reaches 0, and the swing is R times an elastic cycle's of the same
ds, so the set shrinks as in an elastic opening by A; while the gap closes, a
point outside enters when its gap closes, and the gap field outside moves as in
an elastic cycle of amplitude ds (the pressure swing's displacement, G dp/|E*|,
does not depend on the modulus), so the set grows as in an elastic closing by
ds only. "halves" splits the cycle into those two halves; "moving" takes the
set to sweep the whole span, C(s0 - ds) to C(s0 + A), and the mean of k~ over
it. For R = 1 (an elastic cycle) both are the symmetric secant.

Simulations: vr.simulate to the periodic steady state (cycles=None), relaxed
start, 64 steps per cycle, the paper's solid (E0 = 1 MPa, E_inf = 10 MPa,
tau = 0.1 s), s~0 = 0.35, profiles from vr.self_affine_profile (h_rms = 4.5 um,
m2 = 4.5e-4, rolloff 4). Calibration: H = 0.7, seed 1, N = 2048. Held out:
four others. Prints one JSON line per case and a summary of |W_est/W - 1|.

    python bench/edge_correction.py [--quick] [--surface]
"""

import argparse
import json
import time

import numpy as np

import viscorough as vr

TAU, MEAN = 0.1, 0.35
MATERIAL = vr.Material.standard_linear_solid(E0=1e6, E_inf=1e7, tau=TAU, nu=0.5)
OMEGAS = (1.0, 3.0, 8.0, 50.0)
CANDIDATES = ("fixed", "shift", "secant", "opening", "halves", "halves_df", "moving")

CALIBRATION = dict(hurst=0.7, seed=1, scales=64)
HELD_OUT = [dict(hurst=0.6, seed=2, scales=64), dict(hurst=0.9, seed=3, scales=64),
            dict(hurst=0.7, seed=4, scales=128), dict(hurst=0.6, seed=5, scales=128)]


def profile_of(hurst, seed, scales):
    return vr.self_affine_profile(h_rms=4.5e-6, m2=4.5e-4, hurst=hurst, rolloff=4,
                                  scales=scales, points_per_min_wavelength=8, seed=seed)


def candidates(profile, amplitude, omega):
    """Effective k~ of each candidate at ds~ = amplitude, Omega = omega."""
    h = profile.h_rms
    s0, ds = MEAN * h, amplitude * h
    ratio = abs(complex(MATERIAL.complex_modulus(omega / TAU))) / MATERIAL.E0
    swing = ratio * ds

    def load(s):  # P~(s): load per unit modulus
        return vr.elastic_contact(profile, 1.0, MATERIAL.nu, separation=s).load

    def k_at(s):
        return vr.linear_response(profile, MATERIAL, s, 1e-6 * s).stiffness

    def first_harmonic(a, nodes=8):
        # (2/pi) int_0^{pi/2} (P0 - P(s0 + a sin t)) / a sin t dt, the half cycle's
        # share of the describing function (k~0 / 2 for a linear law).
        t, w = np.polynomial.legendre.leggauss(nodes)
        t = (t + 1.0) * np.pi / 4.0
        w = w * np.pi / 4.0
        values = [(p0 - load(s0 + a * np.sin(x))) / a * np.sin(x) for x in t]
        return 2.0 / np.pi * float(np.dot(w, values))

    p0 = load(s0)
    out = {"fixed": k_at(s0), "shift": k_at(s0 + swing / 2.0)}
    out["secant"] = (load(s0 - swing) - load(s0 + swing)) / (2.0 * swing) \
        if swing < s0 else float("nan")
    out["opening"] = (p0 - load(s0 + swing)) / swing
    out["halves"] = ((load(s0 - ds) - p0) / ds + out["opening"]) / 2.0
    out["halves_df"] = first_harmonic(swing) + first_harmonic(-ds)
    # The shipped edges="moving": the secant over the span C(s0 - ds) .. C(s0 + A).
    span = (load(s0 - ds) - load(s0 + swing)) / (ds + swing)
    estimate = vr.linear_response(profile, MATERIAL, s0, ds)
    out["moving"] = float(estimate.moving_stiffness(omega / TAU))
    # The same secant but for the solves' tol (1e-10) over the span's width
    # (the library solves at E0, this at E = 1, and returns k~ itself where one
    # set covers the span): a check of the formula, not of precision.
    assert abs(out["moving"] / span - 1.0) < 1e-5, (out["moving"], span)
    return out, ratio


def simulated_stiffness(profile, amplitude, omega):
    """k~ that makes pi k~ E'' ds^2 the simulation's steady W."""
    law = vr.SinusoidalSeparation.from_dimensionless(MEAN, amplitude, omega,
                                                     profile.h_rms, TAU)
    result = vr.simulate(profile, MATERIAL, law, steps_per_cycle=64, cycles=None,
                         start="relaxed", keep_fields="last-cycle")
    work = result.dissipated_work()[-1]
    loss = float(MATERIAL.loss_modulus(omega / TAU))
    return work / (np.pi * loss * (amplitude * profile.h_rms)**2)


def surfaces(errors) -> None:
    """fixed and moving on self-affine surfaces (W~ by vr.dimensionless; 32
    steps per cycle, where a surface cycle costs seconds)."""
    for hurst, seed, scales in ((0.7, 1, 8), (0.6, 2, 4), (0.9, 3, 4)):
        surface = vr.self_affine_surface(
            h_rms=4.5e-6, m2=4.5e-4, hurst=hurst, rolloff=4, scales=scales,
            points_per_min_wavelength=8, seed=seed)
        for omega in (1.0, 8.0, 50.0):
            for amplitude in (3.5e-3, 0.035):
                law = vr.SinusoidalSeparation.from_dimensionless(
                    MEAN, amplitude, omega, surface.h_rms, TAU)
                result = vr.simulate(surface, MATERIAL, law, steps_per_cycle=32,
                                     cycles=None, start="relaxed",
                                     keep_fields="last-cycle")
                truth = float(vr.dimensionless(result).dissipated_work[-1])
                estimate = vr.linear_response(surface, MATERIAL, MEAN * surface.h_rms,
                                              amplitude * surface.h_rms)
                row = {"group": "surface", "hurst": hurst, "seed": seed,
                       "shape": list(surface.heights.shape), "Omega": omega,
                       "ds": amplitude, "W_sim": round(truth, 6)}
                for name in ("fixed", "moving"):
                    work = float(estimate.dimensionless_work(omega / TAU, name))
                    error = work / truth - 1.0
                    row[name] = round(error, 4)
                    errors.setdefault(("surface", omega, name), []).append(error)
                    errors.setdefault(("surface", "all", name), []).append(error)
                print(json.dumps(row), flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="calibration only")
    parser.add_argument("--surface", action="store_true",
                        help="also surfaces (fixed and moving only; ~2 min)")
    args = parser.parse_args()
    groups = [("calibration", CALIBRATION, (1e-4, 1e-3, 3.5e-3, 0.01, 0.02, 0.035))]
    if not args.quick:
        groups += [("held-out", spec, (3.5e-3, 0.01, 0.035)) for spec in HELD_OUT]
    errors = {}
    started = time.process_time()
    for group, spec, amplitudes in groups:
        profile = profile_of(**spec)
        for omega in OMEGAS:
            for amplitude in amplitudes:
                truth = simulated_stiffness(profile, amplitude, omega)
                ks, ratio = candidates(profile, amplitude, omega)
                row = {"group": group, **spec, "N": profile.heights.size,
                       "Omega": omega, "ds": amplitude, "R": round(ratio, 3),
                       "k_sim": round(truth, 4)}
                for name in CANDIDATES:
                    error = ks[name] / truth - 1.0  # = W_est / W - 1
                    row[name] = round(error, 4)
                    errors.setdefault((group, omega, name), []).append(error)
                    errors.setdefault((group, "all", name), []).append(error)
                print(json.dumps(row), flush=True)
    if args.surface:
        surfaces(errors)
    print(f"# cpu {time.process_time() - started:.0f} s; |W_est/W - 1| median / worst:")
    for group in ("calibration", "held-out", "surface"):
        for omega in OMEGAS + ("all",):
            if (group, omega, "fixed") not in errors:
                continue
            parts = []
            for name in CANDIDATES:
                if (group, omega, name) not in errors:
                    continue
                e = np.abs(np.array(errors[(group, omega, name)]))
                if np.all(np.isnan(e)):
                    continue
                parts.append(f"{name} {np.nanmedian(e):.3f}/{np.nanmax(e):.3f}")
            print(f"# {group:11s} Omega {omega!s:5s}: " + ", ".join(parts))
            signed = [f"{name} {min(errors[(group, omega, name)]):+.3f} .. "
                      f"{max(errors[(group, omega, name)]):+.3f}"
                      for name in ("fixed", "moving")]
            print("#   W_est/W - 1 from .. to: " + ", ".join(signed))


if __name__ == "__main__":
    main()
