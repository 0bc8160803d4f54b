"""Checks of a results store read back: its metadata, every file, every
finished case.

Every read (a resumed run, figures, export) checks every finished case: each
file decodes, each checksum matches (:mod:`viscorough.store_layout`,
"Checksums"), and W~, cycles, lambda (and W~_max, Omega_max when searched) are
finite. What is wrong is a :class:`_Damage`: the file, why, and its case;
:mod:`viscorough.store` decides what follows (recompute, or refuse). Stores of
format 1 (no checksums) get the checks that do not need a checksum (files that
decode, finite values).

The consolidated metadata are read here too (:func:`_consolidated`), refusing
what is no store or of a format this version cannot read, and with them what
tells a store from another made at the same path (:func:`_identity`).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from .store_errors import StoreDamagedError, StoreMismatchError
from .store_layout import (_FINITE, _FINITE_SEARCHED, STATUS_DONE, STATUS_SCREENED,
                           STORE_FORMAT, _case_checksum, _coordinate_sha256)

__all__: List[str] = []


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
        for status in (STATUS_DONE, STATUS_SCREENED):
            for point, realization in zip(*np.nonzero(values["status"] == status)):
                damage += _case_damage(values, layout, attrs, int(point),
                                       int(realization),
                                       screened=status == STATUS_SCREENED)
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
                 point: int, realization: int, screened: bool = False) -> List[_Damage]:
    """What is wrong with a finished case: a variable whose checksum differs,
    or a result that must be a number and is not (whatever its checksum). A
    screened case has only its k~ to be a number."""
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
    for name in ("stiffness",) if screened else _FINITE + searched + ("cycles",):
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


def _format_note(path: Path, attrs: dict) -> Optional[str]:
    """What a store of an older format lacks, for a note; None for this format."""
    store_format = int(attrs.get("store_format", 1))
    if store_format >= STORE_FORMAT:
        return None
    stiffness = ("it has no contact stiffness k~ (read as NaN; a resumed run "
                 "stores its cases without it)")
    if store_format >= 2:
        return (f"{path} was written by viscorough {attrs.get('viscorough_version')} "
                f"in store format {store_format}: {stiffness}")
    searched = ", W~_max, Omega_max" if attrs.get("input_search_enabled", 1) else ""
    return (f"{path} was written by viscorough {attrs.get('viscorough_version')} in "
            "store format 1, without per-case checksums: its finished cases are "
            "checked only for files that do not decode and for missing or non-finite "
            f"W~, cycles, lambda{searched}; and {stiffness}")


def _identity(attrs: dict) -> tuple:
    """What tells this store from another made at the same path."""
    return attrs.get("store_id"), attrs.get("created")


def _damaged(path: Path, damage: Sequence[_Damage]) -> str:
    cases = {item.case for item in damage if item.case is not None}
    what = f"{len(cases)} case(s) and " if cases else ""
    return (f"{path} is damaged: {what}{len(damage)} file(s) do not hold what was "
            f"written:\n{_listed(damage)}\nRun the study on this store again "
            f"(viscorough run STUDY -o {path}; the study is in the store's study_toml "
            "attribute) to recompute the damaged cases, or restore it from a copy.")
