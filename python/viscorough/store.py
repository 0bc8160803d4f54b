"""Results of a study: an xarray Dataset kept in a Zarr store, case by case.

Layout (dims ``point``, ``realization``, ``omega``, ``evaluation``):

=================  =================================  ==========================
variable           dims                               meaning
=================  =================================  ==========================
h_rms, m2, hurst   point                              the parameter point (coords)
seed               realization                        the profile seed (coord)
omega              omega                              Omega = omega tau (coord)
work               point, realization, omega          W~ = W/(E0 h_rms^2)
cycles             point, realization, omega          cycles to the steady state
work_max           point, realization                 W~_max from the search
omega_max          point, realization                 Omega of W~_max
peak_at_edge       point, realization                 1: not bracketed
search_converged   point, realization                 1: tolerance met
search_omega       point, realization, evaluation     every Omega evaluated
search_work        point, realization, evaluation     W~ there
solver_calls       point, realization                 simulate() calls
wall_time          point, realization                 seconds
cpu_time           point, realization                 CPU seconds of the worker
wavelength         point, realization                 period lambda (m)
status             point, realization                 0 pending, 1 done, -1 failed
=================  =================================  ==========================

Every array is chunked one case per chunk, so that a case is written by
replacing whole chunk files; Zarr's local store writes each file to a
temporary name and renames it, so a chunk is either old or new, never half
written. A case's data are written first and its ``status`` last: a kill -9
at any moment loses at most the cases whose status was not yet written (those
in flight), and a resumed run recomputes exactly the cases with status != 1.

The metadata are written once, when the store is created (in a temporary
folder renamed into place), as Zarr format 2 with consolidated metadata
(``.zmetadata``), which xarray reads in one request. Format 2 because
consolidated metadata is not yet part of the Zarr format 3 specification.

The root attributes record the study (``study_toml``, its canonical JSON and
``study_fingerprint``), the seed rule, viscorough's version and the creation
time, plus every input flattened to ``<section>_<key>`` numbers and strings
(netCDF-compatible).
"""

from __future__ import annotations

import contextlib
import datetime
import json
import os
import shutil
import uuid
from pathlib import Path
from typing import Dict

import numpy as np
import xarray as xr
import zarr

from .study import SEED_RULE, Study

__all__ = [
    "ResultStore",
    "StoreMismatchError",
    "StoreBusyError",
    "open_results",
    "study_of",
    "export_netcdf",
    "export_csv",
    "parameter_groups",
    "STATUS_PENDING",
    "STATUS_DONE",
    "STATUS_FAILED",
]

STORE_FORMAT = 1
# zarr-python 3 writes both formats and needs to be told; 2 writes only format 2.
_FORMAT_2 = {"zarr_format": 2} if int(zarr.__version__.split(".")[0]) >= 3 else {}
STATUS_PENDING, STATUS_DONE, STATUS_FAILED = 0, 1, -1
_LOCK = "viscorough.lock"

_CASE_FIELDS = {
    # name: (dtype, attrs)
    "work_max": ("f8", {"long_name": "maximum over Omega of W~ (bracketing search)",
                        "units": "1"}),
    "omega_max": ("f8", {"long_name": "Omega = omega tau where W~ is largest",
                         "units": "1"}),
    "peak_at_edge": ("i1", {"long_name": "1 where the maximum sat at an end of the "
                                         "search range (W~_max is a lower bound)",
                            "units": "1"}),
    "search_converged": ("i1", {"long_name": "1 where the bounded search met its "
                                             "tolerance", "units": "1"}),
    "solver_calls": ("i4", {"long_name": "simulate() calls of the case",
                            "units": "1"}),
    "wall_time": ("f8", {"long_name": "wall time of the case", "units": "s"}),
    "cpu_time": ("f8", {"long_name": "CPU time of the case (its worker process)",
                        "units": "s"}),
    "wavelength": ("f8", {"long_name": "period lambda of the profile",
                          "units": "m"}),
}


class StoreMismatchError(ValueError):
    """The store holds the results of a different study."""


class StoreBusyError(RuntimeError):
    """Another live process is running a study on this store."""


def _flat_attrs(study: Study) -> Dict[str, object]:
    """Every input as a netCDF-compatible attribute (numbers, strings, lists of
    numbers; booleans as 0/1)."""
    out = {}
    for key, value in study.to_dict().items():
        items = value.items() if isinstance(value, dict) else [(None, value)]
        for name, item in items:
            label = key if name is None else f"{key}_{name}"
            if isinstance(item, bool):
                item = int(item)
            if isinstance(item, list):
                item = [float(v) for v in item] if item else "[]"
            out[f"input_{label}"] = item
    return out


def _empty_dataset(study: Study) -> xr.Dataset:
    points = study.points()
    n_points, n_real = len(points), study.realizations
    n_omega = len(study.omega)
    n_eval = study.search.max_evaluations + len(study.omega)
    case_dims = ("point", "realization")
    data = {
        "work": (case_dims + ("omega",), np.full((n_points, n_real, n_omega), np.nan),
                 {"long_name": "dissipated work per cycle in the periodic steady "
                               "state, W~ = W/(E0 h_rms^2)", "units": "1"}),
        "cycles": (case_dims + ("omega",), np.zeros((n_points, n_real, n_omega), "i4"),
                   {"long_name": "cycles simulated to reach the steady state",
                    "units": "1"}),
        "search_omega": (case_dims + ("evaluation",),
                         np.full((n_points, n_real, n_eval), np.nan),
                         {"long_name": "Omega of each evaluation of the case, in the "
                                       "order made (NaN: unused)", "units": "1"}),
        "search_work": (case_dims + ("evaluation",),
                        np.full((n_points, n_real, n_eval), np.nan),
                        {"long_name": "W~ of each evaluation", "units": "1"}),
        "status": (case_dims, np.zeros((n_points, n_real), "i1"),
                   {"long_name": "case status", "flag_values": [0, 1, -1],
                    "flag_meanings": "pending done failed", "units": "1"}),
    }
    for name, (dtype, attrs) in _CASE_FIELDS.items():
        fill = np.nan if dtype == "f8" else 0
        data[name] = (case_dims, np.full((n_points, n_real), fill, dtype), attrs)
    coords = {
        "point": ("point", np.arange(n_points), {"long_name": "parameter point"}),
        "h_rms": ("point", [p.h_rms for p in points],
                  {"long_name": "rms height", "units": "m"}),
        "m2": ("point", [p.m2 for p in points],
               {"long_name": "mean square slope", "units": "1"}),
        "hurst": ("point", [p.hurst for p in points],
                  {"long_name": "Hurst exponent H", "units": "1"}),
        "realization": ("realization", np.arange(n_real),
                        {"long_name": "profile realization"}),
        "seed": ("realization", [study.seed_of(r) for r in range(n_real)],
                 {"long_name": "profile seed", "rule": SEED_RULE}),
        "omega": ("omega", np.asarray(study.omega, float),
                  {"long_name": "Omega = omega tau", "units": "1"}),
        "evaluation": ("evaluation", np.arange(n_eval)),
    }
    from . import __version__

    attrs = {
        "title": f"viscorough study {study.name}",
        "description": study.description,
        "store_format": STORE_FORMAT,
        "study_toml": study.to_toml(),
        "study_canonical": json.dumps(study.canonical(), sort_keys=True),
        "study_fingerprint": study.fingerprint(),
        "seed_rule": SEED_RULE,
        "viscorough_version": __version__,
        "created": datetime.datetime.now(datetime.timezone.utc).isoformat(
            timespec="seconds"),
        "conventions": "DESIGN.md section 5: s~ = s/h_rms, Omega = omega tau, "
                       "W~ = W/(E0 h_rms^2), W per cycle = closed integral of P d(-s)",
    }
    attrs.update(_flat_attrs(study))
    return xr.Dataset(data, coords=coords, attrs=attrs)


def _chunks(ds: xr.Dataset) -> dict:
    encoding = {}
    for name, variable in ds.data_vars.items():
        encoding[name] = {"chunks": tuple(1 if dim in ("point", "realization")
                                          else size for dim, size in
                                          zip(variable.dims, variable.shape))}
    return encoding


def _changes(old: dict, new: dict, prefix: str = "") -> list:
    """Dotted keys whose values differ, with both values."""
    out = []
    for key in sorted(set(old) | set(new)):
        a, b = old.get(key, "(absent)"), new.get(key, "(absent)")
        label = f"{prefix}{key}"
        if isinstance(a, dict) and isinstance(b, dict):
            out += _changes(a, b, label + ".")
        elif a != b:
            out.append(f"{label}: {a!r} -> {b!r}")
    return out


class ResultStore:
    """A study's Zarr store; this process is its only writer while it runs."""

    def __init__(self, path, study: Study):
        self.path = Path(path)
        self.study = study
        self._group = None

    @classmethod
    def open(cls, path, study: Study, overwrite: bool = False) -> "ResultStore":
        """Create the store for `study`, or reopen it to resume.

        Refuses (StoreMismatchError) a store made by a different study: the
        SHA-256 fingerprints of the canonical forms differ. overwrite=True
        deletes such a store (or any folder at `path`) and starts afresh.
        """
        path = Path(path)
        if path.exists():
            existing = None
            try:
                existing = xr.open_zarr(path, consolidated=True, chunks=None)
                fingerprint = existing.attrs.get("study_fingerprint")
                canonical = existing.attrs.get("study_canonical", "{}")
            except Exception as error:  # noqa: BLE001 - any unreadable folder
                if not overwrite:
                    raise StoreMismatchError(
                        f"{path} exists but is not a viscorough results store "
                        f"({type(error).__name__}: {error}); choose another path"
                    ) from None
                fingerprint = None
            finally:
                if existing is not None:
                    existing.close()
            if fingerprint == study.fingerprint():
                store = cls(path, study)
                store._clean_partial_files()
                return store
            if not overwrite:
                changes = _changes(json.loads(canonical), study.canonical())
                listed = "\n  ".join(changes) if changes else "(unknown)"
                raise StoreMismatchError(
                    f"{path} holds the results of a different study (fingerprint "
                    f"{str(fingerprint)[:12]}, this study {study.fingerprint()[:12]}); "
                    f"changed:\n  {listed}\nUse a new store path, or delete {path} "
                    "to start over."
                )
            shutil.rmtree(path)
        cls._create(path, study)
        return cls(path, study)

    @staticmethod
    def _create(path: Path, study: Study) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        temporary = path.with_name(f".{path.name}.{uuid.uuid4().hex}.creating")
        ds = _empty_dataset(study)
        try:
            ds.to_zarr(temporary, mode="w-", encoding=_chunks(ds), consolidated=True,
                       **_FORMAT_2)
            os.rename(temporary, path)
        finally:
            if temporary.exists():
                shutil.rmtree(temporary)

    def _clean_partial_files(self) -> None:
        # Temporary chunk files of writes cut short by a kill (zarr's atomic write).
        for partial in self.path.rglob("*.partial"):
            partial.unlink(missing_ok=True)

    @property
    def group(self):
        if self._group is None:
            self._group = zarr.open_group(str(self.path), mode="r+", **_FORMAT_2)
        return self._group

    def status(self) -> np.ndarray:
        return np.asarray(self.group["status"][...])

    def pending(self) -> list:
        """(point, realization) of the cases not finished, in the study's order."""
        status = self.status()
        return [(p, r) for p, r in self.study.cases() if status[p, r] != STATUS_DONE]

    def write(self, case) -> None:
        """Store a finished case (a CaseResult); its status is written last."""
        group, p, r = self.group, case.point, case.realization
        group["work"][p, r, :] = case.work
        group["cycles"][p, r, :] = case.cycles
        n_eval = group["search_omega"].shape[-1]
        trace = np.full((2, n_eval), np.nan)
        count = min(n_eval, case.search_omega.size)
        trace[0, :count] = case.search_omega[:count]
        trace[1, :count] = case.search_work[:count]
        group["search_omega"][p, r, :] = trace[0]
        group["search_work"][p, r, :] = trace[1]
        for name in _CASE_FIELDS:
            value = getattr(case, {"peak_at_edge": "at_edge",
                                   "search_converged": "converged"}.get(name, name))
            group[name][p, r] = value
        group["status"][p, r] = STATUS_DONE

    def read(self, point: int, realization: int) -> dict:
        """A stored case back, as the fields of a CaseResult (``CaseResult(**)``);
        the search trace without its unused (NaN) tail."""
        group, p, r = self.group, int(point), int(realization)
        search_omega = np.asarray(group["search_omega"][p, r, :], float)
        search_work = np.asarray(group["search_work"][p, r, :], float)
        used = int(np.isfinite(search_omega).sum())  # write() fills from the start
        case = dict(
            point=p, realization=r, seed=self.study.seed_of(r),
            work=np.asarray(group["work"][p, r, :], float),
            cycles=np.asarray(group["cycles"][p, r, :]),
            search_omega=search_omega[:used], search_work=search_work[:used],
        )
        flags = {"peak_at_edge": "at_edge", "search_converged": "converged"}
        for name in _CASE_FIELDS:
            value = group[name][p, r].item()  # a Python int or float
            case[flags.get(name, name)] = bool(value) if name in flags else value
        return case

    def write_failure(self, point: int, realization: int) -> None:
        self.group["status"][point, realization] = STATUS_FAILED

    def dataset(self) -> xr.Dataset:
        return open_results(self.path)

    @contextlib.contextmanager
    def lock(self):
        """Hold the store for this process: a second live run on it is refused;
        the lock of a process that died (kill -9) is taken over."""
        lock = self.path / _LOCK
        for _ in range(2):
            try:
                descriptor = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
            except FileExistsError:
                try:
                    owner = int(lock.read_text().strip() or 0)
                except (OSError, ValueError):
                    owner = 0
                if owner and owner != os.getpid() and _alive(owner):
                    raise StoreBusyError(
                        f"{self.path} is in use by process {owner}; wait for it to "
                        f"finish (or, if it is gone, delete {lock})"
                    ) from None
                lock.unlink(missing_ok=True)
                continue
            with os.fdopen(descriptor, "w") as handle:
                handle.write(str(os.getpid()))
            break
        try:
            yield self
        finally:
            lock.unlink(missing_ok=True)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


# ----------------------------------------------------------------------------
# Reading and exporting


def open_results(path) -> xr.Dataset:
    """The results in memory (consolidated metadata, no Dask)."""
    with xr.open_zarr(path, consolidated=True, chunks=None) as ds:
        return ds.load()


def study_of(results) -> Study:
    """The study a store (path) or a Dataset of results holds."""
    ds = results if isinstance(results, xr.Dataset) else open_results(results)
    return Study.from_toml_text(ds.attrs["study_toml"], source="study_toml attribute")


def _as_dataset(results) -> xr.Dataset:
    return results if isinstance(results, xr.Dataset) else open_results(results)


def export_netcdf(results, path) -> Path:
    """Write the results (a Dataset or a store path) as netCDF-4."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    _as_dataset(results).to_netcdf(path, engine="netcdf4", format="NETCDF4")
    return path


def export_csv(results, path) -> Path:
    """Write the results as one long CSV table: one row per (point,
    realization, omega) with the point's h_rms (m), m2, H, the seed, W~ and
    the cycles at that Omega, and the case's W~_max, Omega_max and status
    repeated on each of its rows. The search trace is left out (netCDF has it).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    ds = _as_dataset(results)
    table = ds.drop_dims("evaluation").to_dataframe()
    table.to_csv(path)
    return path


def parameter_groups(results, variable: str = "work_max",
                     only_done: bool = True) -> Dict[str, Dict[float, np.ndarray]]:
    """{"h_rms" | "m2" | "hurst": {value: values over realizations}} (Fig. 6).

    For each parameter the grid varies: with mode "one-at-a-time", the points
    where the other two parameters sit at their base values (the base point is
    in every group); with mode "product", pooled over the other parameters.
    Cases not done are NaN (left out by the figures and statistics).
    """
    ds = _as_dataset(results)
    study = study_of(ds)
    values = ds[variable].where(ds["status"] == STATUS_DONE) if only_done else \
        ds[variable]
    base = study.base_point()
    groups = {}
    for name in study.grid.parameters:
        others = [other for other in ("h_rms", "m2", "hurst") if other != name]
        group = {}
        for value in getattr(study.grid, name):
            mask = np.asarray(ds[name].values == value)
            if study.grid.mode == "one-at-a-time":
                for other in others:
                    coordinate = ds[other].values
                    reference = getattr(base, other)
                    mask &= (coordinate == reference) | (
                        np.isnan(coordinate) & np.isnan(reference))
            group[float(value)] = np.asarray(
                values.isel(point=np.flatnonzero(mask)).values).ravel()
        groups[name] = group
    return groups
