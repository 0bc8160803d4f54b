"""Self-affine random profiles with a roll-off (paper Eqs. 8-11, DESIGN.md s. 6)."""

from __future__ import annotations

import numpy as np

from . import checks
from .profile import Profile, _cosine_synthesis

__all__ = ["self_affine_profile", "AMPLITUDES"]

AMPLITUDES = ("deterministic", "gaussian")


def self_affine_profile(
    h_rms: float,
    m2: float,
    hurst: float,
    rolloff: int = 4,
    scales: int = 128,
    points_per_min_wavelength: int = 32,
    seed=None,
    amplitudes: str = "deterministic",
) -> Profile:
    """One period of a random self-affine profile with exactly h_rms and m2.

    Paper Eqs. 8-11:

        h(x) = sum_{k = k_r}^{k_c} A_k cos(k q_lambda x + phi_k),
        q_lambda = 2 pi / lambda,  k_r = rolloff (N0),  k_c = rolloff * scales (N0 N),

    sampled at x_i = i lambda / N_grid, N_grid = points_per_min_wavelength * k_c
    (the paper's 32 * 4 * 128 = 16384), and synthesised by one inverse real FFT.

    PSD convention (the package's, :mod:`viscorough.profile`): one-sided on
    q_k = k q_lambda, with h_rms^2 = sum_k C(q_k) dq and m2 = sum_k q_k^2 C(q_k) dq,
    dq = q_lambda, so a mode A_k cos(...) has C(q_k) = A_k^2 / (2 dq). The
    generated spectrum is paper Eq. 9,

        C(q) = C0 (q / q_r)^-(2H + 1) for q_r <= q <= q_c, zero otherwise,

    q_r = k_r q_lambda, q_c = k_c q_lambda: nothing below the roll-off.

    Amplitudes and period. Let w_k be the power weights (below) and
    S0 = sum_k w_k k^-(2H+1), S2 = sum_k w_k k^(1-2H), sums over k_r <= k <= k_c.
    Then A_k^2 = 2 h_rms^2 w_k k^-(2H+1) / S0 gives sum A_k^2 / 2 = h_rms^2, and
    m2 = sum A_k^2 (k q_lambda)^2 / 2 = h_rms^2 q_lambda^2 S2 / S0 fixes

        lambda = 2 pi h_rms sqrt(S2 / (m2 S0)).

    Both hold for the samples to round-off (every mode lies strictly below the
    grid's Nyquist wavenumber), so ``profile.h_rms`` and ``profile.m2`` are the
    requested values.

    * ``amplitudes="deterministic"`` (the paper, after Persson): w_k = 1, so
      |A_k| is fixed, C0 = h_rms^2 lambda k_r^-(2H+1) / (2 pi S0), and lambda
      depends on (h_rms, m2, H, N0, N) only.
    * ``amplitudes="gaussian"``: complex Gaussian coefficients, A_k^2 having
      an exponential distribution of mean proportional to k^-(2H+1) (w_k
      independent, exponential with mean 1). The realization is then scaled,
      heights and lambda by the formulas above with its own w_k, so that it
      too has exactly h_rms and m2; lambda therefore varies a little between
      realizations (and C0 with it), and the *mean* spectrum has the
      exponent -(2H+1).

    Parameters
    ----------
    h_rms : float
        Root-mean-square height (m), > 0.
    m2 : float
        Mean square slope <h'^2> (dimensionless), > 0.
    hurst : float
        Hurst exponent H, 0 < H < 1 (fractal dimension 2 - H).
    rolloff : int
        Roll-off number N0 >= 1: the longest wavelength present is lambda / N0.
    scales : int
        Number of scales N >= 1: the shortest wavelength is lambda / (N0 N).
    points_per_min_wavelength : int
        Samples per shortest wavelength, >= 3: at 2 the top mode would sit on
        the grid's Nyquist wavenumber, where a sampled cosine
        cos(pi i + phi) = cos(phi) (-1)^i loses its phase and part of its power.
    seed : None, int, numpy.random.SeedSequence or numpy.random.Generator
        Passed to ``numpy.random.default_rng``. The phases are drawn first,
        ``rng.uniform(-pi, pi, k_c - k_r + 1)`` in order of increasing k
        (uniform on [-pi, pi)), then for "gaussian" ``rng.exponential(1, ...)``
        for w_k, so one seed gives both kinds the same phases.
    amplitudes : {"deterministic", "gaussian"}

    Returns
    -------
    Profile
        N_grid samples of one period, ``length`` = lambda (m).
    """
    h_rms, m2, hurst, rolloff, scales, points, amplitudes = checked_arguments(
        h_rms, m2, hurst, rolloff, scales, points_per_min_wavelength, amplitudes)

    rng = np.random.default_rng(seed)
    k_roll, k_cut = rolloff, rolloff * scales
    n_grid = points * k_cut
    modes = np.arange(k_roll, k_cut + 1, dtype=float)
    phases = rng.uniform(-np.pi, np.pi, modes.size)
    if amplitudes == "gaussian":
        weights = rng.exponential(1.0, modes.size)
    else:
        weights = np.ones(modes.size)

    # Paper Eq. 11: <|h_k|^2> proportional to k^-(2H+1).
    power = weights * modes ** (-(2.0 * hurst + 1.0))
    s0 = power.sum()
    s2 = (power * modes**2).sum()
    amplitude = h_rms * np.sqrt(2.0 * power / s0)
    length = 2.0 * np.pi * h_rms * np.sqrt(s2 / (m2 * s0))

    # Unnormalised c2r: coefficient A exp(i phi) / 2 at k gives A cos(k q x + phi).
    coefficients = np.zeros(n_grid // 2 + 1, dtype=complex)
    coefficients[k_roll : k_cut + 1] = 0.5 * amplitude * np.exp(1j * phases)
    return Profile(_cosine_synthesis(coefficients, n_grid), length)


def checked_arguments(h_rms, m2, hurst, rolloff, scales, points_per_min_wavelength,
                      amplitudes) -> tuple:
    """The generator's arguments checked (the one place of their rules, which a
    study's [profile] section uses too), in the same order; ParameterError
    names a bad one."""
    checked = (
        checks.positive("h_rms", h_rms, " (m)"),
        checks.positive("m2", m2, " (mean square slope)"),
        checks.fraction("hurst", hurst),
        checks.integer("rolloff", rolloff, 1, " (roll-off number N0)"),
        checks.integer("scales", scales, 1, " (number of scales N)"),
        checks.integer("points_per_min_wavelength", points_per_min_wavelength, 3,
                       " (2 puts the shortest wavelength on the Nyquist wavenumber)"),
    )
    if amplitudes not in AMPLITUDES:
        raise checks.ParameterError(
            "amplitudes", f"must be 'deterministic' or 'gaussian', got {amplitudes!r}")
    return checked + (amplitudes,)
