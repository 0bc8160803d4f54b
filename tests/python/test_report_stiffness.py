"""The report's contact-stiffness section and figure (issue 16).

Truths: made-up stores (no solver) whose k~ and W~_max are known here, so
that every number of the report is recomputed in the test with numpy (medians,
Pearson's r as a correlation coefficient, Spearman's rho as the coefficient of
the ranks) and scipy's Kruskal-Wallis, and found in the report's sentence.
"""

from __future__ import annotations

import functools
import re
from pathlib import Path

import numpy as np
import pytest
import viscorough.store as store_module
from scipy.stats import kruskal, rankdata
from viscorough import figures
from viscorough.execution import CaseResult
from viscorough.report import stiffness_statistics, write_report
from viscorough.store import ResultStore, StoreWarning, open_results
from viscorough.store_layout import _empty_dataset
from viscorough.study import GridSpec, ProfileSpec, SearchSpec, Study

NUMBER = re.compile(r"-?\d+(?:\.\d+)?(?:e[+-]?\d+)?")
REALIZATIONS = 12


def make_study(**grid) -> Study:
    return Study(profile=ProfileSpec(h_rms=4.5e-6, m2=4.5e-4, hurst=0.6, rolloff=4,
                                     scales=8, points_per_min_wavelength=4),
                 omega=(1.0, 6.8), realizations=REALIZATIONS, seed=1,
                 grid=GridSpec(**grid), name="made-up",
                 search=SearchSpec(omega_min=1.0, omega_max=10.0))


def made_up_values(study: Study, seed: int = 0, hurst_effect: bool = True) -> dict:
    """{(point, realization): (k~, W~_max)}: k~ falls with H (if hurst_effect),
    W~_max = 0.012 k~ plus noise; a point that varies h_rms repeats the base
    point's values (the similarity)."""
    rng = np.random.default_rng(seed)
    points, base = study.points(), study.base_point()
    values = {}
    for point, spec in enumerate(points):
        if spec.hurst != base.hurst or point == 0:
            centre = 60.0 - (40.0 * (spec.hurst - 0.6) if hurst_effect else 0.0)
            stiffness = centre + 4.0 * rng.standard_normal(REALIZATIONS)
            work = 0.012 * stiffness + 0.02 * rng.standard_normal(REALIZATIONS)
            for realization in range(REALIZATIONS):
                values[point, realization] = (stiffness[realization],
                                              work[realization])
    for point, spec in enumerate(points):  # the similar points copy the base's
        if (point, 0) not in values:
            source = points.index(base if spec.hurst == base.hurst else spec)
            for realization in range(REALIZATIONS):
                values[point, realization] = values[source, realization]
    return values


def write_store(path: Path, study: Study, values: dict) -> Path:
    store = ResultStore.open(path, study)
    n = len(study.omega)
    for (point, realization), (stiffness, work_max) in values.items():
        store.write(CaseResult(
            point=point, realization=realization, seed=study.seed_of(realization),
            work=np.full(n, 0.9 * work_max), cycles=np.full(n, 4), work_max=work_max,
            omega_max=3.0, peak_at_edge=False, search_converged=True,
            search_omega=np.array([1.0, 3.0, 6.8]),
            search_work=np.array([0.5, 1.0, 0.9]) * work_max, solver_calls=5,
            wall_time=1.0, cpu_time=1.0, wavelength=1e-3,
            stiffness=stiffness))
    return path


def pearson(x, y) -> float:
    return float(np.corrcoef(x, y)[0, 1])


def spearman(x, y) -> float:
    return pearson(rankdata(x), rankdata(y))


def sentence_of(report: Path) -> str:
    lines = [line for line in report.read_text().splitlines()
             if line.startswith("The paper finds that W~_max does not depend on H")]
    assert len(lines) == 1
    return lines[0]


def assert_numbers(text: str, expected) -> None:
    """The numbers of `text`, in order, equal `expected` to the report's 4 (or
    3 for ratios and correlations, 2 for p-values) significant digits."""
    found = [float(value) for value in NUMBER.findall(text)]
    assert len(found) == len(expected), (found, expected)
    for value, (truth, digits) in zip(found, expected):
        assert value == pytest.approx(truth, rel=0.51 * 10.0 ** (1 - digits)), \
            (text, value, truth)


def test_sentence_and_table_are_computed_from_the_store(tmp_path):
    study = make_study(hurst=(0.6, 0.7, 0.9), h_rms=(4.5e-6, 20e-6))
    values = made_up_values(study)
    path = write_store(tmp_path / "r.zarr", study, values)
    report = write_report(path, tmp_path / "report")
    points = study.points()
    # The truth: the base h_rms's cases, by H (the 20 um point repeats H = 0.6).
    by_hurst = {}
    for hurst in (0.6, 0.7, 0.9):
        point = points.index(study.base_point().__class__(4.5e-6, 4.5e-4, hurst))
        by_hurst[hurst] = np.array([values[point, r] for r in range(REALIZATIONS)])
    pooled = np.vstack(list(by_hurst.values()))
    k_low, w_low = np.median(by_hurst[0.6], axis=0)
    k_high, w_high = np.median(by_hurst[0.9], axis=0)
    p_value = kruskal(*(rows[:, 1] for rows in by_hurst.values())).pvalue
    assert p_value < 1e-3  # the made-up H effect is strong
    text = sentence_of(report)
    assert "against it, the median W~_max falls with H" in text
    assert "the median k~ falls in step" in text
    assert_numbers(text, [
        (w_low, 4), (0.6, 4), (w_high, 4), (0.9, 4), (w_high / w_low, 3),
        (p_value, 2), (k_low, 4), (k_high, 4), (k_high / k_low, 3),
        (spearman(pooled[:, 0], pooled[:, 1]), 3),
        (pearson(pooled[:, 0], pooled[:, 1]), 3), (pooled.shape[0], 9)])
    lines = report.read_text().splitlines()
    ratios = next(line for line in lines if line.startswith("Ratios H = 0.9 / H = 0.6"))
    assert_numbers(ratios, [(0.9, 4), (0.6, 4), (w_high / w_low, 3),
                            (k_high / k_low, 3)])
    # The k~ table's row (the Fig. 6 table's rows come first).
    row = [line for line in lines if line.startswith("| 0.7 |")][-1]
    k_mid, w_mid = np.median(by_hurst[0.7], axis=0)
    assert_numbers(row, [(0.7, 4), (REALIZATIONS, 9), (k_mid, 4), (w_mid, 4),
                         (spearman(*by_hurst[0.7].T), 3)])
    assert "![W~_max against the contact stiffness k~](wmax_against_stiffness.png)" \
        in lines
    statistics = stiffness_statistics(path)
    assert statistics["all"]["n"] == 3 * REALIZATIONS
    assert statistics["all"]["pearson"] == pytest.approx(
        pearson(pooled[:, 0], pooled[:, 1]), rel=1e-12)


def test_no_hurst_effect_is_said_in_agreement(tmp_path):
    study = make_study(hurst=(0.6, 0.9))
    values = made_up_values(study, seed=3, hurst_effect=False)
    path = write_store(tmp_path / "r.zarr", study, values)
    text = sentence_of(write_report(path, tmp_path / "report"))
    groups = [np.array([values[point, r][1] for r in range(REALIZATIONS)])
              for point in (0, 1)]
    p_value = kruskal(*groups).pvalue
    assert p_value > 0.05
    assert "in agreement" in text and "no significant difference" in text
    assert "in step" not in text
    assert f"p = {p_value:.1e}" in text or f"p = {p_value:.2g}" in text


def test_figure_draws_the_data(tmp_path):
    rng = np.random.default_rng(2)
    stiffness = rng.uniform(40, 60, 30)
    work = 0.012 * stiffness
    hurst = np.repeat([0.9, 0.6, 0.7], 10)
    stiffness[3], work[14] = np.nan, np.nan  # left out
    figure = figures.stiffness_scatter(stiffness, work, hurst, path=tmp_path / "k")
    for suffix in (".png", ".svg"):
        assert (tmp_path / f"k{suffix}").stat().st_size > 1000
    (ax,) = figure.axes
    assert ax.get_xlabel() == r"$\tilde{k} = -(1/E)\,\mathrm{d}P/\mathrm{d}s$"
    assert ax.get_ylabel().startswith(r"$\tilde{W}_\mathrm{max}$")
    collections = {c.get_gid(): c for c in ax.collections}
    assert list(collections) == ["H=0.6", "H=0.7", "H=0.9"]  # increasing H
    for value in (0.6, 0.7, 0.9):
        chosen = (hurst == value) & np.isfinite(stiffness) & np.isfinite(work)
        np.testing.assert_array_equal(collections[f"H={value:g}"].get_offsets(),
                                      np.column_stack([stiffness, work])[chosen])
    assert [t.get_text() for t in ax.get_legend().get_texts()] == [
        "$H$ = 0.6", "$H$ = 0.7", "$H$ = 0.9"]
    assert "(28 cases)" in ax.get_title()
    # No H: one colour, no legend; a surface's groups.
    figure = figures.stiffness_scatter(stiffness, work, surface=True)
    (ax,) = figure.axes
    assert [c.get_gid() for c in ax.collections] == ["cases"]
    assert ax.get_legend() is None and r"L_x L_y" in ax.get_xlabel()
    with pytest.raises(ValueError, match="same size"):
        figures.stiffness_scatter(stiffness, work[:-1])
    with pytest.raises(ValueError, match="no case"):
        figures.stiffness_scatter(np.full(3, np.nan), np.ones(3))


def test_store_figure_leaves_out_the_similar_points(tmp_path):
    study = make_study(hurst=(0.6, 0.9), h_rms=(4.5e-6, 20e-6))
    values = made_up_values(study)
    path = write_store(tmp_path / "r.zarr", study, values)
    report = write_report(path, tmp_path / "report")
    assert (tmp_path / "report" / "wmax_against_stiffness.svg").is_file()
    statistics = stiffness_statistics(open_results(path))
    assert statistics["all"]["n"] == 2 * REALIZATIONS  # not the 20 um copies
    assert f"over the {2 * REALIZATIONS} cases" in sentence_of(report)


def test_grid_without_hurst_skips_the_hurst_part(tmp_path):
    study = make_study(h_rms=(4.5e-6, 20e-6))
    values = made_up_values(study)
    path = write_store(tmp_path / "r.zarr", study, values)
    text = write_report(path, tmp_path / "report",
                        extra_sections=["## Side by side", "", "a line"]).read_text()
    assert "The paper finds that" not in text
    assert "The study does not vary H" in text
    base = np.array([values[0, r] for r in range(REALIZATIONS)])
    line = next(line for line in text.splitlines() if line.startswith("Across the"))
    assert_numbers(line, _across_expected(base))
    assert text.rstrip().endswith("## Side by side\n\na line")
    assert (tmp_path / "report" / "wmax_against_stiffness.png").is_file()


def _across_expected(base: np.ndarray) -> list:
    from scipy.stats import pearsonr, spearmanr

    return [(base.shape[0], 9), (pearson(*base.T), 3), (pearsonr(*base.T)[1], 2),
            (spearman(*base.T), 3), (spearmanr(*base.T)[1], 2)]


def test_no_stiffness_skips_the_scatter(tmp_path, monkeypatch):
    """A store of format 2 (no k~): the report says so and draws no scatter."""
    study = make_study(hurst=(0.6, 0.9))
    with monkeypatch.context() as patch:
        patch.setattr(store_module, "_empty_dataset",
                      functools.partial(_empty_dataset, store_format=2))
        ResultStore.open(tmp_path / "r.zarr", study)
    path = write_store(tmp_path / "r.zarr", study, made_up_values(study))
    with pytest.warns(StoreWarning, match="store format 2"):
        report = write_report(path, tmp_path / "report")
    text = report.read_text()
    assert "No k~ to compare: this store does not hold k~ (store format 2" in text
    assert "wmax_against_stiffness" not in text
    assert not (tmp_path / "report" / "wmax_against_stiffness.png").exists()
    assert "Fig. 6" in text  # the rest of the report is there
