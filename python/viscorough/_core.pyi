"""Type stub of the compiled core (python/bindings): Kernel, Material,
solvers and the Stepper. The public API is the plain-Python package."""

from typing import Sequence

import numpy as np
import numpy.typing as npt

class ConvergenceError(RuntimeError):
    residual: float
    iterations: int

class Control:
    mean_gap: "Control"
    load: "Control"

class Start:
    virgin: "Start"
    relaxed: "Start"

class Scheme:
    paper: "Scheme"
    linear: "Scheme"

class SolverOptions:
    tolerance: float
    max_iterations: int
    def __init__(
        self, tolerance: float = 1e-10, max_iterations: int = 20000,
        preconditioner: str = "patch",
    ) -> None: ...

class Kernel:
    def __init__(
        self, size: int, length: float, poisson_ratio: float,
        boundary_factor: Sequence[float] = ...,
    ) -> None: ...
    @property
    def size(self) -> int: ...
    @property
    def length(self) -> float: ...
    @property
    def element_width(self) -> float: ...
    @property
    def coefficients(self) -> list[float]: ...
    @property
    def influence(self) -> np.ndarray: ...
    def apply(self, values: npt.ArrayLike) -> np.ndarray: ...
    def dense(self, indices: Sequence[int]) -> np.ndarray: ...

class Material:
    rubbery_modulus: float
    creep_coefficients: list[float]
    relaxation_times: list[float]
    poisson_ratio: float
    glassy_modulus: float
    def __init__(
        self, rubbery_modulus: float, creep_coefficients: Sequence[float],
        relaxation_times: Sequence[float], poisson_ratio: float,
    ) -> None: ...
    def creep(self, time: float) -> float: ...

def solve_contact(
    heights: npt.ArrayLike, length: float, poisson_ratio: float, compliance: float,
    control: Control, value: float, solver: str, options: SolverOptions,
    initial_pressure: npt.ArrayLike = ...,
) -> dict: ...

class Stepper:
    def __init__(
        self, heights: npt.ArrayLike, length: float, material: Material,
        scheme: str = "linear", solver: str = "cg", history: str = "recursive",
        solver_options: SolverOptions = ..., warm_start_period: int = 0,
    ) -> None: ...
    def reset(self, start: Start, control: Control, initial_value: float) -> None: ...
    def run(
        self, times: Sequence[float], control: Control, values: Sequence[float],
        keep: Sequence[int] = ...,
    ) -> dict: ...
    def state(self) -> np.ndarray: ...
    def set_state(self, state: npt.ArrayLike) -> None: ...
    def last_cycle_pressures(self) -> np.ndarray: ...
    def seed_warm_start(self, cycle: npt.ArrayLike) -> None: ...
    @property
    def pressure(self) -> np.ndarray: ...
    @property
    def gap(self) -> np.ndarray: ...
    def displacement(self) -> np.ndarray: ...
    @property
    def steps_taken(self) -> int: ...
