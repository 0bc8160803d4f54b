"""A study: many cases (profile realization x parameter point) run the same way.

A :class:`Study` is plain data, written either in Python or as a TOML file
(:meth:`Study.from_toml`; the schema is in ``examples/paper_study.toml``). All
inputs are SI except the paper's dimensionless groups (DESIGN.md section 5):
the law's s~0 = s0/h_rms and ds~ = ds/h_rms, and the frequencies Omega = omega tau.

Cases. The parameter points are the base profile statistics (h_rms, m2, H) and,
with a ``[grid]``, the values it lists: ``mode = "one-at-a-time"`` (Fig. 6 of
the paper: each list varied with the other two parameters at their base
values; the base point is shared) or ``mode = "product"`` (every combination).
A case is one realization at one parameter point.

Seed rule (:data:`SEED_RULE`): realization r uses the profile seed ``seed + r``
at every parameter point. The generator draws the phases first from that seed
(:func:`viscorough.self_affine.self_affine_profile`), so with deterministic
amplitudes realization r has the same phases everywhere: changing h_rms only
scales its heights (and its period with them), changing m2 only its period,
and changing H only the amplitudes' slope. The parameter points therefore
compare the same profiles (paired samples).
"""

from __future__ import annotations

import dataclasses
import difflib
import hashlib
import inspect
import itertools
import json
import math
import os
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Dict, Hashable, List, Optional, Tuple

import numpy as np

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python < 3.11
    import tomli as tomllib

from .material import Material
from .profile import Profile
from .search import METHODS as SEARCH_METHODS
from .search import coarse_grid, find_peak
from .simulate import SCHEMES, SOLVERS, STARTS, _paper_step_limit

__all__ = [
    "Study",
    "StudyError",
    "MaterialSpec",
    "ProfileSpec",
    "LawSpec",
    "GridSpec",
    "SearchSpec",
    "SolverSpec",
    "Point",
    "SEED_RULE",
    "PAPER_OMEGA",
]

SEED_RULE = "realization r uses the profile seed (seed + r) at every parameter point"

# Fig. 5's frequency axis for the paper's study: 3 points per decade, 0.1 to 100,
# and the paper's base frequency 6.8.
PAPER_OMEGA = tuple(sorted(set(
    [float(f"{value:.4g}") for value in np.logspace(-1, 2, 10)] + [6.8]
)))

# How many grid steps find_peak may extend its bracket below omega_min (as
# execution.run_case calls it, with the default).
_SEARCH_EXTEND = inspect.signature(find_peak).parameters["extend"].default
_GRID_MODES = ("one-at-a-time", "product")
# Profile keys that only a measured (file) or only a generated profile uses.
_FILE_KEYS = ("file", "unit", "length", "detrend")
_GENERATOR_KEYS = ("h_rms", "m2", "hurst", "rolloff", "scales",
                   "points_per_min_wavelength", "amplitudes")
_AMPLITUDES = ("deterministic", "gaussian")
_UNITS = ("m", "mm", "um", "µm", "nm")
_DETRENDS = ("tilt", "mean")


class StudyError(ValueError):
    """A study that cannot be used; names the key (and, from a file, the line)."""

    def __init__(self, message: str, key: Optional[str] = None,
                 line: Optional[int] = None, source: Optional[str] = None):
        self.message = message
        self.key = key
        self.line = line
        self.source = source
        super().__init__(self._text())

    def _text(self) -> str:
        where = ""
        if self.source is not None:
            where = f"{self.source}:{self.line}: " if self.line else f"{self.source}: "
        elif self.line:
            where = f"line {self.line}: "
        what = f"{self.key}: " if self.key else ""
        return f"{where}{what}{self.message}"

    def located(self, key: Optional[str], line: Optional[int],
                source: Optional[str]) -> "StudyError":
        return StudyError(self.message, key=self.key or key,
                          line=self.line or line, source=self.source or source)


# ----------------------------------------------------------------------------
# Value checks: each raises StudyError naming the key.


def _number(key: str, value, *, positive=False, nonnegative=False, finite=True,
            minimum=None, maximum=None, open_interval=False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating,
                                                         np.integer)):
        raise StudyError(f"must be a number, got {value!r}", key)
    value = float(value)
    if finite and not math.isfinite(value):
        raise StudyError(f"must be finite, got {value}", key)
    if positive and not value > 0:
        raise StudyError(f"must be > 0, got {value}", key)
    if nonnegative and not value >= 0:
        raise StudyError(f"must be >= 0, got {value}", key)
    if minimum is not None and maximum is not None and open_interval:
        if not minimum < value < maximum:
            raise StudyError(f"must lie in ({minimum}, {maximum}), got {value}", key)
    return value


def _integer(key: str, value, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise StudyError(f"must be an integer >= {minimum}, got {value!r}", key)
    value = int(value)
    if value < minimum:
        raise StudyError(f"must be an integer >= {minimum}, got {value}", key)
    return value


def _choice(key: str, value, allowed) -> str:
    if value not in allowed:
        raise StudyError(
            f"must be one of {', '.join(map(repr, allowed))}, got {value!r}", key
        )
    return value


def _string(key: str, value) -> str:
    if not isinstance(value, str):
        raise StudyError(f"must be a string, got {value!r}", key)
    return value


def _numbers(key: str, values, **checks) -> tuple:
    if isinstance(values, (str, bytes)) or not hasattr(values, "__iter__"):
        raise StudyError(f"must be a list of numbers, got {values!r}", key)
    values = tuple(_number(f"{key}[{i}]", v, **checks) for i, v in enumerate(values))
    return values


def _frozen_set(instance, name, value):
    object.__setattr__(instance, name, value)


# ----------------------------------------------------------------------------
# The parts of a study


@dataclass(frozen=True)
class MaterialSpec:
    """The solid (SI units).

    Either the paper's standard linear solid (E0, E_inf, tau) or a Prony series
    (E0, creep_coefficients in 1/Pa, times in s, and no E_inf; see
    :class:`viscorough.Material`). tau is also the time unit of the groups
    Omega = omega tau and t~ = t/tau; for a Prony series it defaults to the
    first Prony time. No modulus or time has a default: the solid is the
    study's physics. nu defaults to 0.5 (incompressible, as the paper and
    :class:`viscorough.Material`).
    """

    E0: Optional[float] = None
    E_inf: Optional[float] = None
    tau: Optional[float] = None
    nu: float = 0.5
    creep_coefficients: Optional[tuple] = None
    times: Optional[tuple] = None

    def __post_init__(self):
        if self.E0 is None:
            raise StudyError("missing: the relaxed (rubbery) modulus (Pa)",
                             "material.E0")
        _frozen_set(self, "E0", _number("material.E0", self.E0, positive=True))
        _frozen_set(self, "nu", _number("material.nu", self.nu))
        prony = self.creep_coefficients is not None or self.times is not None
        if prony:
            if self.creep_coefficients is None or self.times is None:
                raise StudyError("a Prony series needs both creep_coefficients and "
                                 "times", "material")
            if self.E_inf is not None:
                raise StudyError("give either E_inf (standard linear solid) or "
                                 "creep_coefficients and times (Prony series), not "
                                 "both", "material.E_inf")
            _frozen_set(self, "creep_coefficients", _numbers(
                "material.creep_coefficients", self.creep_coefficients,
                nonnegative=True))
            _frozen_set(self, "times", _numbers("material.times", self.times,
                                                positive=True))
            if self.tau is None:
                if not self.times:
                    raise StudyError("an elastic Prony series (no terms) needs tau, "
                                     "the time unit of Omega", "material.tau")
                _frozen_set(self, "tau", self.times[0])
        else:
            if self.E_inf is None:
                raise StudyError("missing: give E_inf (Pa) and tau (s), or "
                                 "creep_coefficients and times", "material.E_inf")
            _frozen_set(self, "E_inf", _number("material.E_inf", self.E_inf,
                                               positive=True))
            if self.tau is None:
                raise StudyError("missing: the relaxation time (s)", "material.tau")
        _frozen_set(self, "tau", _number("material.tau", self.tau, positive=True))
        try:
            self.build()
        except ValueError as error:
            raise StudyError(str(error), "material") from None

    def build(self) -> Material:
        if self.creep_coefficients is not None:
            return Material.prony(self.E0, self.creep_coefficients, self.times,
                                  nu=self.nu)
        return Material.standard_linear_solid(self.E0, self.E_inf, self.tau, nu=self.nu)


@dataclass(frozen=True)
class ProfileSpec:
    """The rigid profile: self-affine statistics (paper Eqs. 8-11) or a file.

    Generated: h_rms (m), m2, hurst, rolloff N0, scales N, points on the
    shortest wavelength, amplitudes "deterministic" (paper) or "gaussian"; the
    grid has points_per_min_wavelength * rolloff * scales points.

    Measured: ``file`` (two-column x, h text/CSV or .npy, read with
    :meth:`viscorough.Profile.from_file` with ``unit``, ``length`` and
    ``detrend``); one realization; a grid may then scale h_rms (heights) and m2
    (period), not H. h_rms, m2 and hurst are left out: the file sets them.
    """

    h_rms: Optional[float] = None
    m2: Optional[float] = None
    hurst: Optional[float] = None
    rolloff: int = 4
    scales: int = 128
    points_per_min_wavelength: int = 32
    amplitudes: str = "deterministic"
    file: Optional[str] = None
    unit: str = "m"
    length: Optional[float] = None
    detrend: str = "tilt"

    def __post_init__(self):
        if self.file is None:
            for name in ("h_rms", "m2", "hurst"):
                if getattr(self, name) is None:
                    raise StudyError("missing (or give a profile file)",
                                     f"profile.{name}")
            _frozen_set(self, "h_rms", _number("profile.h_rms", self.h_rms,
                                               positive=True))
            _frozen_set(self, "m2", _number("profile.m2", self.m2, positive=True))
            hurst = _number("profile.hurst", self.hurst)
            if not 0 < hurst < 1:
                raise StudyError(f"must lie in (0, 1), got {hurst}", "profile.hurst")
            _frozen_set(self, "hurst", hurst)
            _frozen_set(self, "rolloff", _integer("profile.rolloff", self.rolloff, 1))
            _frozen_set(self, "scales", _integer("profile.scales", self.scales, 1))
            _frozen_set(self, "points_per_min_wavelength", _integer(
                "profile.points_per_min_wavelength", self.points_per_min_wavelength,
                3))
            _choice("profile.amplitudes", self.amplitudes, _AMPLITUDES)
        else:
            _string("profile.file", self.file)
            for name in ("h_rms", "m2", "hurst"):
                if getattr(self, name) is not None:
                    raise StudyError("leave it out with a profile file: the file "
                                     "sets it (scale it with a [grid])",
                                     f"profile.{name}")
            _choice("profile.unit", self.unit, _UNITS)
            _choice("profile.detrend", self.detrend, _DETRENDS)
            if self.length is not None:
                _frozen_set(self, "length", _number("profile.length", self.length,
                                                    positive=True))

    @property
    def grid_points(self) -> Optional[int]:
        if self.file is not None:
            return None
        return self.points_per_min_wavelength * self.rolloff * self.scales


@dataclass(frozen=True)
class LawSpec:
    """Paper Eq. 12: s~(t~) = s0 - ds sin(Omega t~), in units of h_rms.

    Both are required (the paper's are s0 = 0.35, ds = 0.035).
    """

    s0: Optional[float] = None
    ds: Optional[float] = None

    def __post_init__(self):
        for name, what in (("s0", "the mean separation s~0 = s0/h_rms"),
                           ("ds", "the amplitude ds~ = ds/h_rms")):
            if getattr(self, name) is None:
                raise StudyError(f"missing: {what}", f"law.{name}")
        _frozen_set(self, "s0", _number("law.s0", self.s0, positive=True))
        _frozen_set(self, "ds", _number("law.ds", self.ds))
        if not self.s0 - abs(self.ds) > 0:
            raise StudyError(f"need s0 - |ds| > 0 (the mean gap stays positive), got "
                             f"s0 = {self.s0}, ds = {self.ds}", "law.ds")


@dataclass(frozen=True)
class GridSpec:
    """Parameter values to vary (h_rms in m); empty lists vary nothing."""

    h_rms: tuple = ()
    m2: tuple = ()
    hurst: tuple = ()
    mode: str = "one-at-a-time"

    def __post_init__(self):
        _frozen_set(self, "h_rms", _numbers("grid.h_rms", self.h_rms, positive=True))
        _frozen_set(self, "m2", _numbers("grid.m2", self.m2, positive=True))
        hurst = _numbers("grid.hurst", self.hurst)
        for i, value in enumerate(hurst):
            if not 0 < value < 1:
                raise StudyError(f"must lie in (0, 1), got {value}", f"grid.hurst[{i}]")
        _frozen_set(self, "hurst", hurst)
        for name in ("h_rms", "m2", "hurst"):
            values = getattr(self, name)
            if len(set(values)) != len(values):
                raise StudyError(f"values repeat: {list(values)}", f"grid.{name}")
        _choice("grid.mode", self.mode, _GRID_MODES)

    @property
    def parameters(self) -> tuple:
        return tuple(name for name in ("h_rms", "m2", "hurst") if getattr(self, name))


@dataclass(frozen=True)
class SearchSpec:
    """W~_max and its Omega (:func:`viscorough.search.find_peak`).

    A coarse grid from omega_min to omega_max with points_per_decade points per
    decade of Omega brackets the maximum (together with the study's own omega
    values); in log10 Omega, successive parabolic interpolation
    (method="parabolic") or a bounded Brent search ("brent") then locates it to
    ``tolerance`` (in log10 Omega: 0.01 is 2.3 % in Omega). At most
    max_evaluations simulations per case for the whole search.
    """

    enabled: bool = True
    omega_min: float = 0.1
    omega_max: float = 100.0
    points_per_decade: int = 3
    tolerance: float = 0.01
    max_evaluations: int = 40
    method: str = "parabolic"

    def __post_init__(self):
        if not isinstance(self.enabled, bool):
            raise StudyError(f"must be true or false, got {self.enabled!r}",
                             "search.enabled")
        _frozen_set(self, "omega_min", _number("search.omega_min", self.omega_min,
                                               positive=True))
        _frozen_set(self, "omega_max", _number("search.omega_max", self.omega_max,
                                               positive=True))
        if not self.omega_max > self.omega_min:
            raise StudyError(f"must be > omega_min = {self.omega_min}, got "
                             f"{self.omega_max}", "search.omega_max")
        _frozen_set(self, "points_per_decade", _integer(
            "search.points_per_decade", self.points_per_decade, 1))
        tolerance = _number("search.tolerance", self.tolerance, positive=True)
        if not tolerance < 1:
            raise StudyError(f"must be < 1 (decades of Omega), got {tolerance}",
                             "search.tolerance")
        _frozen_set(self, "tolerance", tolerance)
        _frozen_set(self, "max_evaluations", _integer(
            "search.max_evaluations", self.max_evaluations, 3))
        _choice("search.method", self.method, SEARCH_METHODS)


@dataclass(frozen=True)
class SolverSpec:
    """Options of :func:`viscorough.simulate` (cycles=None: to the steady state).

    The defaults keep W~ within 0.5 % of its converged value (issue 4). Measured
    against tol = 1e-10, steady_tol = 1e-7 on the paper's profiles with H = 0.6
    and 0.9 at Omega = 1, 6.8, 46.42 and 100, the two tolerances together move
    W~ by at most 4.5e-5 up to Omega = 6.8 and 1.3e-3 at 46.42 and 100, where
    the transient decays at more than one rate, so that the geometric tail of
    the steady rule is underestimated (tol = 1e-6 instead: 3.5e-5 and 1.5e-3,
    with 17 to 24 % more CG iterations); 32 steps per cycle add at most 0.27 %
    (Omega = 1 to 46).
    """

    steps_per_cycle: int = 32
    scheme: str = "linear"
    solver: str = "cg"
    start: str = "relaxed"
    tol: float = 3e-6
    steady_tol: float = 1e-3
    max_cycles: int = 200
    max_iterations: int = 20000

    def __post_init__(self):
        _frozen_set(self, "steps_per_cycle", _integer(
            "solver.steps_per_cycle", self.steps_per_cycle, 4))
        _choice("solver.scheme", self.scheme, SCHEMES)
        _choice("solver.solver", self.solver, SOLVERS)
        _choice("solver.start", self.start, STARTS)
        for name in ("tol", "steady_tol"):
            value = _number(f"solver.{name}", getattr(self, name), positive=True)
            if not value < 1:
                raise StudyError(f"must lie in (0, 1), got {value}", f"solver.{name}")
            _frozen_set(self, name, value)
        _frozen_set(self, "max_cycles", _integer("solver.max_cycles",
                                                 self.max_cycles, 2))
        _frozen_set(self, "max_iterations", _integer(
            "solver.max_iterations", self.max_iterations, 1))

    def simulate_options(self) -> dict:
        return dict(steps_per_cycle=self.steps_per_cycle, scheme=self.scheme,
                    solver=self.solver, start=self.start, tol=self.tol,
                    steady_tol=self.steady_tol, max_cycles=self.max_cycles,
                    max_iterations=self.max_iterations)


# The paper's solid and law (DESIGN.md section 7): Study's defaults in Python.
_PAPER_MATERIAL = MaterialSpec(E0=1e6, E_inf=1e7, tau=0.1, nu=0.5)
_PAPER_LAW = LawSpec(s0=0.35, ds=0.035)


@dataclass(frozen=True)
class Point:
    """One parameter point: h_rms (m), m2, H (NaN for a measured profile)."""

    h_rms: float
    m2: float
    hurst: float


# ----------------------------------------------------------------------------
# The study


@dataclass(frozen=True)
class Study:
    """Everything a statistical study computes, and nothing about where it runs.

    omega: the Omega = omega tau values at which W~ is stored for every case
    (Fig. 5). realizations and seed: see :data:`SEED_RULE`. name and
    description are labels; they do not count as a change of the study.
    material and law default to the paper's (DESIGN.md section 7) when a study
    is built in Python; a study file must give its [material], [profile] and
    [law] (:meth:`from_toml`).
    """

    profile: ProfileSpec
    material: MaterialSpec = field(default_factory=lambda: _PAPER_MATERIAL)
    law: LawSpec = field(default_factory=lambda: _PAPER_LAW)
    omega: tuple = (6.8,)
    realizations: int = 1
    seed: int = 0
    grid: GridSpec = field(default_factory=GridSpec)
    search: SearchSpec = field(default_factory=SearchSpec)
    solver: SolverSpec = field(default_factory=SolverSpec)
    name: str = "study"
    description: str = ""

    def __post_init__(self):
        for name, kind in (("profile", ProfileSpec), ("material", MaterialSpec),
                           ("law", LawSpec), ("grid", GridSpec),
                           ("search", SearchSpec), ("solver", SolverSpec)):
            if not isinstance(getattr(self, name), kind):
                raise StudyError(f"must be a {kind.__name__}", name)
        omega = _numbers("frequencies.omega", self.omega, positive=True)
        if not omega:
            raise StudyError("give at least one Omega", "frequencies.omega")
        if len(set(omega)) != len(omega):
            raise StudyError(f"values repeat: {list(omega)}", "frequencies.omega")
        _frozen_set(self, "omega", tuple(sorted(omega)))
        _frozen_set(self, "realizations", _integer("realizations",
                                                   self.realizations, 1))
        _frozen_set(self, "seed", _integer("seed", self.seed, 0))
        _string("name", self.name)
        _string("description", self.description)
        if self.solver.scheme == "paper":
            self._check_paper_steps()
        if self.profile.file is not None:
            if self.realizations != 1:
                raise StudyError("a profile file is one realization: set "
                                 f"realizations = 1, got {self.realizations}",
                                 "realizations")
            if self.grid.hurst:
                raise StudyError("a measured profile's H cannot be varied",
                                 "grid.hurst")

    def _check_paper_steps(self) -> None:
        """scheme = "paper" needs J(dt) <= 2 J(0) on every step (the limit and
        its proof: viscorough.simulate); the largest step is a cycle's at the
        lowest Omega a case computes: the list's, or the search's reach."""
        material = self.material.build()
        twice_glassy = 2.0 * float(material.creep(0.0))
        lowest, which = min(self.omega), "the lowest of frequencies.omega"
        if self.search.enabled:
            grid = coarse_grid(self.search.omega_min, self.search.omega_max,
                               self.search.points_per_decade)
            reach = grid[0] * (grid[0] / grid[1]) ** _SEARCH_EXTEND
            if reach < lowest:
                lowest = float(reach)
                which = (f"where the W~_max search may go (search.omega_min, "
                         f"extended by {_SEARCH_EXTEND} grid steps)")
        period = 2.0 * math.pi * self.material.tau / lowest
        steps = self.solver.steps_per_cycle
        if float(material.creep(period / steps)) <= twice_glassy:
            return
        limit = _paper_step_limit(material)
        raise StudyError(
            f"scheme = 'paper' needs every step dt <= {limit:.6g} s (J(dt) <= 2 J(0) "
            f"for this material); at Omega = {lowest:.6g}, {which}, {steps} steps "
            f"per cycle make dt = {period / steps:.6g} s: give steps_per_cycle >= "
            f"{math.ceil(period / limit)}, or scheme = 'linear'",
            "solver.steps_per_cycle")

    # -- cases ---------------------------------------------------------------

    def base_point(self) -> Point:
        if self.profile.file is None:
            return Point(self.profile.h_rms, self.profile.m2, self.profile.hurst)
        measured = self._measured_profile()
        return Point(measured.h_rms, measured.m2, float("nan"))

    def points(self) -> List[Point]:
        """The parameter points, base point first (DESIGN.md section 7, Fig. 6)."""
        base = self.base_point()
        if not self.grid.parameters:
            return [base]
        if self.grid.mode == "product":
            lists = [getattr(self.grid, name) or (getattr(base, name),)
                     for name in ("h_rms", "m2", "hurst")]
            return [Point(*values) for values in itertools.product(*lists)]
        points = [base]
        for name in self.grid.parameters:
            for value in getattr(self.grid, name):
                point = dataclasses.replace(base, **{name: value})
                if point not in points:
                    points.append(point)
        return points

    def cases(self) -> List[Tuple[int, int]]:
        """(point index, realization) of every case."""
        return [(p, r) for p in range(len(self.points()))
                for r in range(self.realizations)]

    def seed_of(self, realization: int) -> int:
        """The profile seed of a realization (:data:`SEED_RULE`)."""
        return self.seed + int(realization)

    def make_profile(self, point: int, realization: int) -> Profile:
        """The profile of one case."""
        target = self.points()[point]
        if self.profile.file is not None:
            measured = self._measured_profile()
            height = target.h_rms / measured.h_rms
            # m2 ~ (height / length)^2: the period follows the slope and the height.
            length = height * math.sqrt(measured.m2 / target.m2)
            if height == 1.0 and length == 1.0:
                return measured
            return measured.scaled(height_factor=height, length_factor=length)
        from .self_affine import self_affine_profile

        spec = self.profile
        return self_affine_profile(
            target.h_rms, target.m2, target.hurst, rolloff=spec.rolloff,
            scales=spec.scales,
            points_per_min_wavelength=spec.points_per_min_wavelength,
            seed=self.seed_of(realization), amplitudes=spec.amplitudes,
        )

    def similarity_key(self, point: int, realization: int) -> Optional[Hashable]:
        """Equal keys: the same dimensionless problem, hence the same W~ results;
        None: no exact similarity known (the case is never shared).

        h_rms scales the heights and m2 (at fixed h_rms and H) the period: exact
        similarities of the problem in s~ = s/h_rms and Omega = omega tau
        (DESIGN.md section 8), all else being common to the study's cases. So a
        generated profile's h/h_rms against x/lambda is set by its seed, H and
        the generator's settings; a measured one is the file's, scaled, at every
        point.
        """
        spec = self.profile
        if spec.file is not None:
            # One file and one realization: every point is the same shape.
            return ("measured", spec.file, spec.unit, spec.length, spec.detrend,
                    int(realization))
        target = self.points()[int(point)]
        return ("self-affine", float(target.hurst), spec.rolloff, spec.scales,
                spec.points_per_min_wavelength, spec.amplitudes,
                self.seed_of(realization))

    def _measured_profile(self) -> Profile:
        spec = self.profile
        try:
            return Profile.from_file(spec.file, length=spec.length, unit=spec.unit,
                                     detrend=spec.detrend)
        except (OSError, ValueError) as error:
            raise StudyError(f"cannot read the profile: {error}", "profile.file") \
                from None

    # -- canonical form ------------------------------------------------------

    def to_dict(self) -> Dict[str, Any]:
        """Nested plain data (the TOML layout); None values are left out."""
        def section(spec, leave_out=()) -> dict:
            out = {}
            for item in dataclasses.fields(spec):
                value = getattr(spec, item.name)
                if value is None or item.name in leave_out:
                    continue
                out[item.name] = list(value) if isinstance(value, tuple) else value
            return out

        return {
            "name": self.name,
            "description": self.description,
            "realizations": self.realizations,
            "seed": self.seed,
            "material": section(self.material),
            "profile": section(self.profile, _FILE_KEYS if self.profile.file is None
                               else _GENERATOR_KEYS),
            "law": section(self.law),
            "frequencies": {"omega": list(self.omega)},
            "grid": section(self.grid),
            "search": section(self.search),
            "solver": section(self.solver),
        }

    def canonical(self) -> Dict[str, Any]:
        """What the results depend on: to_dict without the labels, and a measured
        profile by the SHA-256 of its file's bytes rather than by its path."""
        data = self.to_dict()
        del data["name"], data["description"]
        if self.profile.file is not None:
            profile = data["profile"]
            try:
                content = Path(profile.pop("file")).read_bytes()
            except OSError as error:
                raise StudyError(f"cannot read the profile file: {error}",
                                 "profile.file") from None
            profile["file_sha256"] = hashlib.sha256(content).hexdigest()
        return data

    def fingerprint(self) -> str:
        """SHA-256 of the canonical form (JSON, sorted keys): equal studies, equal
        fingerprints; any change that affects results changes it."""
        text = json.dumps(self.canonical(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()

    def to_toml(self) -> str:
        """The study as a TOML document (:meth:`from_toml_text` reads it back)."""
        data = self.to_dict()
        lines = ["# viscorough study (SI units; s0, ds and Omega dimensionless)"]
        for key in ("name", "description", "realizations", "seed"):
            lines.append(f"{key} = {_toml_value(data[key])}")
        for name in ("material", "profile", "law", "frequencies", "grid", "search",
                     "solver"):
            lines.append("")
            lines.append(f"[{name}]")
            for key, value in data[name].items():
                lines.append(f"{key} = {_toml_value(value)}")
        return "\n".join(lines) + "\n"

    def replace(self, **changes) -> "Study":
        """A copy with top-level fields or dotted section fields changed, e.g.
        ``study.replace(realizations=2, **{"solver.steps_per_cycle": 16})``."""
        top, nested = {}, {}
        for key, value in changes.items():
            if "." in key:
                section, name = key.split(".", 1)
                nested.setdefault(section, {})[name] = value
            else:
                top[key] = value
        for section, values in nested.items():
            top[section] = dataclasses.replace(top.get(section, getattr(self, section)),
                                               **values)
        return dataclasses.replace(self, **top)

    # -- files -----------------------------------------------------------------

    @classmethod
    def from_toml(cls, path) -> "Study":
        """Read a study file; errors name the key and the line."""
        path = Path(path)
        try:
            text = path.read_text(encoding="utf-8")
        except OSError as error:
            raise StudyError(f"cannot read the study file: {error.strerror}",
                             source=str(path)) from None
        return cls.from_toml_text(text, source=str(path), base_dir=path.parent)

    @classmethod
    def from_toml_text(cls, text: str, source: str = "<study>",
                       base_dir=None) -> "Study":
        """Parse TOML text; ``base_dir`` resolves a relative profile file."""
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as error:
            match = re.search(r"at line (\d+)", str(error))
            raise StudyError(f"not valid TOML: {error}", source=source,
                             line=int(match.group(1)) if match else None) from None
        lines = _key_lines(text)
        try:
            study = _study_from_data(data, base_dir)
            if study.profile.file is not None:
                # Read now, so that a missing or unusable file is named with
                # this study file and the line of its key.
                study._measured_profile()
        except StudyError as error:
            raise error.located(None, _line_of(lines, error.key), source) from None
        return study

    @classmethod
    def paper(cls, realizations: int = 150, **changes) -> "Study":
        """The paper's full study (DESIGN.md section 7, Figs. 5-6)."""
        study = cls(
            name="putignano-2022-fig6",
            description=("Putignano, Tribol. Lett. 2022: W~_max over 150 realizations "
                         "for the twelve parameter values of Fig. 6"),
            material=_PAPER_MATERIAL,
            profile=ProfileSpec(h_rms=4.5e-6, m2=4.5e-4, hurst=0.6, rolloff=4,
                                scales=128, points_per_min_wavelength=32),
            law=_PAPER_LAW,
            omega=PAPER_OMEGA,
            realizations=realizations,
            seed=0,
            grid=GridSpec(h_rms=(1e-6, 4.5e-6, 20e-6, 100e-6),
                          m2=(1e-4, 4.5e-4, 2e-3, 1e-2),
                          hurst=(0.6, 0.7, 0.8, 0.9)),
            search=SearchSpec(omega_min=1.0, omega_max=46.42, points_per_decade=3,
                              tolerance=0.01),
            solver=SolverSpec(),
        )
        return study.replace(**changes) if changes else study


# ----------------------------------------------------------------------------
# TOML reading: schema, unknown keys, line numbers

_SECTIONS = {
    "material": MaterialSpec,
    "profile": ProfileSpec,
    "law": LawSpec,
    "grid": GridSpec,
    "search": SearchSpec,
    "solver": SolverSpec,
}
# Sections a study file must have, and what they hold; the others ([grid],
# [search], [solver]) have defaults that are numerical settings, not physics.
_REQUIRED_SECTIONS = {
    "material": "E0 with E_inf and tau, or E0 with creep_coefficients and times",
    "profile": "h_rms, m2 and hurst, or a profile file",
    "law": "s0 and ds",
}
_TOP_KEYS = ("name", "description", "realizations", "seed", "frequencies")
_FREQUENCY_KEYS = ("omega", "start", "stop", "num", "spacing")


def _unknown(key: str, allowed) -> StudyError:
    name = key.rsplit(".", 1)[-1]
    close = difflib.get_close_matches(name, list(allowed), n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    return StudyError(f"unknown key{hint}; allowed: {', '.join(allowed)}", key)


def _study_from_data(data: dict, base_dir) -> Study:
    allowed = list(_TOP_KEYS) + list(_SECTIONS)
    for key in data:
        if key not in allowed:
            raise _unknown(key, allowed)
    sections = {}
    for name, kind in _SECTIONS.items():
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
        if name == "profile" and isinstance(values.get("file"), str) and base_dir:
            file = Path(values["file"]).expanduser()
            if not file.is_absolute():
                file = Path(base_dir) / file
            values = dict(values, file=os.path.abspath(file))
        sections[name] = kind(**values)
    top = {key: data[key] for key in ("name", "description", "realizations", "seed")
           if key in data}
    frequencies = data.get("frequencies")
    if frequencies is None:
        raise StudyError("missing: the Omega values, as omega = [...] or start, "
                         "stop, num", "frequencies")
    return Study(omega=_frequencies(frequencies), **sections, **top)


def _frequencies(values) -> tuple:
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
        return _numbers("frequencies.omega", values["omega"], positive=True)
    for key in ("start", "stop", "num"):
        if key not in values:
            raise StudyError("missing (or give omega = [...])", f"frequencies.{key}")
    start = _number("frequencies.start", values["start"], positive=True)
    stop = _number("frequencies.stop", values["stop"], positive=True)
    if not stop > start:
        raise StudyError(f"must be > start = {start}, got {stop}", "frequencies.stop")
    num = _integer("frequencies.num", values["num"], 1)
    spacing = _choice("frequencies.spacing", values.get("spacing", "log"),
                      ("log", "linear"))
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
