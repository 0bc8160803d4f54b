"""The study report: figures, tables and the paper's claim tested (Markdown).

For each parameter the grid varies (h_rms, m2, H, four values each in the
paper), the report gives the spread of W~_max at each value (median,
quartiles, min, max, mean, standard deviation) and a Kruskal-Wallis test of
"W~_max has the same distribution at every value" (scipy.stats.kruskal), with
its effect size epsilon^2 = (H - k + 1) / (n - k) (k groups, n values in all;
about 0 when the groups do not differ, 1 when they do not overlap).

Paired samples. By the seed rule the groups hold the same realizations (the
same phases), so they are not independent samples as Kruskal-Wallis assumes;
the report therefore also gives, per parameter, the largest relative change
of W~_max of one realization across the values (paired). On a half-plane W~
depends on the profile's shape only (DESIGN.md section 8): changing h_rms or
m2 at fixed H rescales the profile without changing its shape, so those
changes are expected at the level of the solver's tolerances.

The contact stiffness (issue 16). Where the store holds k~ (store format 3),
the report draws W~_max against k~ (:func:`viscorough.figures.
stiffness_scatter`) over the cases at the base h_rms and m2 (the other points
pose the same dimensionless problems), gives Pearson's and Spearman's
correlations between them (scipy.stats), the per-H medians of both with the
ratios of the largest H's to the smallest H's, and one sentence that sets
these against the paper's claim that W~_max does not depend on H. Every
number is computed from the store.

Screening. For a study with [screen] (:mod:`viscorough.screening`) the
report says how many cases were screened out (stored with k~ only, never
counted as results: every statistic above is over the simulated cases, the
largest estimates), and the error of the estimate on the simulated cases:
W~_max,est / W~_max (median, min, max). Without [screen] the same ratio is
given in the k~ section, where k~ is stored.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Dict, Optional, Sequence

import numpy as np
import xarray as xr

from .store import (STATUS_DONE, STATUS_FAILED, STATUS_SCREENED, open_results,
                    parameter_groups, study_of)

__all__ = ["kruskal_wallis", "summary_table", "write_report", "store_figures",
           "stiffness_statistics", "estimate_error", "ALPHA"]

ALPHA = 0.05
_NAMES = {"h_rms": "h_rms", "m2": "m2", "hurst": "H"}


def kruskal_wallis(groups: Sequence[Sequence[float]],
                   significant: Optional[int] = 8) -> Dict[str, float]:
    """Kruskal-Wallis H test across groups (NaN left out), with epsilon^2.

    Values are first rounded to `significant` digits (None: not rounded), so
    that results equal up to round-off count as ties: the same realization at
    two h_rms values gives W~_max equal to ~1e-15, and ranking such values by
    their round-off would be ranking noise. 8 digits stay well below the
    accuracy of a W~ (steady_tol, the time step).

    Returns {"statistic", "pvalue", "epsilon2", "k", "n"}; statistic and pvalue
    are NaN when fewer than two groups have values or all values are equal.
    """
    from scipy.stats import kruskal

    samples = [np.asarray(g, dtype=float).ravel() for g in groups]
    samples = [s[np.isfinite(s)] for s in samples]
    if significant is not None:
        samples = [np.array([float(f"{v:.{significant}g}") for v in s])
                   for s in samples]
    samples = [s for s in samples if s.size]
    k = len(samples)
    n = int(sum(s.size for s in samples))
    result = {"statistic": math.nan, "pvalue": math.nan, "epsilon2": math.nan,
              "k": k, "n": n}
    if k < 2 or n <= k:
        return result
    pooled = np.concatenate(samples)
    if np.all(pooled == pooled[0]):
        return result
    statistic, pvalue = kruskal(*samples)
    result.update(statistic=float(statistic), pvalue=float(pvalue),
                  epsilon2=float((statistic - k + 1) / (n - k)))
    return result


def _paired_change(group: Dict[float, np.ndarray]) -> float:
    """Largest over realizations of (max - min) / mean of W~_max across values."""
    values = [np.asarray(v, dtype=float) for v in group.values()]
    sizes = {v.size for v in values}
    if len(values) < 2 or len(sizes) != 1:
        return math.nan
    table = np.vstack(values)
    finite = np.all(np.isfinite(table), axis=0)
    if not np.any(finite):
        return math.nan
    table = table[:, finite]
    return float(np.max((table.max(0) - table.min(0)) / np.abs(table.mean(0))))


def summary_table(values: np.ndarray) -> Dict[str, float]:
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values)]
    if values.size == 0:
        return {key: math.nan for key in ("n", "median", "q1", "q3", "min", "max",
                                          "mean", "std")}
    q1, median, q3 = np.percentile(values, [25, 50, 75])
    return {"n": values.size, "median": median, "q1": q1, "q3": q3,
            "min": values.min(), "max": values.max(), "mean": values.mean(),
            "std": values.std(ddof=1) if values.size > 1 else 0.0}


def _value_text(name: str, value: float) -> str:
    if name == "h_rms":
        return f"{value * 1e6:.4g} µm"
    return f"{value:.4g}"


def _base_point_index(ds: xr.Dataset) -> int:
    return 0  # Study.points() puts the base point first


def store_figures(results, directory, prefix: str = "",
                  skip: Sequence[str] = ()) -> Dict[str, Path]:
    """Figs. 5 and 6 from a results store (or Dataset); returns {name: png path}.

    Fig. 5: W~(Omega) over the realizations of the base point (mean and
    spread). Fig. 6: box plots of W~_max for each parameter the grid varies.
    With k~ in the store (format 3): W~_max against k~ ("stiffness",
    :func:`viscorough.figures.stiffness_scatter`). skip: names ("fig5",
    "fig6", "stiffness") not to draw.
    """
    from . import figures

    ds = results if isinstance(results, xr.Dataset) else open_results(results)
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    written = {}
    done = ds["status"] == STATUS_DONE
    base = _base_point_index(ds)
    work = ds["work"].where(done).isel(point=base).values
    study = study_of(ds)
    if "fig5" not in skip and np.any(np.isfinite(work)):
        stem = directory / f"{prefix}fig5_work_bell"
        figures.work_bell(ds["omega"].values, work, path=stem,
                          surface=study.surface is not None)
        written["fig5"] = stem.with_name(stem.name + ".png")
    finished = np.isfinite(ds["work_max"].where(done))
    if "fig6" not in skip and study.grid.parameters and np.any(finished):
        groups = parameter_groups(ds)
        groups = {name: {value: values for value, values in group.items()
                         if np.any(np.isfinite(values))}
                  for name, group in groups.items()}
        groups = {name: group for name, group in groups.items() if group}
        if groups:
            stem = directory / f"{prefix}fig6_wmax_boxplots"
            figures.wmax_boxplots(groups, path=stem)
            written["fig6"] = stem.with_name(stem.name + ".png")
    stiffness, work_max, hurst = _stiffness_cases(ds, study)
    if "stiffness" not in skip and stiffness.size:
        stem = directory / f"{prefix}wmax_against_stiffness"
        figures.stiffness_scatter(stiffness, work_max, hurst, path=stem,
                                  surface=study.surface is not None)
        written["stiffness"] = stem.with_name(stem.name + ".png")
    return written


def _stiffness_cases(ds: xr.Dataset, study) -> tuple:
    """(k~, W~_max, H) of the finished cases at the base point's h_rms and m2
    with a finite k~ and W~_max, flattened (point by point). h_rms and m2 are
    exact similarities of the problem (DESIGN.md section 8): the other points
    repeat these cases' dimensionless problems, and would count them twice."""
    if "stiffness" not in ds:
        return np.empty(0), np.empty(0), np.empty(0)
    base = study.base_point()
    at_base = np.ones(ds.sizes["point"], bool)
    for name in ("h_rms", "m2"):
        coordinate, reference = ds[name].values, getattr(base, name)
        at_base &= (coordinate == reference) | (np.isnan(coordinate) &
                                                np.isnan(reference))
    done = (ds["status"].values == STATUS_DONE)[at_base]
    stiffness = ds["stiffness"].values[at_base]
    work_max = ds["work_max"].values[at_base]
    hurst = np.broadcast_to(ds["hurst"].values[at_base, None], stiffness.shape)
    kept = done & np.isfinite(stiffness) & np.isfinite(work_max)
    return stiffness[kept], work_max[kept], hurst[kept]


def _correlations(x: np.ndarray, y: np.ndarray) -> Dict[str, float]:
    """Pearson's r and Spearman's rho with their p-values; NaN for fewer than
    three pairs or a constant variable (no correlation is defined)."""
    from scipy.stats import pearsonr, spearmanr

    out = {"n": int(x.size), "pearson": math.nan, "pearson_p": math.nan,
           "spearman": math.nan, "spearman_p": math.nan}
    if x.size < 3 or np.all(x == x[0]) or np.all(y == y[0]):
        return out
    pearson, spearman = pearsonr(x, y), spearmanr(x, y)
    out.update(pearson=float(pearson[0]), pearson_p=float(pearson[1]),
               spearman=float(spearman[0]), spearman_p=float(spearman[1]))
    return out


def stiffness_statistics(results) -> Optional[dict]:
    """What the report says of k~ (module docstring), from a store or Dataset;
    None when the store has no finite k~ for a finished case.

    Returns {"all": the correlations of W~_max with k~ over the cases
    (:func:`_correlations`: n, pearson, pearson_p, spearman, spearman_p),
    "by_hurst": {H: {"n", "stiffness" (median k~), "work_max" (median
    W~_max), "spearman" (within H)}}, and, where at least two H values have
    cases, "low"/"high" (the smallest and largest H), "work_ratio" and
    "stiffness_ratio" (median at high over median at low) and "kruskal" (the
    Kruskal-Wallis test of W~_max across the H values, :func:`kruskal_wallis`)}.
    """
    ds = results if isinstance(results, xr.Dataset) else open_results(results)
    stiffness, work_max, hurst = _stiffness_cases(ds, study_of(ds))
    if not stiffness.size:
        return None
    out = {"all": _correlations(stiffness, work_max), "by_hurst": {}}
    for value in np.unique(hurst[np.isfinite(hurst)]):
        chosen = hurst == value
        out["by_hurst"][float(value)] = {
            "n": int(chosen.sum()), "stiffness": float(np.median(stiffness[chosen])),
            "work_max": float(np.median(work_max[chosen])),
            "spearman": _correlations(stiffness[chosen], work_max[chosen])["spearman"]}
    by_hurst = out["by_hurst"]
    if len(by_hurst) >= 2:
        low, high = min(by_hurst), max(by_hurst)
        out.update(low=low, high=high,
                   work_ratio=by_hurst[high]["work_max"] / by_hurst[low]["work_max"],
                   stiffness_ratio=by_hurst[high]["stiffness"] /
                   by_hurst[low]["stiffness"],
                   kruskal=kruskal_wallis([work_max[hurst == value]
                                           for value in by_hurst]))
    return out


def _format(value, digits: int = 4) -> str:
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if value is None or not np.isfinite(value):
        return "–"
    if value != 0 and (abs(value) < 1e-3 or abs(value) >= 1e5):
        return f"{value:.{digits - 1}e}"
    return f"{value:.{digits}g}"


def write_report(results, directory, example_figures: Optional[Dict[str, Path]] = None,
                 timing: Optional[Dict[str, float]] = None,
                 extra_sections: Optional[Sequence[str]] = None) -> Path:
    """Write ``report.md`` (and its figures) for a results store or Dataset.

    example_figures: {"fig2": path, ...} of Figs. 2-4 made elsewhere (the base
    case with its fields, see :mod:`viscorough.demo`), linked from the report.
    timing: {"label": seconds} lines for the report's run section.
    extra_sections: Markdown lines appended at the end of the report (a
    section made elsewhere, e.g. a comparison with another store).
    """
    ds = results if isinstance(results, xr.Dataset) else open_results(results)
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    study = study_of(ds)
    figures = dict(example_figures or {})
    figures.update(store_figures(ds, directory, skip=tuple(figures)))

    status = ds["status"].values
    n_done = int(np.sum(status == STATUS_DONE))
    n_failed = int(np.sum(status == STATUS_FAILED))
    n_screened = int(np.sum(status == STATUS_SCREENED))
    screened_text = (f", {n_screened} screened out by the linear-response estimate "
                     "(not simulated)" if n_screened else "")
    lines = [f"# viscorough report: {study.name}", ""]
    if study.description:
        lines += [study.description, ""]
    lines += [
        f"* viscorough {ds.attrs.get('viscorough_version')}, store created "
        f"{ds.attrs.get('created')}, study fingerprint "
        f"`{ds.attrs.get('study_fingerprint', '')[:16]}`",
        f"* cases done: {n_done} of {status.size} ({n_failed} failed"
        f"{screened_text}); "
        f"{ds.sizes['point']} parameter points x {ds.sizes['realization']} "
        "realizations",
        f"* seed rule: {ds.attrs.get('seed_rule')}",
        f"* material: E0 = {study.material.E0:g} Pa, "
        + (f"E_inf = {study.material.E_inf:g} Pa, " if study.material.E_inf else "")
        + f"tau = {study.material.tau:g} s, nu = {study.material.nu:g}",
        f"* law: s~0 = {study.law.s0:g}, ds~ = {study.law.ds:g}; Omega list: "
        + ", ".join(f"{w:g}" for w in study.omega),
        f"* W~_max search: Omega in [{study.search.omega_min:g}, "
        f"{study.search.omega_max:g}], {study.search.points_per_decade} per decade, "
        f"tolerance {study.search.tolerance:g} in log10 Omega ({study.search.method})",
        f"* solver: {study.solver.steps_per_cycle} steps per cycle, scheme "
        f"{study.solver.scheme}, solver {study.solver.solver}, start "
        f"{study.solver.start}, tol {study.solver.tol:g}, steady_tol "
        f"{study.solver.steady_tol:g}",
    ]
    lines.append(_grid_line(study.geometry))
    done = ds["status"] == STATUS_DONE
    cpu = ds["cpu_time"].where(done).values
    if np.any(np.isfinite(cpu)):
        calls = float(ds["solver_calls"].where(done).mean())
        lines.append(f"* cost per case: CPU time mean {np.nanmean(cpu):.3g} s, max "
                     f"{np.nanmax(cpu):.3g} s; wall time mean "
                     f"{np.nanmean(ds['wall_time'].where(done).values):.3g} s; "
                     f"simulate() calls per case: mean {calls:.3g}")
        lines.append(f"* CPU time of all {n_done} cases done: {np.nansum(cpu):.4g} s; "
                     f"all {status.size} cases projected: "
                     f"{np.nanmean(cpu) * status.size:.4g} s (divide by the workers)")
    for label, seconds in (timing or {}).items():
        lines.append(f"* {label}: {seconds:.1f} s")
    lines.append("")

    for key, title in (("fig2", "Fig. 2: deformed profile"),
                       ("fig3", "Fig. 3: pressure distribution"),
                       ("fig4", "Fig. 4: hysteresis loops"),
                       ("fig5", "Fig. 5: W~ against Omega (base point)"),
                       ("fig6", "Fig. 6: W~_max against h_rms, m2 and H"),
                       ("stiffness", "W~_max against the contact stiffness k~")):
        if key in figures:
            try:
                relative = Path(figures[key]).resolve().relative_to(
                    directory.resolve())
            except ValueError:  # elsewhere: link it as given
                relative = Path(figures[key])
            lines += [f"## {title}", "", f"![{title}]({relative.as_posix()})", ""]

    if study.grid.parameters:
        lines += _statistics_section(ds, study)
    else:
        table = summary_table(ds["work_max"].where(ds["status"] == 1).values)
        lines += ["## W~_max", "", _table_header(), _table_row("all", table), ""]
    if study.screen is not None:
        lines += _screening_section(ds, study)
    lines += _stiffness_section(ds, with_estimate=study.screen is None)
    lines += list(extra_sections or [])

    path = directory / "report.md"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def _grid_line(spec) -> str:
    """The report's line on the study's grid: a [profile] or a [surface]."""
    if spec.file is not None:
        reading = ", ".join(f"{name} {getattr(spec, name)}"
                            for name in spec.FILE_KEYS[1:]
                            if getattr(spec, name) is not None)
        return f"* {spec.SECTION}: measured, {spec.file} ({reading})"
    side = spec.points_per_min_wavelength * spec.rolloff * spec.scales
    points = f"{side} x {side} points" if spec.DIMENSIONS == 2 else f"N = {side} points"
    return (f"* {spec.SECTION} grid: {points} (N0 = {spec.rolloff}, {spec.scales} "
            f"scales, {spec.points_per_min_wavelength} points on the shortest "
            f"wavelength), amplitudes {spec.amplitudes}")


def _table_header() -> str:
    return ("| value | n | median | q1 | q3 | min | max | mean | std | "
            "median Omega_max |\n|---|---|---|---|---|---|---|---|---|---|")


def _table_row(label: str, table: dict, omega_median: float = math.nan) -> str:
    cells = [label] + [_format(table[key]) for key in
                       ("n", "median", "q1", "q3", "min", "max", "mean", "std")]
    cells.append(_format(omega_median))
    return "| " + " | ".join(cells) + " |"


def _statistics_section(ds: xr.Dataset, study) -> list:
    groups = parameter_groups(ds, "work_max")
    omega_groups = parameter_groups(ds, "omega_max")
    lines = ["## W~_max by parameter: spread and Kruskal-Wallis tests", "",
             f"Kruskal-Wallis across the values of each parameter (alpha = {ALPHA}); "
             "epsilon^2 = (H - k + 1)/(n - k). The paired change is the largest "
             "relative change (max - min)/mean of one realization's W~_max across "
             "the values (same seed at every value).", "",
             "| parameter | values k | n | H | p-value | epsilon^2 | paired change | "
             "verdict |", "|---|---|---|---|---|---|---|---|"]
    detail = []
    verdicts = {}
    for name, group in groups.items():
        test = kruskal_wallis(list(group.values()))
        paired = _paired_change(group)
        if not np.isfinite(test["pvalue"]):
            verdict = "not testable (all equal or too few values)"
        elif test["pvalue"] < ALPHA:
            verdict = "significant difference"
        else:
            verdict = "no significant difference"
        verdicts[_NAMES.get(name, name)] = verdict
        lines.append("| " + " | ".join([
            _NAMES.get(name, name), str(test["k"]), str(test["n"]),
            _format(test["statistic"]), _format(test["pvalue"]),
            _format(test["epsilon2"]), _format(paired), verdict]) + " |")
        detail += [f"### {_NAMES.get(name, name)}", "", _table_header()]
        for value, values in group.items():
            omega = omega_groups[name][value]
            omega = np.nanmedian(omega) if np.any(np.isfinite(omega)) else math.nan
            detail.append(_table_row(_value_text(name, value), summary_table(values),
                                     omega))
        detail.append("")
    edges = int(np.sum(ds["peak_at_edge"].where(ds["status"] == 1).values == 1))
    significant = [name for name, verdict in verdicts.items()
                   if verdict == "significant difference"]
    claim = ("The paper (Fig. 6) finds no statistically significant difference of "
             "W~_max across the values of h_rms, m2 or H. Here: ")
    if significant:
        claim += (f"a significant difference (p < {ALPHA}) across the values of "
                  f"{', '.join(significant)}; none for the others.")
    else:
        claim += f"no significant difference (p >= {ALPHA}) for any of them."
    lines += ["", claim, "",
              f"Cases whose maximum was not bracketed (W~_max a lower bound): "
              f"{edges}.", ""]
    return lines + detail


def estimate_error(results) -> Optional[Dict[str, float]]:
    """W~_max,est / W~_max over the simulated cases with k~ and W~_max
    (:func:`viscorough.screening.estimated_work_max`): {"n", "median", "min",
    "max", "peak_omega" (the Omega of max E'')}; None without such cases."""
    from .screening import estimated_work_max, loss_peak

    ds = results if isinstance(results, xr.Dataset) else open_results(results)
    if "stiffness" not in ds:
        return None
    study = study_of(ds)
    done = ds["status"].values == STATUS_DONE
    stiffness, work_max = ds["stiffness"].values[done], ds["work_max"].values[done]
    kept = np.isfinite(stiffness) & np.isfinite(work_max) & (work_max > 0)
    if not np.any(kept):
        return None
    ratio = estimated_work_max(study, stiffness[kept]) / work_max[kept]
    return {"n": int(ratio.size), "median": float(np.median(ratio)),
            "min": float(ratio.min()), "max": float(ratio.max()),
            "peak_omega": loss_peak(study)[1]}


def _estimate_line(ds: xr.Dataset) -> list:
    error = estimate_error(ds)
    if error is None:
        return []
    return [f"The linear-response estimate W~_max,est = pi k~ ds~^2 max(E''/E0) (E'' "
            f"largest at Omega = {_format(error['peak_omega'])}) over the simulated "
            f"W~_max, on {error['n']} cases: median {_format(error['median'])}, min "
            f"{_format(error['min'])}, max {_format(error['max'])} (above 1 where "
            "the contact edges move over the cycle).", ""]


def _screening_section(ds: xr.Dataset, study) -> list:
    """The screening's counts and the estimate's error (module docstring)."""
    status = ds["status"].values
    screened = int(np.sum(status == STATUS_SCREENED))
    screen = study.screen
    rule = (f"the {_format(screen.keep)} of the distinct problems with the largest "
            "estimate (similar cases together)" if screen.rank == "study" else
            f"the {_format(screen.keep)} of each parameter point's realizations with "
            "the largest estimate")
    return ["## Screening by the linear-response estimate", "",
            f"Every case was ranked by W~_max,est = pi k~ ds~^2 max(E''/E0) before "
            f"any simulation, and only {rule} simulated: {screened} of {status.size} "
            f"cases were screened out (stored with k~ only), "
            f"{int(np.sum(status == STATUS_DONE))} simulated. The W~_max statistics "
            "and figures of this report are over the simulated cases only, a "
            "selection by the estimate, not a random sample.", ""] + _estimate_line(ds)


def _stiffness_section(ds: xr.Dataset, with_estimate: bool = True) -> list:
    """The report's lines on k~ (module docstring): nothing to compute without
    k~ (a store of format 2, or no finished case), then a line that says so.
    with_estimate: with the line on W~_max,est / W~_max."""
    title = ["## W~_max and the contact stiffness k~", ""]
    statistics = stiffness_statistics(ds)
    if statistics is None:
        stored = "stiffness" in ds and not np.all(np.isnan(ds["stiffness"].values))
        reason = ("no finished case has both k~ and W~_max" if stored else
                  "this store does not hold k~ (store format "
                  f"{int(ds.attrs.get('store_format', 1))}; rerun the study in a "
                  "new store to get it)")
        return title + [f"No k~ to compare: {reason}.", ""]
    every = statistics["all"]
    lines = title + [
        "k~ = -(1/E) dP/ds is the contact stiffness per unit modulus of the "
        "contact set at the mean gap s~0 (viscorough.linear_response); for a "
        "small amplitude W~ = pi k~ (E''/E0) ds~^2. Cases at the base h_rms and "
        "m2 (the other points are the same dimensionless problems).", "",
        f"Across the {every['n']} cases: Pearson r = {_format(every['pearson'], 3)} "
        f"(p = {_format(every['pearson_p'], 2)}), Spearman rho = "
        f"{_format(every['spearman'], 3)} (p = {_format(every['spearman_p'], 2)}) "
        "between W~_max and k~.", ""]
    if with_estimate:
        lines += _estimate_line(ds)
    by_hurst = statistics["by_hurst"]
    if by_hurst:
        lines += ["| H | n | median k~ | median W~_max | Spearman rho within H |",
                  "|---|---|---|---|---|"]
        lines += [f"| {_format(value)} | {row['n']} | {_format(row['stiffness'])} | "
                  f"{_format(row['work_max'])} | {_format(row['spearman'], 3)} |"
                  for value, row in by_hurst.items()]
        lines.append("")
    if "low" in statistics:
        low, high = statistics["low"], statistics["high"]
        lines += [f"Ratios H = {_format(high)} / H = {_format(low)} of the medians: "
                  f"W~_max {_format(statistics['work_ratio'], 3)}, k~ "
                  f"{_format(statistics['stiffness_ratio'], 3)}.", "",
                  _hurst_sentence(statistics), ""]
    else:
        lines += ["The study does not vary H: no comparison with the paper's claim "
                  "that W~_max does not depend on H.", ""]
    return lines


def _trend(ratio: float) -> str:
    return "falls" if ratio < 1 else "rises" if ratio > 1 else "stays level"


def _hurst_sentence(statistics: dict) -> str:
    """One sentence: the finding on H against the paper's claim (Fig. 6: W~_max
    does not depend on H), every number from `statistics`
    (:func:`stiffness_statistics`)."""
    low, high = statistics["low"], statistics["high"]
    by_hurst, test = statistics["by_hurst"], statistics["kruskal"]
    work_low, work_high = by_hurst[low]["work_max"], by_hurst[high]["work_max"]
    k_low, k_high = by_hurst[low]["stiffness"], by_hurst[high]["stiffness"]
    work_ratio, k_ratio = statistics["work_ratio"], statistics["stiffness_ratio"]
    every = statistics["all"]
    significant = np.isfinite(test["pvalue"]) and test["pvalue"] < ALPHA
    if significant:
        finding = (f"against it, the median W~_max {_trend(work_ratio)} with H, from "
                   f"{_format(work_low)} at H = {_format(low)} to {_format(work_high)}"
                   f" at H = {_format(high)} (ratio {_format(work_ratio, 3)}; "
                   f"Kruskal-Wallis p = {_format(test['pvalue'], 2)})")
    else:
        finding = (f"in agreement, the median W~_max goes from {_format(work_low)} at "
                   f"H = {_format(low)} to {_format(work_high)} at H = {_format(high)}"
                   f" (ratio {_format(work_ratio, 3)}), no significant difference "
                   f"(Kruskal-Wallis p = {_format(test['pvalue'], 2)})")
    in_step = significant and _trend(k_ratio) == _trend(work_ratio)
    stiffness = (f"and the median k~ {_trend(k_ratio)} {'in step' if in_step else 'with H'}"
                 f", from {_format(k_low)} to {_format(k_high)} (ratio "
                 f"{_format(k_ratio, 3)})")
    correlation = (f"with Spearman rho = {_format(every['spearman'], 3)} and Pearson "
                   f"r = {_format(every['pearson'], 3)} between W~_max and k~ over "
                   f"the {every['n']} cases")
    return (f"The paper finds that W~_max does not depend on H; here, {finding}, "
            f"{stiffness}, {correlation}.")
