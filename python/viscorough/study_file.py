"""Study files: TOML in (the schema, unknown keys, the line of each key) and out.

:meth:`viscorough.study.Study.from_toml` and :meth:`~viscorough.study.Study.to_toml`
call these; the schema is in ``examples/paper_study.toml``.
"""

from __future__ import annotations

import dataclasses
import difflib
import json
import math
import os
import re
import sys
from pathlib import Path
from typing import Dict, Optional

import numpy as np

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python < 3.11
    import tomli as tomllib

from . import checks
from .study_sections import (GridSpec, LawSpec, MaterialSpec, ProfileSpec,
                             ScreenSpec, SearchSpec, SolverSpec, StudyError,
                             SurfaceSpec, keys_of)

__all__ = ["read_study", "write_study", "SECTIONS", "GEOMETRY_SECTIONS",
           "OPTIONAL_SECTIONS", "GEOMETRY_CHOICE"]

# The sections in file order, and what builds each.
SECTIONS = {
    "material": MaterialSpec,
    "profile": ProfileSpec,
    "surface": SurfaceSpec,
    "law": LawSpec,
    "grid": GridSpec,
    "search": SearchSpec,
    "solver": SolverSpec,
    "screen": ScreenSpec,
}
# The rough geometry: a study has exactly one of these sections.
GEOMETRY_SECTIONS = ("profile", "surface")
# Sections that a study has only when its file gives them (None otherwise).
OPTIONAL_SECTIONS = GEOMETRY_SECTIONS + ("screen",)
GEOMETRY_CHOICE = ("the [profile] section (a line profile on a half-plane: h_rms, "
                   "m2 and hurst, or a profile file) or the [surface] section (an "
                   "areal surface on a half-space: h_rms, m2 and hurst, or a surface "
                   "file with periodize)")
# Sections a study file must have, and what they hold; the others ([grid],
# [search], [solver]) have defaults that are numerical settings, not physics.
_REQUIRED_SECTIONS = {
    "material": "E0 with E_inf and tau, or E0 with creep_coefficients and times",
    "law": "s0 and ds",
}
_LABELS = ("name", "description", "realizations", "seed")
_TOP_KEYS = _LABELS + ("frequencies",)
_FREQUENCY_KEYS = ("omega", "start", "stop", "num", "spacing")
_SPACINGS = ("log", "linear")


def read_study(kind, text: str, source: str = "<study>", base_dir=None):
    """The study (of class `kind`, viscorough.study.Study) that TOML `text`
    describes; ``base_dir`` resolves a relative profile file. A StudyError
    names the source, the line and the key."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        match = re.search(r"at line (\d+)", str(error))
        raise StudyError(f"not valid TOML: {error}", source=source,
                         line=int(match.group(1)) if match else None) from None
    lines = _key_lines(text)
    try:
        study = kind(**_arguments(data, base_dir))
        if study.geometry.file is not None:
            # Read now, so that a missing or unusable file is named with
            # this study file and the line of its key.
            study.measured_geometry()
    except StudyError as error:
        raise error.located(None, _line_of(lines, error.key), source) from None
    return study


def write_study(data: Dict) -> str:
    """The TOML document of a study's nested data (Study.to_dict)."""
    lines = ["# viscorough study (SI units; s0, ds and Omega dimensionless)"]
    for key in _LABELS:
        lines.append(f"{key} = {_toml_value(data[key])}")
    for name in ("material", *GEOMETRY_SECTIONS, "law", "frequencies", "grid",
                 "search", "solver", "screen"):
        if name not in data:  # a geometry section or [screen] not given
            continue
        lines.append("")
        lines.append(f"[{name}]")
        for key, value in data[name].items():
            lines.append(f"{key} = {_toml_value(value)}")
    return "\n".join(lines) + "\n"


def _unknown(key: str, allowed) -> StudyError:
    name = key.rsplit(".", 1)[-1]
    close = difflib.get_close_matches(name, list(allowed), n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    return StudyError(f"unknown key{hint}; allowed: {', '.join(allowed)}", key)


def _arguments(data: dict, base_dir) -> dict:
    """Study's keyword arguments from the parsed file: every section built."""
    allowed = list(_TOP_KEYS) + list(SECTIONS)
    for key in data:
        if key not in allowed:
            raise _unknown(key, allowed)
    sections = {}
    for name, kind in SECTIONS.items():
        if name == GEOMETRY_SECTIONS[0]:
            _check_geometry_sections(data)
        if name in OPTIONAL_SECTIONS and name not in data:
            continue
        if name in _REQUIRED_SECTIONS and name not in data:
            raise StudyError(f"missing: the [{name}] section "
                             f"({_REQUIRED_SECTIONS[name]}); the physics has no "
                             "defaults", name)
        values = data.get(name, {})
        if not isinstance(values, dict):
            raise StudyError("must be a table ([" + name + "])", name)
        names = [item.name for item in dataclasses.fields(kind)]
        for key in values:
            if key not in names:
                raise _unknown(f"{name}.{key}", names)
        if name in GEOMETRY_SECTIONS and isinstance(values.get("file"), str) \
                and base_dir:
            file = Path(values["file"]).expanduser()
            if not file.is_absolute():
                file = Path(base_dir) / file
            values = dict(values, file=os.path.abspath(file))
        sections[name] = kind(**values)
    labels = {key: data[key] for key in _LABELS if key in data}
    frequencies = data.get("frequencies")
    if frequencies is None:
        raise StudyError("missing: the Omega values, as omega = [...] or start, "
                         "stop, num", "frequencies")
    return dict(omega=_frequencies(frequencies), **sections, **labels)


def _check_geometry_sections(data: dict) -> None:
    """Exactly one of [profile] and [surface]: a StudyError naming the second
    when both are given, and [profile] when neither is."""
    given = [name for name in GEOMETRY_SECTIONS if name in data]
    if len(given) == 1:
        return
    if given:
        raise StudyError(f"give {GEOMETRY_CHOICE}, not both", given[-1])
    raise StudyError(f"missing: {GEOMETRY_CHOICE}; the physics has no defaults",
                     GEOMETRY_SECTIONS[0])


def _frequencies(values) -> tuple:
    """The Omega values of the [frequencies] table: a list, or a log or linear range."""
    if not isinstance(values, dict):
        raise StudyError("must be a table ([frequencies])", "frequencies")
    for key in values:
        if key not in _FREQUENCY_KEYS:
            raise _unknown(f"frequencies.{key}", _FREQUENCY_KEYS)
    if "omega" in values:
        extra = [key for key in values if key != "omega"]
        if extra:
            raise StudyError("give either omega = [...] or start, stop, num",
                             f"frequencies.{extra[0]}")
        with keys_of("frequencies"):
            return checks.each("omega", values["omega"], checks.positive)
    for key in ("start", "stop", "num"):
        if key not in values:
            raise StudyError("missing (or give omega = [...])", f"frequencies.{key}")
    with keys_of("frequencies"):
        start = checks.positive("start", values["start"])
        stop = checks.positive("stop", values["stop"])
        if not stop > start:
            raise StudyError(f"must be > start = {start}, got {stop}",
                             "frequencies.stop")
        num = checks.integer("num", values["num"], 1)
        spacing = checks.choice("spacing", values.get("spacing", "log"), _SPACINGS)
    grid = np.geomspace(start, stop, num) if spacing == "log" else np.linspace(
        start, stop, num)
    return tuple(float(value) for value in grid)


_HEADER = re.compile(r"^\s*\[\s*([A-Za-z0-9_\-]+(?:\s*\.\s*[A-Za-z0-9_\-]+)*)\s*\]")
_KEY = re.compile(r"^\s*([A-Za-z0-9_\-]+(?:\s*\.\s*[A-Za-z0-9_\-]+)*)\s*=")


def _key_lines(text: str) -> Dict[str, int]:
    """Line number (1-based) of each table header and key, by dotted name.

    A line scanner, enough for error messages: tomllib does not report where
    a key was. Keys inside inline tables map to the line of their table.
    """
    lines: Dict[str, int] = {}
    table = ""
    for number, line in enumerate(text.splitlines(), start=1):
        header = _HEADER.match(line)
        if header:
            table = re.sub(r"\s+", "", header.group(1))
            lines.setdefault(table, number)
            continue
        key = _KEY.match(line)
        if key:
            name = re.sub(r"\s+", "", key.group(1))
            lines.setdefault(f"{table}.{name}" if table else name, number)
    return lines


def _line_of(lines: Dict[str, int], key: Optional[str]) -> Optional[int]:
    """The line of the key, else of its closest enclosing table or key."""
    if not key:
        return None
    key = re.sub(r"\[\d+\]$", "", key)
    while key:
        if key in lines:
            return lines[key]
        if "." not in key:
            break
        key = key.rsplit(".", 1)[0]
    return None


def _toml_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        if math.isnan(value):
            return "nan"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(item) for item in value) + "]"
    raise TypeError(f"cannot write {value!r} as TOML")
