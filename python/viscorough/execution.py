"""What one case computes, and running a study's cases in parallel.

A case (:func:`run_case`) is one realization at one parameter point: the
profile from the seed rule, then, for every Omega needed, ``vr.simulate`` to
the periodic steady state (cycles=None) and W~ = W/(E0 h_rms^2) of the last
cycle; W~ is kept on the study's Omega list, and W~_max with its Omega comes
from the bracketing search (:mod:`viscorough.search`), which reuses those values.
Each Omega after the first starts from the steady state of the nearest Omega
already done (``simulate(start=state)``): the same limit within steady_tol, in
fewer cycles, and its first cycle warm-started from that steady cycle.

Where cases run (:func:`run_study`): a local process pool, one worker per core
(default); a Dask distributed cluster (a ``dask.distributed.Client`` passed
in, or ``scheduler="tcp://host:port"``); or this process (``serial=True``:
debugging, profiling, tests). Results come back to this process, which alone
writes the store, case by case as they finish (:mod:`viscorough.store`).

Similar cases (``similarity=True``, the default): cases with the same
:meth:`Study.similarity_key` pose the same dimensionless problem (h_rms and
m2 only rescale the profile), so one of each group is computed and the others
are stored as copies of its results, with their own point, seed and
wavelength and with solver_calls, wall_time and cpu_time 0. A group with a
member already in the store (a resumed run) is copied from the store.
"""

from __future__ import annotations

import dataclasses
import multiprocessing
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from typing import Dict, Iterator, List, Optional, Tuple

import numpy as np

from .laws import SinusoidalSeparation
from .search import find_peak
from .simulate import simulate
from .study import Study

__all__ = ["CaseResult", "CaseFailure", "StudyFailures", "ExecutionError", "run_case",
           "run_study", "default_workers"]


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


class ExecutionError(RuntimeError):
    """The study cannot be run where it was asked to (no scheduler at the address,
    not enough memory, ...); nothing was computed."""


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
    steady_states = {}  # Omega -> the State at the end of its steady cycle

    def work_at(omega: float) -> float:
        law = SinusoidalSeparation.from_dimensionless(
            study.law.s0, study.law.ds, omega, h_rms, tau
        )
        run_options = dict(options)
        if steady_states and options.get("history", "recursive") == "recursive":
            # Continuation in Omega: start from the steady state of the nearest
            # frequency done (the same limit, within steady_tol, in fewer cycles).
            nearest = min(steady_states, key=lambda done: abs(np.log(done / omega)))
            run_options["start"] = steady_states[nearest]
        result = simulate(profile, material, law, cycles=None, **run_options)
        cycles_used[omega] = result.cycles
        if result.final_state is not None:
            steady_states[omega] = result.final_state
        return float(result.dissipated_work()[-1] / (material.E0 * h_rms**2))

    work = np.array([work_at(omega) for omega in study.omega])
    calls = len(study.omega)
    search = study.search
    if search.enabled:
        peak = find_peak(
            work_at, search.omega_min, search.omega_max,
            points_per_decade=search.points_per_decade, tolerance=search.tolerance,
            known=dict(zip(study.omega, work)),
            max_evaluations=search.max_evaluations, method=search.method,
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
    similarity: bool = True,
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
    similarity: compute one case per group of equal Study.similarity_key and
    store the others as its copies (see the module docstring); False computes
    every case.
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
                         serial, progress, similarity)
        return results.dataset()


@dataclass
class _Plan:
    """What a run does with the pending cases (:func:`_plan`)."""

    compute: List[Case]  # in the study's order
    copies: Dict[Case, List[Case]]  # computed case -> pending cases that copy it
    from_store: List[Tuple[Case, Case]]  # (pending case, stored case it copies)

    @property
    def copied(self) -> int:
        return len(self.from_store) + sum(map(len, self.copies.values()))


def _plan(study: Study, pending: List[Case], status: np.ndarray,
          similarity: bool) -> _Plan:
    """Group the pending cases by similarity key: a stored member of the group
    is copied; otherwise its first pending case is computed for all of them."""
    if not similarity:
        return _Plan(list(pending), {}, [])
    from .store import STATUS_DONE

    keys = {case: study.similarity_key(*case) for case in study.cases()}
    stored = {}  # key -> a finished case (first in the study's order)
    for case, key in keys.items():
        if key is not None and status[case] == STATUS_DONE:
            stored.setdefault(key, case)
    plan = _Plan([], {}, [])
    computed = {}  # key -> the case computed for it
    for case in pending:
        key = keys[case]
        if key is None:
            plan.compute.append(case)
        elif key in stored:
            plan.from_store.append((case, stored[key]))
        elif key in computed:
            plan.copies[computed[key]].append(case)
        else:
            computed[key] = case
            plan.compute.append(case)
            plan.copies[case] = []
    return plan


def _copy(study: Study, source: CaseResult, point: int,
          realization: int) -> CaseResult:
    """The results of `source` for a similar case: the same W~ and search, the
    case's own point, seed and wavelength, and no cost (solver_calls 0 marks a
    copy in the store)."""
    # Generating the profile is cheap next to solving, and gives lambda exactly
    # as run_case would (for "gaussian" amplitudes it depends on the seed).
    wavelength = study.make_profile(point, realization).length
    return dataclasses.replace(
        source, point=int(point), realization=int(realization),
        seed=study.seed_of(realization), solver_calls=0, wall_time=0.0,
        cpu_time=0.0, wavelength=float(wavelength),
        work=np.array(source.work), cycles=np.array(source.cycles),
        search_omega=np.array(source.search_omega),
        search_work=np.array(source.search_work),
    )


def _write_copies(study, results, source: CaseResult, cases, failures) -> None:
    for point, realization in cases:
        try:
            copy = _copy(study, source, point, realization)
        except Exception as error:  # noqa: BLE001 - recorded, the study goes on
            failures.append(CaseFailure(point, realization,
                                        f"{type(error).__name__}: {error}"))
            results.write_failure(point, realization)
            continue
        results.write(copy)


def _run_pending(study, results, pending, total, workers, scheduler, client, serial,
                 progress, similarity=True):
    from tqdm import tqdm

    plan = _plan(study, pending, results.status(), similarity)
    failures = []
    bar = tqdm(total=total, initial=total - len(pending), unit="case",
               desc=study.name, disable=not progress, file=sys.stderr,
               dynamic_ncols=True, smoothing=0.1)
    if progress and not plan.compute:
        bar.write(f"0 of {total} cases to run: {plan.copied} copied from similar "
                  f"stored cases; results in {results.path}", file=sys.stderr)
    try:
        # Groups already in the store first: no solving, and done at once.
        for case, source in plan.from_store:
            _write_copies(study, results, CaseResult(**results.read(*source)),
                          [case], failures)
            bar.update()
        if plan.compute:
            _compute(study, results, plan, total, workers, scheduler, client, serial,
                     progress, bar, failures)
    finally:
        bar.close()
    if failures:
        raise StudyFailures(failures)


def _compute(study, results, plan, total, workers, scheduler, client, serial,
             progress, bar, failures):
    own_client = None
    if scheduler is not None:
        from dask.distributed import Client

        own_client = client = Client(scheduler)
    if client is not None:
        stream = _dask(study, plan.compute, client)
        where = f"Dask cluster {client.scheduler.address}"
    elif serial:
        stream = _serial(study, plan.compute)
        where = "this process"
    else:
        count = min(workers or default_workers(), len(plan.compute))
        stream = _pool(study, plan.compute, count)
        where = f"{count} local worker process(es)"
    if progress:
        copied = (f"; {plan.copied} copied from similar cases (the same "
                  "dimensionless problem)" if plan.copied else "")
        bar.write(f"{len(plan.compute)} of {total} cases to run on {where}{copied}; "
                  f"results in {results.path}", file=sys.stderr)
    try:
        for outcome in stream:
            members = plan.copies.get((outcome.point, outcome.realization), [])
            if isinstance(outcome, CaseFailure):
                # Its copies are marked failed too, so that a rerun retries them.
                failures.append(outcome)
                results.write_failure(outcome.point, outcome.realization)
                for point, realization in members:
                    failures.append(CaseFailure(
                        point, realization, "not computed: the similar case it "
                        f"copies (point {outcome.point}, realization "
                        f"{outcome.realization}) failed"))
                    results.write_failure(point, realization)
                bar.set_postfix(failed=len(failures))
            else:
                results.write(outcome)
                _write_copies(study, results, outcome, members, failures)
            bar.update(1 + len(members))
    finally:
        stream.close()
        if own_client is not None:
            own_client.close()
