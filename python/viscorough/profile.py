"""Rigid periodic 1D profiles: samples of one period h(x_i), x_i = i * a."""

from __future__ import annotations

import numpy as np

__all__ = ["Profile"]


class Profile:
    """One period of a rigid rough profile.

    Parameters
    ----------
    heights : array_like, shape (N,)
        Samples h(x_i) at x_i = i * length / N (m). Heights are measured from
        their mean plane: the mean is subtracted, so that the separation s of
        the simulation is the mean gap (DESIGN.md section 1).
    length : float
        Period lambda (m), > 0.
    """

    def __init__(self, heights, length: float):
        heights = np.asarray(heights, dtype=float)
        if heights.ndim != 1:
            raise ValueError(
                f"heights must be a 1D array, got an array of shape {heights.shape}"
            )
        if heights.size < 8:
            raise ValueError(f"heights must have >= 8 points, got {heights.size}")
        if not np.all(np.isfinite(heights)):
            raise ValueError("heights must be finite (no NaN or inf)")
        length = float(length)
        if not (np.isfinite(length) and length > 0.0):
            raise ValueError(f"length must be finite and > 0 (m), got {length}")
        self._heights = np.ascontiguousarray(heights - heights.mean())
        self._heights.setflags(write=False)
        self._length = length

    @property
    def heights(self) -> np.ndarray:
        """Zero-mean heights (m), read-only."""
        return self._heights

    @property
    def length(self) -> float:
        """Period lambda (m)."""
        return self._length

    @property
    def size(self) -> int:
        """Number of samples N."""
        return self._heights.size

    @property
    def spacing(self) -> float:
        """Sample spacing a = lambda / N (m)."""
        return self._length / self.size

    @property
    def x(self) -> np.ndarray:
        """Sample positions x_i = i * a (m)."""
        return np.arange(self.size) * self.spacing

    @property
    def h_rms(self) -> float:
        """Root-mean-square height (m)."""
        return float(np.sqrt(np.mean(self._heights**2)))

    @property
    def m2(self) -> float:
        """Mean square slope <h'^2>, from the spectral derivative of the samples."""
        spectrum = np.fft.rfft(self._heights)
        wavenumbers = 2.0 * np.pi * np.arange(spectrum.size) / self._length
        weights = np.full(spectrum.size, 2.0)
        weights[0] = 1.0
        if self.size % 2 == 0:
            weights[-1] = 1.0
        power = weights * np.abs(spectrum) ** 2 / self.size**2
        return float(np.sum(power * wavenumbers**2))

    def scaled(self, height_factor: float = 1.0, length_factor: float = 1.0) -> "Profile":
        """The same shape with heights x height_factor and period x length_factor."""
        return Profile(self._heights * height_factor, self._length * length_factor)

    def __repr__(self) -> str:
        return (
            f"Profile(N={self.size}, length={self._length:.6g} m, "
            f"h_rms={self.h_rms:.6g} m)"
        )
