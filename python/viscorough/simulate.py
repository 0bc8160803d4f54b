"""Time-stepped viscoelastic contact (the C++ Stepper) and one-shot elastic solves."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Optional, Sequence, Union

import numpy as np
from scipy.optimize import brentq

from . import _core, checks
from .laws import LoadHistory, SeparationHistory, SinusoidalSeparation
from .material import Material
from .options import (HISTORIES, SCHEMES, SOLVE_SETTINGS, SOLVERS, STARTS, Options,
                      resolve)
from .grid import Geometry, grid_of
from .layer import Layer, boundary_factors
from .periodic import PeriodicJump, pattern_groups, pattern_keys

__all__ = [
    "simulate",
    "elastic_contact",
    "Result",
    "State",
    "ElasticSolution",
    "ConvergenceError",
    "SCHEMES",
    "SOLVERS",
    "HISTORIES",
    "STARTS",
]

ConvergenceError = _core.ConvergenceError

Law = Union[SinusoidalSeparation, SeparationHistory, LoadHistory]


# The paper's scheme (gamma_m = 1, DESIGN.md section 3) has a step limit; the
# linear scheme has none. Hold the mean gap after a jump, full contact: the
# recursion gives p^a = p^(a-1) - sum_m C_m (1 - d_m) q_m^(a-1) / J(0), d_m =
# exp(-dt_a / tau_m), q_m^(a-1) the memory. Right after a jump (q_m = p = 1/J(0)
# for a unit jump) this is the discrete relaxation
#     p^a = (2 J(0) - J(dt_a)) / J(0)^2,
# negative exactly when J(dt_a) > 2 J(0), i.e. sum_m C_m (1 - d_m) > J(0). So the
# limit is necessary on every step that can follow a jump (any step: a law may
# change between any two knots). It is also sufficient: for one Prony term the
# memory's factor per step is r_a = d_a - kappa (1 - d_a), kappa = E_inf/E0 - 1,
# and J(dt_a) <= 2 J(0) is r_a >= -1/kappa; with every factor in [-1/kappa, 1]
# the relaxation E0 (1 + kappa prod r_a) stays >= 0 on any grid, even or not.
# For several terms, measured: 4e5 relaxations (1 to 5 terms, E_inf/E0 up to
# 1e4, tau over six decades, random uneven grids with every step inside the
# limit) never went negative. Beyond the limit the factor soon drops below -1
# (dt > 0.223 tau for the paper's solid; 0.118 tau is the limit) and the run
# diverges: a load of 1e21 N/m instead of the relaxed 94 (issue 10). The limit
# holds for both histories (recursion = full sum, measured: the same 1e21),
# under load control too (a hold at 0.30 h_rms crept to 0.93: the contact's
# non-uniform modes are held, as in relaxation), and from either start; step 0,
# a jump, has dt = 0 and no limit.
#
# The linear scheme (gamma_m = (tau_m/dt)(1 - d_m)) cannot diverge on any grid:
# for one term its factor r = d - C gamma (1 - d)/c_eff lies in (-1, 1) since
# 2 C gamma/(1 + d) = C 2 tanh(x/2)/x < C < 1/E0, x = dt/tau (measured for 1 to
# 5 terms: |p| never above the glassy response E_inf). It is not positivity-
# preserving: right after a jump, with dt several times tau E0/E_inf, its
# first step undershoots (for the paper's solid, dt = 0.3 to 9 tau after the
# virgin start's jump; a ramp followed by a hold for E_inf/E0 above 11); the
# contact then opens where the pressure would be negative and the undershoot
# dies by |r| < 1 per step (the hold ends at the elastic value to 1e-10).


def _paper_step_limit(material: Material) -> float:
    """The largest step of scheme="paper": J(dt) = 2 J(0) (inf where E_inf <= 2 E0).

    J rises from J(0) = 1/E_inf to 1/E0, so the limit exists when 1/E0 > 2 J(0).
    """
    twice_glassy = 2.0 * float(material.creep(0.0))
    if not 1.0 / material.E0 > twice_glassy:
        return np.inf
    total = sum(material.creep_coefficients)
    # J(t) >= 1/E0 - total exp(-t / tau_max): at this t J already reaches 2 J(0).
    upper = max(material.times) * np.log(total / (1.0 / material.E0 - twice_glassy))
    limit = brentq(lambda t: float(material.creep(t)) - twice_glassy, 0.0, upper,
                   xtol=1e-15 * upper, rtol=4 * np.finfo(float).eps)
    while float(material.creep(limit)) > twice_glassy:  # the root's last ulps
        limit = np.nextafter(limit, 0.0)
    return float(limit)


def _over_paper_limit(material: Material, steps) -> np.ndarray:
    """Which steps dt break the paper scheme's limit J(dt) <= 2 J(0) (see above)."""
    return material.creep(steps) > 2.0 * float(material.creep(0.0))


def _check_paper_steps(material: Material, times: np.ndarray,
                       period: Optional[float] = None) -> None:
    """Refuse a time grid with a step over the paper scheme's limit (see above).

    times: the grid, step 0 (a jump) first; period: given for the periodic grid
    (uniform steps, so its first step stands for all), whose steps_per_cycle the
    message then says how to raise.
    """
    steps = np.diff(times)
    over = np.flatnonzero(_over_paper_limit(material, steps))
    if not over.size:
        return
    twice_glassy = 2.0 * float(material.creep(0.0))
    creep = material.creep(steps)
    k = int(over[0]) + 1
    limit = _paper_step_limit(material)
    if period is not None:
        remedy = f"steps_per_cycle >= {int(np.ceil(period / limit))}"
    else:
        remedy = f"split step {k} into at least {int(np.ceil(steps[k - 1] / limit))}"
    raise ValueError(
        f"scheme='paper': step {k} (t = {times[k]:.6g} s) has dt = {steps[k - 1]:.6g} "
        f"s, where J(dt) = {creep[k - 1]:.6g} 1/Pa > 2 J(0) = {twice_glassy:.6g} 1/Pa: "
        "the discrete relaxation turns negative there (it oscillates, and "
        "diverges at larger steps). Every step needs J(dt) <= 2 J(0), i.e. dt <= "
        f"{limit:.6g} s for this material: {remedy}, or scheme='linear'"
    )


@dataclass
class Result:
    """Per-step observables (SI) of a simulation, and the fields that were kept.

    time (s), separation s (m), load P (N/m of a profile, N per cell of a
    surface), contact_area A (m of a profile, m^2 per cell of a surface),
    contact_fraction A/lambda or A/(Lx Ly), iterations and residual of each
    contact solve; where each solve started (initial_residual, the warm
    start's residual in the same measure as tol) and its iterations by kind
    (cg_steps, expansion_steps, proportioning_steps: they sum to iterations;
    all 0 for the active set); pressure and displacement (m) have one row per
    entry of field_times: shape (n_fields, N), or (n_fields, nx, ny) for a surface.
    profile: the Profile or Surface that was simulated; body: the
    :class:`viscorough.Layer` it indented, None for the half-space.
    state_changes: for a periodic run to the steady state (cycles=None,
    history="recursive"), the relative change of the internal state over each
    cycle, ||X_end - X_start|| / ||X_end|| (Frobenius, over the internal
    variables and the last pressure); None otherwise. options: the
    :class:`viscorough.Options` of the run as a dict, with start "virgin",
    "relaxed" or "state" (continued from a State).
    """

    time: np.ndarray
    separation: np.ndarray
    load: np.ndarray
    contact_area: np.ndarray
    iterations: np.ndarray
    residual: np.ndarray
    pressure: np.ndarray
    displacement: np.ndarray
    field_times: np.ndarray
    profile: Geometry
    material: Material
    law: Law
    steps_per_cycle: Optional[int] = None
    cycles: Optional[int] = None
    options: dict = field(default_factory=dict)
    final_state: Optional[State] = None
    state_changes: Optional[np.ndarray] = None
    body: Optional[Layer] = None
    initial_residual: Optional[np.ndarray] = None
    cg_steps: Optional[np.ndarray] = None
    expansion_steps: Optional[np.ndarray] = None
    proportioning_steps: Optional[np.ndarray] = None

    @property
    def contact_fraction(self) -> np.ndarray:
        return self.contact_area / grid_of(self.profile).cell_measure

    def cycle_slices(self) -> list:
        """Index slices of each completed cycle, both ends included."""
        if self.steps_per_cycle is None:
            raise ValueError("cycles are defined only for a periodic law on the "
                             "default time grid (times=None)")
        n = self.steps_per_cycle
        completed = (self.time.size - 1) // n
        return [slice(c * n, (c + 1) * n + 1) for c in range(completed)]

    def dissipated_work(self, quadrature: str = "time") -> np.ndarray:
        """W per completed cycle (J/m of a profile, J per cell of a surface):
        W = closed integral of P d(-s) >= 0.

        quadrature "time" (default): W = -integral of P(t) ds/dt dt by the
        trapezoid rule in t with the law's exact ds/dt. On a steady cycle the
        integrand is periodic and this rule converges faster than any power of
        dt, leaving only the time scheme's error. "separation": the trapezoid
        rule in s (the area of the sampled P-s polygon, DESIGN.md section 5);
        for the sinusoid it equals "time" with ds/dt replaced by its central
        difference, i.e. W times sinc(2 pi / steps_per_cycle): -0.16 % at 64
        steps, -0.64 % at 32.

        Resolution: the loads are contact solves to the tolerance tol, so a W
        with |W| <= (2 tol + n eps) sum |P ds| over the cycle's n terms is 0
        to what the run resolves, and is reported as 0 (an elastic solid gives
        exactly 0; see WORK_RESOLUTION). W >= 0 holds in the periodic steady
        state and over a cycle from the relaxed state (the second law); a
        negative W beyond the resolution (e.g. the first cycle after a jump) is
        reported as computed, never clipped.
        """
        checks.choice("quadrature", quadrature, ("time", "separation"))
        works = []
        for part in self.cycle_slices():
            works.append(_cycle_work(self.time[part], self.load[part],
                                     self.separation[part], self.law, quadrature,
                                     self.options.get("tol", 0.0)))
        return np.asarray(works)

    def last_cycle(self) -> slice:
        return self.cycle_slices()[-1]


@dataclass
class State:
    """The body at the end of a run: what `simulate(..., start=state)` continues.

    internal_state: N x (M + 1), the internal variables q_1..q_M and the last
    pressure (Pa, DESIGN.md section 3): everything the future depends on (N
    elements in the grid's C order: nx ny on a surface). cycle_pressures: the
    pressures of the last cycle, phases 0..n (Pa, shape (n + 1, N)) when the run
    had a periodic grid of n = steps_per_cycle steps, kept sparse as the stepper
    keeps them (a `_core.PressureCycle`: 1/8 byte per point plus 8 per contact
    point and phase; `np.asarray` gives the dense array, and a dense array may
    be put in its place); a run started from this state with the same
    steps_per_cycle warm-starts its first cycle from them. None otherwise.
    """

    internal_state: np.ndarray
    separation: float
    cycle_pressures: Union[None, "_core.PressureCycle", np.ndarray] = None
    steps_per_cycle: Optional[int] = None


@dataclass
class ElasticSolution:
    """An elastic contact at one separation or load (SI units; per unit length of
    a profile, per cell of a surface, fields shaped as its heights)."""

    pressure: np.ndarray
    gap: np.ndarray
    displacement: np.ndarray
    separation: float
    load: float
    contact_area: float
    contact_fraction: float
    iterations: int
    residual: float
    # Cold solves on surfaces of 256^2 elements and more, and on lines of 2^18
    # points and more, start from coarser grids (_cascadic_start): their CG
    # iterations, coarsest first; () if none.
    coarse_iterations: tuple = ()
    # The solve on this grid as Result records each step's: where it started
    # (tol's measure) and its iterations by kind, which sum to `iterations`
    # (all 0 for the active set).
    initial_residual: float = 0.0
    cg_steps: int = 0
    expansion_steps: int = 0
    proportioning_steps: int = 0


def _core_solver_options(options: Options) -> "_core.SolverOptions":
    """The contact-solve part of the options, as the core takes it."""
    return _core.SolverOptions(tol=options.tol, max_iterations=options.max_iterations,
                               preconditioner=options.preconditioner)


def elastic_contact(
    profile: Geometry,
    E: float,
    nu: float = 0.5,
    separation: Optional[float] = None,
    load: Optional[float] = None,
    *,
    body: Optional[Layer] = None,
    options: Optional[Options] = None,
    **settings,
) -> ElasticSolution:
    """Contact of the rigid profile on an elastic half-plane, or of the rigid
    surface on an elastic half-space (modulus E, Pa); body: a
    :class:`viscorough.Layer` of that solid on a rigid base instead (None: the
    half-space).

    profile: a Profile or a Surface. Give exactly one of separation (mean gap
    s > 0, m) or load (P > 0: N/m for a profile, N per cell for a surface).
    The contact solve runs with `options` (:class:`viscorough.Options`; its
    time-stepping settings do not apply), changed by the keyword settings
    solver, tol, max_iterations and preconditioner.
    """
    grid = grid_of(profile)
    material = Material.elastic(E, nu)
    factors = boundary_factors(body, grid.shape, grid.lengths, material.nu)
    options = resolve(options, settings, allowed=SOLVE_SETTINGS)
    if (separation is None) == (load is None):
        raise ValueError("give exactly one of separation or load")
    if separation is not None:
        separation = checks.number("separation", separation, "> 0 (mean gap, m)")
        if not (np.isfinite(separation) and separation > 0):
            raise ValueError(f"separation must be > 0 (mean gap, m), got {separation}")
        control, value = _core.Control.separation, float(separation)
    else:
        load = checks.number("load", load, "> 0")
        if not (np.isfinite(load) and load > 0):
            unit = "N/m" if len(grid.shape) == 1 else "N per cell"
            raise ValueError(f"load must be > 0 ({unit}), got {load}")
        control, value = _core.Control.load, float(load)
    heights = np.asarray(profile.heights, dtype=float)
    start, coarse_iterations = _cascadic_start(
        heights, grid, material, body, control, value, options)
    out = _core.solve_contact(
        heights.ravel(), list(grid.shape), list(grid.lengths), material.nu,
        1.0 / material.E0, control,
        value, options.solver, _core_solver_options(options), initial_pressure=start,
        boundary_factor=factors,
    )
    pressure = out.pressure
    area = grid.element_measure * np.count_nonzero(pressure > 0)
    # u = G p / E = g + h - s: both solvers end on a gap recomputed by FFT, so
    # no second kernel and transform (at 256^2 they took 2 of a 57 ms solve).
    displacement = out.gap + heights.ravel() - out.separation
    return ElasticSolution(
        pressure=pressure.reshape(grid.shape),
        gap=out.gap.reshape(grid.shape),
        displacement=displacement.reshape(grid.shape),
        separation=out.separation,
        load=out.load,
        contact_area=area,
        contact_fraction=area / grid.cell_measure,
        iterations=out.iterations,
        residual=out.residual,
        coarse_iterations=coarse_iterations,
        initial_residual=out.initial_residual,
        cg_steps=out.cg_steps,
        expansion_steps=out.expansion_steps,
        proportioning_steps=out.proportioning_steps,
    )


# A cold surface solve first finds its contact face, which on a fine grid takes
# many projected steps; the same problem on the grid coarsened 2 x 2 (heights
# averaged) finds nearly the same face at a quarter of the cost per iteration.
# So a cold solve on a surface of CASCADE_MIN_ELEMENTS or more starts from the
# solution of the coarser grid, itself started the same way down to a side of
# CASCADE_MIN_SIDE, each coarse solve to CASCADE_TOLERANCE (the pressure is
# intensive: a coarse element's value stands for its four fine ones). Measured
# (H = 0.6, s~ = 0.35, tol 1e-10; compare.py's surfaces), with conjugate
# directions kept through expansion steps: the finest solve then takes 36 and
# 40 iterations at 256^2 and 512^2 on the refined surface against 45 and 51
# cold (61 against 65 ms at 256^2, 1.06x; 0.98x at 128^2, so not there), and
# 41 at 1024^2; 44 and 56 with the paper's statistics at 512^2 and 1024^2,
# against 65 and 89 cold before that change. Coarse tolerances 1e-2 and 1e-4
# did worse at 512^2 (1.27x against 1.53x then, and 1e-4 at 256^2 1.01x);
# stopping at a side of 64 instead of 32 made no difference beyond the noise.
# Lines gain nothing: their patch preconditioner needs 21 to 40 iterations
# cold, and a cascade took 0.29x to 1.0x the time at N = 4096 to 65536 (each
# level builds its own preconditioner).
CASCADE_MIN_ELEMENTS = 256 * 256
CASCADE_MIN_SIDE = 32
CASCADE_TOLERANCE = 1e-3


# A line's patch preconditioner finds the face of a cold solve in a few dozen
# iterations up to N = 2^16, beyond that it takes ever more (40, 90, 117, 174
# at 2^16, 2^18, 2^20, 2^22, bench/many_patches.py), while the prolonged face
# of the line coarsened 2 : 1 is nearly right. Measured (the paper's
# statistics at 8 points per wavelength, s~ = 0.35, tol 1e-10): three coarser
# lines, each solved to 1e-5, leave the finest solve 34, 38 and 64 iterations
# at 2^18, 2^20 and 2^22, in 2.3, 10.7 and 93 s against 2.2, 15.7 and 131 s
# from p = 0 (bench/many_patches.py, one run): neutral at 2^18, where the
# iterations already grow, and at 2^16 (0.45 against 0.47 s), so not below
# 2^18. A coarse tolerance of 1e-3 let the finer levels start converged and
# the finest take 103 at 2^20; 1e-6 and one, two or four levels were within
# 10 % of this.
LINE_CASCADE_MIN_POINTS = 2**18
LINE_CASCADE_LEVELS = 3
LINE_CASCADE_TOLERANCE = 1e-5


def _coarse_levels(heights: np.ndarray) -> list:
    """The coarser grids of a cascadic start, finest first, heights averaged
    over 2 x 2 elements of a surface or 2 of a line; [] where a cold solve
    starts from p = 0."""
    levels, fine = [], heights
    if heights.ndim == 2:
        if heights.size < CASCADE_MIN_ELEMENTS:
            return []
        while all(side % 2 == 0 and side >= 2 * CASCADE_MIN_SIDE
                  for side in fine.shape):
            rows, columns = fine.shape[0] // 2, fine.shape[1] // 2
            fine = fine.reshape(rows, 2, columns, 2).mean(axis=(1, 3))
            levels.append(fine)
        return levels
    if heights.size < LINE_CASCADE_MIN_POINTS:
        return []
    while len(levels) < LINE_CASCADE_LEVELS and fine.size % 2 == 0:
        fine = fine.reshape(-1, 2).mean(axis=1)
        levels.append(fine)
    return levels


def _cascadic_start(heights, grid, material, body, control, value, options):
    """(initial pressure, the coarse solves' iterations) for a cold solve: the
    prolonged solution of the coarser grids on a large surface or line with the
    CG solver; (empty, ()) otherwise (the solve starts from p = 0)."""
    levels = _coarse_levels(heights) if options.solver == "cg" else []
    if not levels:
        return np.zeros(0), ()
    tolerance = CASCADE_TOLERANCE if heights.ndim == 2 else LINE_CASCADE_TOLERANCE
    coarse_options = _core.SolverOptions(
        tol=max(options.tol, tolerance), max_iterations=options.max_iterations,
        preconditioner=options.preconditioner)
    pressure, iterations = np.zeros(0), []
    for coarse in reversed(levels):
        factors = boundary_factors(body, coarse.shape, grid.lengths, material.nu)
        try:
            out = _core.solve_contact(
                coarse.ravel(), list(coarse.shape), list(grid.lengths), material.nu,
                1.0 / material.E0, control, value, "cg", coarse_options,
                initial_pressure=pressure, boundary_factor=factors)
        except _core.ConvergenceError:
            # Only a start: the fine solve then starts cold.
            return np.zeros(0), ()
        iterations.append(out.iterations)
        pressure = out.pressure.reshape(coarse.shape)
        for axis in range(coarse.ndim):
            pressure = np.repeat(pressure, 2, axis=axis)
        pressure = pressure.ravel()
    return pressure, tuple(iterations)


_KEEP_CHOICES = ("all", "last-cycle")


@dataclass(frozen=True, eq=False)  # arrays: no == or hash
class _KeptFields:
    """keep_fields, checked and resolved once: the steps whose p(x) and u(x) a
    run keeps. choice: None, "all" or "last-cycle"; times: the times asked for
    (the nearest steps are kept), None unless keep_fields gave times."""

    choice: Optional[str] = None
    times: Optional[np.ndarray] = None

    @classmethod
    def resolve(cls, keep_fields, periodic_grid: bool) -> "_KeptFields":
        if keep_fields is None:
            return cls()
        if isinstance(keep_fields, str):
            checks.choice("keep_fields", keep_fields, _KEEP_CHOICES)
            if keep_fields == "last-cycle" and not periodic_grid:
                raise ValueError("keep_fields='last-cycle' needs a periodic law on the "
                                 "default time grid (times=None)")
            return cls(choice=keep_fields)
        wanted = np.atleast_1d(np.asarray(keep_fields, dtype=float))
        if wanted.ndim != 1 or not np.all(np.isfinite(wanted)):
            raise ValueError(
                "keep_fields must be None, 'all', 'last-cycle' or 1D times")
        if periodic_grid and np.any(wanted < 0):
            raise ValueError("keep_fields times must be >= 0 (the law starts at t = 0)")
        return cls(times=wanted)

    def indices(self, times: np.ndarray, last_cycle: Optional[slice] = None):
        """Step indices kept on a whole grid (last_cycle: its last cycle's steps)."""
        if self.choice == "all":
            return np.arange(times.size)
        if self.choice == "last-cycle":
            return np.arange(times.size)[last_cycle]
        if self.times is None:
            return np.zeros(0, dtype=int)
        if np.any(self.times < times[0]) or np.any(self.times > times[-1]):
            raise ValueError(f"keep_fields times must lie in [{times[0]}, "
                             f"{times[-1]}], the simulated time range")
        return _nearest(times, self.times)

    def in_cycle(self, cycle_times: np.ndarray, dt: float):
        """Indices kept among one cycle's steps (phases 1..n) of a run to the
        steady state: a time asked for belongs to the cycle whose steps lie
        within dt/2 of it."""
        if self.choice is not None:
            return np.arange(cycle_times.size)
        if self.times is None:
            return np.zeros(0, dtype=int)
        inside = self.times[(self.times > cycle_times[0] - dt / 2)
                            & (self.times <= cycle_times[-1] + dt / 2)]
        return _nearest(cycle_times, inside)

    def at_start(self, dt: float) -> bool:
        """Whether the step at t = 0, which opens the first cycle, is kept: for
        "all", for "last-cycle" (until a later cycle completes), for times <= dt/2."""
        return self.choice is not None or (self.times is not None
                                           and bool(np.any(self.times <= dt / 2)))


def _nearest(times: np.ndarray, wanted: np.ndarray) -> np.ndarray:
    """The indices of the steps nearest to the wanted times, each once."""
    return np.unique(np.abs(times[None, :] - wanted[:, None]).argmin(axis=1))


@dataclass(frozen=True, eq=False)
class _TimeGrid:
    """Where a run steps: the given (or the law's own) times, or, for a periodic
    law, steps_per_cycle steps per period over `cycles` periods (None: period
    after period until the steady state)."""

    times: Optional[np.ndarray] = None
    steps_per_cycle: Optional[int] = None
    cycles: Optional[int] = None

    @classmethod
    def of(cls, law: Law, times, cycles, options: Options) -> "_TimeGrid":
        if times is not None:
            times = np.asarray(times, dtype=float)
            if times.ndim != 1 or times.size < 1 or not np.all(np.isfinite(times)):
                raise ValueError("times must be a non-empty 1D array of finite values")
            if np.any(np.diff(times) <= 0):
                raise ValueError("times must be strictly increasing")
            return cls(times=times)
        if law.periodic:
            return cls(steps_per_cycle=options.steps_per_cycle,
                       cycles=checks.integer("cycles", cycles, 1, optional=True))
        return cls(times=law.default_times())

    @property
    def periodic(self) -> bool:
        return self.steps_per_cycle is not None


def simulate(
    profile: Geometry,
    material: Material,
    law: Law,
    times: Optional[Sequence[float]] = None,
    *,
    cycles: Optional[int] = None,
    start: Union[None, str, State] = None,
    keep_fields=None,
    body: Optional[Layer] = None,
    options: Optional[Options] = None,
    **settings,
) -> Result:
    """Step the viscoelastic contact through the law (DESIGN.md section 3).

    profile: a Profile (a line on a half-plane) or a Surface (an areal cell on
    a half-space, section 10): the same options and results, with the load per
    cell and the fields shaped (n_fields, nx, ny).

    body: a :class:`viscorough.Layer` of the material on a rigid base (its
    boundary factor S(q) in the kernel; the recursion is unchanged), or None
    for the half-plane or half-space. Result.body records it.

    options: how it runs (:class:`viscorough.Options`; None: its defaults);
    keyword settings (steps_per_cycle=..., tol=..., any field of Options)
    change it for this call.

    Time grid: `times` if given; otherwise, for a periodic law,
    options.steps_per_cycle steps per period over `cycles` periods, or
    (cycles=None) period after period until the periodic steady state (the
    rules of Options.steady_tol; Result.state_changes), each cycle starting
    from a Newton jump towards the periodic state (steady_state="accelerated",
    the default) or where the last ended ("cycling"; Options.steady_state);
    for a piecewise-linear law, its own knot times.

    keep_fields: None, "all", "last-cycle", or times at which p(x) and u(x) are
    kept (the nearest steps).

    start: None (options.start), "virgin" (unloaded body), "relaxed" (a long
    hold at s(0)), or a State (`result.final_state` of an earlier run on the
    same profile, material and body, history="recursive"): the body continues from
    it, and a periodic run with the same steps_per_cycle takes its last cycle
    as the previous one for the warm start. Starting a frequency's run from the
    steady state of a neighbouring frequency reaches its own steady state in
    fewer cycles.
    """
    space = grid_of(profile)  # a TypeError for anything else
    if not isinstance(material, Material):
        raise TypeError("material must be a viscorough.Material")
    factors = boundary_factors(body, space.shape, space.lengths, material.nu)
    if not isinstance(law, (SinusoidalSeparation, SeparationHistory, LoadHistory)):
        raise TypeError("law must be a SinusoidalSeparation, SeparationHistory or "
                        "LoadHistory")
    if start is not None and not isinstance(start, State):
        settings = dict(settings, start=start)
    options = resolve(options, settings)
    grid = _TimeGrid.of(law, times, cycles, options)
    kept = _KeptFields.resolve(keep_fields, grid.periodic)
    if options.scheme == "paper":
        if grid.periodic:
            _check_paper_steps(material, law.period / grid.steps_per_cycle
                               * np.arange(2.0), period=law.period)
        else:
            _check_paper_steps(material, grid.times)

    run = _Run(profile, material, law, options, grid,
               start if isinstance(start, State) else None, body, factors)
    if not grid.periodic:
        run.begin(float(grid.times[0]))
        run.step(grid.times, kept.indices(grid.times))
    elif grid.cycles is not None:
        n, cycles = grid.steps_per_cycle, grid.cycles
        run.begin(0.0)
        times = law.period / n * np.arange(cycles * n + 1)
        run.step(times, kept.indices(times, slice((cycles - 1) * n, cycles * n + 1)))
        run.completed_cycles = cycles
    else:
        run.begin(0.0)
        _run_to_steady_state(run, kept)
    return run.result(start)


class _Run:
    """One simulation's Stepper and the chunks of steps it has run: (times,
    RunRecord) pairs, in order."""

    def __init__(self, profile: Geometry, material: Material, law: Law,
                 options: Options, grid: _TimeGrid, state: Optional[State],
                 body: Optional[Layer] = None, factors: Sequence[float] = ()):
        self.profile, self.material, self.law = profile, material, law
        self.body = body
        self.options, self.grid, self.state = options, grid, state
        self.control = (_core.Control.load if law.control == "load"
                        else _core.Control.separation)
        # The previous-cycle warm start needs cycles of equal steps.
        self.cycle_warm_start = grid.periodic and options.warm_start == "previous-cycle"
        self.space = grid_of(profile)
        self.stepper = _core.Stepper(
            profile.heights.ravel(), list(self.space.shape), list(self.space.lengths),
            material.to_core(),
            scheme=options.scheme,
            solver=options.solver, history=options.history,
            solver_options=_core_solver_options(options),
            warm_start_period=grid.steps_per_cycle if self.cycle_warm_start else 0,
            boundary_factor=list(factors),
        )
        self.chunks: list = []
        self.completed_cycles: Optional[int] = None
        self.state_changes: Optional[np.ndarray] = None

    def begin(self, first_time: float) -> None:
        """Set the body's state before the first step (at first_time)."""
        value = float(self.law(np.asarray([first_time]))[0])
        state = self.state
        if state is None:
            start = (_core.Start.relaxed if self.options.start == "relaxed"
                     else _core.Start.virgin)
            self.stepper.reset(start, self.control, value)
            return
        # The first step (at time 0, a jump) then leaves the body as it is
        # when the control there is the state's: s(0) = state.separation.
        self.stepper.reset(_core.Start.virgin, self.control, value)
        self.stepper.set_state(state.internal_state)
        if (self.cycle_warm_start and state.cycle_pressures is not None
                and state.steps_per_cycle == self.grid.steps_per_cycle):
            self.stepper.seed_warm_start(state.cycle_pressures)

    def step(self, times: np.ndarray, keep: np.ndarray) -> "_core.RunRecord":
        """Step through `times`, keeping the fields of the steps `keep` (indices
        into times); the record is appended to the chunks and returned."""
        record = self.stepper.run(list(times), self.control, list(self.law(times)),
                                  list(keep))
        self.chunks.append((times, record))
        return record

    def internal_state(self) -> Optional[np.ndarray]:
        """The internal state now (None for history="full-sum", which has none)."""
        return self.stepper.state() if self.options.history == "recursive" else None

    def result(self, start: Union[None, str, State]) -> Result:
        chunks, options, profile = self.chunks, self.options, self.profile

        def gather(key):
            return np.concatenate([getattr(record, key) for _, record in chunks])

        def fields(key):
            rows = [getattr(record, key) for _, record in chunks
                    if getattr(record, key).size]
            return self.space.fields(np.vstack(rows) if rows
                                     else np.zeros((0, self.space.points)))

        field_times = np.concatenate(
            [times[record.field_steps.astype(int)] for times, record in chunks])
        final_state = None
        if options.history == "recursive":
            # Moved out of the stepper, which is done (the run ends here), as it
            # keeps them: no dense cycle of fields at the peak (memory, issue 12).
            cycle_pressures = (self.stepper.take_last_cycle_pressures()
                               if self.cycle_warm_start else None)
            final_state = State(
                internal_state=self.stepper.state(),
                separation=float(gather("separation")[-1]),
                cycle_pressures=cycle_pressures if cycle_pressures is not None
                and len(cycle_pressures) else None,
                steps_per_cycle=self.grid.steps_per_cycle,
            )
        return Result(
            time=gather("time"),
            separation=gather("separation"),
            load=gather("load"),
            contact_area=gather("contact_area"),
            iterations=gather("iterations"),
            residual=gather("residual"),
            pressure=fields("pressure"),
            displacement=fields("displacement"),
            field_times=field_times,
            profile=profile,
            material=self.material,
            law=self.law,
            steps_per_cycle=self.grid.steps_per_cycle,
            cycles=self.completed_cycles,
            options=dict(dataclasses.asdict(options),
                         start="state" if isinstance(start, State) else options.start),
            final_state=final_state,
            state_changes=self.state_changes,
            body=self.body,
            initial_residual=gather("initial_residual"),
            cg_steps=gather("cg_steps"),
            expansion_steps=gather("expansion_steps"),
            proportioning_steps=gather("proportioning_steps"),
        )


# W of a cycle is resolved only as well as the contact solves resolve the
# loads: each is a solve to the tolerance tol, so a cycle integral of terms of
# total size sum |P ds| carries an error of order tol sum |P ds|. Measured on
# an elastic solid, where W = 0 exactly: |W| <= 0.94 tol sum |P ds| over 1584
# cycles (99th percentile 0.73; N = 128 to 2048, H = 0.6 and 0.9, loops
# s~ = 0.2 +- 0.01 to 1.2 +- 0.9, tol 1e-10 to 1e-4, 16 to 64 steps, both
# solvers and quadratures); at the default tol 1e-10 that is the -2.9e-16 J/m
# per cycle of issue 10. Below twice the worst of it (plus the sum's own
# round-off, n eps for n terms) W cannot be told from 0 and is reported as 0.
# The paper's loop (s~ = 0.35 +- 0.035, 256 points) has W / sum |P ds| = 6.8e-3
# at Omega = 0.1, 0.26 at 10, 4.6e-2 at 100 and 6.8e-5 at 1e-3: the study's
# tol 3e-6 puts the floor at 6e-6, under all of them.
WORK_RESOLUTION = 2.0


def _cycle_work(times, load, separation, law, quadrature="time", tol=0.0) -> float:
    """W = closed integral of P d(-s) over the steps of one cycle (both ends);
    0 where |W| is below the resolution the contact tolerance tol gives
    (WORK_RESOLUTION). A negative W beyond it is returned as it is."""
    if quadrature == "time":
        if not hasattr(law, "rate"):
            raise ValueError("quadrature='time' needs a law with an exact rate "
                             "ds/dt; use quadrature='separation'")
        integrand = -load * law.rate(times)
        terms = 0.5 * (integrand[1:] + integrand[:-1]) * np.diff(times)
        sizes = 0.5 * (np.abs(integrand[1:]) + np.abs(integrand[:-1])) * np.diff(times)
    else:
        terms = -0.5 * (load[1:] + load[:-1]) * np.diff(separation)
        sizes = (0.5 * (np.abs(load[1:]) + np.abs(load[:-1]))
                 * np.abs(np.diff(separation)))
    work = float(np.sum(terms))
    resolution = (WORK_RESOLUTION * tol + terms.size * np.finfo(float).eps) * float(
        np.sum(sizes))
    return 0.0 if abs(work) <= resolution else work


def _drop_fields(record: "_core.RunRecord", keep_last: bool) -> None:
    rows = slice(-1, None) if keep_last else slice(0, 0)
    for key in ("pressure", "displacement", "field_steps"):
        setattr(record, key, getattr(record, key)[rows])


def _steady(works, steady_tol) -> bool:
    """Whether the last cycle's W is within steady_tol (relative) of the limit.

    The last change must be below steady_tol, and so must the rest of a
    geometric tail: the transient decays by a ratio r per cycle (measured from
    the last two changes; about 0.5 at Omega = 46 and 0.05 at 6.8 on the paper's
    base case), so W still moves by change r / (1 - r) after this cycle.
    """
    return _steady_verdict(works, steady_tol)[0]


def _steady_verdict(works, steady_tol) -> tuple:
    """(_steady's answer, why not: a sentence with the numbers, "" when steady)."""
    if len(works) < 2:
        return False, "W needs two cycles to change"
    change = abs(works[-1] - works[-2])
    if works[-1] == works[-2]:
        return True, ""
    scale = max(abs(works[-1]), 1e-300)
    if change > steady_tol * abs(works[-1]):
        return False, (f"W changed by {change:.3e} J/m (relative {change / scale:.3e})"
                       f" in the last cycle, above steady_tol = {steady_tol:g}")
    if len(works) < 3 or works[-2] == works[-3]:
        return True, ""
    ratio = change / abs(works[-2] - works[-3])
    below = (f"W changed by {change:.3e} J/m (relative {change / scale:.3e}) in the "
             f"last cycle, below steady_tol = {steady_tol:g}, but its geometric tail ")
    if ratio >= 1.0:
        return False, below + (f"is unbounded: the change grew by r = {ratio:.4g} "
                               "over the cycle before (r >= 1: not yet decaying)")
    tail = change * ratio / (1.0 - ratio)
    if tail <= steady_tol * abs(works[-1]):
        return True, ""
    return False, below + (f"is not: changes shrink by r = {ratio:.4g} per cycle, so W "
                           f"may still move by change r/(1 - r) = {tail:.3e} J/m "
                           f"(relative {tail / scale:.3e}), above steady_tol")


# A cycle whose internal state comes back to where it started, to this
# fraction of steady_tol, is periodic: its W is the steady one. Measured on the
# paper's base case (Omega = 0.1 to 100, tol 1e-6): a cycle's W error against
# the steady state is at most 0.4 x its state change up to Omega = 21.5 and
# 1.6 x at Omega = 100 (slow transients), and 2.8e-5 at the state-change floor
# of about 1.5e-6 that the contact tolerance sets.
STATE_CHANGE_FRACTION = 0.1


# The jump linearises about the last cycle: after a cycle that changed the
# state by more than the state itself (the first cycle after the virgin start's
# jump: 4e2 at omega = 10 rad/s for the 31-term rubber), its contact pattern
# says little about the periodic one, and a jump from it diverged.
MODEL_CHANGE = 1.0


def _periodic(state_change, steady_tol) -> bool:
    return (state_change is not None
            and state_change <= STATE_CHANGE_FRACTION * steady_tol)


def _run_to_steady_state(run: _Run, kept: _KeptFields) -> None:
    """Cycle after cycle until the steady state: W within steady_tol of its limit
    (:func:`_steady`), or a cycle that brings the internal state back to where it
    started (:func:`_periodic`; history="recursive" only). After a transient that
    dies within a cycle (low Omega) that takes two cycles where the W rule takes
    three. Sets run.completed_cycles and run.state_changes.

    Requested fields are kept as each cycle runs; with "last-cycle" the previous
    cycle's fields are dropped when a new cycle completes.
    """
    n = run.grid.steps_per_cycle
    dt = run.law.period / n
    steady_tol, max_cycles = run.options.steady_tol, run.options.max_cycles
    first = run.step(np.zeros(1), np.zeros(int(kept.at_start(dt)), dtype=int))
    works, state_changes = [], []
    state = run.internal_state()
    jump = (PeriodicJump(run.material, dt, run.options.scheme, n)
            if run.options.steady_state == "accelerated" and state is not None
            and run.material.terms > 0 else None)
    # Without the previous-cycle warm start the stepper keeps no cycle of
    # pressures: the contact pattern then comes from fields kept for it.
    pattern_fields = jump is not None and not run.cycle_warm_start
    damping, last_distance = 1.0, np.inf
    previous_tail = (first.load[-1], first.separation[-1])
    for cycle in range(max_cycles):
        cycle_times = dt * np.arange(cycle * n + 1, (cycle + 1) * n + 1)
        keep = kept.in_cycle(cycle_times, dt)
        record = run.step(cycle_times, np.arange(n) if pattern_fields else keep)
        if pattern_fields:
            groups = pattern_groups(pattern_keys(np.packbits(
                record.pressure > 0.0, axis=1, bitorder="little"), run.space.points))
            for key in ("pressure", "displacement", "field_steps"):
                setattr(record, key, getattr(record, key)[keep])
        if kept.choice == "last-cycle":
            # Only the final cycle's fields are wanted, both ends included (as in
            # Result.cycle_slices): keep the previous chunk's last step only.
            for _, older in run.chunks[:-2]:
                _drop_fields(older, keep_last=False)
            _drop_fields(run.chunks[-2][1], keep_last=True)
        load = np.concatenate([[previous_tail[0]], record.load])
        separation = np.concatenate([[previous_tail[1]], record.separation])
        times = np.concatenate([[cycle_times[0] - dt], cycle_times])
        previous_tail = (load[-1], separation[-1])
        works.append(_cycle_work(times, load, separation, run.law, tol=run.options.tol))
        change, target = None, None
        if state is not None:
            new_state = run.internal_state()
            # Sums of squares, not np.linalg.norm: its BLAS call wakes
            # OpenBLAS threads that then spin against the solver (measured: a
            # study case 70 % slower).
            scale = max(np.square(new_state).sum(), 1e-300)
            change = float(np.sqrt(np.square(new_state - state).sum() / scale))
            state_changes.append(change)
            # After a cycle that moved the state by more than MODEL_CHANGE the
            # model neither jumps nor can let the run stop unless W's rule holds:
            # no estimate (the virgin start's first cycle: 13 at Omega = 0.1).
            if jump is not None and (change <= MODEL_CHANGE or cycle == max_cycles - 1
                                     or _steady(works, steady_tol)):
                if not pattern_fields:
                    # From the stepper's sparse cycle: no dense copy.
                    groups = run.stepper.last_cycle_contact_groups(1)
                target = jump.estimate(state, new_state, groups)
            state = new_state
        # Accelerated, both rules also ask the model's periodic state to be
        # near (within steady_tol for W's, steady_tol/10 for the state's): a
        # slow mode moves by only 1 - exp(-T/tau) of its distance in a cycle, so
        # W can look steady far from the periodic state (from the virgin start
        # at omega = 1e7 rad/s, with the damping stalled, the 31-term rubber's W
        # "converged" to 64 x its value).
        # (A singular model gives no target: that cycle is judged as cycling.)
        # target turns into its offset from the state in place (memory: a state
        # is N (M + 1) numbers; einsum, not a BLAS call, for the same reason).
        distance = 0.0
        if target is not None:
            target -= state
            distance = float(np.sqrt(np.einsum("ij,ij->", target, target) / scale))
        if (_steady(works, steady_tol) and distance <= steady_tol) or _periodic(
                None if change is None else max(change, distance), steady_tol):
            run.completed_cycles = len(works)
            run.state_changes = np.asarray(state_changes) if state is not None else None
            return
        if target is not None and change <= MODEL_CHANGE:
            # Trust the model more while its distance shrinks, less when it
            # grows (from the virgin start at omega = 10 rad/s, the 31-term
            # rubber diverged with full jumps and converged with this).
            # Judged on the absolute distance: from the glassy virgin start the
            # state shrinks by E_inf/E0 on the way, which a relative one hides.
            absolute = distance * np.sqrt(scale)
            damping = (min(1.0, 2.0 * damping) if absolute < last_distance
                       else damping / 4.0)
            last_distance = absolute
            target *= damping
            target += state
            state = target
            run.stepper.set_state(state)
    _, why = _steady_verdict(works, steady_tol)
    if state is None:
        state_rule = ("the state rule is off (it needs history='recursive', "
                      "cycles=None)")
    else:
        state_rule = (f"the internal state changed by {state_changes[-1]:.3e} "
                      "(relative) over the last cycle, above steady_tol/10 = "
                      f"{STATE_CHANGE_FRACTION * steady_tol:.3e}")
        if jump is not None:
            state_rule = (f"the internal state changed by {state_changes[-1]:.3e} "
                          "(relative) over the last cycle and, steady_state="
                          "'accelerated', the model's periodic state was "
                          f"{distance:.3e} away (damping {damping:.3g}): the larger "
                          "must be below "
                          f"steady_tol/10 = {STATE_CHANGE_FRACTION * steady_tol:.3e}")
    if jump is None:
        hint = "; steady_state='accelerated', history='recursive' jumps towards it"
    elif run.state is None and run.options.start == "virgin":
        hint = "; start='relaxed' is nearer the periodic state than the virgin start"
    else:
        hint = ""
    error = ConvergenceError(
        f"no periodic steady state after max_cycles={max_cycles} cycles: {why}; and "
        f"{state_rule}. Raise max_cycles (a Prony time tau far above the period "
        f"lets the transient fade only by about exp(-period/tau) per cycle{hint}) "
        "or steady_tol"
    )
    error.residual = abs(works[-1] - works[-2]) / max(abs(works[-1]), 1e-300)
    error.iterations = max_cycles
    raise error
