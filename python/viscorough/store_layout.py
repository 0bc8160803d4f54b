"""The layout of a results store: its variables, their checksums, and the
empty store a study starts as (:mod:`viscorough.store` creates it and writes
into it).

Layout (dims ``point``, ``realization``, ``omega``, ``evaluation``):

=================  =================================  ==========================
variable           dims                               meaning
=================  =================================  ==========================
h_rms, m2, hurst   point                              the parameter point (coords)
seed               realization                        the profile seed (coord)
omega              omega                              Omega = omega tau (coord)
work               point, realization, omega          W~ = W/(E0 h_rms^2) (*)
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
stiffness          point, realization                 k~ = -(1/E) dP/ds at s0 (**)
checksum           point, realization, case_variable  see "Checksums"
status             point, realization                 0 pending, 1 done, -1 failed,
                                                      2 screened (***)
=================  =================================  ==========================

(*) On a surface (a [surface] study), W~ = w lambda/(E0 h_rms^2), w = W/(Lx Ly),
lambda = Lx (DESIGN.md section 10; :func:`viscorough.dimensionless`), and the
wavelength is Lx.

(**) The contact stiffness per unit modulus of the contact set at the law's
mean gap, :func:`viscorough.linear_response` (dimensionless; on a surface per
cell per unit lambda): the small-amplitude estimate W~ = pi k~ (E''/E0) ds~^2
(issue 16).

(***) A study with a [screen] section (:mod:`viscorough.screening`) stores the
cases it does not simulate as screened: their k~ (``stiffness``) and
checksums, every other variable its fill value; they are never results.

Store formats. 1: no checksums, no store_id. 2: per-case checksums. 3 (this
version): the case variable ``stiffness`` added (and checksummed). Stores of
formats 1 and 2 are still read: their ``stiffness`` is not stored, and reads
give it as NaN with a note (:func:`viscorough.store_integrity._format_note`);
a run resumed on them stores the cases it computes without k~.

Every array is chunked one case per chunk (:func:`_chunks`): a case is
written by replacing whole chunk files (:mod:`viscorough.store` says why).

Checksums (store format 2). ``checksum[p, r, i]`` holds the first 8 bytes
(little-endian, signed) of the SHA-256 of the study fingerprint, the variable's
name, p and r, and the little-endian bytes of the case's values of the i-th
variable of ``checksum.attrs["variables"]`` (every NaN hashed as the same NaN:
Zarr does not store a chunk that holds only its fill value). The coordinates'
SHA-256 are attributes of ``checksum``. Both are checked when the store is read
back (:mod:`viscorough.store_integrity`).

The metadata are written once, when the store is created, as Zarr format 2
with consolidated metadata (``.zmetadata``), which xarray reads in one request.
Format 2 because consolidated metadata is not yet part of the Zarr format 3
specification.

The root attributes record the study (``study_toml``, its canonical JSON and
``study_fingerprint``), the seed rule, viscorough's version, the creation
time and ``store_id``, plus every input flattened to ``<section>_<key>``
numbers and strings (netCDF-compatible).
"""

from __future__ import annotations

import datetime
import hashlib
import json
from typing import Dict

import numpy as np
import xarray as xr
import zarr

from .study import SEED_RULE, Study

__all__ = ["STATUS_DONE", "STATUS_FAILED", "STATUS_PENDING", "STATUS_SCREENED",
           "STORE_FORMAT"]

STORE_FORMAT = 3  # 1: no checksums, no store_id; 2: no stiffness (module docstring)
# zarr-python 3 writes both formats and needs to be told; 2 writes only format 2.
_FORMAT_2 = {"zarr_format": 2} if int(zarr.__version__.split(".")[0]) >= 3 else {}
STATUS_PENDING, STATUS_DONE, STATUS_FAILED, STATUS_SCREENED = 0, 1, -1, 2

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
    "stiffness": ("f8", {"long_name": "contact stiffness per unit modulus "
                                      "k~ = -(1/E) dP/ds at the mean gap s0 "
                                      "(viscorough.linear_response)", "units": "1"}),
}
# The case variables a store format added (absent from older stores).
_ADDED_IN = {"stiffness": 3}
# Every variable a case writes (checksummed, in this order), with its stored dtype.
_CASE_DTYPES = {"work": "f8", "cycles": "i4", "search_omega": "f8",
                "search_work": "f8",
                **{name: dtype for name, (dtype, _) in _CASE_FIELDS.items()}}
# What a finished case must hold, whatever its checksum says (a NaN W~ is no result).
_FINITE = ("work", "wavelength", "stiffness")
_FINITE_SEARCHED = ("work_max", "omega_max")
_CHECKSUM_DIM = "case_variable"


def _case_dtypes(store_format: int = STORE_FORMAT) -> Dict[str, str]:
    """The case variables a store of `store_format` holds, in checksum order."""
    return {name: dtype for name, dtype in _CASE_DTYPES.items()
            if _ADDED_IN.get(name, 1) <= store_format}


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


# What W~ is, by the study's geometry section (DESIGN.md sections 5 and 10).
_WORK_GROUP = {"profile": "W~ = W/(E0 h_rms^2)",
               "surface": "W~ = w lambda/(E0 h_rms^2), w = W/(Lx Ly), lambda = Lx"}


def _empty_dataset(study: Study, store_id: str,
                   store_format: int = STORE_FORMAT) -> xr.Dataset:
    """The store of `study` before any case. store_format = 2 makes the store
    the previous version made (its case variables only; the tests of reading
    old stores use it)."""
    coords = _coordinates(study)
    dtypes = _case_dtypes(store_format)
    work_group = _WORK_GROUP[study.geometry.SECTION]
    n_points, n_real = len(coords["point"][1]), study.realizations
    n_omega, n_eval = len(study.omega), len(coords["evaluation"][1])
    case_dims = ("point", "realization")
    data = {
        "work": (case_dims + ("omega",), np.full((n_points, n_real, n_omega), np.nan),
                 {"long_name": "dissipated work per cycle in the periodic steady "
                               f"state, {work_group}", "units": "1"}),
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
                   {"long_name": "case status", "flag_values": [0, 1, -1, 2],
                    "flag_meanings": "pending done failed screened", "units": "1"}),
    }
    for name, (dtype, attrs) in _CASE_FIELDS.items():
        if name not in dtypes:
            continue
        fill = np.nan if dtype == "f8" else 0
        data[name] = (case_dims, np.full((n_points, n_real), fill, dtype), attrs)
    checksum_attrs = {
        "long_name": "first 8 bytes of the SHA-256 of each case variable (see "
                     "viscorough.store)", "variables": " ".join(dtypes)}
    checksum_attrs.update({f"sha256_{name}": _coordinate_sha256(values)
                           for name, (_, values, _) in coords.items()})
    data["checksum"] = (case_dims + (_CHECKSUM_DIM,),
                        np.zeros((n_points, n_real, len(dtypes)), "i8"),
                        checksum_attrs)
    from . import __version__

    attrs = {
        "title": f"viscorough study {study.name}",
        "description": study.description,
        "store_format": int(store_format),
        "store_id": store_id,
        "study_toml": study.to_toml(),
        "study_canonical": json.dumps(study.canonical(), sort_keys=True),
        "study_fingerprint": study.fingerprint(),
        "seed_rule": SEED_RULE,
        "viscorough_version": __version__,
        "created": datetime.datetime.now(datetime.timezone.utc).isoformat(
            timespec="seconds"),
        "conventions": "DESIGN.md section 5: s~ = s/h_rms, Omega = omega tau, "
                       f"{work_group}, W per cycle = closed integral of P d(-s)"
                       + ("" if study.profile is not None else
                          " (per cell; section 10)"),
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



# ----------------------------------------------------------------------------
# Checksums


def _canonical_bytes(values) -> bytes:
    data = np.asarray(values)
    if data.dtype.kind == "f":
        data = np.where(np.isnan(data), np.nan, data)
    return np.ascontiguousarray(data, dtype=data.dtype.newbyteorder("<")).tobytes()


def _case_checksum(fingerprint: str, name: str, point: int, realization: int,
                   values) -> int:
    """The checksum of one variable of one case (module docstring, "Checksums");
    the fingerprint, name and case are hashed too, so that data of another
    study, variable or case do not pass for this one."""
    digest = hashlib.sha256(f"{fingerprint}/{name}/{point}/{realization}/".encode())
    digest.update(_canonical_bytes(values))
    return int.from_bytes(digest.digest()[:8], "little", signed=True)


def _coordinate_sha256(values) -> str:
    return hashlib.sha256(_canonical_bytes(values)).hexdigest()
