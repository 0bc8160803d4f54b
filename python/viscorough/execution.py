"""What one case computes, and running a study's cases in parallel.

A case (:func:`run_case`) is one realization at one parameter point: the
profile from the seed rule, then, for every Omega needed, ``vr.simulate`` to
the periodic steady state (cycles=None) and W~ = W/(E0 h_rms^2) of the last
cycle; W~ is kept on the study's Omega list, and W~_max with its Omega comes
from the bracketing search (:mod:`viscorough.search`), which reuses those values.

Where cases run (:func:`run_study`): a local process pool, one worker per core
(default); a Dask distributed cluster (a ``dask.distributed.Client`` passed
in, or ``scheduler="tcp://host:port"``); or this process (``serial=True``:
debugging, profiling, tests). Results come back to this process, which alone
writes the store, case by case as they finish (:mod:`viscorough.store`).
"""

from __future__ import annotations

import multiprocessing
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from typing import Iterator, List, Optional, Tuple

import numpy as np

from .laws import SinusoidalSeparation
from .search import find_peak
from .simulate import simulate
from .study import Study

__all__ = ["CaseResult", "CaseFailure", "StudyFailures", "run_case", "run_study",
           "default_workers"]


@dataclass
class CaseResult:
    """What a case returns (plain numbers and arrays: cheap to pickle).

    work, cycles: W~ and the number of cycles simulated, on the study's omega.
    work_max, omega_max, at_edge, converged: the search (NaN/False if disabled).
    search_omega, search_work: every (Omega, W~) of the case, in the order made.
    solver_calls: simulate() calls; wall_time, cpu_time: seconds (the CPU time
    of the worker process: the cost of the case even on a busy machine);
    wavelength: lambda (m).
    """

    point: int
    realization: int
    seed: int
    work: np.ndarray
    cycles: np.ndarray
    work_max: float
    omega_max: float
    at_edge: bool
    converged: bool
    search_omega: np.ndarray
    search_work: np.ndarray
    solver_calls: int
    wall_time: float
    cpu_time: float
    wavelength: float


@dataclass
class CaseFailure:
    point: int
    realization: int
    message: str


class StudyFailures(RuntimeError):
    """Some cases raised; the others are stored. Rerun to retry the failed ones."""

    def __init__(self, failures: List[CaseFailure]):
        self.failures = failures
        lines = [f"  point {f.point}, realization {f.realization}: {f.message}"
                 for f in failures[:10]]
        if len(failures) > 10:
            lines.append(f"  ... and {len(failures) - 10} more")
        super().__init__(f"{len(failures)} case(s) failed (the others are stored; "
                         "rerun to retry):\n" + "\n".join(lines))


def run_case(study: Study, point: int, realization: int) -> CaseResult:
    """Compute one case (module level, so that pools and Dask can pickle it)."""
    started, cpu_started = time.perf_counter(), time.process_time()
    profile = study.make_profile(point, realization)
    material = study.material.build()
    tau = study.material.tau
    h_rms = profile.h_rms
    options = study.solver.simulate_options()
    cycles_used = {}

    def work_at(omega: float) -> float:
        law = SinusoidalSeparation.from_dimensionless(
            study.law.s0, study.law.ds, omega, h_rms, tau
        )
        result = simulate(profile, material, law, cycles=None, **options)
        cycles_used[omega] = result.cycles
        return float(result.dissipated_work()[-1] / (material.E0 * h_rms**2))

    work = np.array([work_at(omega) for omega in study.omega])
    calls = len(study.omega)
    search = study.search
    if search.enabled:
        peak = find_peak(
            work_at, search.omega_min, search.omega_max,
            points_per_decade=search.points_per_decade, tolerance=search.tolerance,
            known=dict(zip(study.omega, work)),
            max_evaluations=search.max_evaluations,
        )
        calls += peak.evaluations
        work_max, omega_max = peak.value, peak.omega
        at_edge, converged = peak.at_edge, peak.converged
        search_omega, search_work = peak.omegas, peak.values
    else:
        work_max = omega_max = float("nan")
        at_edge = converged = False
        search_omega = np.asarray(study.omega, dtype=float)
        search_work = work
    return CaseResult(
        point=int(point), realization=int(realization),
        seed=study.seed_of(realization), work=work,
        cycles=np.array([cycles_used[omega] for omega in study.omega]),
        work_max=float(work_max), omega_max=float(omega_max), at_edge=bool(at_edge),
        converged=bool(converged), search_omega=np.asarray(search_omega, float),
        search_work=np.asarray(search_work, float), solver_calls=int(calls),
        wall_time=time.perf_counter() - started,
        cpu_time=time.process_time() - cpu_started, wavelength=float(profile.length),
    )


def default_workers() -> int:
    """One worker per core this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


# ----------------------------------------------------------------------------
# Backends: each yields CaseResult or CaseFailure as cases finish.

Case = Tuple[int, int]


def _serial(study: Study, cases: List[Case]) -> Iterator:
    for point, realization in cases:
        # Looked up at each call, so that tests can wrap run_case in-process.
        function = sys.modules[__name__].run_case
        try:
            yield function(study, point, realization)
        except Exception as error:  # noqa: BLE001 - recorded, the study goes on
            yield CaseFailure(point, realization, f"{type(error).__name__}: {error}")


def _pool(study: Study, cases: List[Case], workers: int) -> Iterator:
    # forkserver/spawn, not fork: the parent has threads (tqdm, zarr's event loop).
    if "forkserver" in multiprocessing.get_all_start_methods():
        context = multiprocessing.get_context("forkserver")
        # The server imports the package once; each worker is then a cheap fork.
        context.set_forkserver_preload([__name__])
    else:  # pragma: no cover - Windows
        context = multiprocessing.get_context("spawn")
    executor = ProcessPoolExecutor(max_workers=workers, mp_context=context)
    futures = {}
    finished = False
    try:
        for case in cases:
            futures[executor.submit(run_case, study, *case)] = case
        for future in as_completed(list(futures)):
            point, realization = futures.pop(future)
            try:
                outcome = future.result()
            except BrokenProcessPool:
                raise  # a worker died: the pool is gone, not this case
            except Exception as error:  # noqa: BLE001
                outcome = CaseFailure(point, realization,
                                      f"{type(error).__name__}: {error}")
            yield outcome
        finished = True
    finally:
        if not finished:
            # Interrupted (Ctrl-C, an error while storing): stop the cases in
            # flight now rather than wait for them; they are recomputed next run.
            _terminate_workers(executor)
        executor.shutdown(wait=True, cancel_futures=True)


def _terminate_workers(executor: ProcessPoolExecutor) -> None:
    terminate = getattr(executor, "terminate_workers", None)  # Python >= 3.14
    if terminate is not None:
        terminate()
        return
    for process in list((getattr(executor, "_processes", None) or {}).values()):
        if process.is_alive():
            process.terminate()


def _dask(study: Study, cases: List[Case], client) -> Iterator:
    from dask.distributed import as_completed

    # One copy of the study on the cluster rather than one per task.
    [study_future] = client.scatter([study], broadcast=False)
    futures = {}
    for point, realization in cases:
        future = client.submit(run_case, study_future, point, realization, pure=False,
                               key=f"viscorough-case-{point}-{realization}-"
                                   f"{os.getpid()}-{time.monotonic_ns()}")
        futures[future] = (point, realization)
    try:
        for future in as_completed(list(futures)):
            point, realization = futures.pop(future)
            try:
                yield future.result()
            except Exception as error:  # noqa: BLE001
                yield CaseFailure(point, realization,
                                  f"{type(error).__name__}: {error}")
            future.release()
    finally:
        for future in futures:
            future.cancel()
        study_future.release()


def run_study(
    study: Study,
    store,
    *,
    workers: Optional[int] = None,
    scheduler: Optional[str] = None,
    client=None,
    serial: bool = False,
    progress: bool = True,
    overwrite: bool = False,
):
    """Run every case of `study` not yet in the store at path `store`; returns
    the results as an xarray Dataset (see :mod:`viscorough.store`).

    Rerunning on the same store resumes: finished cases are not recomputed. A
    store holding a different study is refused (StoreMismatchError) unless
    overwrite=True. Cases that raise are marked failed and retried by the next
    run; StudyFailures is raised once the other cases are stored.

    workers: local pool size (default one per core). scheduler: address of a
    Dask scheduler to connect to; client: a dask.distributed.Client to use
    (workers must have viscorough installed). serial: run in this process.
    progress: a tqdm bar (cases done, rate, time left) on stderr.
    """
    from .store import ResultStore

    backends = sum([client is not None, scheduler is not None, bool(serial)])
    if backends > 1:
        raise ValueError("choose one of client, scheduler or serial")
    if workers is not None and (int(workers) != workers or workers < 1):
        raise ValueError(f"workers must be an integer >= 1, got {workers}")
    if workers is not None and backends:
        raise ValueError("workers sets the local pool: not with client, scheduler "
                         "or serial")

    results = ResultStore.open(store, study, overwrite=overwrite)
    with results.lock():
        pending = results.pending()
        total = len(study.cases())
        if pending:
            _run_pending(study, results, pending, total, workers, scheduler, client,
                         serial, progress)
        return results.dataset()


def _run_pending(study, results, pending, total, workers, scheduler, client, serial,
                 progress):
    from tqdm import tqdm

    own_client = None
    if scheduler is not None:
        from dask.distributed import Client

        own_client = client = Client(scheduler)
    if client is not None:
        stream = _dask(study, pending, client)
        where = f"Dask cluster {client.scheduler.address}"
    elif serial:
        stream = _serial(study, pending)
        where = "this process"
    else:
        count = min(workers or default_workers(), len(pending))
        stream = _pool(study, pending, count)
        where = f"{count} local worker process(es)"
    failures = []
    bar = tqdm(total=total, initial=total - len(pending), unit="case",
               desc=study.name, disable=not progress, file=sys.stderr,
               dynamic_ncols=True, smoothing=0.1)
    if progress:
        bar.write(f"{len(pending)} of {total} cases to run on {where}; results in "
                  f"{results.path}", file=sys.stderr)
    try:
        for outcome in stream:
            if isinstance(outcome, CaseFailure):
                failures.append(outcome)
                results.write_failure(outcome.point, outcome.realization)
                bar.set_postfix(failed=len(failures))
            else:
                results.write(outcome)
            bar.update()
    finally:
        stream.close()
        bar.close()
        if own_client is not None:
            own_client.close()
    if failures:
        raise StudyFailures(failures)
