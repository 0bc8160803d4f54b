"""The linear-response estimate of the work per cycle, W = pi k E''(omega) ds^2.

For a small sinusoid s(t) = s0 - ds sin(omega t) about the mean gap s0, while
the discrete contact set C stays the one at s0, the gap condition on C,
s - h_C + G_CC p_C / E = 0 (DESIGN.md sections 1-2), is linear in s: the
pressure on C is p_C = E G_CC^-1 (h_C - s), and the load P = a 1^T p_C moves
as P = P0 - E k~ (s - s0) with the contact stiffness per unit modulus

    k~ = -(1/E) dP/ds = a 1^T G_CC^-1 1      (dimensionless: P per unit length),

G_CC the kernel at unit modulus on C (its 2 (1 - nu^2) included), a = lambda/N.
Being linear, the viscoelastic response is the elastic one with E replaced by
the relaxation modulus (Lee-Radok on a fixed set): in the steady cycle
P(t) = P0 + k~ ds (E' sin(omega t) + E'' cos(omega t)), and

    W = closed integral of P d(-s) = pi k~ E''(omega) ds^2,
    W~ = W / (E0 h_rms^2) = pi k~ (E''/E0) ds~^2   (paper's groups, DESIGN.md s. 5).

That is exact for the discrete model while C holds (to the time scheme's
error, which the estimate does not have); once the contact edges move over the
cycle it is an estimate, which over-predicts W (issue 16).

On a surface (DESIGN.md section 10) the same holds per cell, with a b in place
of a; k~ is then given per unit length lambda = Lx of the cell, k~ = -(1/E)
(dP/ds) lambda/(Lx Ly), the groups of viscorough.dimensionless: on a square
cell W~ = W/(E0 h_rms^2 lambda) = pi k~ (E''/E0) ds~^2 as on a line.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from . import _core, checks
from .material import Material
from .grid import Geometry, grid_of
from .layer import Layer, boundary_factors
from .options import Options
from .fourier import inverse_real_fft, real_fft
from .simulate import ConvergenceError, elastic_contact

__all__ = ["linear_response", "LinearResponse"]

# CG on G_CC x = 1 stops at ||r|| <= this fraction of ||1||. The error of
# k~ = a 1^T x is then e^T G_CC e <= ||r||^2 / lambda_min (CG's iterate
# minimises the energy error, so 1^T x converges quadratically in the
# residual): measured 1e-13 relative against a dense Cholesky solve at
# N = 4096 and 16384 (paper's base profile, s~0 = 0.35).
_STIFFNESS_TOL = 1e-12


@dataclass(frozen=True)
class LinearResponse:
    """The linear-response estimate at one mean gap and amplitude (SI units).

    stiffness: k~ = -(1/E) dP/ds at the mean gap, the exact contact stiffness
    of the contact set there (dimensionless: for a profile P per unit length,
    for a surface P per cell per unit length lambda/(Lx Ly), module
    docstring); 0 when nothing touches. separation: s0 (m); amplitude: ds (m);
    contact_fraction: the area fraction of that set; h_rms: the profile's or
    surface's (m), for the dimensionless work; material: whose loss modulus E''
    sets the work; cell_per_length: Lx Ly / lambda of a surface (m), 1 for a
    profile, what turns k~ back into the stiffness per cell.
    """

    stiffness: float
    separation: float
    amplitude: float
    contact_fraction: float
    h_rms: float
    material: Material
    cell_per_length: float = 1.0

    def dissipated_work(self, omega) -> np.ndarray:
        """W = pi k~ E''(omega) ds^2: J per cycle per unit length of a profile
        (per cell of a surface: times cell_per_length), at the angular
        frequencies omega (rad/s, >= 0; array in, array out)."""
        omega = _frequencies(omega)
        return np.pi * self.stiffness * self.cell_per_length * self.material.loss_modulus(
            omega) * self.amplitude**2

    def dimensionless_work(self, omega) -> np.ndarray:
        """W~ = pi k~ (E''/E0) ds~^2 at omega (rad/s), the W~ of
        viscorough.dimensionless (W / (E0 h_rms^2) on a line); for the paper's
        Omega = omega tau, pass Omega / tau."""
        return self.dissipated_work(omega) / (
            self.cell_per_length * self.material.E0 * self.h_rms**2)


def linear_response(
    profile: Geometry,
    material: Material,
    separation: float,
    amplitude: float,
    *,
    body: Optional[Layer] = None,
    options: Optional[Options] = None,
    **settings,
) -> LinearResponse:
    """The estimate W = pi k~ E''(omega) ds^2 for s(t) = separation - amplitude
    sin(omega t) (module docstring): one elastic solve at the mean gap for its
    contact set, then k~ = a 1^T G_CC^-1 1 on that set by conjugate gradients.

    Why the set's exact stiffness and not a finite difference of two solves:
    the discrete load-separation law is piecewise linear (linear on each
    contact set), so the set's stiffness is exactly what a cycle that keeps
    the set sees, while a difference quotient needs a step small enough to stay
    on one set (sets change every ~1e-4 h_rms on a fine grid) and divides the
    solves' tolerance by that step.

    separation: mean gap s0 > 0 (m); amplitude: ds in (0, separation) (m).
    body: a :class:`viscorough.Layer` (None: the half-plane or half-space);
    the solve and G_CC use its boundary factor S(q) alike.
    options / settings: the elastic solve's (:data:`viscorough.options.
    SOLVE_SETTINGS`: solver, tol, max_iterations, preconditioner).
    """
    grid = grid_of(profile)
    if not isinstance(material, Material):
        raise TypeError("material must be a viscorough.Material")
    factors = boundary_factors(body, grid.shape, grid.lengths, material.nu)
    separation = checks.positive("separation", separation, " (mean gap, m)")
    amplitude = checks.positive("amplitude", amplitude, " (m)")
    if not amplitude < separation:
        raise checks.ParameterError(
            "amplitude", f"must lie in (0, separation) = (0, {separation:g}) m (the "
            f"mean gap separation - amplitude stays > 0), got {amplitude:g}")
    # The contact set at s0 does not depend on the modulus; E0 is the relaxed
    # state about which the steady cycle oscillates.
    solution = elastic_contact(profile, material.E0, material.nu, separation=separation,
                               body=body, options=options, **settings)
    contact = np.flatnonzero(solution.pressure.ravel() > 0)
    kernel = _core.Kernel(list(grid.shape), list(grid.lengths), material.nu, factors)
    cell_per_length = grid.cell_measure / grid.lengths[0]
    stiffness = grid.element_measure * _sum_of_inverse(kernel, contact) / cell_per_length
    return LinearResponse(stiffness=float(stiffness), separation=separation,
                          amplitude=amplitude,
                          contact_fraction=contact.size / grid.points,
                          h_rms=profile.h_rms, material=material,
                          cell_per_length=cell_per_length)


def _sum_of_inverse(kernel, contact: np.ndarray) -> float:
    """1^T G_CC^-1 1 by conjugate gradients with FFT products (G_CC is positive
    definite for a proper subset C: G's only null vector, the constant, is not
    supported on C), preconditioned as the core's "fft" option by the inverse
    kernel on the whole grid restricted to C (positive definite on C for the
    same reason). Dense Cholesky gives the same to 1e-13 but costs 3.5 s at
    |C| = 3236 against 0.06 s (N = 16384); the preconditioner takes a 256 x 256
    surface at s~0 = 0.35 from 2.0 s to 0.76 s (34 iterations)."""
    if contact.size == 0:
        return 0.0
    shape = tuple(kernel.shape)
    half = shape[:-1] + (shape[-1] // 2 + 1,)
    coefficients = np.asarray(kernel.coefficients).reshape(half)
    inverse = np.zeros_like(coefficients)
    inverse[coefficients != 0] = 1.0 / coefficients[coefficients != 0]
    inverse /= kernel.size  # apply() is irfft(coefficients rfft(x)) / size
    full = np.zeros(kernel.size)

    def product(values):
        full[contact] = values
        return kernel.apply(full)[contact]

    def preconditioned(values):
        full[:] = 0.0
        full[contact] = values
        spectrum = real_fft(full.reshape(shape)) * inverse
        return inverse_real_fft(spectrum, shape).ravel()[contact]

    rhs = np.ones(contact.size)
    solution = np.zeros(contact.size)
    residual = rhs.copy()
    conditioned = preconditioned(residual)
    direction = conditioned.copy()
    inner = residual @ conditioned
    target = (_STIFFNESS_TOL * np.sqrt(rhs @ rhs))**2
    # In exact arithmetic CG ends within |C| steps; round-off may need more.
    for _ in range(4 * contact.size + 10):
        if residual @ residual <= target:
            return float(rhs @ solution)
        full[:] = 0.0
        image = product(direction)
        step = inner / (direction @ image)
        solution += step * direction
        residual -= step * image
        conditioned = preconditioned(residual)
        new_inner = residual @ conditioned
        direction = conditioned + (new_inner / inner) * direction
        inner = new_inner
    raise ConvergenceError(
        f"contact stiffness: CG on the {contact.size} contact points did not reach "
        f"the relative residual {_STIFFNESS_TOL:g} (got "
        f"{np.sqrt((residual @ residual) / (rhs @ rhs)):.3e})")


def _frequencies(omega) -> np.ndarray:
    try:
        omega = np.asarray(omega, dtype=float)
    except (TypeError, ValueError):
        raise checks.ParameterError(
            "omega", f"must be numbers (angular frequency, rad/s), got {omega!r}"
        ) from None
    if not np.all(np.isfinite(omega) & (omega >= 0)):
        bad = omega[~(np.isfinite(omega) & (omega >= 0))].ravel()[0]
        raise checks.ParameterError(
            "omega", f"must be finite and >= 0 (angular frequency, rad/s), got {bad}")
    return omega
