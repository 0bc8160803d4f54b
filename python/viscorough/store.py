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
checksum           point, realization, case_variable  see "Integrity"
status             point, realization                 0 pending, 1 done, -1 failed
=================  =================================  ==========================

Every array is chunked one case per chunk, so that a case is written by
replacing whole chunk files; Zarr's local store writes each file to a
temporary name and renames it, so a chunk is either old or new, never half
written. A case's data are written first, then its checksums, and its
``status`` last: a kill -9 at any moment loses at most the cases whose status
was not yet written (those in flight), and a resumed run recomputes exactly the
cases with status != 1.

Integrity (store format 2). ``checksum[p, r, i]`` holds the first 8 bytes
(little-endian, signed) of the SHA-256 of the study fingerprint, the variable's
name, p and r, and the little-endian bytes of the case's values of the i-th
variable of ``checksum.attrs["variables"]`` (every NaN hashed as the same NaN:
Zarr does not store a chunk that holds only its fill value). The coordinates'
SHA-256 are attributes of ``checksum``. Every read (a resumed run, figures,
export) checks every finished case: each file decodes, each checksum matches,
and W~, cycles, lambda (and W~_max, Omega_max when searched) are finite. A
resumed run recomputes the damaged cases (and rewrites damaged coordinates from
the study), and says which; figures and export refuse the store (:class:`StoreDamagedError`), naming the case and the file.
Stores of format 1 (no checksums) are still read, with a note
(:class:`StoreWarning`): their results cost compute time, and the checks that
do not need a checksum (files that decode, finite values) still apply.

One writer at a time. A run holds ``viscorough.lock`` in the store with an
exclusive ``flock`` while it writes (the kernel releases it when the process
dies, so a killed run's store is taken over at once and two runs never both
take it over); ``overwrite`` takes the same lock before it moves the old store
away, so a live run's store is never deleted; and taking the lock checks that
the store is still the one opened (``store_id``), so a run never writes into a
store another run has just put in its place.

The metadata are written once, when the store is created (in a temporary
folder ``.NAME.<id>.creating``, held by the lock file beside it, then renamed
into place), as Zarr format 2 with consolidated metadata (``.zmetadata``),
which xarray reads in one request. Format 2 because consolidated metadata is
not yet part of the Zarr format 3 specification. A temporary folder whose
creator was killed is removed by the next run on the store.

The root attributes record the study (``study_toml``, its canonical JSON and
``study_fingerprint``), the seed rule, viscorough's version, the creation
time and ``store_id``, plus every input flattened to ``<section>_<key>``
numbers and strings (netCDF-compatible).
"""

from __future__ import annotations

import contextlib
import datetime
import errno
import glob
import hashlib
import json
import os
import shutil
import socket
import uuid
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np
import xarray as xr
import zarr

from .study import SEED_RULE, Study

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None
    import msvcrt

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
]

STORE_FORMAT = 2  # 1: no checksums, no store_id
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
# Every variable a case writes (checksummed, in this order), with its stored dtype.
_CASE_DTYPES = {"work": "f8", "cycles": "i4", "search_omega": "f8",
                "search_work": "f8",
                **{name: dtype for name, (dtype, _) in _CASE_FIELDS.items()}}
# What a finished case must hold, whatever its checksum says (a NaN W~ is no result).
_FINITE = ("work", "wavelength")
_FINITE_SEARCHED = ("work_max", "omega_max")
_CHECKSUM_DIM = "case_variable"


class StoreMismatchError(ValueError):
    """The store holds the results of a different study (or is no store)."""


class StoreDamagedError(StoreMismatchError):
    """Files of the store were lost or changed after they were written: its data
    cannot be trusted. The message names each case and file."""


class StoreBusyError(RuntimeError):
    """Another live process is running a study on this store (or replaced it)."""


class StoreWarning(UserWarning):
    """A note on a store read or resumed: damaged cases recomputed, a store
    written before the checksums."""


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


def _coordinates(study: Study) -> Dict[str, tuple]:
    """{name: (dim, values, attrs)} of the coordinates: what the study sets."""
    points = study.points()
    n_eval = study.search.max_evaluations + len(study.omega)
    return {
        "point": ("point", np.arange(len(points)), {"long_name": "parameter point"}),
        "h_rms": ("point", np.array([p.h_rms for p in points], float),
                  {"long_name": "rms height", "units": "m"}),
        "m2": ("point", np.array([p.m2 for p in points], float),
               {"long_name": "mean square slope", "units": "1"}),
        "hurst": ("point", np.array([p.hurst for p in points], float),
                  {"long_name": "Hurst exponent H", "units": "1"}),
        "realization": ("realization", np.arange(study.realizations),
                        {"long_name": "profile realization"}),
        "seed": ("realization",
                 np.array([study.seed_of(r) for r in range(study.realizations)]),
                 {"long_name": "profile seed", "rule": SEED_RULE}),
        "omega": ("omega", np.asarray(study.omega, float),
                  {"long_name": "Omega = omega tau", "units": "1"}),
        "evaluation": ("evaluation", np.arange(n_eval), {}),
    }


def _empty_dataset(study: Study, store_id: str) -> xr.Dataset:
    coords = _coordinates(study)
    n_points, n_real = len(coords["point"][1]), study.realizations
    n_omega, n_eval = len(study.omega), len(coords["evaluation"][1])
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
    checksum_attrs = {
        "long_name": "first 8 bytes of the SHA-256 of each case variable (see "
                     "viscorough.store)", "variables": " ".join(_CASE_DTYPES)}
    checksum_attrs.update({f"sha256_{name}": _coordinate_sha256(values)
                           for name, (_, values, _) in coords.items()})
    data["checksum"] = (case_dims + (_CHECKSUM_DIM,),
                        np.zeros((n_points, n_real, len(_CASE_DTYPES)), "i8"),
                        checksum_attrs)
    from . import __version__

    attrs = {
        "title": f"viscorough study {study.name}",
        "description": study.description,
        "store_format": STORE_FORMAT,
        "store_id": store_id,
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


# ----------------------------------------------------------------------------
# Checksums and checks


def _canonical_bytes(values) -> bytes:
    data = np.asarray(values)
    if data.dtype.kind == "f":
        data = np.where(np.isnan(data), np.nan, data)
    return np.ascontiguousarray(data, dtype=data.dtype.newbyteorder("<")).tobytes()


def _case_checksum(fingerprint: str, name: str, point: int, realization: int,
                   values) -> int:
    """The checksum of one variable of one case (module docstring, "Integrity");
    the fingerprint, name and case are hashed too, so that data of another
    study, variable or case do not pass for this one."""
    digest = hashlib.sha256(f"{fingerprint}/{name}/{point}/{realization}/".encode())
    digest.update(_canonical_bytes(values))
    return int.from_bytes(digest.digest()[:8], "little", signed=True)


def _coordinate_sha256(values) -> str:
    return hashlib.sha256(_canonical_bytes(values)).hexdigest()


@dataclass(frozen=True)
class _Damage:
    """A file of the store that does not hold what was written to it."""

    file: str  # relative to the store, e.g. "work/0.1.0"
    reason: str  # "is missing", "cannot be decoded (...)", ...
    case: Optional[Tuple[int, int]] = None  # (point, realization) of a case file

    def __str__(self) -> str:
        where = "" if self.case is None else \
            f"point {self.case[0]}, realization {self.case[1]}: "
        return f"{where}{self.file} {self.reason}"


def _listed(damage: Sequence[_Damage], limit: int = 10) -> str:
    lines = [f"  {item}" for item in damage[:limit]]
    if len(damage) > limit:
        lines.append(f"  ... and {len(damage) - limit} more")
    return "\n".join(lines)


class _Layout:
    """Where each array's chunks are, from the consolidated metadata."""

    def __init__(self, path: Path, metadata: dict):
        self.path = path
        self.arrays = {key[:-len("/.zarray")]: value for key, value in metadata.items()
                       if key.endswith("/.zarray")}
        self.attrs = {key[:-len("/.zattrs")]: value for key, value in metadata.items()
                      if key.endswith("/.zattrs")}

    def names(self) -> List[str]:
        """Every array, status first: a case seen done has all its data written
        (data before status), even while a run writes other cases."""
        return sorted(self.arrays, key=lambda name: name != "status")

    def chunk_file(self, name: str, block: Sequence[int]) -> str:
        separator = self.arrays[name].get("dimension_separator") or "."
        return f"{name}/{separator.join(map(str, block))}"

    def case_file(self, name: str, point: int, realization: int) -> str:
        ndim = len(self.arrays[name]["shape"])
        return self.chunk_file(name, (point, realization) + (0,) * (ndim - 2))

    def is_case_array(self, name: str) -> bool:
        dims = self.attrs.get(name, {}).get("_ARRAY_DIMENSIONS", [])
        return list(dims[:2]) == ["point", "realization"]

    def exists(self, file: str) -> bool:
        return (self.path / file).is_file()


def _read_arrays(group, layout: _Layout) -> Tuple[Dict[str, np.ndarray], List[_Damage]]:
    """Every array of the store in memory, chunk by chunk where a chunk does not
    decode (it is then its fill value, and named in the damage)."""
    values, damage = {}, []
    for name in layout.names():
        try:
            array = group[name]
        except KeyError:
            damage.append(_Damage(f"{name}/.zarray", "is missing"))
            continue
        try:
            values[name] = np.asarray(array[...])
            continue
        except Exception:  # noqa: BLE001 - any undecodable chunk: found below
            pass
        fill = np.nan if array.dtype.kind == "f" else 0
        data = np.full(array.shape, fill, array.dtype)
        for block in np.ndindex(*array.cdata_shape):
            selection = tuple(slice(index * size, (index + 1) * size)
                              for index, size in zip(block, array.chunks))
            try:
                data[selection] = array[selection]
            except Exception as error:  # noqa: BLE001 - named in the damage
                case = tuple(block[:2]) if layout.is_case_array(name) else None
                damage.append(_Damage(layout.chunk_file(name, block),
                                      f"cannot be decoded ({type(error).__name__}: "
                                      f"{error})", case))
        values[name] = data
    return values, damage


def _check_values(values: Dict[str, np.ndarray], layout: _Layout,
                  attrs: dict) -> List[_Damage]:
    """The damage in data read back: coordinates that differ from those written,
    finished cases that fail :func:`_case_damage`."""
    damage = _coordinate_damage(values, layout)
    if "status" in values:
        for point, realization in zip(*np.nonzero(values["status"] == STATUS_DONE)):
            damage += _case_damage(values, layout, attrs, int(point), int(realization))
    return damage


def _coordinate_damage(values: Dict[str, np.ndarray], layout: _Layout) -> List[_Damage]:
    checksum_attrs = layout.attrs.get("checksum")
    damage = []
    for name in layout.names():
        if name not in values:
            continue
        if checksum_attrs is not None:
            recorded = checksum_attrs.get(f"sha256_{name}")
            bad = recorded is not None and _coordinate_sha256(values[name]) != recorded
        else:  # format 1: no checksums; these at least must be numbers
            bad = name in ("omega", "h_rms", "m2") and \
                not np.all(np.isfinite(values[name]))
        if bad:
            shape, chunks = layout.arrays[name]["shape"], layout.arrays[name]["chunks"]
            files = [layout.chunk_file(name, (index,))
                     for index in range(-(-shape[0] // chunks[0]))]
            missing = [file for file in files if not layout.exists(file)]
            damage += [_Damage(file, "is missing") for file in missing] or [
                _Damage(file, "does not hold the values written") for file in files]
    return damage


def _case_damage(values: Dict[str, np.ndarray], layout: _Layout, attrs: dict,
                 point: int, realization: int) -> List[_Damage]:
    """What is wrong with a finished case: a variable whose checksum differs,
    or a result that must be a number and is not (whatever its checksum)."""
    found = {}  # file -> reason, one per file
    checksum = values.get("checksum")
    if checksum is not None:
        names = layout.attrs["checksum"]["variables"].split()
        differ = [name for index, name in enumerate(names) if name in values and
                  _case_checksum(attrs["study_fingerprint"], name, point, realization,
                                 values[name][point, realization])
                  != checksum[point, realization, index]]
        if len(differ) == len(names):  # the checksums themselves, rather
            found[layout.case_file("checksum", point, realization)] = \
                "does not match any of the case's data"
        for name in differ if len(differ) < len(names) else ():
            found[layout.case_file(name, point, realization)] = \
                "does not match its checksum (changed after it was written)"
    searched = _FINITE_SEARCHED if attrs.get("input_search_enabled", 1) else ()
    for name in _FINITE + searched + ("cycles",):
        if name not in values:
            continue  # the whole array is gone: named by _read_arrays
        value = values[name][point, realization]
        if name == "cycles" and np.any(value < 1):
            reason = "holds cycles < 1"
        elif name != "cycles" and not np.all(np.isfinite(value)):
            reason = "holds non-finite values"
        else:
            continue
        found.setdefault(layout.case_file(name, point, realization), reason)
    # A file that is gone says so, whichever check found it.
    return [_Damage(file, reason if layout.exists(file) else "is missing",
                    (point, realization)) for file, reason in found.items()]


def _consolidated(path: Path) -> dict:
    """The store's consolidated metadata (``.zmetadata``: every array's and
    group's metadata, the root attributes under ".zattrs")."""
    if not path.exists():
        raise StoreMismatchError(f"{path}: no results store there")
    if not path.is_dir():
        raise StoreMismatchError(f"{path} exists but is not a viscorough results "
                                 "store (it is a file); choose another path")
    file = path / ".zmetadata"
    if not file.is_file():
        if (path / ".zgroup").is_file() or (path / ".zattrs").is_file():
            raise StoreDamagedError(
                f"{path} is damaged: its consolidated metadata {file} are missing. "
                "If nothing else was lost, rebuild them with python3 -c \"import "
                f"zarr; zarr.consolidate_metadata('{path}', zarr_format=2)\" (the "
                "cases are verified when the store is next read); otherwise restore "
                "the store from a copy, or start over (--overwrite or a new path).")
        raise StoreMismatchError(f"{path} exists but is not a viscorough results "
                                 f"store (it has no {file.name}); choose another path")
    try:
        metadata = json.loads(file.read_text())["metadata"]
        attrs = metadata[".zattrs"]
    except (OSError, UnicodeDecodeError, ValueError, KeyError, TypeError) as error:
        raise StoreDamagedError(f"{path} is damaged: {file} cannot be read "
                                f"({type(error).__name__}: {error}); restore the store "
                                "from a copy, or start over (--overwrite or a new "
                                "path)") from None
    if not isinstance(attrs, dict) or "study_fingerprint" not in attrs:
        raise StoreMismatchError(f"{path} exists but is not a viscorough results "
                                 "store (no study in its attributes); choose another "
                                 "path")
    return metadata


def _checksummed(path: Path, attrs: dict) -> bool:
    """Whether the store has checksums; refuses a format this version cannot read."""
    store_format = int(attrs.get("store_format", 1))
    if store_format > STORE_FORMAT:
        from . import __version__

        raise StoreMismatchError(
            f"{path} was written by viscorough {attrs.get('viscorough_version')} in "
            f"store format {store_format}; this viscorough ({__version__}) reads "
            f"formats up to {STORE_FORMAT}: upgrade viscorough to read it")
    return store_format >= 2


def _legacy_note(path: Path, attrs: dict) -> str:
    searched = ", W~_max, Omega_max" if attrs.get("input_search_enabled", 1) else ""
    return (f"{path} was written by viscorough {attrs.get('viscorough_version')} in "
            "store format 1, without per-case checksums: its finished cases are "
            "checked only for files that do not decode and for missing or non-finite "
            f"W~, cycles, lambda{searched}")


def _identity(attrs: dict) -> tuple:
    """What tells this store from another made at the same path."""
    return attrs.get("store_id"), attrs.get("created")


# ----------------------------------------------------------------------------
# Locks


def _try_lock(descriptor: int, file: Path) -> bool:
    """Take the lock if no one holds it; False if someone does."""
    try:
        if fcntl is not None:
            fcntl.flock(descriptor, fcntl.LOCK_EX | fcntl.LOCK_NB)
        else:  # pragma: no cover - Windows
            msvcrt.locking(descriptor, msvcrt.LK_NBLCK, 1)
    except (BlockingIOError, PermissionError):
        return False
    except OSError as error:
        os.close(descriptor)
        raise StoreBusyError(f"cannot lock {file} ({error}): its file system does "
                             "not support file locks; put the store on one that "
                             "does (a local disk)") from None
    return True


class _FileLock:
    """An exclusive lock on a file (flock): held until release() or the death
    of this process (kill -9 included: the kernel drops it). The file names
    its holder, for the message of whoever is refused."""

    def __init__(self, file: Path, descriptor: int):
        self.file = file
        self._descriptor: Optional[int] = descriptor

    @classmethod
    def acquire(cls, file: Path, what) -> "_FileLock":
        """Raises StoreBusyError if a live process holds it, FileNotFoundError if
        its folder is gone."""
        while True:
            descriptor = os.open(file, os.O_RDWR | os.O_CREAT, 0o644)
            if not _try_lock(descriptor, file):
                os.lseek(descriptor, 0, os.SEEK_SET)
                holder = os.read(descriptor, 256).decode(errors="replace").split()
                os.close(descriptor)
                who = f"process {' on '.join(holder[:2])}" if holder else \
                    "another process"  # it has not yet written its name
                raise StoreBusyError(f"{what} is in use by {who}; wait for it to "
                                     "finish")
            try:
                same = os.path.samestat(os.stat(file), os.fstat(descriptor))
            except FileNotFoundError:
                same = False
            if same:
                break
            # Its last holder removed it while this process opened it: the file
            # now at that name (if any) is the lock.
            os.close(descriptor)
        os.ftruncate(descriptor, 0)
        os.write(descriptor, f"{os.getpid()} {socket.gethostname()}\n".encode())
        return cls(file, descriptor)

    def release(self) -> None:
        if self._descriptor is None:
            return
        try:
            # Removed while still held, so that no one locks a file on its way out.
            if os.path.samestat(os.stat(self.file), os.fstat(self._descriptor)):
                os.unlink(self.file)
        except FileNotFoundError:
            pass
        finally:
            os.close(self._descriptor)
            self._descriptor = None


class _LostCreationRace(Exception):
    """Another run created the store first."""


def _remove_leftovers(path: Path) -> None:
    """Remove what runs killed while creating or deleting the store at `path`
    left beside it; a creation in progress holds its lock file and is kept."""
    if not path.parent.is_dir():
        return
    prefix = glob.escape(f".{path.name}.")
    for trash in path.parent.glob(prefix + "*.deleting"):
        shutil.rmtree(trash, ignore_errors=True)  # a deleted store on its way out
    markers = path.parent.glob(prefix + "*.creating.lock")
    leftovers = set(path.parent.glob(prefix + "*.creating")) | {
        marker.with_suffix("") for marker in markers}
    for temporary in sorted(leftovers):
        try:
            marker = _FileLock.acquire(temporary.with_name(temporary.name + ".lock"),
                                       temporary)
        except (StoreBusyError, OSError):
            continue  # its run is creating the store now
        try:
            shutil.rmtree(temporary, ignore_errors=True)
        finally:
            marker.release()


def _delete_store(path: Path) -> None:
    """Delete the folder at `path` (overwrite), unless a live run holds it."""
    if not path.is_dir():
        path.unlink()
        return
    try:
        held = _FileLock.acquire(path / _LOCK, path)
    except FileNotFoundError:
        return  # already gone
    trash = path.with_name(f".{path.name}.{uuid.uuid4().hex}.deleting")
    try:
        os.rename(path, trash)  # at once: no run sees it half deleted
        held.file = trash / _LOCK
    finally:
        held.release()
    shutil.rmtree(trash, ignore_errors=True)


# ----------------------------------------------------------------------------
# The store of a run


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
        return _Layout(self.path, metadata), attrs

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
            if item.case is not None and status[item.case] == STATUS_DONE:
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
            stored[item.case] == STATUS_DONE or item.file.startswith("status/"))]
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
        if not self._checksummed:
            warnings.warn(StoreWarning(_legacy_note(self.path, attrs)), stacklevel=4)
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
        """(point, realization) of the cases not finished, in the study's order."""
        status = self.status()
        return [(p, r) for p, r in self.study.cases() if status[p, r] != STATUS_DONE]

    def _stored_values(self, case) -> Dict[str, np.ndarray]:
        """A CaseResult as the values its variables store, in their dtypes."""
        n_eval = self.group["search_omega"].shape[-1]
        trace = np.full((2, n_eval), np.nan)
        count = min(n_eval, case.search_omega.size)
        trace[0, :count] = case.search_omega[:count]
        trace[1, :count] = case.search_work[:count]
        values = {"work": case.work, "cycles": case.cycles, "search_omega": trace[0],
                  "search_work": trace[1]}
        for name in _CASE_FIELDS:
            values[name] = getattr(case, name)
        return {name: np.asarray(value).astype(_CASE_DTYPES[name])
                for name, value in values.items()}

    def write(self, case) -> None:
        """Store a finished case (a CaseResult): its data, its checksums, and its
        status last."""
        group, p, r = self.group, case.point, case.realization
        values = self._stored_values(case)
        for name, value in values.items():
            group[name][p, r, ...] = value
        if self._checksummed is None:
            self._layout()
        if self._checksummed:
            if self._fingerprint is None:
                self._fingerprint = self.study.fingerprint()
            group["checksum"][p, r, :] = [
                _case_checksum(self._fingerprint, name, p, r, values[name])
                for name in _CASE_DTYPES]
        group["status"][p, r] = STATUS_DONE
        if self._status is not None:
            self._status[p, r] = STATUS_DONE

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
        flags = ("peak_at_edge", "search_converged")
        for name in _CASE_FIELDS:
            value = group[name][p, r].item()  # a Python int or float
            case[name] = bool(value) if name in flags else value
        return case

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
    checksummed = _checksummed(path, attrs)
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
    if note and not checksummed:
        warnings.warn(StoreWarning(_legacy_note(path, attrs)), stacklevel=3)
    return ds


def _damaged(path: Path, damage: Sequence[_Damage]) -> str:
    cases = {item.case for item in damage if item.case is not None}
    what = f"{len(cases)} case(s) and " if cases else ""
    return (f"{path} is damaged: {what}{len(damage)} file(s) do not hold what was "
            f"written:\n{_listed(damage)}\nRun the study on this store again "
            f"(viscorough run STUDY -o {path}; the study is in the store's study_toml "
            "attribute) to recompute the damaged cases, or restore it from a copy.")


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
