"""Time-stepped viscoelastic contact (the C++ Stepper) and one-shot elastic solves."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional, Sequence, Union

import numpy as np
from scipy.optimize import brentq

from . import _core
from .laws import LoadHistory, SeparationHistory, SinusoidalSeparation
from .material import Material
from .profile import Profile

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

SCHEMES = ("paper", "linear")
SOLVERS = ("cg", "active-set")
PRECONDITIONERS = ("patch", "fft", "none")
HISTORIES = ("recursive", "full-sum")
STARTS = ("virgin", "relaxed")
WARM_STARTS = ("previous-cycle", "extrapolate")

Law = Union[SinusoidalSeparation, SeparationHistory, LoadHistory]


def _check_choice(name: str, value: str, allowed: Sequence[str]) -> None:
    if value not in allowed:
        raise ValueError(f"{name} must be one of {', '.join(map(repr, allowed))}, "
                         f"got {value!r}")


def _check_tolerance(name: str, value: float) -> None:
    if not (np.isfinite(value) and 0 < value < 1):
        raise ValueError(f"{name} must lie in (0, 1), got {value}")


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


def _check_paper_steps(material: Material, times: np.ndarray,
                       period: Optional[float] = None) -> None:
    """Refuse a time grid with a step over the paper scheme's limit (see above).

    times: the grid, step 0 (a jump) first; period: given for the periodic grid
    (uniform steps, so its first step stands for all), whose steps_per_cycle the
    message then says how to raise.
    """
    steps = np.diff(times)
    twice_glassy = 2.0 * float(material.creep(0.0))
    creep = material.creep(steps)
    over = np.flatnonzero(creep > twice_glassy)
    if not over.size:
        return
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

    time (s), separation s (m), load P (N/m), contact_area A (m),
    contact_fraction A/lambda, iterations and residual of each contact solve;
    pressure and displacement (m) have one row per entry of field_times.
    state_changes: for a periodic run to the steady state (cycles=None,
    history="recursive"), the relative change of the internal state over each
    cycle, ||X_end - X_start|| / ||X_end|| (Frobenius, over the internal
    variables and the last pressure); None otherwise.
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
    profile: Profile
    material: Material
    law: Law
    steps_per_cycle: Optional[int] = None
    cycles: Optional[int] = None
    options: dict = field(default_factory=dict)
    final_state: Optional[State] = None
    state_changes: Optional[np.ndarray] = None

    @property
    def contact_fraction(self) -> np.ndarray:
        return self.contact_area / self.profile.length

    def cycle_slices(self) -> list:
        """Index slices of each completed cycle, both ends included."""
        if self.steps_per_cycle is None:
            raise ValueError("cycles are defined only for a periodic law on the "
                             "default time grid (times=None)")
        n = self.steps_per_cycle
        completed = (self.time.size - 1) // n
        return [slice(c * n, (c + 1) * n + 1) for c in range(completed)]

    def dissipated_work(self, quadrature: str = "time") -> np.ndarray:
        """W per completed cycle (J/m): W = closed integral of P d(-s) >= 0.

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
        _check_choice("quadrature", quadrature, ("time", "separation"))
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
    pressure (Pa, DESIGN.md section 3): everything the future depends on.
    cycle_pressures: the pressures of the last cycle, phases 0..n ((n + 1) x N,
    Pa) when the run had a periodic grid of n = steps_per_cycle steps; a run
    started from this state with the same steps_per_cycle warm-starts its first
    cycle from them. None otherwise.
    """

    internal_state: np.ndarray
    separation: float
    cycle_pressures: Optional[np.ndarray] = None
    steps_per_cycle: Optional[int] = None


@dataclass
class ElasticSolution:
    """An elastic contact at one separation or load (SI units)."""

    pressure: np.ndarray
    gap: np.ndarray
    displacement: np.ndarray
    separation: float
    load: float
    contact_area: float
    contact_fraction: float
    iterations: int
    residual: float


def _solver_options(tol: float, max_iterations: int, preconditioner: str = "patch"):
    _check_tolerance("tol", tol)
    if int(max_iterations) < 1:
        raise ValueError(f"max_iterations must be >= 1, got {max_iterations}")
    _check_choice("preconditioner", preconditioner, PRECONDITIONERS)
    return _core.SolverOptions(
        tol=float(tol), max_iterations=int(max_iterations),
        preconditioner=preconditioner,
    )


def elastic_contact(
    profile: Profile,
    E: float,
    nu: float = 0.5,
    separation: Optional[float] = None,
    load: Optional[float] = None,
    solver: str = "cg",
    tol: float = 1e-10,
    max_iterations: int = 20000,
    preconditioner: str = "patch",
) -> ElasticSolution:
    """Contact of the rigid profile on an elastic half-plane (modulus E, Pa).

    Give exactly one of separation (mean gap s > 0, m) or load (P > 0, N/m).
    """
    material = Material.elastic(E, nu)
    _check_choice("solver", solver, SOLVERS)
    if (separation is None) == (load is None):
        raise ValueError("give exactly one of separation or load")
    if separation is not None:
        if not (np.isfinite(separation) and separation > 0):
            raise ValueError(f"separation must be > 0 (mean gap, m), got {separation}")
        control, value = _core.Control.separation, float(separation)
    else:
        if not (np.isfinite(load) and load > 0):
            raise ValueError(f"load must be > 0 (N/m), got {load}")
        control, value = _core.Control.load, float(load)
    options = _solver_options(tol, max_iterations, preconditioner)
    out = _core.solve_contact(
        profile.heights, profile.length, material.nu, 1.0 / material.E0, control,
        value, solver, options,
    )
    pressure = out.pressure
    area = profile.spacing * np.count_nonzero(pressure > 0)
    kernel = _core.Kernel(profile.size, profile.length, material.nu)
    displacement = kernel.apply(pressure / material.E0)
    return ElasticSolution(
        pressure=pressure,
        gap=out.gap,
        displacement=displacement,
        separation=out.separation,
        load=out.load,
        contact_area=area,
        contact_fraction=area / profile.length,
        iterations=out.iterations,
        residual=out.residual,
    )


def _check_keep_fields(keep_fields, periodic_grid: bool):
    """keep_fields checked before anything is computed: None, a choice, or 1D times."""
    if keep_fields is None:
        return None
    if isinstance(keep_fields, str):
        _check_choice("keep_fields", keep_fields, ("all", "last-cycle"))
        if keep_fields == "last-cycle" and not periodic_grid:
            raise ValueError("keep_fields='last-cycle' needs a periodic law on the "
                             "default time grid (times=None)")
        return keep_fields
    wanted = np.atleast_1d(np.asarray(keep_fields, dtype=float))
    if wanted.ndim != 1 or not np.all(np.isfinite(wanted)):
        raise ValueError("keep_fields must be None, 'all', 'last-cycle' or 1D times")
    if periodic_grid and np.any(wanted < 0):
        raise ValueError("keep_fields times must be >= 0 (the law starts at t = 0)")
    return wanted


def _keep_indices(keep_fields, times: np.ndarray, last_cycle: Optional[slice]):
    """Global step indices whose fields are kept."""
    if keep_fields is None:
        return np.zeros(0, dtype=int)
    if isinstance(keep_fields, str):
        _check_choice("keep_fields", keep_fields, ("all", "last-cycle"))
        if keep_fields == "all":
            return np.arange(times.size)
        return np.arange(times.size)[last_cycle]
    wanted = np.atleast_1d(np.asarray(keep_fields, dtype=float))
    if wanted.ndim != 1 or not np.all(np.isfinite(wanted)):
        raise ValueError("keep_fields must be None, 'all', 'last-cycle' or 1D times")
    if np.any(wanted < times[0]) or np.any(wanted > times[-1]):
        raise ValueError(
            f"keep_fields times must lie in [{times[0]}, {times[-1]}], the simulated "
            "time range"
        )
    return np.unique(np.abs(times[None, :] - wanted[:, None]).argmin(axis=1))


def simulate(
    profile: Profile,
    material: Material,
    law: Law,
    times: Optional[Sequence[float]] = None,
    steps_per_cycle: int = 64,
    cycles: Optional[int] = None,
    scheme: str = "linear",
    solver: str = "cg",
    history: str = "recursive",
    start: Union[str, State] = "virgin",
    tol: float = 1e-10,
    steady_tol: float = 1e-4,
    keep_fields=None,
    max_cycles: int = 200,
    max_iterations: int = 20000,
    preconditioner: str = "patch",
    warm_start: str = "previous-cycle",
) -> Result:
    """Step the viscoelastic contact through the law (DESIGN.md section 3).

    Time grid: `times` if given; otherwise, for a periodic law, steps_per_cycle
    steps per period over `cycles` periods, or (cycles=None) period after period
    until the periodic steady state: W within steady_tol (relative) of its limit
    by the geometric-tail rule, or a cycle that brings the internal state back
    to within steady_tol / 10 of where it started (Result.state_changes); for a
    piecewise-linear law, its own knot times.

    keep_fields: None, "all", "last-cycle", or times at which p(x) and u(x) are
    kept (the nearest steps).

    preconditioner (solver="cg" under separation control): "patch" (two-level:
    exact per contact patch plus patch levels; the default), "fft" (inverse
    kernel) or "none" (plain projected CG).

    start: "virgin" (unloaded body), "relaxed" (a long hold at s(0)), or a
    State (`result.final_state` of an earlier run on the same profile and
    material, history="recursive"): the body continues from it, and a periodic
    run with the same steps_per_cycle takes its last cycle as the previous one
    for the warm start. Starting a frequency's run from the steady state of a
    neighbouring frequency reaches its own steady state in fewer cycles.

    warm_start: the first guess of each contact solve. "previous-cycle" (periodic
    law on the default grid): from the second cycle on, the last pressure plus
    the increment the previous cycle took at the same phase, exact once the
    cycle is steady; before that, and for any other grid, the linear
    extrapolation of the last two pressures ("extrapolate"). Only the iteration
    count depends on it, never the solution (to tol).
    """
    if not isinstance(profile, Profile):
        raise TypeError("profile must be a viscorough.Profile")
    if not isinstance(material, Material):
        raise TypeError("material must be a viscorough.Material")
    if not isinstance(law, (SinusoidalSeparation, SeparationHistory, LoadHistory)):
        raise TypeError("law must be a SinusoidalSeparation, SeparationHistory or "
                        "LoadHistory")
    _check_choice("scheme", scheme, SCHEMES)
    _check_choice("solver", solver, SOLVERS)
    _check_choice("history", history, HISTORIES)
    if not isinstance(start, State):
        _check_choice("start", start, STARTS)
    _check_tolerance("steady_tol", steady_tol)
    _check_choice("warm_start", warm_start, WARM_STARTS)
    options = _solver_options(tol, max_iterations, preconditioner)
    control = _core.Control.load if law.control == "load" else _core.Control.separation

    steps_per_cycle_used = None
    if times is not None:
        times = np.asarray(times, dtype=float)
        if times.ndim != 1 or times.size < 1 or not np.all(np.isfinite(times)):
            raise ValueError("times must be a non-empty 1D array of finite values")
        if np.any(np.diff(times) <= 0):
            raise ValueError("times must be strictly increasing")
    elif law.periodic:
        if int(steps_per_cycle) != steps_per_cycle or steps_per_cycle < 4:
            raise ValueError(
                f"steps_per_cycle must be an integer >= 4, got {steps_per_cycle}"
            )
        steps_per_cycle_used = int(steps_per_cycle)
        if cycles is not None and (int(cycles) != cycles or cycles < 1):
            raise ValueError(f"cycles must be None or an integer >= 1, got {cycles}")
        if int(max_cycles) < 2:
            raise ValueError(f"max_cycles must be >= 2, got {max_cycles}")
    else:
        times = law.default_times()
    keep_fields = _check_keep_fields(keep_fields, steps_per_cycle_used is not None)
    if scheme == "paper":
        if steps_per_cycle_used is None:
            _check_paper_steps(material, times)
        else:
            _check_paper_steps(material, law.period / steps_per_cycle_used
                               * np.arange(2.0), period=law.period)

    periodic_warm_start = steps_per_cycle_used is not None and warm_start == "previous-cycle"
    stepper = _core.Stepper(
        profile.heights, profile.length, material.to_core(), scheme=scheme,
        solver=solver, history=history, solver_options=options,
        warm_start_period=steps_per_cycle_used if periodic_warm_start else 0,
    )

    def run_chunk(chunk_times: np.ndarray, keep: np.ndarray) -> dict:
        values = law(chunk_times)
        return stepper.run(list(chunk_times), control, list(values), list(keep))

    def initial(first_time: float) -> None:
        value = float(law(np.asarray([first_time]))[0])
        if isinstance(start, State):
            # The first step (at time 0, a jump) then leaves the body as it is
            # when the control there is the state's: s(0) = state.separation.
            stepper.reset(_core.Start.virgin, control, value)
            stepper.set_state(start.internal_state)
            if (periodic_warm_start and start.cycle_pressures is not None
                    and start.steps_per_cycle == steps_per_cycle_used):
                stepper.seed_warm_start(start.cycle_pressures)
            return
        stepper.reset(_core.Start.relaxed if start == "relaxed" else _core.Start.virgin,
                      control, value)

    chunks = []
    completed_cycles = None
    state_changes = None
    if steps_per_cycle_used is None:
        initial(float(times[0]))
        keep = _keep_indices(keep_fields, times, None)
        chunks.append((times, run_chunk(times, keep)))
    else:
        n = steps_per_cycle_used
        dt = law.period / n
        initial(0.0)
        if cycles is not None:
            times = dt * np.arange(int(cycles) * n + 1)
            last = slice((int(cycles) - 1) * n, int(cycles) * n + 1)
            keep = _keep_indices(keep_fields, times, last)
            chunks.append((times, run_chunk(times, keep)))
            completed_cycles = int(cycles)
        else:
            chunks, completed_cycles, state_changes = _run_to_steady_state(
                run_chunk, law, dt, n, steady_tol, int(max_cycles), keep_fields,
                stepper.state if history == "recursive" else None, tol=tol,
            )

    def gather(key):
        return np.concatenate([getattr(record, key) for _, record in chunks])

    all_times = gather("time")
    pressure = [record.pressure for _, record in chunks if record.pressure.size]
    displacement = [
        record.displacement for _, record in chunks if record.displacement.size
    ]
    field_times = np.concatenate(
        [chunk_times[record.field_steps.astype(int)] for chunk_times, record in chunks]
    )
    n_points = profile.size
    final_state = None
    if history == "recursive":
        cycle_pressures = stepper.last_cycle_pressures() if periodic_warm_start else None
        final_state = State(
            internal_state=stepper.state(), separation=float(gather("separation")[-1]),
            cycle_pressures=cycle_pressures if cycle_pressures is not None
            and cycle_pressures.size else None,
            steps_per_cycle=steps_per_cycle_used,
        )
    return Result(
        time=all_times,
        separation=gather("separation"),
        load=gather("load"),
        contact_area=gather("contact_area"),
        iterations=gather("iterations"),
        residual=gather("residual"),
        pressure=np.vstack(pressure) if pressure else np.zeros((0, n_points)),
        displacement=np.vstack(displacement) if displacement else np.zeros((0, n_points)),
        field_times=field_times,
        profile=profile,
        material=material,
        law=law,
        steps_per_cycle=steps_per_cycle_used,
        cycles=completed_cycles,
        options=dict(scheme=scheme, solver=solver, history=history,
                     start=start if isinstance(start, str) else "state",
                     tol=tol, steady_tol=steady_tol, warm_start=warm_start),
        final_state=final_state,
        state_changes=state_changes,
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


def _periodic(state_change, steady_tol) -> bool:
    return state_change is not None and state_change <= STATE_CHANGE_FRACTION * steady_tol


def _run_to_steady_state(run_chunk, law, dt, n, steady_tol, max_cycles, keep_fields,
                         cycle_state=None, tol=0.0):
    """Cycle after cycle until the steady state: W within steady_tol of its limit
    (:func:`_steady`), or a cycle that brings the internal state back to where it
    started (`cycle_state` reads it; :func:`_periodic`). After a transient that
    dies within a cycle (low Omega) that takes two cycles where the W rule takes
    three.

    Requested fields are kept as each cycle runs; with "last-cycle" the previous
    cycle's fields are dropped when a new cycle completes.
    """
    chunks = []
    first = np.zeros(1)
    # The step at t = 0 opens the first cycle: its fields are wanted for "all",
    # for "last-cycle" (until a later cycle completes) and for times <= dt/2.
    keep_first = isinstance(keep_fields, str) or (
        keep_fields is not None and np.any(keep_fields <= dt / 2)
    )
    chunks.append((first, run_chunk(first, np.zeros(int(keep_first), dtype=int))))
    works, state_changes = [], []
    state = cycle_state() if cycle_state is not None else None
    previous_tail = (chunks[0][1].load[-1], chunks[0][1].separation[-1])
    for cycle in range(max_cycles):
        cycle_times = dt * np.arange(cycle * n + 1, (cycle + 1) * n + 1)
        if keep_fields is None:
            keep = np.zeros(0, dtype=int)
        elif isinstance(keep_fields, str):
            _check_choice("keep_fields", keep_fields, ("all", "last-cycle"))
            keep = np.arange(n)
        else:
            wanted = np.atleast_1d(np.asarray(keep_fields, dtype=float))
            inside = wanted[(wanted > cycle_times[0] - dt / 2)
                            & (wanted <= cycle_times[-1] + dt / 2)]
            keep = np.unique(np.abs(cycle_times[None, :] - inside[:, None]).argmin(1))
        record = run_chunk(cycle_times, keep)
        if isinstance(keep_fields, str) and keep_fields == "last-cycle":
            # Only the final cycle's fields are wanted, both ends included (as in
            # Result.cycle_slices): keep the previous chunk's last step only.
            for _, older in chunks[:-1]:
                _drop_fields(older, keep_last=False)
            _drop_fields(chunks[-1][1], keep_last=True)
        chunks.append((cycle_times, record))
        load = np.concatenate([[previous_tail[0]], record.load])
        separation = np.concatenate([[previous_tail[1]], record.separation])
        times = np.concatenate([[cycle_times[0] - dt], cycle_times])
        previous_tail = (load[-1], separation[-1])
        works.append(_cycle_work(times, load, separation, law, tol=tol))
        change = None
        if state is not None:
            new_state = cycle_state()
            # Sums of squares, not np.linalg.norm: its BLAS call wakes
            # OpenBLAS threads that then spin against the solver (measured: a
            # study case 70 % slower).
            change = float(np.sqrt(np.square(new_state - state).sum()
                                   / max(np.square(new_state).sum(), 1e-300)))
            state_changes.append(change)
            state = new_state
        if _steady(works, steady_tol) or _periodic(change, steady_tol):
            return chunks, len(works), (np.asarray(state_changes)
                                        if state is not None else None)
    _, why = _steady_verdict(works, steady_tol)
    if state is None:
        state_rule = ("the state rule is off (it needs history='recursive', "
                      "cycles=None)")
    else:
        state_rule = (f"the internal state changed by {state_changes[-1]:.3e} "
                      "(relative) over the last cycle, above steady_tol/10 = "
                      f"{STATE_CHANGE_FRACTION * steady_tol:.3e}")
    error = ConvergenceError(
        f"no periodic steady state after max_cycles={max_cycles} cycles: {why}; and "
        f"{state_rule}. Raise max_cycles (a Prony time tau far above the period "
        "lets the transient fade only by about exp(-period/tau) per cycle) or "
        "steady_tol"
    )
    error.residual = abs(works[-1] - works[-2]) / max(abs(works[-1]), 1e-300)
    error.iterations = max_cycles
    raise error
