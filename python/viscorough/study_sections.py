"""The sections of a study: what each holds, its defaults and its checks.

Each section is a frozen dataclass, checked when it is built (in Python or from
a study file); an error is a :class:`StudyError` that names the key
("profile.hurst"). The rules themselves live where the values are used
(:mod:`viscorough.checks`, :class:`viscorough.Material`,
:func:`viscorough.self_affine_profile` and :func:`viscorough.self_affine_surface`,
:class:`viscorough.Options`): a section
checks what a file can get wrong on top (a missing key, a string for a number,
keys that exclude each other).
"""

from __future__ import annotations

import contextlib
import dataclasses
import inspect
from dataclasses import dataclass
from typing import Optional

from . import checks
from .checks import ParameterError
from .material import Material
from .options import Options
from .profile import DETRENDS, LENGTH_UNITS, Profile
from .search import METHODS as SEARCH_METHODS
from .self_affine import checked_arguments, self_affine_profile
from .self_affine_surface import self_affine_surface
from .surface import PERIODIZATIONS, Surface

__all__ = [
    "StudyError",
    "MaterialSpec",
    "ProfileSpec",
    "SurfaceSpec",
    "LawSpec",
    "GridSpec",
    "SearchSpec",
    "SolverSpec",
    "ScreenSpec",
    "Point",
]

_GRID_MODES = ("one-at-a-time", "product")
SCREEN_RANKS = ("study", "point")
# Defaults that a section shares with the function it feeds: read from there.
_GENERATOR, _SURFACE_GENERATOR = (
    {name: parameter.default for name, parameter
     in inspect.signature(generator).parameters.items()}
    for generator in (self_affine_profile, self_affine_surface))
_NU = {item.name: item.default for item in dataclasses.fields(Material)}["nu"]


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


@contextlib.contextmanager
def keys_of(section: str):
    """A check's ParameterError as the StudyError of its key in `section`
    ("" for the top level)."""
    try:
        yield
    except ParameterError as error:
        key = f"{section}.{error.name}" if section else error.name
        raise StudyError(error.requirement, key) from None


def _set(instance, name, value):
    object.__setattr__(instance, name, value)


@dataclass(frozen=True)
class MaterialSpec:
    """The solid (SI units).

    Either the paper's standard linear solid (E0, E_inf, tau) or a Prony series
    (E0, creep_coefficients in 1/Pa, times in s, and no E_inf; see
    :class:`viscorough.Material`). tau is also the time unit of the groups
    Omega = omega tau and t~ = t/tau; for a Prony series it defaults to the
    first Prony time. No modulus or time has a default: the solid is the
    study's physics. nu defaults to Material's (0.5, incompressible, as the paper).
    """

    E0: Optional[float] = None
    E_inf: Optional[float] = None
    tau: Optional[float] = None
    nu: float = _NU
    creep_coefficients: Optional[tuple] = None
    times: Optional[tuple] = None

    def __post_init__(self):
        with keys_of("material"):
            self._check_keys()
            # Material checks the ranges, naming the parameter; a rule between
            # parameters (E_inf >= E0, sum C_m < 1/E0) names the section.
            try:
                self.build()
            except ParameterError as error:
                if error.name in {item.name for item in dataclasses.fields(self)}:
                    raise
                raise StudyError(str(error), "material") from None
            except ValueError as error:
                raise StudyError(str(error), "material") from None
            if self.tau is None:  # a Prony series' first time (checked by Material)
                if not self.times:
                    raise StudyError("an elastic Prony series (no terms) needs tau, "
                                     "the time unit of Omega", "material.tau")
                _set(self, "tau", self.times[0])
            _set(self, "tau", checks.positive("tau", self.tau, " (s)"))

    def _check_keys(self) -> None:
        """Which keys are given, and numbers where numbers go."""
        if self.E0 is None:
            raise StudyError("missing: the relaxed (rubbery) modulus (Pa)",
                             "material.E0")
        _set(self, "E0", checks.number("E0", self.E0))
        _set(self, "nu", checks.number("nu", self.nu))
        if self.creep_coefficients is not None or self.times is not None:
            if self.creep_coefficients is None or self.times is None:
                raise StudyError("a Prony series needs both creep_coefficients and "
                                 "times", "material")
            if self.E_inf is not None:
                raise StudyError("give either E_inf (standard linear solid) or "
                                 "creep_coefficients and times (Prony series), not "
                                 "both", "material.E_inf")
            for name in ("creep_coefficients", "times"):
                _set(self, name, checks.each(name, getattr(self, name), checks.number))
        else:
            if self.E_inf is None:
                raise StudyError("missing: give E_inf (Pa) and tau (s), or "
                                 "creep_coefficients and times", "material.E_inf")
            _set(self, "E_inf", checks.number("E_inf", self.E_inf))
            if self.tau is None:
                raise StudyError("missing: the relaxation time (s)", "material.tau")
        if self.tau is not None:
            _set(self, "tau", checks.number("tau", self.tau))

    def build(self) -> Material:
        if self.creep_coefficients is not None:
            return Material.prony(self.E0, self.creep_coefficients, self.times,
                                  nu=self.nu)
        return Material.standard_linear_solid(self.E0, self.E_inf, self.tau, nu=self.nu)


class _RoughnessSpec:
    """What a [profile] and a [surface] share: the checks of their keys.

    Either generated (h_rms, m2, hurst and the generator's settings, checked by
    :func:`viscorough.self_affine.checked_arguments`, the generators' one
    place of their rules) or measured (``file`` and how to read it, and none
    of h_rms, m2, hurst: the file sets them). Each section names its own keys
    and defaults (its generator's) and how its file is read; the checks are
    written once, here.
    """

    SECTION = ""  # the section's name, "profile" or "surface"
    GENERATOR_KEYS = ("h_rms", "m2", "hurst", "rolloff", "scales",
                      "points_per_min_wavelength", "amplitudes")
    FILE_KEYS = ()  # the keys only a measured one uses
    GENERATOR = None  # the function that generates it (GENERATOR_KEYS, seed)
    DIMENSIONS = 1  # of the grid: points_per_min_wavelength N0 N along each

    def __post_init__(self):
        with keys_of(self.SECTION):
            if self.file is None:
                self._check_generated()
            else:
                self._check_measured()

    def _check_generated(self) -> None:
        for name in ("h_rms", "m2", "hurst"):
            if getattr(self, name) is None:
                raise StudyError(f"missing (or give a {self.SECTION} file)",
                                 f"{self.SECTION}.{name}")
        self._refuse_unused(self.FILE_KEYS[1:], f"only with a {self.SECTION} file "
                            "(file = ...); a generated one has no use for it")
        values = checked_arguments(*(getattr(self, name)
                                     for name in self.GENERATOR_KEYS))
        for name, value in zip(self.GENERATOR_KEYS, values):
            _set(self, name, value)

    def _check_measured(self) -> None:
        checks.text("file", self.file)
        for name in ("h_rms", "m2", "hurst"):
            if getattr(self, name) is not None:
                raise StudyError(f"leave it out with a {self.SECTION} file: the file "
                                 "sets it (scale it with a [grid])",
                                 f"{self.SECTION}.{name}")
        self._refuse_unused(self.GENERATOR_KEYS[3:], "only for a generated "
                            f"{self.SECTION}; a file has its own grid")
        if self.unit is not None:  # a surface's may be the file's own
            checks.choice("unit", self.unit, tuple(LENGTH_UNITS))
        checks.choice("detrend", self.detrend, DETRENDS)
        self._check_file_keys()

    def _refuse_unused(self, names, why: str) -> None:
        """A StudyError for the first of `names` given other than its default:
        a key the section would not use is an error, not ignored."""
        defaults = {item.name: item.default for item in dataclasses.fields(self)}
        for name in names:
            if getattr(self, name) != defaults[name]:
                raise StudyError(why, f"{self.SECTION}.{name}")

    def _check_file_keys(self) -> None:
        """The keys of one section's file reader (its FILE_KEYS beyond file,
        unit and detrend)."""

    def generate(self, point: "Point", seed: int):
        """The generated profile or surface at a parameter point, from `seed`."""
        settings = {name: getattr(self, name) for name in self.GENERATOR_KEYS[3:]}
        return self.GENERATOR(point.h_rms, point.m2, point.hurst, seed=seed,
                              **settings)

    @property
    def grid_points(self) -> Optional[int]:
        """Points of a generated grid (None for a file: the file's)."""
        if self.file is not None:
            return None
        return (self.points_per_min_wavelength * self.rolloff
                * self.scales) ** self.DIMENSIONS


@dataclass(frozen=True)
class ProfileSpec(_RoughnessSpec):
    """The rigid profile: self-affine statistics (paper Eqs. 8-11) or a file.

    Generated: h_rms (m), m2, hurst, rolloff N0, scales N, points on the
    shortest wavelength, amplitudes "deterministic" (paper) or "gaussian"; the
    grid has points_per_min_wavelength * rolloff * scales points. Their rules
    and defaults are :func:`viscorough.self_affine_profile`'s.

    Measured: ``file`` (two-column x, h text/CSV or .npy, read with
    :meth:`viscorough.Profile.from_file` with ``unit``, ``length`` and
    ``detrend``); one realization; a grid may then scale h_rms (heights) and m2
    (period), not H. h_rms, m2 and hurst are left out: the file sets them.
    """

    h_rms: Optional[float] = None
    m2: Optional[float] = None
    hurst: Optional[float] = None
    rolloff: int = _GENERATOR["rolloff"]
    scales: int = _GENERATOR["scales"]
    points_per_min_wavelength: int = _GENERATOR["points_per_min_wavelength"]
    amplitudes: str = _GENERATOR["amplitudes"]
    file: Optional[str] = None
    unit: str = "m"
    length: Optional[float] = None
    detrend: str = "tilt"

    SECTION = "profile"
    FILE_KEYS = ("file", "unit", "length", "detrend")
    GENERATOR = staticmethod(self_affine_profile)

    def _check_file_keys(self) -> None:
        if self.length is not None:
            _set(self, "length", checks.positive("length", self.length, " (m)"))

    def read(self) -> Profile:
        """The file as :meth:`viscorough.Profile.from_file` reads it."""
        return Profile.from_file(self.file, length=self.length, unit=self.unit,
                                 detrend=self.detrend)


@dataclass(frozen=True)
class SurfaceSpec(_RoughnessSpec):
    """The rigid areal surface (DESIGN.md section 10): isotropic self-affine
    statistics on a square cell, or a measured map.

    Generated: as [profile], with m2 the mean square of the FULL gradient
    <|grad h|^2> (a line scan has half of it); the grid is n x n,
    n = points_per_min_wavelength * rolloff * scales. The rules and defaults
    are :func:`viscorough.self_affine_surface`'s (scales 16 and 8 points per
    shortest wavelength: 512^2; 1D's would be 16384^2).

    Measured: ``file`` (.npy, a text matrix, or what SurfaceTopography reads),
    read by :meth:`viscorough.Surface.from_file` with ``size`` = [Lx, Ly] in
    ``unit`` (left out where the file states them), ``detrend`` and
    ``periodize``, which is required ("mirror" or "wrap": a measured map is not
    periodic, and the choice is never made for the user). One realization; a
    grid may scale h_rms and m2, not H.
    """

    h_rms: Optional[float] = None
    m2: Optional[float] = None
    hurst: Optional[float] = None
    rolloff: int = _SURFACE_GENERATOR["rolloff"]
    scales: int = _SURFACE_GENERATOR["scales"]
    points_per_min_wavelength: int = _SURFACE_GENERATOR["points_per_min_wavelength"]
    amplitudes: str = _SURFACE_GENERATOR["amplitudes"]
    file: Optional[str] = None
    unit: Optional[str] = None
    size: Optional[tuple] = None
    detrend: str = "tilt"
    periodize: Optional[str] = None

    SECTION = "surface"
    FILE_KEYS = ("file", "unit", "size", "detrend", "periodize")
    GENERATOR = staticmethod(self_affine_surface)
    DIMENSIONS = 2

    def _check_file_keys(self) -> None:
        if self.periodize is None:
            raise StudyError(
                "missing: a measured map is not periodic, so choose how the solver's "
                "periodic cell is made: 'mirror' (the map and its mirror images, a "
                "2 x 2 cell) or 'wrap' (the map as one period, with the jump at its "
                "edges); there is no default", "surface.periodize")
        checks.choice("periodize", self.periodize, PERIODIZATIONS)
        if self.size is not None:
            size = checks.each("size", self.size, checks.positive)
            if len(size) != 2:
                raise StudyError(f"must be two lengths [Lx, Ly] (in unit), got "
                                 f"{list(size)}", "surface.size")
            _set(self, "size", size)

    def read(self) -> Surface:
        """The file as :meth:`viscorough.Surface.from_file` reads it."""
        return Surface.from_file(self.file, size=self.size, unit=self.unit,
                                 periodize=self.periodize, detrend=self.detrend)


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
        with keys_of("law"):
            _set(self, "s0", checks.positive("s0", self.s0))
            _set(self, "ds", checks.finite("ds", self.ds))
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
        with keys_of("grid"):
            _set(self, "h_rms", checks.each("h_rms", self.h_rms, checks.positive))
            _set(self, "m2", checks.each("m2", self.m2, checks.positive))
            _set(self, "hurst", checks.each("hurst", self.hurst, checks.fraction))
            for name in ("h_rms", "m2", "hurst"):
                values = getattr(self, name)
                if len(set(values)) != len(values):
                    raise StudyError(f"values repeat: {list(values)}", f"grid.{name}")
            checks.choice("mode", self.mode, _GRID_MODES)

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
        with keys_of("search"):
            _set(self, "omega_min", checks.positive("omega_min", self.omega_min))
            _set(self, "omega_max", checks.positive("omega_max", self.omega_max))
            if not self.omega_max > self.omega_min:
                raise StudyError(f"must be > omega_min = {self.omega_min}, got "
                                 f"{self.omega_max}", "search.omega_max")
            _set(self, "points_per_decade",
                 checks.integer("points_per_decade", self.points_per_decade, 1))
            tolerance = checks.positive("tolerance", self.tolerance)
            if not tolerance < 1:
                raise StudyError(f"must be < 1 (decades of Omega), got {tolerance}",
                                 "search.tolerance")
            _set(self, "tolerance", tolerance)
            _set(self, "max_evaluations",
                 checks.integer("max_evaluations", self.max_evaluations, 3))
            checks.choice("method", self.method, SEARCH_METHODS)


@dataclass(frozen=True)
class SolverSpec(Options):
    """The [solver] section: the :class:`viscorough.Options` of every
    :func:`viscorough.simulate` call of a case (cycles=None: to the steady
    state), key by key, with the study's own defaults for four of them.

    Those keep W~ within 0.5 % of its converged value (issue 4). Measured
    against tol = 1e-10, steady_tol = 1e-7 on the paper's profiles with H = 0.6
    and 0.9 at Omega = 1, 6.8, 46.42 and 100, the two tolerances together move
    W~ by at most 4.5e-5 up to Omega = 6.8 and 1.3e-3 at 46.42 and 100, where
    the transient decays at more than one rate, so that the geometric tail of
    the steady rule is underestimated (tol = 1e-6 instead: 3.5e-5 and 1.5e-3,
    with 17 to 24 % more CG iterations); 32 steps per cycle add at most 0.27 %
    (Omega = 1 to 46). A case starts its first Omega from the relaxed state
    (the steady state does not depend on it) and each later one from the
    steady state of the nearest Omega done (viscorough.execution.run_case).
    """

    steps_per_cycle: int = 32
    start: str = "relaxed"
    tol: float = 3e-6
    steady_tol: float = 1e-3

    def __post_init__(self):
        with keys_of("solver"):
            super().__post_init__()


@dataclass(frozen=True)
class ScreenSpec:
    """The optional [screen] section: rank the cases by the linear-response
    estimate of W~_max before simulating, and simulate only those that matter
    (:mod:`viscorough.screening`; issue 16).

    The estimate is W~_max,est = pi k~ max_Omega (E''/E0) ds~^2, with k~ the
    case's contact stiffness at s~0 (one elastic solve, milliseconds to
    seconds against a sweep's minutes). keep: the fraction in (0, 1] of what
    is ranked that is simulated, the largest estimates first; the others are
    stored as screened (k~ only, never as results). rank = "study": the
    distinct problems of the whole study are ranked (a problem's similar cases
    are simulated or screened together, copies costing nothing), and
    ceil(keep x problems) are kept; "point": each parameter point's cases are
    ranked on their own, and ceil(keep x realizations) kept at each point, so
    that every point keeps simulated cases (its statistics are then those of
    its largest estimates).
    """

    keep: float = 0.25
    rank: str = "study"

    def __post_init__(self):
        with keys_of("screen"):
            keep = checks.number("keep", self.keep, "in (0, 1]")
            if not (0 < keep <= 1):
                raise StudyError(f"must lie in (0, 1] (the fraction of cases "
                                 f"simulated), got {keep}", "screen.keep")
            _set(self, "keep", keep)
            checks.choice("rank", self.rank, SCREEN_RANKS)


@dataclass(frozen=True)
class Point:
    """One parameter point: h_rms (m), m2, H (NaN for a measured profile)."""

    h_rms: float
    m2: float
    hurst: float
