"""Similar cases: one computation per dimensionless problem, the others copied.

The truth each copy is held to is the case computed on its own by run_case
(rel 1e-10: the similarity is exact, the two runs differ by round-off) and its
own profile (wavelength). The key's claim itself is checked on the profiles:
equal keys, equal shapes h/h_rms against x/lambda.
"""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest
import viscorough.execution as execution
from conftest import counting
import xarray as xr
from viscorough.cli import _execution, build_parser, main
from viscorough.execution import CaseResult, StudyFailures, run_study
from viscorough.store import ResultStore, open_results
from viscorough.study import (
    GridSpec,
    ProfileSpec,
    SearchSpec,
    SolverSpec,
    Study,
)

TINY = Path(__file__).parent / "data" / "tiny_study.toml"
RUN_CASE = execution.run_case  # the real one, before any test wraps it
RESULTS = ("work", "cycles", "work_max", "omega_max", "peak_at_edge",
           "search_converged", "search_omega", "search_work", "solver_calls",
           "wall_time", "cpu_time", "wavelength", "status")
SMALL_SEARCH = SearchSpec(omega_min=2.0, omega_max=20.0, points_per_decade=2,
                          tolerance=0.05, max_evaluations=8)
SMALL_SOLVER = SolverSpec(steps_per_cycle=16, steady_tol=1e-3, tol=1e-10)


@pytest.fixture(scope="module")
def study() -> Study:
    """128-point profiles; every combination of two h_rms, two m2 and two H
    (both scalings at once too), two realizations: 16 cases, 4 problems."""
    return Study(
        profile=ProfileSpec(h_rms=4.5e-6, m2=4.5e-4, hurst=0.6, rolloff=4, scales=8,
                            points_per_min_wavelength=4),
        omega=(1.0, 6.8), realizations=2, seed=3,
        grid=GridSpec(h_rms=(4.5e-6, 1.3e-6), m2=(4.5e-4, 2.1e-3),
                      hurst=(0.6, 0.8), mode="product"),
        search=SMALL_SEARCH, solver=SMALL_SOLVER, name="similar",
    )


@pytest.fixture(scope="module")
def direct(study):
    """Every case computed on its own: the truth for the copies."""
    return {case: RUN_CASE(study, *case) for case in study.cases()}


@pytest.fixture(scope="module")
def shared(study, tmp_path_factory):
    """The study run with similarity (the default), in this process."""
    return run_study(study, tmp_path_factory.mktemp("shared") / "r.zarr",
                     serial=True, progress=False)


def keys_of(study) -> dict:
    return {case: study.similarity_key(*case) for case in study.cases()}


def shape(profile) -> np.ndarray:
    return profile.heights / profile.h_rms


def assert_case_matches(ds, case, truth):
    """A stored case against the case computed on its own."""
    p, r = case
    used = truth.search_omega.size
    np.testing.assert_allclose(ds["work"].values[p, r], truth.work, rtol=1e-10)
    # The parabolic search places each new Omega at the vertex through the
    # values found so far, so the differences between two similar problems
    # (each solved to tol = 1e-10) move its Omegas: by dW / (|W''| h), h the
    # spacing of the three points, measured 6.8e-10 relative in Omega and
    # 1.1e-10 in W.
    for name, rtol in (("search_omega", 5e-9), ("search_work", 5e-10)):
        np.testing.assert_allclose(ds[name].values[p, r, :used], getattr(truth, name),
                                   rtol=rtol, err_msg=name)
    assert np.all(np.isnan(ds["search_omega"].values[p, r, used:]))
    for name, rtol in (("work_max", 5e-10), ("omega_max", 5e-9)):  # NaN: no search
        assert float(ds[name].values[p, r]) == pytest.approx(
            getattr(truth, name), rel=rtol, nan_ok=True), name
    np.testing.assert_array_equal(ds["cycles"].values[p, r], truth.cycles)
    assert bool(ds["peak_at_edge"].values[p, r]) == truth.peak_at_edge
    assert bool(ds["search_converged"].values[p, r]) == truth.search_converged
    assert int(ds["seed"].values[r]) == truth.seed
    assert int(ds["status"].values[p, r]) == 1


def test_key_groups_exactly_the_same_shapes(study):
    """Equal keys where, and only where, the profiles have the same shape; the
    key separates H and realizations."""
    keys = keys_of(study)
    points = study.points()
    for a, b in itertools.combinations(study.cases(), 2):
        same_problem = (points[a[0]].hurst == points[b[0]].hurst and a[1] == b[1])
        assert (keys[a] == keys[b]) == same_problem, (a, b)
        first, second = study.make_profile(*a), study.make_profile(*b)
        if same_problem:
            np.testing.assert_allclose(shape(second), shape(first), rtol=0,
                                       atol=1e-12 * np.abs(shape(first)).max())
        else:
            assert not np.allclose(shape(second), shape(first), rtol=0, atol=1e-3)
    assert len(set(keys.values())) == 2 * 2  # H values x realizations
    # The paper's ten points are four problems per realization (its H values).
    paper = Study.paper(realizations=3)
    paper_keys = keys_of(paper)
    assert len(paper_keys) == 30 and len(set(paper_keys.values())) == 4 * 3
    # Gaussian amplitudes: the weights come from the seed, not from h_rms or m2.
    gaussian = study.replace(**{"profile.amplitudes": "gaussian"})
    gaussian_keys = keys_of(gaussian)
    for a, b in itertools.combinations(gaussian.cases(), 2):
        if gaussian_keys[a] == gaussian_keys[b]:
            first = shape(gaussian.make_profile(*a))
            np.testing.assert_allclose(shape(gaussian.make_profile(*b)), first,
                                       rtol=0, atol=1e-12 * np.abs(first).max())
    assert len(set(gaussian_keys.values())) == 4
    assert set(gaussian_keys.values()).isdisjoint(keys.values())


def test_one_computation_per_problem_and_copies_equal_direct(study, direct, tmp_path,
                                                             monkeypatch):
    calls = counting(monkeypatch)
    ds = run_study(study, tmp_path / "r.zarr", serial=True, progress=False)
    keys = keys_of(study)
    assert len(calls) == len(set(keys.values())) == 4
    assert len({keys[case] for case in calls}) == len(calls)  # one per key
    for case, truth in direct.items():
        assert_case_matches(ds, case, truth)
        p, r = case
        # Its own period, from its own profile (h_rms and m2 set it).
        assert float(ds["wavelength"].values[p, r]) == study.make_profile(p, r).length
        if case in calls:
            assert int(ds["solver_calls"].values[p, r]) == truth.solver_calls
            assert float(ds["cpu_time"].values[p, r]) > 0
        else:
            assert int(ds["solver_calls"].values[p, r]) == 0
            assert float(ds["wall_time"].values[p, r]) == 0
            assert float(ds["cpu_time"].values[p, r]) == 0


def test_pool_shares_like_serial(study, shared, tmp_path):
    ds = run_study(study, tmp_path / "pool.zarr", workers=2, progress=False)
    for name in set(RESULTS) - {"wall_time", "cpu_time"}:
        np.testing.assert_array_equal(ds[name], shared[name], err_msg=name)


def test_resume_copies_from_the_store(study, direct, shared, tmp_path,
                                      monkeypatch):
    """A store holding one case of a group (here: the first case, alone)
    gives the group's pending cases without computing them."""
    path = tmp_path / "r.zarr"
    counting(monkeypatch, fail_after=1)
    with pytest.raises(KeyboardInterrupt):
        run_study(study, path, serial=True, progress=False, similarity=False)
    done = open_results(path)["status"].values == 1
    assert done.sum() == 1 and done[0, 0]

    keys = keys_of(study)
    group = [case for case in study.cases() if keys[case] == keys[(0, 0)]]
    calls = counting(monkeypatch)
    ds = run_study(study, path, serial=True, progress=False)
    assert not set(calls) & set(group)
    assert len(calls) == len(set(keys.values())) - 1  # the other problems, once
    for case, truth in direct.items():
        assert_case_matches(ds, case, truth)
    for name in set(RESULTS) - {"wall_time", "cpu_time"}:
        np.testing.assert_array_equal(ds[name], shared[name], err_msg=name)

    calls = counting(monkeypatch)
    run_study(study, path, serial=True, progress=False)  # all done: nothing to run
    assert calls == []


def test_failed_case_fails_its_group(study, tmp_path, monkeypatch):
    path = tmp_path / "r.zarr"
    keys = keys_of(study)
    group = [case for case in study.cases() if keys[case] == keys[(0, 1)]]
    counting(monkeypatch, fail_case=(0, 1))
    with pytest.raises(StudyFailures, match=r"point 0, realization 1: RuntimeError"):
        run_study(study, path, serial=True, progress=False)
    status = open_results(path)["status"].values
    for case in study.cases():
        assert status[case] == (-1 if case in group else 1), case
    calls = counting(monkeypatch)
    run_study(study, path, serial=True, progress=False)
    assert calls == [(0, 1)]
    assert np.all(open_results(path)["status"].values == 1)


def test_similarity_off_computes_every_case(study, shared, tmp_path, monkeypatch):
    calls = counting(monkeypatch)
    ds = run_study(study, tmp_path / "off.zarr", serial=True, progress=False,
                   similarity=False)
    assert calls == study.cases()
    assert np.all(ds["solver_calls"].values > 0)
    np.testing.assert_allclose(ds["work"], shared["work"], rtol=1e-10)
    # A key of None is never shared either.
    monkeypatch.setattr(Study, "similarity_key", lambda self, point, realization: None)
    calls = counting(monkeypatch)
    run_study(study, tmp_path / "none.zarr", serial=True, progress=False)
    assert calls == study.cases()


def test_measured_profile_is_one_problem(tmp_path, monkeypatch):
    """A measured profile is scaled in height and period at every point."""
    n = 64
    x = np.arange(n) * 1e-6
    h = 1e-6 * (np.cos(2 * np.pi * 3 * np.arange(n) / n)
                + 0.3 * np.sin(2 * np.pi * 7 * np.arange(n) / n))
    np.savetxt(tmp_path / "scan.csv", np.column_stack([x / 1e-6, h / 1e-6]),
               delimiter=",")
    study = Study(profile=ProfileSpec(file=str(tmp_path / "scan.csv"), unit="um",
                                      detrend="mean"),
                  omega=(1.0, 6.8), grid=GridSpec(h_rms=(20e-6,), m2=(1e-2,)),
                  search=SearchSpec(enabled=False), solver=SMALL_SOLVER)
    assert len(study.points()) == 3 and len(set(keys_of(study).values())) == 1
    calls = counting(monkeypatch)
    ds = run_study(study, tmp_path / "r.zarr", serial=True, progress=False)
    assert calls == [(0, 0)]
    base = shape(study.make_profile(0, 0))
    for point in range(3):
        profile = study.make_profile(point, 0)
        np.testing.assert_allclose(shape(profile), base, rtol=0,
                                   atol=1e-12 * np.abs(base).max())
        assert_case_matches(ds, (point, 0), RUN_CASE(study, point, 0))
        assert float(ds["wavelength"].values[point, 0]) == profile.length


def test_cli_flag_reaches_run_study(monkeypatch, capsys):
    for command in ("demo", "reproduce"):
        args = build_parser().parse_args([command, "--no-similarity"])
        assert _execution(args)["similarity"] is False
        assert _execution(build_parser().parse_args([command]))["similarity"] is True
    seen = []

    def fake_run_study(study, store, **options):
        seen.append(options["similarity"])
        return xr.Dataset({"status": ("case", np.ones(1))})

    monkeypatch.setattr(execution, "run_study", fake_run_study)
    assert main(["run", str(TINY), "-o", "unused.zarr", "--no-similarity"]) == 0
    assert main(["run", str(TINY), "-o", "unused.zarr"]) == 0
    assert seen == [False, True]
    with pytest.raises(SystemExit):
        main(["run", "--help"])
    assert "--no-similarity" in capsys.readouterr().out


def test_store_reads_a_case_back(study, direct, tmp_path):
    """ResultStore.read returns what write stored (the copies from a store)."""
    store = ResultStore.open(tmp_path / "r.zarr", study)
    written = direct[(1, 1)]
    store.write(written)
    back = CaseResult(**store.read(1, 1))
    for name, value in vars(written).items():
        if isinstance(value, np.ndarray):
            np.testing.assert_array_equal(getattr(back, name), value, err_msg=name)
        else:
            assert getattr(back, name) == value and type(getattr(back, name)) is \
                type(value), name
