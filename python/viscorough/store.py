"""Results of a study: an xarray Dataset kept in a Zarr store, case by case.

A :class:`ResultStore` creates a study's store (or reopens it to resume) and
writes each case as it finishes; :func:`open_results` reads the results back,
:func:`export_netcdf` and :func:`export_csv` write them out, and
:func:`parameter_groups` groups them by parameter (Fig. 6).

Every array is chunked one case per chunk, so that a case is written by
replacing whole chunk files; Zarr's local store writes each file to a
temporary name and renames it, so a chunk is either old or new, never half
written. A case's data are written first, then its checksums, and its
``status`` last: a kill -9 at any moment loses at most the cases whose status
was not yet written (those in flight), and a resumed run recomputes exactly the
cases with status != 1.

Integrity. Every read (a resumed run, figures, export) checks every finished
case (:mod:`viscorough.store_integrity`). A resumed run recomputes the damaged
cases (and rewrites damaged coordinates from the study), and says which;
figures and export refuse the store (:class:`StoreDamagedError`), naming the
case and the file. Stores of format 1 (no checksums) and 2 (no contact
stiffness k~) are still read, with a note (:class:`StoreWarning`): their
results cost compute time. Their k~ reads as NaN, and a run resumed on them
stores its cases without it (the metadata are never rewritten).

One writer at a time: a run holds the store's lock while it writes, and
``overwrite`` takes it before it deletes a store (:mod:`viscorough.store_lock`).
The metadata are written once, when the store is created (in a temporary
folder, then renamed into place).

Where the parts live: the variables, their checksums and the empty store in
:mod:`viscorough.store_layout`; the checks of a store read back in
:mod:`viscorough.store_integrity`; the lock, the leftovers of killed runs and
deletion in :mod:`viscorough.store_lock`; the errors in
:mod:`viscorough.store_errors` (re-exported here). This module holds the store
of a run and the reading and exporting of results.
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import shutil
import uuid
import warnings
from pathlib import Path
from typing import Dict, Optional, Tuple

import numpy as np
import xarray as xr
import zarr

from .store_errors import (StoreBusyError, StoreDamagedError, StoreMismatchError,
                           StoreWarning)
from .store_integrity import (_check_values, _checksummed, _consolidated, _damaged,
                              _format_note, _identity, _Layout, _listed, _read_arrays)
from .store_layout import STORE_FORMAT  # noqa: F401 - viscorough.store.STORE_FORMAT
from .store_layout import (_CASE_DTYPES, _CASE_FIELDS, _FORMAT_2, STATUS_DONE,
                           STATUS_SCREENED, _case_dtypes,
                           STATUS_FAILED, STATUS_PENDING, _case_checksum, _chunks,
                           _coordinates, _empty_dataset)
from .store_lock import (_LOCK, _delete_store, _FileLock, _LostCreationRace,
                         _remove_leftovers)
from .study import Study

__all__ = [
    "ResultStore",
    "StoreMismatchError",
    "StoreDamagedError",
    "StoreBusyError",
    "StoreWarning",
    "open_results",
    "study_of",
    "export_netcdf",
    "export_csv",
    "parameter_groups",
    "STATUS_PENDING",
    "STATUS_DONE",
    "STATUS_FAILED",
    "STATUS_SCREENED",
]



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



# ----------------------------------------------------------------------------
# The store of a run

# The statuses whose cases are checked on every read, and not run again.
_CHECKED = (STATUS_DONE, STATUS_SCREENED)


class ResultStore:
    """A study's Zarr store; this process is its only writer while it holds
    :meth:`lock`."""

    def __init__(self, path, study: Study, identity: Optional[tuple] = None):
        self.path = Path(path)
        self.study = study
        self._identity = identity
        self._group = None
        self._status: Optional[np.ndarray] = None  # checked, while locked
        self._checksummed: Optional[bool] = None
        self._variables: Optional[list] = None  # the case variables it holds
        self._fingerprint: Optional[str] = None  # cached: it may read a profile file

    @classmethod
    def open(cls, path, study: Study, overwrite: bool = False) -> "ResultStore":
        """Create the store for `study`, or reopen it to resume.

        Refuses (StoreMismatchError) a store made by a different study: the
        SHA-256 fingerprints of the canonical forms differ; and a damaged one
        (StoreDamagedError) whose metadata cannot be read. overwrite=True deletes
        such a store (or any folder at `path`) and starts afresh, unless a live
        run holds it (StoreBusyError). If another run creates the store at the
        same moment, its store is reopened (and refused if of another study).
        """
        path = Path(path)
        _remove_leftovers(path)
        for _ in range(3):
            if path.exists():
                store = cls._reopen(path, study, overwrite)
                if store is not None:
                    return store
            try:
                identity = cls._create(path, study)
            except _LostCreationRace:
                overwrite = False  # never delete the store another run just made
                continue
            return cls(path, study, identity)
        raise StoreBusyError(f"{path} keeps being created and deleted by other runs; "
                             "run again when they are done")

    @classmethod
    def _reopen(cls, path: Path, study: Study, overwrite: bool):
        """The store at `path` if it holds `study`; None once deleted (overwrite)."""
        try:
            attrs = _consolidated(path)[".zattrs"]
        except StoreMismatchError:
            if not overwrite:
                raise
            _delete_store(path)
            return None
        fingerprint = attrs.get("study_fingerprint")
        if fingerprint == study.fingerprint():
            _checksummed(path, attrs)
            return cls(path, study, _identity(attrs))
        if not overwrite:
            canonical = attrs.get("study_canonical", "{}")
            changes = _changes(json.loads(canonical), study.canonical())
            listed = "\n  ".join(changes) if changes else "(unknown)"
            raise StoreMismatchError(
                f"{path} holds the results of a different study (fingerprint "
                f"{str(fingerprint)[:12]}, this study {study.fingerprint()[:12]}); "
                f"changed:\n  {listed}\nUse a new store path, or delete {path} "
                "to start over."
            )
        _delete_store(path)
        return None

    @staticmethod
    def _create(path: Path, study: Study) -> tuple:
        path.parent.mkdir(parents=True, exist_ok=True)
        store_id = uuid.uuid4().hex
        temporary = path.with_name(f".{path.name}.{store_id}.creating")
        # Held while the folder exists, so that the next run can tell a creation
        # in progress from the leftover of a killed one.
        marker = _FileLock.acquire(temporary.with_name(temporary.name + ".lock"),
                                   temporary)
        try:
            ds = _empty_dataset(study, store_id)
            ds.to_zarr(temporary, mode="w-", encoding=_chunks(ds), consolidated=True,
                       **_FORMAT_2)
            try:
                os.rename(temporary, path)
            except OSError as error:
                if error.errno in (errno.ENOTEMPTY, errno.EEXIST):
                    raise _LostCreationRace from None
                raise
            return _identity(ds.attrs)
        finally:
            if temporary.exists():
                shutil.rmtree(temporary, ignore_errors=True)
            marker.release()

    def _clean_partial_files(self) -> None:
        # Temporary chunk files of writes cut short by a kill (zarr's atomic write);
        # only under the lock: those of a live run are its writes in progress.
        for partial in self.path.rglob("*.partial"):
            partial.unlink(missing_ok=True)

    @property
    def group(self):
        if self._group is None:
            self._group = zarr.open_group(str(self.path), mode="r+", **_FORMAT_2)
        return self._group

    def _layout(self) -> Tuple[_Layout, dict]:
        metadata = _consolidated(self.path)
        attrs = metadata[".zattrs"]
        self._checksummed = _checksummed(self.path, attrs)
        layout = _Layout(self.path, metadata)
        if self._checksummed:  # in the order of the checksums
            self._variables = layout.attrs["checksum"]["variables"].split()
        else:
            self._variables = list(_case_dtypes(1))
        return layout, attrs

    def _inspect(self):
        """Read the store back: (the status with every damaged finished case
        pending, the damage, the status as stored, the root attributes)."""
        layout, attrs = self._layout()
        values, damage = _read_arrays(self.group, layout)
        undecodable = {item.file for item in damage}  # their fill values fail too
        damage += [item for item in _check_values(values, layout, attrs)
                   if item.file not in undecodable]
        stored = values.get("status")
        if stored is None:
            raise StoreDamagedError(f"{self.path} is damaged:\n{_listed(damage)}")
        status = stored.copy()
        for item in damage:
            if item.case is not None and status[item.case] in _CHECKED:
                status[item.case] = STATUS_PENDING
        return status, damage, stored, attrs

    def _verify_for_resume(self) -> None:
        """Check every finished case before a run resumes: a damaged one is set
        back to pending (and so recomputed), damaged coordinates are rewritten
        from the study; the user is told (StoreWarning). Other damage (an
        array's metadata lost) is refused: StoreDamagedError."""
        status, damage, stored, attrs = self._inspect()
        coordinates = _coordinates(self.study)
        in_store = [item for item in damage if item.case is None]
        lost = [item for item in in_store if item.file.split("/")[0] not in coordinates]
        if lost:
            raise StoreDamagedError(f"{self.path} is damaged:\n{_listed(lost)}\n"
                                    "Restore the store from a copy, or start over "
                                    "(--overwrite or a new path).")
        group = self.group
        repaired = sorted({item.file.split("/")[0] for item in in_store})
        for name in repaired:
            group[name][...] = coordinates[name][1]
        # A case seen done, or whose status cannot be read: set back to pending
        # in the store too, so that no reader takes it for a result meanwhile.
        recomputed = [item for item in damage if item.case is not None and (
            stored[item.case] in _CHECKED or item.file.startswith("status/"))]
        for case in sorted({item.case for item in recomputed}):
            group["status"][case] = STATUS_PENDING
        self._status = status
        if recomputed:
            cases = len({item.case for item in recomputed})
            warnings.warn(StoreWarning(
                f"{self.path}: {cases} finished case(s) failed verification and are "
                f"recomputed:\n{_listed(recomputed)}"), stacklevel=4)
        if repaired:
            warnings.warn(StoreWarning(
                f"{self.path}: the coordinate(s) {', '.join(repaired)} were damaged "
                "and are rewritten from the study"), stacklevel=4)
        note = _format_note(self.path, attrs)
        if note is not None:
            warnings.warn(StoreWarning(note), stacklevel=4)
        from . import __version__

        created_by = attrs.get("viscorough_version")
        if created_by != __version__ and np.any(status == STATUS_DONE):
            # The fingerprint covers every setting, not the code that ran them.
            warnings.warn(StoreWarning(
                f"{self.path} was created by viscorough {created_by}, and this is "
                f"{__version__}: its cases are resumed under the same settings, but "
                "those computed by the two versions differ wherever the solver "
                "changed between them"), stacklevel=4)

    def status(self) -> np.ndarray:
        """The status of every case; a finished case whose data fail the checks
        (module docstring, "Integrity") counts as pending."""
        if self._status is not None:
            return self._status.copy()
        return self._inspect()[0]

    def pending(self) -> list:
        """(point, realization) of the cases not finished (neither done nor
        screened), in the study's order."""
        status = self.status()
        return [(p, r) for p, r in self.study.cases() if status[p, r] not in _CHECKED]

    def _stored_values(self, case) -> Dict[str, np.ndarray]:
        """A CaseResult as the values its variables store, in their dtypes (those
        the store holds: an older format has fewer)."""
        n_eval = self.group["search_omega"].shape[-1]
        trace = np.full((2, n_eval), np.nan)
        count = min(n_eval, case.search_omega.size)
        trace[0, :count] = case.search_omega[:count]
        trace[1, :count] = case.search_work[:count]
        values = {"work": case.work, "cycles": case.cycles, "search_omega": trace[0],
                  "search_work": trace[1]}
        for name in _CASE_FIELDS:
            values[name] = getattr(case, name)
        if self._variables is None:
            self._layout()
        return {name: np.asarray(values[name]).astype(_CASE_DTYPES[name])
                for name in self._variables}

    def write(self, case) -> None:
        """Store a finished case (a CaseResult): its data, its checksums, and its
        status last."""
        group, p, r = self.group, case.point, case.realization
        values = self._stored_values(case)
        for name, value in values.items():
            group[name][p, r, ...] = value
        if self._checksummed:
            if self._fingerprint is None:
                self._fingerprint = self.study.fingerprint()
            group["checksum"][p, r, :] = [
                _case_checksum(self._fingerprint, name, p, r, values[name])
                for name in self._variables]
        group["status"][p, r] = STATUS_DONE
        if self._status is not None:
            self._status[p, r] = STATUS_DONE

    def read(self, point: int, realization: int) -> dict:
        """A stored case back, as the fields of a CaseResult (``CaseResult(**)``);
        the search trace without its unused (NaN) tail; a variable an older
        store format lacks (stiffness) as NaN."""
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
        flags = ("peak_at_edge", "search_converged")
        for name in _CASE_FIELDS:
            if name not in group:
                case[name] = float("nan")
                continue
            value = group[name][p, r].item()  # a Python int or float
            case[name] = bool(value) if name in flags else value
        return case

    def write_screened(self, point: int, realization: int, stiffness: float) -> None:
        """Store a case the screening does not simulate (:mod:`viscorough.
        screening`): its k~, every other variable its fill value (so that no
        earlier data of the case remain), the checksums, and the status
        STATUS_SCREENED last."""
        if self._variables is None:
            self._layout()
        if "stiffness" not in self._variables:
            raise StoreMismatchError(f"{self.path} (store format < 3) cannot hold "
                                     "screened cases: it has no stiffness")
        group, p, r = self.group, int(point), int(realization)
        values = {}
        for name in self._variables:
            shape = group[name].shape[2:]
            fill = np.nan if _CASE_DTYPES[name] == "f8" else 0
            values[name] = np.full(shape, fill, _CASE_DTYPES[name])
        values["stiffness"] = np.asarray(float(stiffness), "f8")
        for name, value in values.items():
            group[name][p, r, ...] = value
        if self._fingerprint is None:
            self._fingerprint = self.study.fingerprint()
        group["checksum"][p, r, :] = [
            _case_checksum(self._fingerprint, name, p, r, values[name])
            for name in self._variables]
        group["status"][p, r] = STATUS_SCREENED
        if self._status is not None:
            self._status[p, r] = STATUS_SCREENED

    def write_failure(self, point: int, realization: int) -> None:
        self.group["status"][point, realization] = STATUS_FAILED
        if self._status is not None:
            self._status[point, realization] = STATUS_FAILED

    def dataset(self) -> xr.Dataset:
        return _load(self.path, note=False)

    @contextlib.contextmanager
    def lock(self):
        """Hold the store for this process while it writes, and check it first.

        A second live run on it is refused (StoreBusyError); the lock of a
        process that died (kill -9) is taken over. Refused too (StoreBusyError):
        a store another run replaced after this one opened it (the study and
        store_id differ from those opened). Then every finished case is checked
        (:meth:`_verify_for_resume`).
        """
        try:
            held = _FileLock.acquire(self.path / _LOCK, self.path)
        except (FileNotFoundError, NotADirectoryError):
            raise StoreBusyError(f"{self.path} was removed (by another run with "
                                 "--overwrite?) while this run opened it; run "
                                 "again") from None
        try:
            attrs = _consolidated(self.path)[".zattrs"]
            if attrs.get("study_fingerprint") != self.study.fingerprint() or (
                    self._identity is not None and _identity(attrs) != self._identity):
                raise StoreBusyError(
                    f"{self.path} was replaced by another run (with --overwrite) "
                    "after this run opened it; nothing was written. Run again to "
                    "see what the store now holds.")
            self._identity, self._group = _identity(attrs), None
            self._clean_partial_files()
            self._verify_for_resume()
            yield self
        finally:
            self._status = None
            held.release()


# ----------------------------------------------------------------------------
# Reading and exporting


def open_results(path) -> xr.Dataset:
    """The results in memory (consolidated metadata, no Dask), once every file
    and every finished case is checked (module docstring, "Integrity"):
    StoreDamagedError names each damaged case and file."""
    return _load(Path(path), note=True)


def _load(path: Path, note: bool) -> xr.Dataset:
    metadata = _consolidated(path)
    attrs = metadata[".zattrs"]
    _checksummed(path, attrs)  # refuses a format newer than this version reads
    layout = _Layout(path, metadata)
    try:
        with xr.open_zarr(path, consolidated=True, chunks=None) as lazy:
            # Read once (xarray keeps what it read): the data checked are the
            # data returned, status first.
            values = {name: lazy.variables[name].values for name in layout.names()
                      if name in lazy.variables}
            ds = lazy.load()
    except Exception as error:  # noqa: BLE001 - a file that does not decode
        group = zarr.open_group(str(path), mode="r", **_FORMAT_2)
        damage = _read_arrays(group, layout)[1]
        raise StoreDamagedError(_damaged(path, damage) if damage else
                                f"{path} is damaged: it cannot be read "
                                f"({type(error).__name__}: {error})") from None
    damage = _check_values(values, layout, attrs)
    if damage:
        raise StoreDamagedError(_damaged(path, damage))
    for name, (_, variable_attrs) in _CASE_FIELDS.items():
        if name not in ds:  # an older format (module docstring): NaN, noted
            ds[name] = (("point", "realization"),
                        np.full((ds.sizes["point"], ds.sizes["realization"]), np.nan),
                        {**variable_attrs, "comment": "not stored (store format "
                         f"{int(attrs.get('store_format', 1))})"})
    note_text = _format_note(path, attrs)
    if note and note_text is not None:
        warnings.warn(StoreWarning(note_text), stacklevel=3)
    return ds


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
    repeated on each of its rows. The search trace and the checksums are left
    out (netCDF has them).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    ds = _as_dataset(results)
    others = [dim for dim in ds.dims if dim not in ("point", "realization", "omega")]
    table = ds.drop_dims(others).to_dataframe()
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
