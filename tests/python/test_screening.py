"""Screening a study with the linear-response estimate ([screen], issue 16).

Truths: the standard linear solid's loss peak in closed form (relaxation
time tau E0/E_inf: E''/E0 = (E_inf - E0)/(2 E0) at Omega = E_inf/E0);
viscorough.linear_response's own W~ curve for the estimate; k~ recomputed
here by linear_response for the ranking; and the statuses and counts a rule
must give, counted by hand.
"""

from __future__ import annotations

import math
import shutil
import warnings
from pathlib import Path

import numpy as np
import pytest
import viscorough as vr
import viscorough.store as store_module
from conftest import counting, line_of, write
from viscorough.execution import run_study
from viscorough.report import write_report
from viscorough.screening import (estimated_work_max, kept_cases, loss_peak,
                                  search_range)
from viscorough.store import (STATUS_DONE, STATUS_SCREENED, StoreDamagedError,
                              StoreWarning, open_results)
from viscorough.study import (GridSpec, ProfileSpec, ScreenSpec, SearchSpec,
                              SolverSpec, Study, StudyError)

TINY = Path(__file__).parent / "data" / "tiny_study.toml"
SOLVER = SolverSpec(steps_per_cycle=16, steady_tol=1e-3, tol=1e-10)
SEARCH = SearchSpec(omega_min=2.0, omega_max=30.0, points_per_decade=2,
                    tolerance=0.05, max_evaluations=8)


def small_study(**screen) -> Study:
    """256-point profiles, H = 0.6 and 0.9 and a second h_rms (a similarity),
    4 realizations: 12 cases, 8 problems."""
    return Study(
        profile=ProfileSpec(h_rms=4.5e-6, m2=4.5e-4, hurst=0.6, rolloff=4, scales=8,
                            points_per_min_wavelength=8),
        omega=(6.8,), realizations=4, seed=11,
        grid=GridSpec(h_rms=(4.5e-6, 18e-6), hurst=(0.6, 0.9)),
        search=SEARCH, solver=SOLVER, name="screened",
        screen=ScreenSpec(**screen) if screen else None)


def stiffness_of(study: Study, case) -> float:
    geometry = study.make_geometry(*case)
    h_rms = geometry.h_rms
    return vr.linear_response(geometry, study.material.build(), study.law.s0 * h_rms,
                              study.law.ds * h_rms, tol=study.solver.tol).stiffness


# ----------------------------------------------------------------------------
# The section


def test_screen_section_is_read_and_written():
    text = TINY.read_text()
    plain = Study.from_toml_text(text)
    assert plain.screen is None and "screen" not in plain.to_dict()
    screened = Study.from_toml_text(text + "\n[screen]\nkeep = 0.5\nrank = \"point\"\n")
    assert screened.screen == ScreenSpec(keep=0.5, rank="point")
    assert Study.from_toml_text(screened.to_toml()) == screened
    assert screened.fingerprint() != plain.fingerprint()
    defaults = Study.from_toml_text(text + "\n[screen]\n")
    assert defaults.screen == ScreenSpec(keep=0.25, rank="study")


@pytest.mark.parametrize("lines, key, message", [
    ("keep = 0", "screen.keep", "must lie in (0, 1]"),
    ("keep = 1.5", "screen.keep", "must lie in (0, 1]"),
    ("keep = \"half\"", "screen.keep", "must be a number in (0, 1]"),
    ("rank = \"all\"", "screen.rank", "must be one of 'study', 'point'"),
    ("kep = 0.5", "screen.kep", "did you mean 'keep'?"),
])
def test_screen_errors_name_the_key_and_line(tmp_path, lines, key, message):
    text = TINY.read_text() + "\n[screen]\n" + lines + "\n"
    path = write(tmp_path, text)
    with pytest.raises(StudyError) as caught:
        Study.from_toml(path)
    assert caught.value.key == key
    assert caught.value.line == line_of(text, lines)
    assert message in str(caught.value) and f"{path}:{caught.value.line}:" in \
        str(caught.value)


# ----------------------------------------------------------------------------
# The estimate and the rule


def test_loss_peak_is_the_standard_linear_solids():
    study = small_study()  # E0 = 1 MPa, E_inf = 10 MPa: peak 4.5 at Omega = 10
    assert search_range(study) == (2.0, 30.0)
    peak, omega = loss_peak(study)
    assert peak == pytest.approx(4.5, rel=1e-12)
    # A flat top: E'' is quadratic there, so Omega is found to about the square
    # root of the round-off (measured 7e-9).
    assert omega == pytest.approx(10.0, rel=1e-6)
    # A range below the peak: its upper end, the study's Omega = 6.8 (the
    # search uses the Omega list too).
    low = study.replace(**{"search.omega_max": 5.0})
    assert search_range(low) == (2.0, 6.8)
    peak, omega = loss_peak(low)
    ratio = 9.0 * 0.68 / (1 + 0.68**2)  # (E_inf - E0)/E0 x w/(1 + w^2), w = 6.8/10
    assert (peak, omega) == (pytest.approx(ratio, rel=1e-12), pytest.approx(6.8))


def test_estimate_is_linear_responses_curve_at_the_peak():
    study = small_study()
    geometry = study.make_geometry(0, 1)
    h_rms = geometry.h_rms
    estimate = vr.linear_response(geometry, study.material.build(),
                                  study.law.s0 * h_rms, study.law.ds * h_rms)
    _, omega = loss_peak(study)
    expected = estimate.dimensionless_work(omega / study.material.tau)
    assert estimated_work_max(study, estimate.stiffness) == pytest.approx(
        expected, rel=1e-12)


def test_kept_cases_follow_the_rule():
    study = small_study(keep=0.25)  # 3 points x 4 realizations
    rng = np.random.default_rng(0)
    stiffness = {case: float(value) for case, value in
                 zip(study.cases(), rng.uniform(30, 70, len(study.cases())))}
    # Without keys every case is its own problem: ceil(0.25 x 12) = 3 largest.
    largest = sorted(stiffness, key=stiffness.get)[-3:]
    assert kept_cases(study, stiffness) == set(largest)
    # Point 1 (the second h_rms) repeats point 0: one problem each, kept whole.
    keys = {case: study.similarity_key(*case) for case in study.cases()}
    for realization in range(4):
        stiffness[1, realization] = stiffness[0, realization]
    problems = {(0, r): stiffness[0, r] for r in range(4)}
    problems.update({(2, r): stiffness[2, r] for r in range(4)})
    top = sorted(problems, key=problems.get)[-2:]  # ceil(0.25 x 8) = 2 problems
    expected = set(top) | {(1, r) for p, r in top if p == 0}
    assert kept_cases(study, stiffness, keys) == expected
    # A case not estimated (NaN) is kept; the others as before.
    stiffness[2, 3] = math.nan
    assert (2, 3) in kept_cases(study, stiffness, keys)
    # rank = "point": ceil(0.25 x 4) = 1 per point, its largest.
    by_point = study.replace(**{"screen.rank": "point"})
    del stiffness[2, 3]
    chosen = kept_cases(by_point, stiffness)
    assert chosen == {(2, 3)} | {max(((p, r) for r in range(4)),
                                     key=stiffness.get) for p in (0, 1)} | {
        max(((2, r) for r in range(3)), key=stiffness.get)}


# ----------------------------------------------------------------------------
# A screened run


@pytest.fixture(scope="module")
def screened_run(tmp_path_factory):
    path = tmp_path_factory.mktemp("screen") / "r.zarr"
    study = small_study(keep=0.25)
    run_study(study, path, serial=True, progress=False)
    return study, path


def test_screened_run_simulates_the_largest_estimates(screened_run):
    study, path = screened_run
    ds = open_results(path)
    status = ds["status"].values
    truth = {case: stiffness_of(study, case) for case in study.cases()}
    # 8 problems (point 1 copies point 0), 2 kept: the two largest k~.
    problems = [case for case in study.cases() if case[0] != 1]
    top = sorted(problems, key=truth.get)[-2:]
    simulated = set(top) | {(1, r) for p, r in top if p == 0}
    for case in study.cases():
        assert status[case] == (STATUS_DONE if case in simulated else
                                STATUS_SCREENED), case
        assert ds["stiffness"].values[case] == pytest.approx(truth[case], rel=1e-9)
        if case not in simulated:  # k~ only: never a result
            assert np.all(np.isnan(ds["work"].values[case]))
            assert np.isnan(ds["work_max"].values[case])
    assert np.all(np.isfinite(ds["work_max"].values[status == STATUS_DONE]))


def test_report_counts_the_screened_and_the_estimates_error(screened_run, tmp_path):
    study, path = screened_run
    ds = open_results(path)
    status = ds["status"].values
    text = write_report(path, tmp_path / "report").read_text()
    screened = int(np.sum(status == STATUS_SCREENED))
    simulated = int(np.sum(status == STATUS_DONE))
    assert f"{screened} of {status.size} cases were screened out" in text
    assert f"({0} failed, {screened} screened out by the linear-response " \
           f"estimate (not simulated))" in text
    done = status == STATUS_DONE
    # pi k~ ds~^2 x 4.5 (the solid's loss peak) over the simulated W~_max.
    ratio = (np.pi * ds["stiffness"].values[done] * study.law.ds**2 * 4.5
             / ds["work_max"].values[done])
    line = next(line for line in text.splitlines()
                if line.startswith("The linear-response estimate W~_max,est"))
    assert f"on {simulated} cases" in line
    numbers = [float(value) for value in
               line.split("median ")[1].replace("min ", "").replace("max ", "")
               .split(" (")[0].split(", ")]
    assert numbers == pytest.approx([np.median(ratio), ratio.min(), ratio.max()],
                                    rel=6e-4)
    assert ratio.min() > 1  # ds~ = 0.035 moves the contact edges: over-predicted


def test_resume_screens_nothing_again(screened_run, tmp_path, monkeypatch):
    study, path = screened_run
    copy = tmp_path / "r.zarr"
    shutil.copytree(path, copy)
    calls = counting(monkeypatch)
    run_study(study, copy, serial=True, progress=False)
    assert calls == []
    np.testing.assert_array_equal(open_results(copy)["status"],
                                  open_results(path)["status"])


def test_damaged_screened_case_is_screened_again(screened_run, tmp_path):
    study, path = screened_run
    copy = tmp_path / "r.zarr"
    shutil.copytree(path, copy)
    status = open_results(copy)["status"].values
    case = tuple(int(i) for i in np.argwhere(status == STATUS_SCREENED)[0])
    group = store_module.zarr.open_group(str(copy), mode="r+",
                                         **store_module._FORMAT_2)
    group["stiffness"][case] = 1e3  # would rank first if believed
    with pytest.raises(StoreDamagedError, match=f"point {case[0]}, realization "
                       f"{case[1]}: stiffness/{case[0]}.{case[1]} does not match"):
        open_results(copy)
    with pytest.warns(StoreWarning, match="failed verification"):
        run_study(study, copy, serial=True, progress=False)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        again = open_results(copy)
    np.testing.assert_array_equal(again["status"], status)
    np.testing.assert_array_equal(again["stiffness"], open_results(path)["stiffness"])


def test_rank_by_point_keeps_every_point(tmp_path):
    study = small_study(keep=0.5, rank="point")
    path = tmp_path / "r.zarr"
    run_study(study, path, serial=True, progress=False)
    ds = open_results(path)
    status = ds["status"].values
    assert np.all(np.sum(status == STATUS_DONE, axis=1) == 2)  # ceil(0.5 x 4)
    for point in range(3):
        done = ds["stiffness"].values[point][status[point] == STATUS_DONE]
        screened = ds["stiffness"].values[point][status[point] == STATUS_SCREENED]
        assert done.min() >= screened.max()
    text = write_report(path, tmp_path / "report").read_text()
    assert "each parameter point's realizations with the largest estimate" in text
