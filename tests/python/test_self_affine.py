"""Self-affine generator (paper Eqs. 8-11) against closed forms and its own spectrum."""

import math

import numpy as np
import pytest
from scipy import stats

from viscorough.self_affine import self_affine_profile

# The paper's base profile (DESIGN.md section 7).
H_RMS, M2, HURST = 4.5e-6, 4.5e-4, 0.6


def closed_form_length(h_rms, m2, hurst, rolloff, scales):
    """lambda from h_rms^2 = sum A_k^2 / 2, m2 = sum A_k^2 (2 pi k / lambda)^2 / 2.

    Written independently of the package: plain Python sums, A_k^2 normalised
    to h_rms first, then lambda = 2 pi sqrt(sum A_k^2 k^2 / (2 m2)).
    """
    ks = range(rolloff, rolloff * scales + 1)
    unnormalised = [k ** (-(2 * hurst + 1)) for k in ks]
    norm = 2 * h_rms**2 / math.fsum(unnormalised)
    squared = [norm * a for a in unnormalised]  # A_k^2, sum A_k^2 / 2 = h_rms^2
    return 2 * math.pi * math.sqrt(
        math.fsum(a * k**2 for a, k in zip(squared, ks)) / (2 * m2)
    )


def mode_power(profile):
    """Fraction of h_rms^2 in each mode k = 1 .. N/2: C(q_k) dq / h_rms^2."""
    q, psd = profile.psd()
    return psd * q[0] / profile.h_rms**2


CASES = [
    # h_rms, m2, H, rolloff, scales, points per shortest wavelength
    (H_RMS, M2, HURST, 4, 128, 32),  # the paper: N_grid = 16384
    (1e-6, 1e-2, 0.9, 4, 128, 32),
    (100e-6, 1e-4, 0.7, 2, 64, 8),
    (2.0, 0.3, 0.3, 1, 16, 3),  # no roll-off, the coarsest grid allowed
    (1.0, 1.0, 0.5, 5, 1, 4),  # one mode
]


@pytest.mark.parametrize("amplitudes", ["deterministic", "gaussian"])
@pytest.mark.parametrize("h_rms, m2, hurst, rolloff, scales, points", CASES)
def test_requested_statistics_are_exact(
    h_rms, m2, hurst, rolloff, scales, points, amplitudes
):
    profile = self_affine_profile(
        h_rms, m2, hurst, rolloff, scales, points, seed=7, amplitudes=amplitudes
    )
    assert profile.size == points * rolloff * scales
    # Measured: relative errors <= 4.5e-16 in every case (round-off of the
    # FFT and of the sums); 1e-12 leaves room for other FFTW builds.
    assert profile.h_rms == pytest.approx(h_rms, rel=1e-12)
    assert profile.m2 == pytest.approx(m2, rel=1e-12)
    # The same through the PSD moments (Parseval, independent of Profile.h_rms).
    q, psd = profile.psd()
    assert np.sum(psd) * q[0] == pytest.approx(h_rms**2, rel=1e-12)
    assert np.mean(profile.heights) == pytest.approx(0.0, abs=1e-14 * h_rms)
    if amplitudes == "deterministic":
        expected = closed_form_length(h_rms, m2, hurst, rolloff, scales)
        assert profile.length == pytest.approx(expected, rel=1e-13)


def test_paper_grid_and_period():
    profile = self_affine_profile(H_RMS, M2, HURST, seed=0)
    assert profile.size == 16384  # 32 * 4 * 128, paper section 3
    # lambda = 41.835 mm for the paper's base case: 4.5 um rms at 2.1 % rms slope.
    assert profile.length == pytest.approx(0.041835231, rel=1e-8)
    assert profile.length == pytest.approx(
        closed_form_length(H_RMS, M2, HURST, 4, 128), rel=1e-13
    )


def test_synthesis_is_the_sum_of_cosines():
    """The FFT synthesis equals Eq. 8 summed directly, with the documented draws."""
    seed, rolloff, scales, hurst = 3, 2, 8, 0.7
    profile = self_affine_profile(
        1.0, 0.3, hurst, rolloff, scales, points_per_min_wavelength=4, seed=seed
    )
    ks = np.arange(rolloff, rolloff * scales + 1)
    phases = np.random.default_rng(seed).uniform(-np.pi, np.pi, ks.size)
    power = ks ** (-(2 * hurst + 1.0))
    amplitudes = np.sqrt(2 * power / power.sum())  # h_rms = 1
    q_lambda = 2 * np.pi / profile.length
    direct = np.sum(
        amplitudes[:, None]
        * np.cos(ks[:, None] * q_lambda * profile.x[None, :] + phases[:, None]),
        axis=0,
    )
    # Measured max difference 8.5e-15 on heights of order 1.
    np.testing.assert_allclose(profile.heights, direct, rtol=0, atol=1e-13)


@pytest.mark.parametrize("amplitudes", ["deterministic", "gaussian"])
def test_spectrum_is_zero_outside_the_band(amplitudes):
    rolloff, scales = 4, 128
    profile = self_affine_profile(H_RMS, M2, HURST, seed=11, amplitudes=amplitudes)
    power = mode_power(profile)  # index k - 1
    inside = power[rolloff - 1 : rolloff * scales]
    outside = np.concatenate([power[: rolloff - 1], power[rolloff * scales :]])
    assert np.all(inside > 0)
    # Measured: outside / max(inside) <= 4e-33, the square of FFT round-off.
    assert outside.max() < 1e-28 * inside.max()


def test_deterministic_amplitudes_follow_eq_11_in_every_realization():
    hurst = 0.8
    profile = self_affine_profile(H_RMS, M2, hurst, seed=5)
    ks = np.arange(4, 4 * 128 + 1)
    compensated = mode_power(profile)[ks - 1] * ks ** (2 * hurst + 1)
    # |h_k|^2 k^(2H+1) is one constant; measured spread 2e-14 relative (the
    # smallest modes carry 1e-5 of the largest one's power, so FFT round-off
    # shows there first).
    np.testing.assert_allclose(compensated, compensated[0], rtol=1e-12)


def fitted_slope(hurst, amplitudes, seeds):
    """Log-log least-squares slope of the mean mode power over the band."""
    realizations = [
        self_affine_profile(H_RMS, M2, hurst, seed=s, amplitudes=amplitudes)
        for s in seeds
    ]
    mean_power = np.mean([mode_power(p) for p in realizations], axis=0)
    ks = np.arange(4, 4 * 128 + 1)
    return np.polyfit(np.log(ks), np.log(mean_power[ks - 1]), 1)[0]


@pytest.mark.parametrize("hurst", [0.6, 0.9])
def test_mean_spectrum_slope(hurst):
    seeds = range(100, 120)  # 20 realizations
    # Deterministic amplitudes: exact in each realization (measured error 4e-16).
    assert fitted_slope(hurst, "deterministic", seeds) == pytest.approx(
        -(2 * hurst + 1), abs=1e-10
    )
    # Gaussian amplitudes: over 50 independent sets of 20 realizations the
    # slope error measured mean +0.007, standard deviation 0.011, largest 0.028
    # (509 modes, each a mean of 20 exponentials); 0.05 is 4 sigma from the
    # mean. These seeds: +0.0065 (H = 0.6), +0.0071 (H = 0.9).
    assert fitted_slope(hurst, "gaussian", seeds) == pytest.approx(
        -(2 * hurst + 1), abs=0.05
    )


def test_phases_are_uniform_and_shared_by_both_amplitude_kinds():
    ks = np.arange(4, 4 * 128 + 1)
    phases = []
    for seed in range(20):
        spectra = [
            np.fft.rfft(
                self_affine_profile(H_RMS, M2, HURST, seed=seed, amplitudes=a).heights
            )
            for a in ("deterministic", "gaussian")
        ]
        angles = [np.angle(s[ks]) for s in spectra]
        # One seed, one set of phases (measured difference 1.2e-13).
        np.testing.assert_allclose(
            np.exp(1j * angles[0]), np.exp(1j * angles[1]), rtol=0, atol=1e-9
        )
        phases.append(angles[0])
    # 10180 phases: Kolmogorov-Smirnov against uniform on [-pi, pi). Fixed
    # seeds, measured p = 0.39; phases on half the circle would give p ~ 0.
    result = stats.kstest(np.concatenate(phases), stats.uniform(-np.pi, 2 * np.pi).cdf)
    assert result.pvalue > 1e-3


@pytest.mark.parametrize("amplitudes", ["deterministic", "gaussian"])
def test_seeds_are_reproducible_and_distinct(amplitudes):
    def make(seed):
        return self_affine_profile(H_RMS, M2, HURST, seed=seed, amplitudes=amplitudes)

    first, again, other = make(42), make(42), make(43)
    np.testing.assert_array_equal(first.heights, again.heights)
    assert first.length == again.length
    assert np.max(np.abs(first.heights - other.heights)) > 0.1 * H_RMS
    unseeded = [make(None).heights for _ in range(2)]
    assert not np.array_equal(*unseeded)
    from_generator = make(np.random.default_rng(42))
    np.testing.assert_array_equal(from_generator.heights, first.heights)


def test_gaussian_period_varies_between_realizations():
    deterministic = self_affine_profile(H_RMS, M2, HURST, seed=0).length
    lengths = np.array(
        [
            self_affine_profile(H_RMS, M2, HURST, seed=s, amplitudes="gaussian").length
            for s in range(100)
        ]
    )
    # Each realization gets its own lambda (to keep h_rms and m2 exact); the
    # lowest modes dominate S0, so lambda spreads: measured over 400 seeds
    # std 16 %, mean +3.7 % of the deterministic value.
    assert np.std(lengths) > 0.05 * deterministic
    assert np.mean(lengths) == pytest.approx(deterministic, rel=0.1)


BAD_ARGUMENTS = [
    ({"h_rms": 0.0}, "h_rms"),
    ({"h_rms": -1e-6}, "h_rms"),
    ({"h_rms": float("nan")}, "h_rms"),
    ({"h_rms": "big"}, "h_rms"),
    ({"m2": 0.0}, "m2"),
    ({"m2": float("inf")}, "m2"),
    ({"hurst": 0.0}, r"hurst must lie in \(0, 1\)"),
    ({"hurst": 1.0}, r"hurst must lie in \(0, 1\)"),
    ({"hurst": float("nan")}, "hurst"),
    ({"hurst": None}, "hurst"),
    ({"rolloff": 0}, "rolloff must be an integer >= 1"),
    ({"rolloff": 4.0}, "rolloff must be an integer >= 1"),
    ({"rolloff": True}, "rolloff must be an integer >= 1"),
    ({"scales": 0}, "scales must be an integer >= 1"),
    ({"scales": 2.5}, "scales must be an integer >= 1"),
    ({"points_per_min_wavelength": 2}, "points_per_min_wavelength.*>= 3.*Nyquist"),
    ({"points_per_min_wavelength": "32"}, "points_per_min_wavelength"),
    ({"amplitudes": "rayleigh"}, "amplitudes must be 'deterministic' or 'gaussian'"),
]


@pytest.mark.parametrize("change, message", BAD_ARGUMENTS)
def test_bad_arguments_raise(change, message):
    arguments = {"h_rms": H_RMS, "m2": M2, "hurst": HURST, "scales": 8}
    arguments.update(change)
    with pytest.raises(ValueError, match=message):
        self_affine_profile(**arguments)


def test_numpy_integers_are_accepted():
    profile = self_affine_profile(
        H_RMS,
        M2,
        HURST,
        rolloff=np.int64(2),
        scales=np.int32(8),
        points_per_min_wavelength=np.uint8(4),
        seed=1,
    )
    assert profile.size == 64
