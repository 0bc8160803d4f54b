"""Prescribed histories: the mean separation s(t) or the load P(t)."""

from __future__ import annotations

from typing import Optional

import numpy as np

__all__ = ["SinusoidalSeparation", "SeparationHistory", "LoadHistory"]


class SinusoidalSeparation:
    """s(t) = mean - amplitude * sin(omega * t) (paper Eq. 12 in SI units).

    mean - |amplitude| must be > 0: the mean gap stays positive at all times.
    """

    control = "separation"
    periodic = True

    def __init__(self, mean: float, amplitude: float, omega: float):
        for name, value in (("mean", mean), ("amplitude", amplitude), ("omega", omega)):
            if not np.isfinite(value):
                raise ValueError(f"{name} must be finite, got {value}")
        if not omega > 0:
            raise ValueError(f"omega must be > 0 (rad/s), got {omega}")
        if not mean - abs(amplitude) > 0:
            raise ValueError(
                "separation must stay > 0 (mean gap positive): need "
                f"mean - |amplitude| > 0, got mean={mean}, amplitude={amplitude}"
            )
        self.mean = float(mean)
        self.amplitude = float(amplitude)
        self.omega = float(omega)

    @classmethod
    def from_dimensionless(
        cls, s0: float, ds: float, Omega: float, h_rms: float, tau: float
    ) -> "SinusoidalSeparation":
        """From the paper's groups: s~0 = s0/h_rms, ds~ = ds/h_rms, Omega = omega tau."""
        if not (h_rms > 0 and tau > 0):
            raise ValueError("h_rms and tau must be > 0")
        return cls(mean=s0 * h_rms, amplitude=ds * h_rms, omega=Omega / tau)

    @property
    def period(self) -> float:
        return 2.0 * np.pi / self.omega

    def __call__(self, t) -> np.ndarray:
        return self.mean - self.amplitude * np.sin(self.omega * np.asarray(t, float))

    def rate(self, t) -> np.ndarray:
        """ds/dt (m/s), exact: what the dissipated work is integrated against."""
        return -self.amplitude * self.omega * np.cos(self.omega * np.asarray(t, float))

    def default_times(self) -> Optional[np.ndarray]:
        return None

    def __repr__(self) -> str:
        return (
            f"SinusoidalSeparation(mean={self.mean!r}, amplitude={self.amplitude!r}, "
            f"omega={self.omega!r})"
        )


class _PiecewiseLinear:
    control = ""
    periodic = False
    _value_name = ""

    def __init__(self, times, values):
        times = np.asarray(times, dtype=float)
        values = np.asarray(values, dtype=float)
        if times.ndim != 1 or values.shape != times.shape or times.size < 2:
            raise ValueError(
                f"times and {self._value_name} must be 1D arrays of the same length "
                ">= 2"
            )
        if not (np.all(np.isfinite(times)) and np.all(np.isfinite(values))):
            raise ValueError(f"times and {self._value_name} must be finite")
        if np.any(np.diff(times) <= 0):
            raise ValueError("times must be strictly increasing")
        self._check_values(values)
        self.times = times
        self.values = values

    def _check_values(self, values):
        raise NotImplementedError

    def __call__(self, t) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        # Round-off overshoot (e.g. T * k / n) is inside; anything more is not.
        slack = 1e-12 * (self.times[-1] - self.times[0])
        if np.any(t < self.times[0] - slack) or np.any(t > self.times[-1] + slack):
            raise ValueError(
                f"times must lie in [{self.times[0]}, {self.times[-1]}], the range "
                f"where the {self._value_name} are given"
            )
        return np.interp(t, self.times, self.values)

    def default_times(self) -> np.ndarray:
        return self.times


class SeparationHistory(_PiecewiseLinear):
    """Piecewise linear s(t) through (times, separations); separations > 0 (m)."""

    control = "separation"
    _value_name = "separations"

    def _check_values(self, values):
        if np.any(values <= 0):
            raise ValueError(
                "separations must be > 0 at all times (mean gap positive), got "
                f"min {values.min()}"
            )

    @property
    def separations(self) -> np.ndarray:
        return self.values


class LoadHistory(_PiecewiseLinear):
    """Piecewise linear load per unit length P(t) (N/m) through (times, loads).

    loads must be > 0: at zero load the mean gap is not determined.
    """

    control = "load"
    _value_name = "loads"

    def _check_values(self, values):
        if np.any(values <= 0):
            raise ValueError(
                f"loads must be > 0 (N/m) at all times, got min {values.min()}"
            )

    @property
    def loads(self) -> np.ndarray:
        return self.values
