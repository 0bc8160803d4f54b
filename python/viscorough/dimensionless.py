"""The paper's dimensionless groups (DESIGN.md section 5)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["DimensionlessResult", "dimensionless"]


@dataclass
class DimensionlessResult:
    """s~ = s/h_rms, t~ = t/tau, P~ = P/(E0 h_rms), a~ = A/lambda,
    W~ = W/(E0 h_rms^2), u~ = u/h_rms, p~ = p/E0, x~ = x/lambda."""

    time: np.ndarray
    separation: np.ndarray
    load: np.ndarray
    contact_fraction: np.ndarray
    dissipated_work: np.ndarray
    displacement: np.ndarray
    pressure: np.ndarray
    field_times: np.ndarray
    x: np.ndarray
    heights: np.ndarray


def dimensionless(result, h_rms: float = None, tau: float = None) -> DimensionlessResult:
    """The result in the paper's groups; h_rms defaults to the profile's, tau to
    the material's first relaxation time (1 for an elastic material)."""
    h_rms = result.profile.h_rms if h_rms is None else float(h_rms)
    if tau is None:
        tau = result.material.times[0] if result.material.times else 1.0
    if not (h_rms > 0 and tau > 0):
        raise ValueError("h_rms and tau must be > 0")
    E0 = result.material.E0
    try:
        work = result.dissipated_work() / (E0 * h_rms**2)
    except ValueError:
        work = np.zeros(0)
    return DimensionlessResult(
        time=result.time / tau,
        separation=result.separation / h_rms,
        load=result.load / (E0 * h_rms),
        contact_fraction=result.contact_fraction,
        dissipated_work=work,
        displacement=result.displacement / h_rms,
        pressure=result.pressure / E0,
        field_times=result.field_times / tau,
        x=result.profile.x / result.profile.length,
        heights=result.profile.heights / h_rms,
    )
