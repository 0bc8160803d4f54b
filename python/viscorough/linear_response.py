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

Moving edges (edges="moving", opt-in). The steady cycle's pressure swing is
R = |E*(omega)|/E0 times an elastic cycle's at the same ds, while its
displacement swing is ds. So the two edges of the set move on different
scales: while the gap opens, a point leaves when its pressure reaches 0, as in
an elastic opening by A = R ds; while it closes, a point outside enters when
its gap closes, and the gap outside moves as the displacement does, as in an
elastic closing by ds only (G dp / |E*| does not depend on the modulus). Over
the cycle the set spans C(s0 - ds) to C(s0 + A), and the stiffness the cycle
sees is the mean of k~ over that span, the secant of the elastic law P~(s)
(load per unit modulus, per unit lambda on a surface):

    k~_moving(omega) = (P~(s0 - ds) - P~(s0 + A)) / (ds + A),   A = ds |E*|/E0,

equal to k~ while one contact set covers the span (P~ is linear on a set), so
-> k~ as ds -> 0; for an elastic solid (R = 1) the symmetric secant. A model,
not an exact result, with no fitted constant: on 48 held-out points (4
profiles, Omega = 1 to 50, ds~ = 3.5e-3 to 0.035) |W/W_sim - 1| is median 0.4 %,
worst 4.0 % against 4.9 % / 75 % for the fixed set; the alternatives measured
(k~ at s0 + A/2, the symmetric secant over s0 +- A, the opening secant over
s0 .. s0 + A, the mean of the two halves' secants) do worse: worst 19 %, 485 %,
9 %, 41 % (bench/edge_correction.py; table in LinearResponse.dissipated_work).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Optional

import numpy as np

from . import _core, checks
from .material import Material
from .grid import Geometry, grid_of
from .layer import Layer, boundary_factors
from .options import Options
from .fourier import inverse_real_fft, real_fft
from .simulate import ConvergenceError, elastic_contact

__all__ = ["linear_response", "LinearResponse", "EDGES"]

# dissipated_work's edge models: the contact set at s0 held over the cycle
# (exact while it holds), or its edges moving (module docstring).
EDGES = ("fixed", "moving")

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
    profile, what turns k~ back into the stiffness per cell. elastic_solve:
    s -> (P~(s), contact set), P~ the elastic load per unit modulus in k~'s
    units (m), for edges="moving" (set by linear_response; None: only
    "fixed" is available).
    """

    stiffness: float
    separation: float
    amplitude: float
    contact_fraction: float
    h_rms: float
    material: Material
    cell_per_length: float = 1.0
    elastic_solve: Optional[Callable[[float], tuple]] = field(
        default=None, repr=False, compare=False)

    def dissipated_work(self, omega, edges: str = "fixed") -> np.ndarray:
        """W = pi k~ E''(omega) ds^2: J per cycle per unit length of a profile
        (per cell of a surface: times cell_per_length), at the angular
        frequencies omega (rad/s, >= 0; array in, array out).

        edges: "fixed" (default) uses k~ of the set at s0, exact while that
        set holds over the cycle, an over-prediction once the edges move;
        "moving" uses moving_stiffness(omega) (module docstring), one more
        elastic solve per distinct frequency. Measured |W_est/W - 1| against
        full simulations (bench/edge_correction.py, results in
        bench/results/edge_correction.txt: the paper's solid, s~0 = 0.35,
        steady state; 64 steps per cycle on profiles, 32 on surfaces),
        median / worst:

            Omega                           1          3          8          50
            calibration     fixed    0.1/3.4%  1.6/13%   5.5/35%   12/66%
            (1 profile,     moving   0.1/0.3%  0.3/1.3%  0.4/0.7%  0.2/3.3%
            24 points)
            held out        fixed    0.6/8.4%  2.3/19%   9.4/43%   17/75%
            (4 profiles,    moving   0.1/1.1%  0.3/0.9%  0.5/1.0%  1.0/4.0%
            48 points)
            surfaces        fixed    1.4/3.0%     -      17/30%    30/55%
            (3, 18 points)  moving   0.4/0.7%     -      0.1/0.2%  1.7/3.1%

        Calibration: H = 0.7, N = 2048, ds~ = 1e-4 to 0.035 (the model has no
        fitted constant; this profile only chose it among candidates); held
        out: H = 0.6/0.7/0.9, N = 2048 and 4096, ds~ = 3.5e-3/0.01/0.035;
        surfaces: H = 0.6/0.7/0.9 at 128^2 and 256^2, ds~ = 3.5e-3/0.035.
        "fixed" over-predicts (-0.2 % to +75 %), "moving" lies within -1.3 %
        to +4.0 %. "moving" is worst where the opening swing A = ds |E*|/E0
        nears the mean gap (Omega = 50 at ds~ = 0.035, A ~ s0: over by 1.6 to
        4.0 %; elsewhere within 1.6 %); at low Omega (Omega = 1, |E*|/E0 =
        1.4) the edges move little and "fixed" is within 1.4 % up to ds~ =
        0.01, "moving" within 0.6 %.
        """
        omega = _frequencies(omega)
        edges = checks.choice("edges", edges, EDGES)
        stiffness = self.stiffness if edges == "fixed" else self.moving_stiffness(omega)
        return np.pi * stiffness * self.cell_per_length * self.material.loss_modulus(
            omega) * self.amplitude**2

    def dimensionless_work(self, omega, edges: str = "fixed") -> np.ndarray:
        """W~ = pi k~ (E''/E0) ds~^2 at omega (rad/s), the W~ of
        viscorough.dimensionless (W / (E0 h_rms^2) on a line); for the paper's
        Omega = omega tau, pass Omega / tau. edges: as dissipated_work."""
        return self.dissipated_work(omega, edges) / (
            self.cell_per_length * self.material.E0 * self.h_rms**2)

    def moving_stiffness(self, omega) -> np.ndarray:
        """k~_moving(omega) = (P~(s0 - ds) - P~(s0 + A)) / (ds + A), A = ds
        |E*(omega)|/E0 (module docstring): the mean of k~ over the span the
        contact set sweeps in the steady cycle; array shaped as omega."""
        omega = _frequencies(omega)
        if self.elastic_solve is None:
            raise checks.ParameterError(
                "edges", "'moving' needs the elastic load law P~(s): build the "
                "estimate with viscorough.linear_response")
        s0, ds = self.separation, self.amplitude
        closed, closed_set = self.elastic_solve(s0 - ds)
        mean_set = self.elastic_solve(s0)[1]
        closes_on_mean = np.array_equal(closed_set, mean_set)
        swings = ds * np.abs(self.material.complex_modulus(omega)) / self.material.E0
        unique, where = np.unique(swings, return_inverse=True)
        secants = np.empty(unique.size)
        for i, swing in enumerate(unique):
            opened, opened_set = self.elastic_solve(s0 + swing)
            if closes_on_mean and np.array_equal(opened_set, mean_set):
                # One set over the span (sets nest as s grows): P~ is linear
                # there, its secant is k~, which has no solve error divided by
                # the span (measured 2e-6 at a span of 2.4e-6 h_rms).
                secants[i] = self.stiffness
            else:
                secants[i] = (closed - opened) / (ds + swing)
        return secants[where].reshape(omega.shape)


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
    The estimate keeps the elastic solve (profile, body, options) for
    edges="moving", which solves again at s0 - ds and s0 + ds |E*|/E0.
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
    scale = material.E0 * cell_per_length
    solves = {separation: (solution.load / scale, solution.pressure > 0)}

    def elastic_solve(gap: float):
        # (P~(s), contact set) by the same solve as at s0; cached, as the
        # secants of many frequencies share the one at s0 - ds.
        if gap not in solves:
            other = elastic_contact(profile, material.E0, material.nu, separation=gap,
                                    body=body, options=options, **settings)
            solves[gap] = (other.load / scale, other.pressure > 0)
        return solves[gap]

    return LinearResponse(stiffness=float(stiffness), separation=separation,
                          amplitude=amplitude,
                          contact_fraction=contact.size / grid.points,
                          h_rms=profile.h_rms, material=material,
                          cell_per_length=cell_per_length, elastic_solve=elastic_solve)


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
