"""The paper's study on areal surfaces (issue 13): ``viscorough reproduce
--surface``.

The question of the paper's Fig. 6 asked of surfaces: does W~_max depend on
the Hurst exponent H? On a half-space h_rms and m2 are exact similarities
(DESIGN.md sections 8, 10), so only H and the realization matter; the study
varies H over the paper's four values and shows the similarities on a few
cases (h_rms and m2 at one other value each: those cases are the base
problem, computed once and copied, and :func:`similarity_check` computes a
few of them afresh).

The grid comes from the resolution study (README, "Surfaces: resolution";
bench/surface_resolution.py, bench/line_scales.py): 8 points per shortest
wavelength keep W~ within 0.5 % of 16, in 1D and 2D alike. The number of
scales is not a discretisation parameter: at H = 0.6, W~ grows by 5 to 20 %
per doubling of the band of scales in 1D up to the paper's 128 scales and in
2D up to the 32 measured, so no affordable band converges it; it is part of
the question. The surface study therefore takes 8 scales (256 x 256 points,
about a minute per case), and its 1D counterpart (:func:`line_counterpart`)
asks the same question of line profiles with the same band, so that 1D and 2D
are compared like for like; the paper's 128 scales in 1D are the third column
when their store is given.
"""

from __future__ import annotations

from typing import Optional

import numpy as np

from .study import (GridSpec, ProfileSpec, SearchSpec, SolverSpec, Study,
                    SurfaceSpec)

__all__ = ["SURFACE_OMEGA", "surface_paper_study", "line_counterpart", "similarity_check",
           "resolution_check", "side_by_side_section"]

# Fig. 5's axis on surfaces: 3 points per decade from 1 to 46.42 (the search's
# bracket) and the paper's 6.8; the peak of the base case lies near 7 to 10.
SURFACE_OMEGA = tuple(sorted(set(
    [float(f"{value:.4g}") for value in np.logspace(0, np.log10(46.42), 6)] + [6.8])))


def surface_paper_study(realizations: int = 150, scales: int = 8,
                        points_per_min_wavelength: int = 8) -> Study:
    """The 2D version of the paper's study (module docstring): H in {0.6, 0.7,
    0.8, 0.9}, and h_rms, m2 at a second value each to show the similarities."""
    side = points_per_min_wavelength * 4 * scales
    return Study(
        name="putignano-2022-fig6-surface",
        description=(f"The paper's question on isotropic self-affine surfaces: "
                     f"W~_max over {realizations} realizations at H = 0.6 to 0.9, "
                     f"{side} x {side} points ({scales} scales, "
                     f"{points_per_min_wavelength} points per shortest wavelength)"),
        surface=SurfaceSpec(h_rms=4.5e-6, m2=4.5e-4, hurst=0.6, rolloff=4,
                            scales=scales,
                            points_per_min_wavelength=points_per_min_wavelength),
        omega=SURFACE_OMEGA,
        realizations=realizations,
        seed=0,
        grid=GridSpec(h_rms=(4.5e-6, 20e-6), m2=(4.5e-4, 2e-3),
                      hurst=(0.6, 0.7, 0.8, 0.9)),
        search=SearchSpec(omega_min=1.0, omega_max=46.42, points_per_decade=3,
                          tolerance=0.01),
        solver=SolverSpec(),
    )


def line_counterpart(study: Study, points_per_min_wavelength: int = 32,
                     scales: Optional[int] = None) -> Study:
    """The same study on line profiles: the surface's band of scales (or
    `scales`), the paper's 32 points per shortest wavelength, the same H, law,
    material, frequencies, search, solver and realizations."""
    surface = study.surface
    if surface is None or surface.file is not None:
        raise ValueError("study: needs a generated [surface] (statistics, not a file)")
    scales = surface.scales if scales is None else scales
    profile = ProfileSpec(h_rms=surface.h_rms, m2=surface.m2, hurst=surface.hurst,
                          rolloff=surface.rolloff, scales=scales,
                          points_per_min_wavelength=points_per_min_wavelength,
                          amplitudes=surface.amplitudes)
    return study.replace(
        name=study.name.replace("-surface", "") + f"-line-{scales}-scales",
        description=(f"Line profiles with the surface study's band ({scales} scales, "
                     f"N = {points_per_min_wavelength * surface.rolloff * scales})"),
        profile=profile, surface=None)


def _steady_work(study: Study, geometry, omega: float) -> float:
    """W~ of `geometry` in the periodic steady state at Omega = `omega` under
    the study's law, material and solver (as one Omega of a case)."""
    from .dimensionless import dimensionless
    from .laws import SinusoidalSeparation
    from .simulate import simulate

    tau = study.material.tau
    law = SinusoidalSeparation.from_dimensionless(study.law.s0, study.law.ds, omega,
                                                  geometry.h_rms, tau)
    result = simulate(geometry, study.material.build(), law, cycles=None,
                      options=study.solver)
    return float(dimensionless(result, h_rms=geometry.h_rms, tau=tau)
                 .dissipated_work[-1])


def similarity_check(study: Study, realizations=(0, 1), omega: float = 6.8) -> list:
    """Show the exact similarities on a few cases (Markdown lines): W~ at
    `omega` computed afresh, not copied, at the base point and at each other
    h_rms and m2 of the grid, for the given realizations; the relative
    differences should sit at the solver's tolerance, not at the spread
    between realizations."""
    points = study.points()
    base = study.base_point()
    others = [(name, index) for index, point in enumerate(points)
              for name in ("h_rms", "m2")
              if getattr(point, name) != getattr(base, name)
              and point.hurst == base.hurst]
    if not others:
        return []
    def work(point: int, realization: int) -> float:
        return _steady_work(study, study.make_geometry(point, realization), omega)

    lines = ["## Exact similarities on surfaces, shown", "",
             f"W~ at Omega = {omega:g}, each case computed afresh (not copied), "
             "against the base point's (h_rms and m2 rescale the surface without "
             "changing its shape, DESIGN.md section 10). The study itself then "
             "computes each distinct problem once.", "",
             "| realization | changed | value | W~ base | W~ changed | relative difference |",
             "|---|---|---|---|---|---|"]
    worst = 0.0
    for realization in realizations:
        reference = work(0, realization)
        for name, index in others:
            value = getattr(points[index], name)
            changed = work(index, realization)
            difference = abs(changed - reference) / abs(reference)
            worst = max(worst, difference)
            shown = f"{value * 1e6:.4g} µm" if name == "h_rms" else f"{value:.4g}"
            lines.append(f"| {realization} | {name} | {shown} | {reference:.6g} | "
                         f"{changed:.6g} | {difference:.1e} |")
    lines += ["", f"Largest relative difference: {worst:.1e} (solver tol "
              f"{study.solver.tol:g}, steady_tol {study.solver.steady_tol:g}).", ""]
    return lines


def _hurst_groups(store) -> dict:
    """{H: W~_max over the realizations done} of a store whose grid varies H."""
    from .store import parameter_groups

    groups = parameter_groups(store, "work_max")
    if "hurst" not in groups:
        return {}
    return {value: values[np.isfinite(values)]
            for value, values in groups["hurst"].items()}


def side_by_side_section(surface_store, line_store, paper_store=None) -> list:
    """The 1D and 2D answers side by side (Markdown lines): per H the median
    and quartiles of W~_max on the surfaces, on line profiles with the same
    band of scales, and (if given) on the paper's line profiles (128 scales);
    Kruskal-Wallis across H for each, and the ratio of the medians at the
    largest and smallest H. Every number is read from the stores."""
    from .report import kruskal_wallis
    from .store import open_results, study_of

    columns = [("surface", surface_store), ("line, same band", line_store)]
    if paper_store is not None:
        columns.append(("line, the paper's band", paper_store))
    groups, labels = [], []
    for label, store in columns:
        dataset = open_results(store)
        spec = study_of(dataset).geometry
        side = spec.points_per_min_wavelength * spec.rolloff * spec.scales
        grid = f"{side}²" if spec.DIMENSIONS == 2 else f"N = {side}"
        labels.append(f"{label} ({spec.scales} scales, {grid})")
        groups.append(_hurst_groups(dataset))
    hursts = sorted(set().union(*[set(group) for group in groups]))
    if not hursts:
        return []
    lines = ["## 1D and 2D side by side", "",
             "W~_max per H: median [q1, q3] (n realizations). On a surface W~ is "
             "per unit lambda of the square cell (DESIGN.md section 10), so that an "
             "extruded line profile gives exactly its 1D W~.", "",
             "| H | " + " | ".join(labels) + " |",
             "|---|" + "---|" * len(labels)]
    for hurst in hursts:
        cells = []
        for group in groups:
            values = group.get(hurst, np.array([]))
            if values.size:
                q1, median, q3 = np.percentile(values, [25, 50, 75])
                cells.append(f"{median:.4g} [{q1:.4g}, {q3:.4g}] ({values.size})")
            else:
                cells.append("–")
        lines.append(f"| {hurst:g} | " + " | ".join(cells) + " |")
    tests, ratios = [], []
    for group in groups:
        tests.append(kruskal_wallis([group[h] for h in hursts if h in group]))
        low, high = group.get(hursts[0]), group.get(hursts[-1])
        ratios.append(float(np.median(high) / np.median(low))
                      if low is not None and high is not None and low.size and high.size
                      else float("nan"))
    lines.append("| Kruskal-Wallis p across H | " + " | ".join(
        f"{test['pvalue']:.2g}" for test in tests) + " |")
    lines.append("| effect size epsilon² | " + " | ".join(
        f"{test['epsilon2']:.2f}" for test in tests) + " |")
    lines.append(f"| median at H = {hursts[-1]:g} / at H = {hursts[0]:g} | " + " | ".join(
        f"{ratio:.3f}" for ratio in ratios) + " |")
    verdicts = [("falls" if ratio < 1 else "rises") + f" with H (p = {test['pvalue']:.2g})"
                if test["pvalue"] < 0.05 else f"shows no significant dependence on H "
                f"(p = {test['pvalue']:.2g})" for test, ratio in zip(tests, ratios)]
    lines += ["", f"On surfaces W~_max {verdicts[0]}; on line profiles with the same "
              f"band it {verdicts[1]}"
              + (f", and with the paper's band it {verdicts[2]}" if len(verdicts) > 2
                 else "") + ".", ""]
    return lines


def resolution_check(study: Study, omega: float = 6.8, realization: int = 0) -> list:
    """The grid's convergence, shown in the report (Markdown lines): W~ at
    `omega` for one realization at the smallest and largest H of the grid, on
    the study's grid, with twice the points per shortest wavelength, and with
    twice the scales (the README's resolution table says more)."""
    from dataclasses import replace

    surface = study.surface
    if surface is None or surface.file is not None:
        return []
    hursts = sorted(set(study.grid.hurst) | {surface.hurst})
    hursts = [hursts[0], hursts[-1]] if len(hursts) > 1 else hursts
    variants = (("study grid", surface.scales, surface.points_per_min_wavelength),
                ("2x points per wavelength", surface.scales,
                 2 * surface.points_per_min_wavelength),
                ("2x scales", 2 * surface.scales, surface.points_per_min_wavelength))

    def work(hurst: float, scales: int, points: int) -> float:
        spec = replace(surface, hurst=hurst, scales=scales,
                       points_per_min_wavelength=points)
        geometry = study.replace(surface=spec, grid=type(study.grid)()).make_geometry(
            0, realization)
        return _steady_work(study, geometry, omega)

    lines = ["## The grid's convergence, shown", "",
             f"W~ at Omega = {omega:g}, realization {realization}, on the study's "
             "grid and on grids refined in each direction; relative change against "
             "the study's grid. The points per wavelength converge; the band of "
             "scales is part of the question (README, \"Surfaces: resolution\").", "",
             "| H | grid | points | W~ | change |", "|---|---|---|---|---|"]
    for hurst in hursts:
        reference = None
        for label, scales, points in variants:
            value = work(hurst, scales, points)
            reference = value if reference is None else reference
            side = points * surface.rolloff * scales
            lines.append(f"| {hurst:g} | {label} ({scales} scales, {points} per "
                         f"wavelength) | {side}² | {value:.5g} | "
                         f"{(value - reference) / reference:+.2%} |")
    return lines + [""]
