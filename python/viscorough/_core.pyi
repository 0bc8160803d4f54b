"""Type stub of the compiled core (python/bindings): Kernel, Material,
solvers and the Stepper. The public API is the plain-Python package."""

from typing import Any, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

class ConvergenceError(RuntimeError):
    residual: float
    iterations: int

class Control:
    separation: "Control"
    load: "Control"

class Start:
    virgin: "Start"
    relaxed: "Start"

class Scheme:
    paper: "Scheme"
    linear: "Scheme"

class SolverOptions:
    tol: float
    max_iterations: int
    def __init__(
        self, tol: float = ..., max_iterations: int = ...,
        preconditioner: str = "cluster",
    ) -> None: ...

class Kernel:
    """Fields are flat arrays in the grid's C order; shape is [N] or [nx, ny]."""
    def __init__(
        self, shape: Sequence[int], lengths: Sequence[float], nu: float,
        boundary_factor: Sequence[float] = ...,
    ) -> None: ...
    @property
    def size(self) -> int: ...
    @property
    def shape(self) -> list[int]: ...
    @property
    def lengths(self) -> list[float]: ...
    @property
    def element_measure(self) -> float: ...
    @property
    def wavenumbers(self) -> list[float]: ...
    @property
    def coefficients(self) -> list[float]: ...
    @property
    def influence(self) -> np.ndarray: ...
    def apply(self, values: npt.ArrayLike) -> np.ndarray: ...
    def dense(self, indices: Sequence[int]) -> np.ndarray: ...

def write_fftw_wisdom(path: str, shapes: Sequence[Sequence[int]], planner: str) -> None:
    """Measured FFTW plans for these grid shapes, as wisdom in the file `path`."""

class Material:
    E0: float
    creep_coefficients: list[float]
    times: list[float]
    nu: float
    E_inf: float
    def __init__(
        self, E0: float, creep_coefficients: Sequence[float],
        times: Sequence[float], nu: float,
    ) -> None: ...
    def creep(self, time: float) -> float: ...

class ContactSolution:
    """One step problem solved: p (Pa), g (m), s (m), P (N/m)."""
    pressure: np.ndarray
    gap: np.ndarray
    separation: float
    load: float
    iterations: int
    residual: float
    fallbacks: int  # the cluster preconditioner stagnated: FFT from there on
    # As in RunRecord: where the solve started (tol's measure) and its
    # iterations by kind (they sum to iterations; all 0 for the active set).
    initial_residual: float
    cg_steps: int
    expansion_steps: int
    proportioning_steps: int

def solve_contact(
    heights: npt.ArrayLike, shape: Sequence[int], lengths: Sequence[float],
    nu: float, compliance: float,
    control: Control, value: float, solver: str, options: SolverOptions,
    initial_pressure: npt.ArrayLike = ...,
    boundary_factor: Sequence[float] = ...,
) -> ContactSolution: ...

class RunRecord:
    """Stepper.run's observables per step, and the kept fields (rows)."""
    time: np.ndarray
    separation: np.ndarray
    load: np.ndarray
    contact_area: np.ndarray
    residual: np.ndarray
    iterations: np.ndarray
    field_steps: np.ndarray
    pressure: np.ndarray
    displacement: np.ndarray
    initial_residual: np.ndarray
    cg_steps: np.ndarray
    expansion_steps: np.ndarray
    proportioning_steps: np.ndarray

class PressureCycle:
    """A cycle of pressures (phases, N) kept sparse; picklable."""
    @property
    def shape(self) -> Tuple[int, int]: ...
    def __len__(self) -> int: ...
    @property
    def nbytes(self) -> int: ...
    def dense(self) -> np.ndarray: ...
    def contact_bits(self) -> np.ndarray:
        """uint8 (phases, ceil(N / 8)): np.packbits(dense() > 0, axis=1,
        bitorder="little")."""
    def __array__(self, dtype: Any = None, copy: Any = None) -> np.ndarray: ...

class Stepper:
    def __init__(
        self, heights: npt.ArrayLike, shape: Sequence[int], lengths: Sequence[float],
        material: Material, scheme: str = "linear", solver: str = "cg", history: str = "recursive",
        solver_options: SolverOptions = ..., warm_start_period: int = 0,
        boundary_factor: Sequence[float] = ...,
    ) -> None: ...
    def reset(self, start: Start, control: Control, initial_value: float) -> None: ...
    def run(
        self, times: Sequence[float], control: Control, values: Sequence[float],
        keep: Sequence[int] = ...,
    ) -> RunRecord: ...
    def state(self) -> np.ndarray: ...
    def set_state(self, state: npt.ArrayLike) -> None: ...
    def last_cycle_pressures(self) -> np.ndarray: ...
    def last_cycle_contact_groups(
        self, first: int = 0
    ) -> Tuple[np.ndarray, np.ndarray]:
        """(patterns, group): the points grouped by p > 0 over the last cycle's
        phases first..; patterns uint64 (G, ceil(phases / 64)), phase first + k at
        bit k % 64 of word k // 64, in the order first met; group int64 (N,), each
        point's row. Without the dense cycle."""
    def take_last_cycle_pressures(self) -> PressureCycle: ...
    def seed_warm_start(self, cycle: Union[PressureCycle, npt.ArrayLike]) -> None: ...
    @property
    def pressure(self) -> np.ndarray: ...
    @property
    def gap(self) -> np.ndarray: ...
    def displacement(self) -> np.ndarray: ...
    @property
    def steps_taken(self) -> int: ...
