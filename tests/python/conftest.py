"""Shared fixtures: a small seeded rough profile (sum of cosines, DESIGN.md §6).

Deliberately independent of the package's own profile generator, so that the
solver tests do not rest on it.
"""

from __future__ import annotations

import numpy as np
import pytest

import viscorough as vr
import viscorough.execution as _execution


def rough_heights(
    n_points: int = 512,
    h_rms: float = 1.0,
    hurst: float = 0.6,
    k_min: int = 4,
    k_max: int | None = None,
    seed: int = 0,
) -> tuple[np.ndarray, np.ndarray]:
    """Samples of h(x) = sum_k A_k cos(2 pi k x / lambda + phi_k) at x_i = i/n.

    A_k ∝ k^-(H + 1/2) for k_min <= k <= k_max (default n_points // 16, i.e. 16
    points on the shortest wavelength), phases uniform in [-pi, pi) from `seed`,
    amplitudes scaled so that the rms height is h_rms. Returns (heights, A).
    """
    if k_max is None:
        k_max = n_points // 16
    k = np.arange(k_min, k_max + 1)
    amplitudes = k ** -(hurst + 0.5)
    amplitudes *= h_rms / np.sqrt(np.sum(amplitudes**2) / 2.0)
    phases = np.random.default_rng(seed).uniform(-np.pi, np.pi, k.size)
    x = np.arange(n_points) / n_points
    heights = np.cos(2.0 * np.pi * np.outer(x, k) + phases) @ amplitudes
    return heights, amplitudes


def period_for_slope(amplitudes: np.ndarray, k_min: int, m2: float) -> float:
    """Period lambda giving mean square slope m2 = sum A_k^2 (2 pi k / lambda)^2 / 2."""
    k = np.arange(k_min, k_min + amplitudes.size)
    return 2.0 * np.pi * np.sqrt(np.sum(amplitudes**2 * k**2) / 2.0 / m2)


def make_rough_profile(
    n_points: int = 512,
    h_rms: float = 4.5e-6,
    m2: float = 4.5e-4,
    hurst: float = 0.6,
    k_min: int = 4,
    k_max: int | None = None,
    seed: int = 0,
) -> vr.Profile:
    """A seeded rough vr.Profile with the given rms height (m) and mean square slope."""
    heights, amplitudes = rough_heights(n_points, h_rms, hurst, k_min, k_max, seed)
    return vr.Profile(heights, period_for_slope(amplitudes, k_min, m2))


@pytest.fixture
def rough_profile() -> vr.Profile:
    """256 points, h_rms = 4.5 um, m2 = 4.5e-4 (paper's base profile, DESIGN.md §7)."""
    return make_rough_profile(n_points=256)


def paper_material(**overrides) -> vr.Material:
    """The paper's standard linear solid (DESIGN.md §7)."""
    values = dict(E0=1e6, E_inf=1e7, tau=0.1, nu=0.5)
    values.update(overrides)
    return vr.Material.standard_linear_solid(**values)


@pytest.fixture
def material() -> vr.Material:
    return paper_material()


# The real run_case, before any test wraps it.
_REAL_RUN_CASE = _execution.run_case


def counting(monkeypatch, fail_after=None, fail_case=None):
    """Wrap execution.run_case (used by the in-process runner) with a counter:
    returns the list of (point, realization) computed; fail_after: stop the run
    (KeyboardInterrupt) after that many cases; fail_case: that case raises."""
    real = _REAL_RUN_CASE
    calls = []

    def wrapper(study, point, realization):
        if fail_after is not None and len(calls) == fail_after:
            raise KeyboardInterrupt  # the run is stopped here
        calls.append((point, realization))
        if (point, realization) == fail_case:
            raise RuntimeError("made to fail")
        return real(study, point, realization)

    monkeypatch.setattr(_execution, "run_case", wrapper)
    return calls


# ----------------------------------------------------------------------------
# Helpers shared by the study, time-order and surface tests.


def write(tmp_path, text: str, name: str = "study.toml"):
    """Write a study file's text into tmp_path; returns its path."""
    path = tmp_path / name
    path.write_text(text)
    return path


def line_of(text: str, needle: str) -> int:
    """The (1-based) line of the first line of text that holds needle."""
    return next(i for i, line in enumerate(text.splitlines(), 1) if needle in line)


def assert_bad_key_is_located(tmp_path, text: str, old: str, new: str, key: str,
                               needle: str, words: str) -> None:
    """A study file with `old` replaced by `new` is refused with a StudyError
    naming `key`, the line holding `needle` and the file, and saying `words`."""
    from viscorough.study import Study, StudyError

    assert old in text
    bad = text.replace(old, new, 1)
    path = write(tmp_path, bad)
    with pytest.raises(StudyError) as caught:
        Study.from_toml(path)
    error = caught.value
    assert error.key == key
    assert error.line == line_of(bad, needle)
    assert str(error).startswith(f"{path}:{error.line}: {key}: ")
    assert words in str(error)


def observed_order(errors) -> float:
    """log2 of the error ratio per halving of the step, averaged over the halvings."""
    errors = np.asarray(errors)
    return float(np.mean(np.log2(errors[:-1] / errors[1:])))


def smooth_nonuniform_grid(steps: int, duration: float) -> np.ndarray:
    """t(xi) = T (xi - 0.6 sin(2 pi xi) / (2 pi)): dt varies smoothly by a factor 4."""
    xi = np.linspace(0.0, 1.0, steps + 1)
    return duration * (xi - 0.6 * np.sin(2.0 * np.pi * xi) / (2.0 * np.pi))
