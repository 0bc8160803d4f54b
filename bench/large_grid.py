"""Issue 4, target 6: one cycle of the paper's law at N = 2^20 within 1 GB.

The paper's profile family with 8192 scales instead of 128 (N0 = 4, 32 points
on the smallest wavelength: N = 32 * 4 * 8192 = 2^20), the paper's material and
law at Omega = 6.8, started relaxed, one cycle of `--steps` steps. Prints the
peak resident memory of the process (getrusage), the time and the CG
iterations per step.

    python bench/large_grid.py [--steps 16] [--scales 8192]
"""

from __future__ import annotations

import argparse
import resource
import time

import numpy as np
import viscorough as vr
from viscorough.laws import SinusoidalSeparation
from viscorough.study import Study


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=16, help="steps per cycle")
    parser.add_argument("--scales", type=int, default=8192, help="profile scales N")
    parser.add_argument("--omega", type=float, default=6.8, help="Omega = omega tau")
    parser.add_argument("--tol", type=float, default=1e-6, help="contact tolerance")
    args = parser.parse_args()

    study = Study.paper(realizations=1, **{"profile.scales": args.scales})
    started = time.process_time()
    profile = study.make_profile(0, 0)
    material = study.material.build()
    law = SinusoidalSeparation.from_dimensionless(
        study.law.s0, study.law.ds, args.omega, profile.h_rms, study.material.tau)
    print(f"N = {profile.heights.size}, profile made in "
          f"{time.process_time() - started:.1f} s", flush=True)
    started = time.process_time()
    result = vr.simulate(profile, material, law, steps_per_cycle=args.steps, cycles=1,
                         start="relaxed", tol=args.tol)
    cpu = time.process_time() - started
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    work = result.dissipated_work()[-1] / (material.E0 * profile.h_rms**2)
    print(f"one cycle of {args.steps} steps: {cpu:.1f} s CPU "
          f"({cpu / (args.steps + 1):.2f} s per step, relaxed start included)")
    print(f"CG iterations per step: {np.array2string(result.iterations)}")
    print(f"contact fraction {result.contact_fraction.min():.3f} to "
          f"{result.contact_fraction.max():.3f}; W~ of the cycle {work:.4f}")
    print(f"peak resident memory: {peak_mb:.0f} MB")


if __name__ == "__main__":
    main()
