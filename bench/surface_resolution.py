"""First resolution study for surfaces (issue 13): W~ at the paper's base point
(s~0 = 0.35, ds~ = 0.035, Omega = 6.8, the paper's solid) on one realization
(seed 1) of the isotropic self-affine surface, against the number of scales
and the points per shortest wavelength, at H = 0.6 and 0.9. Periodic steady
state as vr.simulate's default (cycles=None), 32 steps per cycle, tol 1e-8.
Prints one JSON line per grid; results in bench/results/surface_resolution.txt.

    python bench/surface_resolution.py
"""

import json
import time

import viscorough as vr


def main() -> None:
    material = vr.Material.standard_linear_solid(E0=1e6, E_inf=1e7, tau=0.1, nu=0.5)
    grids = ((4, 4), (4, 8), (4, 16), (8, 4), (8, 8), (8, 16), (16, 4), (16, 8),
             (32, 4))
    for hurst in (0.6, 0.9):
        for scales, points in grids:
            surface = vr.self_affine_surface(
                h_rms=4.5e-6, m2=4.5e-4, hurst=hurst, rolloff=4, scales=scales,
                points_per_min_wavelength=points, seed=1)
            law = vr.SinusoidalSeparation.from_dimensionless(0.35, 0.035, 6.8,
                                                             surface.h_rms, 0.1)
            started = time.process_time()
            result = vr.simulate(surface, material, law, steps_per_cycle=32, tol=1e-8)
            work = float(vr.dimensionless(result).dissipated_work[-1])
            print(json.dumps({"hurst": hurst, "scales": scales,
                              "points_per_min_wavelength": points,
                              "n": surface.shape[0], "W": round(work, 6),
                              "cycles": result.cycles,
                              "cpu_s": round(time.process_time() - started, 1)}),
                  flush=True)


if __name__ == "__main__":
    main()
