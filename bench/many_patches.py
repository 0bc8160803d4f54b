"""Issue 12, "many clusters": cold elastic solves on lines with many contact
patches, where the preconditioner's coarse space groups consecutive patches
beyond 1024 of them (ClusterPreconditioner::kLineMaxCoarseSize).

The paper's profile family (Study.paper) at 8 points per smallest wavelength,
N = 32 x scales, solved cold at s~ = 0.35 with the relaxed modulus and the
default tolerance. Prints N, the patches of the solution, the CG iterations and
the CPU time. The issue's target: the iterations at N = 2^22 (scales 131072)
within 2x of those at 2^16 (scales 2048).

    python bench/many_patches.py [SCALES ...]      (default 2048 8192 32768)
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import viscorough as vr
from viscorough.study import Study

MEAN_GAP = 0.35  # s~ = s / h_rms


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scales", type=int, nargs="*", default=[2048, 8192, 32768],
                        help="profile scales (N = 32 x scales)")
    args = parser.parse_args()
    print(f"{'scales':>7} {'N':>8} {'patches':>8} {'iterations':>10} {'cpu':>9}")
    for scales in args.scales:
        study = Study.paper(realizations=1, **{"profile.scales": scales,
                                               "profile.points_per_min_wavelength": 8})
        profile = study.make_profile(0, 0)
        started = time.process_time()
        solution = vr.elastic_contact(profile, study.material.E0, study.material.nu,
                                      separation=MEAN_GAP * profile.h_rms)
        cpu = time.process_time() - started
        touching = solution.pressure > 0
        patches = int(np.count_nonzero(touching & ~np.roll(touching, 1)))
        print(f"{scales:>7} {profile.heights.size:>8} {patches:>8} "
              f"{solution.iterations:>10} {cpu:>8.2f}s", flush=True)


if __name__ == "__main__":
    main()
