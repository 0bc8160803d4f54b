"""`viscorough reproduce --surface` (issue 13) end to end on a 64 x 64 band
(2 scales, 2 realizations): the two stores, the figures, the similarities
computed afresh, and a side-by-side table whose every number is recomputed
here from the stores."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from viscorough.cli import main
from viscorough.report import kruskal_wallis
from viscorough.store import open_results, parameter_groups, study_of
from viscorough.study import Study
from viscorough.surface_study import (SURFACE_OMEGA, line_counterpart,
                                      surface_paper_study)


@pytest.fixture(scope="module")
def reproduced(tmp_path_factory):
    output = tmp_path_factory.mktemp("reproduce") / "out"
    status = main(["reproduce", "--surface", "--scales", "2", "--realizations", "2",
                   "-o", str(output), "--no-progress", "--workers", "2"])
    assert status == 0
    return output


def _section(report: str, title: str) -> str:
    start = report.index(f"## {title}")
    end = report.find("\n## ", start + 1)
    return report[start:] if end < 0 else report[start:end]


def test_the_surface_study_is_the_papers_question_on_surfaces():
    study = surface_paper_study()
    assert study.realizations == 150 and study.surface is not None
    assert study.grid.hurst == (0.6, 0.7, 0.8, 0.9)
    assert study.make_geometry(0, 0).shape == (256, 256)
    assert 6.8 in SURFACE_OMEGA and min(SURFACE_OMEGA) == study.search.omega_min
    assert max(SURFACE_OMEGA) == study.search.omega_max


def test_the_example_study_file_is_reproduce_surfaces_study():
    example = Path(__file__).parents[2] / "examples" / "surface_study.toml"
    assert Study.from_toml(example) == surface_paper_study()


def test_the_line_counterpart_has_the_same_band_and_everything_else():
    study = surface_paper_study(realizations=3, scales=4)
    line = line_counterpart(study)
    assert line.surface is None and line.profile.scales == 4
    assert line.profile.rolloff == study.surface.rolloff
    assert (line.profile.h_rms, line.profile.m2, line.profile.hurst) == (
        study.surface.h_rms, study.surface.m2, study.surface.hurst)
    for name in ("grid", "law", "material", "omega", "search", "solver",
                 "realizations", "seed"):
        assert getattr(line, name) == getattr(study, name), name
    assert line.make_geometry(0, 0).heights.shape == (32 * 4 * 4,)


def test_a_measured_surface_has_no_line_counterpart(tmp_path):
    np.save(tmp_path / "map.npy", np.random.default_rng(0).normal(size=(16, 16)))
    text = ('realizations = 1\n[material]\nE0 = 1e6\nE_inf = 1e7\ntau = 0.1\n'
            'nu = 0.5\n[surface]\nfile = "map.npy"\nsize = [1e-3, 1e-3]\n'
            'periodize = "wrap"\n[law]\ns0 = 0.35\nds = 0.035\n'
            '[frequencies]\nomega = [6.8]\n')
    (tmp_path / "s.toml").write_text(text)
    with pytest.raises(ValueError, match="generated"):
        line_counterpart(Study.from_toml(tmp_path / "s.toml"))


def test_reproduce_surface_writes_both_stores_and_the_figures(reproduced):
    surface, line = open_results(reproduced / "results.zarr"), \
        open_results(reproduced / "line.zarr")
    assert np.all(surface["status"].values == 1) and np.all(line["status"].values == 1)
    assert study_of(surface).surface is not None and study_of(line).profile is not None
    for name in ("fig2_surface_section", "fig3_pressure_map", "fig4_hysteresis_loops",
                 "fig5_work_bell", "fig6_wmax_boxplots"):
        assert (reproduced / f"{name}.png").stat().st_size > 1000, name


def test_the_similarities_are_shown_afresh_at_round_off(reproduced):
    section = _section((reproduced / "report.md").read_text(), "Exact similarities")
    differences = [float(value) for value in
                   re.findall(r"\| ([0-9.]+e[-+][0-9]+) \|\n", section)]
    assert len(differences) == 4  # 2 realizations x (h_rms, m2)
    # Exact in the model; in floating point the rescaled problem is the same
    # one up to round-off (measured 1.2e-15), far below the solver's 3e-6.
    assert max(differences) < 1e-12


def test_side_by_side_numbers_come_from_the_stores(reproduced):
    section = _section((reproduced / "report.md").read_text(), "1D and 2D side by side")
    rows = {float(match[0]): match[1:] for match in re.findall(
        r"\| (0\.\d) \| ([0-9.]+) \[[^]]*\] \((\d+)\) \| ([0-9.]+) \[[^]]*\] \((\d+)\) \|",
        section)}
    assert sorted(rows) == [0.6, 0.7, 0.8, 0.9]
    groups = [parameter_groups(open_results(reproduced / name))["hurst"]
              for name in ("results.zarr", "line.zarr")]
    for hurst, (surface, n_surface, line, n_line) in rows.items():
        assert float(surface) == pytest.approx(np.median(groups[0][hurst]), rel=1e-3)
        assert float(line) == pytest.approx(np.median(groups[1][hurst]), rel=1e-3)
        assert int(n_surface) == int(n_line) == 2
    pvalues = re.search(r"\| Kruskal-Wallis p across H \| ([^|]+) \| ([^|]+) \|",
                        section).groups()
    for text, group in zip(pvalues, groups):
        expected = kruskal_wallis([group[h] for h in sorted(group)])["pvalue"]
        assert float(text) == pytest.approx(expected, rel=0.05)


def test_surface_options_need_surface(capsys):
    assert main(["reproduce", "--quick"]) == 2
    assert "--surface" in capsys.readouterr().err
    assert main(["reproduce", "--surface", "--study", "x.toml"]) == 2
    assert "--study" in capsys.readouterr().err


def test_the_grids_convergence_is_shown_from_fresh_runs(reproduced):
    section = _section((reproduced / "report.md").read_text(), "The grid's convergence")
    rows = re.findall(r"\| (0\.\d) \| ([^|]+) \| (\d+)² \| ([0-9.]+) \| ([-+0-9.]+)% \|",
                      section)
    assert [(h, int(side)) for h, _, side, _, _ in rows] == [
        ("0.6", 64), ("0.6", 128), ("0.6", 128), ("0.9", 64), ("0.9", 128), ("0.9", 128)]
    # The refined rows are fresh runs on other grids (not the study's again),
    # and their changes are those of their W~ against the study grid's.
    for first in (0, 3):
        reference = float(rows[first][3])
        assert float(rows[first][4]) == 0.0
        for row in rows[first + 1:first + 3]:
            assert float(row[3]) != reference
            assert float(row[4]) == pytest.approx(
                100 * (float(row[3]) - reference) / reference, abs=0.02)  # 5 digits
