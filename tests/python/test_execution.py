"""Running studies: pool, Dask LocalCluster and in-process give the same numbers;
resuming recomputes nothing finished, also after a kill -9.

These tests compute every case (similarity=False): what similar cases share
is tested in test_similarity.py."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import viscorough.execution as execution
from conftest import counting
import zarr
import viscorough as vr
from viscorough.execution import StudyFailures, run_study
from viscorough.simulate import State
from viscorough.store import StoreMismatchError, open_results
from viscorough.study import Study

TINY = Path(__file__).parent / "data" / "tiny_study.toml"
RESULTS = ("work", "cycles", "work_max", "omega_max", "peak_at_edge",
           "search_converged", "search_omega", "search_work", "solver_calls",
           "wavelength", "status")


@pytest.fixture(scope="module", autouse=True)
def default_planner():
    """The core's default FFTW planner in this process and in the workers it
    starts (they inherit the environment)."""
    saved = os.environ.pop("VISCOROUGH_FFTW_PLANNER", None)
    yield
    if saved is not None:
        os.environ["VISCOROUGH_FFTW_PLANNER"] = saved


@pytest.fixture(scope="module")
def study() -> Study:
    return Study.from_toml(TINY)


@pytest.fixture(scope="module")
def reference(study, tmp_path_factory):
    """The tiny study run in this process, case after case."""
    return run_study(study, tmp_path_factory.mktemp("serial") / "r.zarr", serial=True,
                     progress=False, similarity=False)


def assert_same_results(a, b):
    """Identical, bit for bit: a case is a deterministic function of the study
    and its (point, realization), whichever process computes it. This holds
    with the core's default FFTW planner (FFTW_ESTIMATE: the same plan, so the
    same round-off, in every process); VISCOROUGH_FFTW_PLANNER=measure would
    let the last digits differ between processes."""
    for name in RESULTS:
        np.testing.assert_array_equal(a[name], b[name], err_msg=name)


def test_reference_run(reference, study):
    ds = reference
    assert np.all(ds["status"] == 1)
    assert np.all(np.isfinite(ds["work"])) and np.all(ds["work"] > 0)
    # The search's maximum is at least the best value on the Omega list ...
    assert np.all(ds["work_max"] >= ds["work"].max("omega") * (1 - 1e-12))
    # ... bracketed inside [omega_min, omega_max] for this bell.
    assert np.all(ds["peak_at_edge"] == 0) and np.all(ds["search_converged"] == 1)
    assert np.all((ds["omega_max"] > 2.0) & (ds["omega_max"] < 20.0))
    # The h_rms point is the base profile scaled: W~ is the same (DESIGN.md sec. 8).
    np.testing.assert_allclose(ds["work"].isel(point=1), ds["work"].isel(point=0),
                               rtol=1e-9)
    assert np.all(ds["solver_calls"] >= len(study.omega))


def test_pool_matches_serial(study, reference, tmp_path):
    ds = run_study(study, tmp_path / "pool.zarr", workers=2, progress=False,
                   similarity=False)
    assert_same_results(ds, reference)


def test_dask_local_cluster_matches_serial(study, reference, tmp_path):
    from dask.distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        ds = run_study(study, tmp_path / "dask.zarr", client=client, progress=False,
                       similarity=False)
        assert_same_results(ds, reference)
        # By address too, as `--scheduler tcp://...` does.
        again = run_study(study, tmp_path / "address.zarr",
                          scheduler=cluster.scheduler_address, progress=False,
                          similarity=False)
        assert_same_results(again, reference)


def test_resume_recomputes_nothing_finished(study, reference, tmp_path, monkeypatch):
    path = tmp_path / "r.zarr"
    calls = counting(monkeypatch, fail_after=4)
    with pytest.raises(KeyboardInterrupt):
        run_study(study, path, serial=True, progress=False, similarity=False)
    first = list(calls)
    assert len(first) == 4
    done = open_results(path)["status"].values == 1
    assert done.sum() == 4

    calls = counting(monkeypatch)
    ds = run_study(study, path, serial=True, progress=False, similarity=False)
    assert sorted(calls) == sorted(set(study.cases()) - set(first))
    assert_same_results(ds, reference)

    calls = counting(monkeypatch)
    # All done: nothing to run.
    run_study(study, path, serial=True, progress=False, similarity=False)
    assert calls == []


def test_failed_cases_are_recorded_and_retried(study, tmp_path, monkeypatch):
    path = tmp_path / "r.zarr"
    counting(monkeypatch, fail_case=(1, 0))
    with pytest.raises(StudyFailures, match=r"point 1, realization 0: RuntimeError"):
        run_study(study, path, serial=True, progress=False, similarity=False)
    status = open_results(path)["status"].values
    assert status[1, 0] == -1 and (status == 1).sum() == status.size - 1
    calls = counting(monkeypatch)
    run_study(study, path, serial=True, progress=False, similarity=False)
    assert calls == [(1, 0)]


def test_changed_study_is_refused(study, tmp_path):
    path = tmp_path / "r.zarr"
    small = study.replace(realizations=1, **{"grid.hurst": ()})
    run_study(small, path, serial=True, progress=False)
    with pytest.raises(StoreMismatchError, match="realizations: 1 -> 2"):
        run_study(study.replace(**{"grid.hurst": ()}), path, serial=True,
                  progress=False)


def test_search_disabled(study, tmp_path):
    small = study.replace(realizations=1, **{"grid.hurst": (), "grid.h_rms": (),
                                              "search.enabled": False})
    ds = run_study(small, tmp_path / "r.zarr", serial=True, progress=False)
    assert np.all(np.isnan(ds["work_max"])) and np.all(np.isnan(ds["omega_max"]))
    assert np.all(ds["solver_calls"] == len(small.omega))
    np.testing.assert_array_equal(ds["search_omega"][0, 0, :3], small.omega)


def test_progress_bar(study, tmp_path, capsys):
    small = study.replace(realizations=1, **{"grid.hurst": (), "grid.h_rms": ()})
    run_study(small, tmp_path / "r.zarr", serial=True, progress=True)
    err = capsys.readouterr().err
    assert "1 of 1 cases to run on this process" in err
    assert "1/1" in err and "case/s" in err


def test_kill_minus_9_loses_only_cases_in_flight(study, reference, tmp_path,
                                                 monkeypatch):
    """A run killed by SIGKILL (the whole process group, pool workers included)
    keeps every case it had stored; the rerun computes only the others."""
    path = tmp_path / "killed.zarr"
    command = [sys.executable, "-m", "viscorough", "run", str(TINY), "-o", str(path),
               "--workers", "1", "--no-progress", "--no-similarity"]
    log = tmp_path / "run.log"
    with open(log, "wb") as output:
        process = subprocess.Popen(command, stdout=output, stderr=subprocess.STDOUT,
                                   start_new_session=True)
    before = None
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and process.poll() is None:
            try:
                status = zarr.open_group(str(path), mode="r")["status"][...]
            except Exception:  # noqa: BLE001 - not created yet
                status = None
            if status is not None and (status == 1).sum() >= 2:
                before = status == 1
                break
            time.sleep(0.02)
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
        process.wait(timeout=30)
    assert before is not None, log.read_text()
    assert process.returncode == -signal.SIGKILL, "the run ended before the kill"

    after = open_results(path)
    done = after["status"].values == 1
    assert np.all(done[before]), "a case stored before the kill was lost"
    assert done.sum() < done.size
    # What was stored is intact.
    for name in ("work", "work_max", "omega_max"):
        np.testing.assert_array_equal(after[name].values[done],
                                      reference[name].values[done])

    calls = counting(monkeypatch)
    ds = run_study(study, path, serial=True, progress=False, similarity=False)
    assert len(calls) == int((~done).sum())
    assert set(calls) == {tuple(case) for case in np.argwhere(~done)}
    assert_same_results(ds, reference)


def test_run_case_runs_with_the_studys_solver_section(study, monkeypatch):
    # The whole [solver] section reaches every simulate call of a case, the
    # settings that only count iterations too.
    changed = study.replace(**{"solver.preconditioner": "fft",
                               "solver.warm_start": "extrapolate"})
    calls = []

    def recording(*arguments, **keywords):
        calls.append(keywords)
        return vr.simulate(*arguments, **keywords)

    monkeypatch.setattr(execution, "simulate", recording)
    case = execution.run_case(changed, 0, 0)
    assert len(calls) == case.solver_calls
    assert all(call["options"] == changed.solver for call in calls)
    # The first Omega starts as the section says, the others from a steady state.
    assert calls[0]["start"] is None and changed.solver.start == "relaxed"
    assert all(isinstance(call["start"], State) for call in calls[1:])


def test_continuation_in_omega_reaches_the_same_steady_states(study, reference):
    # Truth: each Omega simulated on its own from the study's start. run_case
    # starts each Omega after the first from the nearest one's steady state:
    # the same limit, both within steady_tol of it.
    point, realization = 0, 0
    profile = study.make_profile(point, realization)
    material = study.material.build()
    alone, cycles_alone = [], []
    for omega in study.omega:
        law = vr.SinusoidalSeparation.from_dimensionless(
            study.law.s0, study.law.ds, omega, profile.h_rms, study.material.tau)
        result = vr.simulate(profile, material, law, cycles=None,
                             options=study.solver)
        alone.append(result.dissipated_work()[-1] / (material.E0 * profile.h_rms**2))
        cycles_alone.append(result.cycles)
    case = reference.sel(point=point, realization=realization)
    # Measured: 0 (the first Omega), 3.5e-5 and 1.5e-4 relative at steady_tol 1e-3.
    np.testing.assert_allclose(case["work"], alone, rtol=2 * study.solver.steady_tol)
