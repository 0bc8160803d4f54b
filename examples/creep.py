"""A creep test: a step load held in time on the paper's base profile.

The load is the relaxed (E0) elastic load at s = 0.35 h_rms, applied at t = 0
to the virgin body and held for 5 tau. While the contact grows, Lee-Radok's
correspondence gives the mean gap and the contact area exactly: those of the
elastic contact at the modulus 1/J(t) under the same load. The script checks
that and draws both (docs/creep.png and .svg, or the folder given).

    python examples/creep.py [OUTPUT_FOLDER]
"""

import sys
from pathlib import Path

import numpy as np

import viscorough as vr
from viscorough import figures


def main(folder: Path) -> None:
    profile = vr.self_affine_profile(h_rms=4.5e-6, m2=4.5e-4, hurst=0.6, scales=64,
                                     points_per_min_wavelength=16, seed=1)
    material = vr.Material.standard_linear_solid(E0=1e6, E_inf=1e7, tau=0.1, nu=0.5)
    load = vr.elastic_contact(profile, E=material.E0, nu=material.nu,
                              separation=0.35 * profile.h_rms).load
    times = np.linspace(0.0, 0.5, 101)
    result = vr.simulate(profile, material, vr.LoadHistory([0.0, 0.5], [load, load]),
                         times=times)
    marks = times[::10]
    elastic = [vr.elastic_contact(profile, E=1.0 / material.creep(t), nu=material.nu,
                                  load=load) for t in marks]
    correspondence = {"time": marks,
                      "separation": [solution.separation for solution in elastic],
                      "contact_area": [solution.contact_area for solution in elastic]}
    worst = np.max(np.abs(result.separation[::10] / correspondence["separation"] - 1))
    print(f"mean gap against the elastic correspondence: max relative difference "
          f"{worst:.1e}; contact areas equal: "
          f"{np.array_equal(result.contact_area[::10], correspondence['contact_area'])}")
    print(f"{result.iterations.mean():.1f} CG iterations per step")
    figures.creep_curves(result, correspondence, path=folder / "creep")
    print(f"wrote {folder / 'creep'}.png and .svg")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("docs"))
