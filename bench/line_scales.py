"""W~ against the number of scales on line profiles (issue 13's resolution
study, 1D side): the paper's base point (s~0 = 0.35, ds~ = 0.035, Omega = 6.8,
the paper's solid), H = 0.6 and 0.9, realizations (seeds) 1..R, scales from 4
to the paper's 128 at 8 and 32 points per shortest wavelength. The 2D study
cannot afford 128 scales (a 16384^2 grid); this table says how W~ depends on
the band of scales in 1D, where every band is affordable, so that the 1D and
2D answers can be compared at the same band. Periodic steady state as
vr.simulate's default (cycles=None), 32 steps per cycle, tol 1e-8.
Prints one JSON line per case; results in bench/results/line_scales.txt.

    python bench/line_scales.py [--realizations R]
"""

import argparse
import json
import time

import numpy as np

import viscorough as vr


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--realizations", type=int, default=8)
    args = parser.parse_args()
    material = vr.Material.standard_linear_solid(E0=1e6, E_inf=1e7, tau=0.1, nu=0.5)
    for hurst in (0.6, 0.9):
        for points in (8, 32):
            for scales in (4, 8, 16, 32, 64, 128):
                works, started = [], time.process_time()
                for seed in range(1, args.realizations + 1):
                    profile = vr.self_affine_profile(
                        h_rms=4.5e-6, m2=4.5e-4, hurst=hurst, rolloff=4, scales=scales,
                        points_per_min_wavelength=points, seed=seed)
                    law = vr.SinusoidalSeparation.from_dimensionless(
                        0.35, 0.035, 6.8, profile.h_rms, 0.1)
                    result = vr.simulate(profile, material, law, steps_per_cycle=32,
                                         tol=1e-8)
                    works.append(float(vr.dimensionless(result).dissipated_work[-1]))
                works = np.array(works)
                print(json.dumps({
                    "hurst": hurst, "scales": scales, "points_per_min_wavelength": points,
                    "n": 4 * scales * points, "W_median": round(float(np.median(works)), 5),
                    "W_mean": round(float(works.mean()), 5),
                    "W_std": round(float(works.std(ddof=1)), 5),
                    "W_seed1": round(float(works[0]), 6),
                    "cpu_s": round(time.process_time() - started, 1)}), flush=True)


if __name__ == "__main__":
    main()
