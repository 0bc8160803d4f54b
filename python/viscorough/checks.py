"""Checks of single parameters, each rule written once for the whole package.

Every check returns the value in its canonical type (float, int, str) or
raises :class:`ParameterError`, a ValueError that names the parameter and says
what it allows. The C++ core checks again, as the last line of defence; a study
file turns the name into its key and line (:mod:`viscorough.study_sections`).
"""

from __future__ import annotations

import math
import numbers
import operator
from typing import Callable, Optional, Sequence

import numpy as np

__all__ = ["ParameterError"]


class ParameterError(ValueError):
    """A value its parameter does not allow: ``name``, and ``requirement`` (what
    it allows and what it got, e.g. "must lie in (0, 1), got 2.0")."""

    def __init__(self, name: str, requirement: str):
        self.name = name
        self.requirement = requirement
        super().__init__(f"{name} {requirement}")

    def __reduce__(self):  # two arguments: picklable from a worker process
        return type(self), (self.name, self.requirement)


def _is_real(value) -> bool:
    if isinstance(value, (bool, np.bool_)):
        return False
    if isinstance(value, np.ndarray):  # a 0-d array, as numpy reductions give
        return value.ndim == 0 and value.dtype.kind in "iuf"
    return isinstance(value, numbers.Real)


def number(name: str, value, allowed: str = "") -> float:
    """A real number (not a bool, not a string), as a float; any value, NaN too.

    allowed: the range the caller checks next, quoted in the message."""
    if not _is_real(value):
        what = f"a number {allowed}" if allowed else "a number"
        raise ParameterError(name, f"must be {what}, got {value!r}")
    return float(value)


def finite(name: str, value) -> float:
    value = number(name, value)
    if not math.isfinite(value):
        raise ParameterError(name, f"must be finite, got {value}")
    return value


def positive(name: str, value, unit: str = "") -> float:
    """A finite number > 0; unit, e.g. " (m)", is quoted in the message."""
    value = number(name, value, f"> 0{unit}")
    if not (math.isfinite(value) and value > 0):
        raise ParameterError(name, f"must be finite and > 0{unit}, got {value}")
    return value


def nonnegative(name: str, value, unit: str = "") -> float:
    value = number(name, value, f">= 0{unit}")
    if not (math.isfinite(value) and value >= 0):
        raise ParameterError(name, f"must be finite and >= 0{unit}, got {value}")
    return value


def fraction(name: str, value) -> float:
    """A number in the open interval (0, 1): a relative tolerance, a Hurst exponent."""
    value = number(name, value, "in (0, 1)")
    if not 0.0 < value < 1.0:  # NaN fails too
        raise ParameterError(name, f"must lie in (0, 1), got {value}")
    return value


def integer(name: str, value, minimum: int, why: str = "",
            optional: bool = False) -> Optional[int]:
    """An integer >= minimum (a Python or NumPy integer: 4.0 is refused, not
    truncated); why, e.g. " (roll-off number N0)", is quoted in the message.
    optional: None is allowed (and returned)."""
    if optional and value is None:
        return None
    allowed = f"{'None or ' if optional else ''}an integer >= {minimum}{why}"
    try:
        if isinstance(value, (bool, np.bool_)):
            raise TypeError
        value = operator.index(value)
    except TypeError:
        raise ParameterError(name, f"must be {allowed}, got {value!r}") from None
    if value < minimum:
        raise ParameterError(name, f"must be {allowed}, got {value}")
    return value


def choice(name: str, value, allowed: Sequence[str]) -> str:
    if not isinstance(value, str) or value not in allowed:
        raise ParameterError(
            name, f"must be one of {', '.join(map(repr, allowed))}, got {value!r}")
    return value


def text(name: str, value) -> str:
    if not isinstance(value, str):
        raise ParameterError(name, f"must be a string, got {value!r}")
    return value


def each(name: str, values, check: Callable, *arguments) -> tuple:
    """check(f"{name}[i]", value, *arguments) on every entry of a list of numbers."""
    if isinstance(values, (str, bytes)) or not hasattr(values, "__iter__"):
        raise ParameterError(name, f"must be a list of numbers, got {values!r}")
    return tuple(check(f"{name}[{i}]", value, *arguments)
                 for i, value in enumerate(values))
