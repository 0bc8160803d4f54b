"""Studies: the TOML form, its errors (key and line), cases and the seed rule."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from conftest import assert_bad_key_is_located, line_of, write
from viscorough.study import (
    GridSpec,
    MaterialSpec,
    ProfileSpec,
    SolverSpec,
    Study,
    StudyError,
)

DATA = Path(__file__).parent / "data"
TINY = DATA / "tiny_study.toml"
EXAMPLE = Path(__file__).parents[2] / "examples" / "paper_study.toml"


def tiny_text() -> str:
    return TINY.read_text()


def test_tiny_study_reads_with_its_values():
    study = Study.from_toml(TINY)
    assert study.name == "tiny" and study.realizations == 2 and study.seed == 7
    assert study.profile.grid_points == 4 * 4 * 16
    assert study.omega == (1.0, 6.8, 30.0)
    assert study.solver.steps_per_cycle == 16
    assert study.material.build().E_inf == pytest.approx(1e7)
    # One-at-a-time grid: base point first, each list varied around it.
    assert [(p.h_rms, p.hurst) for p in study.points()] == [
        (4.5e-6, 0.6), (20e-6, 0.6), (4.5e-6, 0.8)]
    assert study.cases() == [(p, r) for p in range(3) for r in range(2)]
    assert [study.seed_of(r) for r in range(2)] == [7, 8]


def test_toml_round_trip_and_fingerprint():
    study = Study.from_toml(TINY)
    again = Study.from_toml_text(study.to_toml())
    assert again == study
    assert again.fingerprint() == study.fingerprint()
    # Labels do not count as a change; anything computed does.
    assert study.replace(name="other", description="x").fingerprint() == \
        study.fingerprint()
    changed = study.replace(**{"solver.steps_per_cycle": 32})
    assert changed.fingerprint() != study.fingerprint()
    assert study.replace(realizations=3).fingerprint() != study.fingerprint()


# The fingerprints of these files before one Options object served the
# [solver] section (issue 11): stores made then carry them, and a store resumes
# only a study with its own fingerprint.
PRE_REFACTOR_FINGERPRINTS = {
    EXAMPLE: "f702b9d5346deca55ef218e9b87a211b1d11f34a5e8b048ba67ec6715b6a2b21",
    TINY: "658607835d2042b6e0b04f6cc4486a5b8a6a0f1784066ca41df8ea699e79506e",
}


@pytest.mark.parametrize("path", list(PRE_REFACTOR_FINGERPRINTS))
def test_existing_study_files_keep_their_fingerprints(path):
    assert Study.from_toml(path).fingerprint() == PRE_REFACTOR_FINGERPRINTS[path]


def test_solver_settings_added_later_reach_the_study(tmp_path):
    added = ('[solver]\npreconditioner = "fft"\nwarm_start = "extrapolate"\n'
             'history = "full-sum"\n')
    study = Study.from_toml(write(tmp_path, tiny_text().replace("[solver]\n", added)))
    solver = study.solver
    assert (solver.preconditioner, solver.warm_start, solver.history) == (
        "fft", "extrapolate", "full-sum")
    assert solver.steps_per_cycle == 16  # the file's other keys stay
    assert Study.from_toml_text(study.to_toml()) == study
    tiny = Study.from_toml(TINY)
    assert study.fingerprint() != tiny.fingerprint()
    # Written only where they differ from their defaults: given at the default,
    # the same study as leaving them out, and the same canonical form as before.
    defaults = ('[solver]\npreconditioner = "patch"\nwarm_start = "previous-cycle"\n'
                'history = "recursive"\n')
    same = Study.from_toml(write(tmp_path, tiny_text().replace("[solver]\n", defaults)))
    assert same.canonical() == tiny.canonical()
    assert "preconditioner" not in tiny.to_toml()
    assert study.canonical()["solver"]["warm_start"] == "extrapolate"


def test_example_file_is_the_papers_study():
    study = Study.from_toml(EXAMPLE)
    assert study == Study.paper()
    paper = Study.paper()
    # Fig. 6: twelve parameter values, ten distinct points (the base is shared).
    assert sum(len(getattr(paper.grid, name)) for name in paper.grid.parameters) == 12
    assert len(paper.points()) == 10
    assert paper.profile.grid_points == 16384
    assert len(paper.cases()) == 1500


def test_product_grid():
    study = Study.from_toml(TINY).replace(**{"grid.mode": "product"})
    assert len(study.points()) == 4
    assert {(p.h_rms, p.hurst) for p in study.points()} == {
        (4.5e-6, 0.6), (4.5e-6, 0.8), (20e-6, 0.6), (20e-6, 0.8)}


def test_frequency_range_form(tmp_path):
    text = tiny_text().replace("omega = [1.0, 6.8, 30.0]",
                               'start = 0.1\nstop = 100.0\nnum = 4\nspacing = "log"')
    study = Study.from_toml(write(tmp_path, text))
    np.testing.assert_allclose(study.omega, [0.1, 1.0, 10.0, 100.0], rtol=1e-12)


@pytest.mark.parametrize(
    "old, new, key, needle, words",
    [
        # unknown key, with a suggestion
        ("steps_per_cycle = 16", "step_per_cycle = 16", "solver.step_per_cycle",
         "step_per_cycle", "did you mean 'steps_per_cycle'"),
        # wrong type
        ("steps_per_cycle = 16", "steps_per_cycle = 16.5", "solver.steps_per_cycle",
         "steps_per_cycle", "integer"),
        # out of range
        ("hurst = 0.6\n", "hurst = 1.2\n", "profile.hurst", "hurst = 1.2", "(0, 1)"),
        # one bad entry of a list: the line of the list
        ("hurst = [0.6, 0.8]", "hurst = [0.6, 1.8]", "grid.hurst[1]",
         "hurst = [0.6, 1.8]", "(0, 1)"),
        # a bad choice
        ('points_per_min_wavelength = 4', 'points_per_min_wavelength = 4\n'
         'amplitudes = "uniform"', "profile.amplitudes", "amplitudes", "gaussian"),
        # a [solver] setting of viscorough.Options
        ("[solver]", '[solver]\npreconditioner = "ilu"', "solver.preconditioner",
         "preconditioner", "'cluster', 'fft', 'none'"),
        # a search method that does not exist
        ("[search]", '[search]\nmethod = "golden"', "search.method", "method",
         "'parabolic', 'brent'"),
        # the law would let the gap close
        ("ds = 0.035", "ds = 0.5", "law.ds", "ds = 0.5", "s0 - |ds| > 0"),
        # unknown section
        ("[search]", "[serch]", "serch", "[serch]", "did you mean 'search'"),
        # a material that cannot exist
        ("E_inf = 1e7", "E_inf = 1e5", "material", "[material]", "E_inf"),
    ],
)
def test_bad_keys_name_the_key_and_the_line(tmp_path, old, new, key, needle, words):
    assert_bad_key_is_located(tmp_path, tiny_text(), old, new, key, needle, words)


def test_missing_keys_and_syntax_errors(tmp_path):
    text = tiny_text()
    without = text.replace("hurst = 0.6\n", "", 1)
    with pytest.raises(StudyError, match=r"profile\.hurst: missing") as caught:
        Study.from_toml(write(tmp_path, without))
    assert caught.value.line == line_of(without, "[profile]")

    no_frequencies = text.replace("[frequencies]\nomega = [1.0, 6.8, 30.0]\n", "")
    with pytest.raises(StudyError, match="frequencies: missing"):
        Study.from_toml(write(tmp_path, no_frequencies))

    broken = text.replace("s0 = 0.35", "s0 = = 0.35")
    with pytest.raises(StudyError, match="not valid TOML") as caught:
        Study.from_toml(write(tmp_path, broken))
    assert caught.value.line == line_of(broken, "s0 = = 0.35")

    with pytest.raises(StudyError, match="cannot read the study file"):
        Study.from_toml(tmp_path / "absent.toml")


def test_python_construction_checks_values():
    profile = ProfileSpec(h_rms=1e-6, m2=1e-4, hurst=0.7)
    with pytest.raises(StudyError, match="realizations: must be an integer >= 1"):
        Study(profile=profile, realizations=0)
    with pytest.raises(StudyError, match=r"frequencies\.omega: values repeat"):
        Study(profile=profile, omega=(1.0, 1.0))
    with pytest.raises(StudyError, match="solver.scheme"):
        SolverSpec(scheme="euler")
    with pytest.raises(StudyError, match="grid.mode"):
        GridSpec(mode="random")
    with pytest.raises(StudyError, match="material.E_inf: give either"):
        MaterialSpec(E0=1e6, E_inf=1e7, creep_coefficients=(1e-7,), times=(0.1,))
    with pytest.raises(StudyError, match="material.E0: missing"):
        MaterialSpec(E_inf=1e7, tau=0.1)
    # A Prony series needs no E_inf=None: E_inf has no default (issue 10).
    prony = MaterialSpec(E0=1e6, creep_coefficients=(5e-7, 2e-7), times=(0.1, 1.0))
    assert prony.tau == 0.1 and prony.build().terms == 2


def test_seed_rule_same_profile_when_only_h_rms_changes():
    study = Study.from_toml(TINY)
    for realization in range(2):
        base = study.make_profile(0, realization)
        scaled = study.make_profile(1, realization)  # h_rms 20 um instead of 4.5
        factor = 20e-6 / 4.5e-6
        largest = np.abs(scaled.heights).max()
        np.testing.assert_allclose(scaled.heights, factor * base.heights,
                                   rtol=1e-12, atol=1e-12 * largest)
        assert scaled.length == pytest.approx(factor * base.length, rel=1e-12)
        assert base.h_rms == pytest.approx(4.5e-6, rel=1e-12)
    # Different realizations are different profiles.
    assert not np.allclose(study.make_profile(0, 0).heights,
                           study.make_profile(0, 1).heights)


def test_measured_profile_file(tmp_path):
    x = np.arange(64) * 1e-6
    h = 1e-6 * np.cos(2 * np.pi * 3 * np.arange(64) / 64)
    np.savetxt(tmp_path / "scan.csv", np.column_stack([x / 1e-6, h / 1e-6]),
               delimiter=",")
    text = tiny_text()
    start = text.index("[profile]")
    end = text.index("[law]")
    text = (text[:start] + '[profile]\nfile = "scan.csv"\nunit = "um"\n'
            'detrend = "mean"\n\n' + text[end:])
    text = text.replace("realizations = 2", "realizations = 1")
    text = text.replace("hurst = [0.6, 0.8]", "m2 = [1e-2]")
    study = Study.from_toml(write(tmp_path, text))
    assert Path(study.profile.file) == tmp_path / "scan.csv"
    # Points: the file's own statistics, h_rms 4.5 and 20 um, m2 = 1e-2.
    assert len(study.points()) == 4
    assert np.isnan(study.points()[0].hurst)
    base, _, scaled, slope = (study.make_profile(p, 0) for p in range(4))
    assert base.h_rms == pytest.approx(np.sqrt(0.5) * 1e-6, rel=1e-12)
    assert scaled.h_rms == pytest.approx(20e-6, rel=1e-12)
    assert scaled.m2 == pytest.approx(base.m2, rel=1e-9)
    assert slope.m2 == pytest.approx(1e-2, rel=1e-9)
    assert slope.h_rms == pytest.approx(base.h_rms, rel=1e-12)
    # The fingerprint follows the file's content, not its path.
    fingerprint = study.fingerprint()
    (tmp_path / "scan.csv").write_text((tmp_path / "scan.csv").read_text() + "\n")
    assert study.fingerprint() != fingerprint
    with pytest.raises(StudyError, match="realizations"):
        dataclasses.replace(study, realizations=2)


def test_keys_a_profile_would_not_use_are_refused(tmp_path):
    # A file's key with a generated profile, a generator's with a file: each
    # would be ignored, so each is an error naming the key and its line.
    bad = tiny_text().replace("scales = 16\n", 'scales = 16\nunit = "um"\n')
    with pytest.raises(StudyError, match="only with a profile file") as caught:
        Study.from_toml(write(tmp_path, bad))
    assert (caught.value.key, caught.value.line) == ("profile.unit",
                                                     line_of(bad, 'unit = "um"'))
    with pytest.raises(StudyError, match="profile.scales: only for a generated "
                                         "profile"):
        ProfileSpec(file="scan.csv", scales=8)
    # Given at their defaults they change nothing (and are not written).
    same = ProfileSpec(h_rms=1e-6, m2=1e-4, hurst=0.7, unit="m", detrend="tilt")
    assert same == ProfileSpec(h_rms=1e-6, m2=1e-4, hurst=0.7)
