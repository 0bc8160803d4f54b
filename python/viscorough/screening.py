"""Screening a study with the linear-response estimate (issue 16; a study's
[screen] section, :class:`viscorough.study.ScreenSpec`).

For a small amplitude, while the contact set holds, the work per cycle is
W~ = pi k~ (E''(Omega)/E0) ds~^2 (:mod:`viscorough.linear_response`), so

    W~_max,est = pi k~ ds~^2 max_Omega E''(Omega/tau)/E0,

the maximum taken over the Omega range the study's W~_max search covers
(:func:`loss_peak`). k~ is one elastic solve per case (0.1 s at N = 16384
against the minutes of a sweep), so every case is estimated, the cases are
ranked by it, and only those kept (:func:`kept_cases`) are simulated; the
others are stored as screened (their k~, status
:data:`viscorough.store.STATUS_SCREENED`), never as results. Within one study
the material and ds~ are common, so the ranking is that of k~; the estimate
over-predicts W~_max once the contact edges move over the cycle (at the
paper's ds~ = 0.035 by about 1/0.76, issue 16), which the report measures on
the simulated cases (estimated over simulated W~_max).

Cases of one similarity group (:meth:`viscorough.study.Study.similarity_key`)
share k~ (it is dimensionless; measured bit for bit under h_rms x 4), so one
estimate per group is computed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Dict, Hashable, Iterable, Optional, Set, Tuple

import numpy as np

from .study import Study

__all__ = ["ScreenEstimate", "screen_case", "loss_peak", "estimated_work_max",
           "kept_cases"]

Case = Tuple[int, int]

# Points per decade of the grid on which max E''(Omega) is bracketed before it
# is refined (a Prony series' loss peaks are at least a decade wide).
_PEAK_GRID = 64


@dataclass
class ScreenEstimate:
    """What the screening computes for a case (cheap to pickle): k~ at s~0."""

    point: int
    realization: int
    stiffness: float


def screen_case(study: Study, point: int, realization: int) -> ScreenEstimate:
    """k~ of one case, as :func:`viscorough.execution.run_case` computes it
    (module level, so that pools and Dask can pickle it)."""
    from .execution import _stiffness

    geometry = study.make_geometry(point, realization)
    return ScreenEstimate(int(point), int(realization),
                          _stiffness(study, geometry, study.material.build()))


def search_range(study: Study) -> Tuple[float, float]:
    """The Omega range W~_max is sought over: the search's, with the study's
    Omega list (which the search uses too), or the list alone without search."""
    low, high = min(study.omega), max(study.omega)
    if study.search.enabled:
        low, high = min(low, study.search.omega_min), max(high, study.search.omega_max)
    return float(low), float(high)


def loss_peak(study: Study) -> Tuple[float, float]:
    """(max E''/E0, its Omega) over :func:`search_range`: a log grid of
    _PEAK_GRID points per decade, then a bounded scalar search between the
    best grid point's neighbours (round-off of E'' aside, exact for a single
    loss peak; at an end of the range, that end's value)."""
    from scipy.optimize import minimize_scalar

    material = study.material.build()
    tau, modulus = study.material.tau, material.E0
    low, high = (math.log10(value) for value in search_range(study))

    def ratio(log_omega):
        return material.loss_modulus(10.0 ** np.asarray(log_omega) / tau) / modulus

    count = max(3, int(math.ceil((high - low) * _PEAK_GRID)) + 1)
    grid = np.linspace(low, high, count) if high > low else np.array([low])
    values = ratio(grid)
    best = int(np.argmax(values))
    if 0 < best < grid.size - 1:
        found = minimize_scalar(lambda x: -float(ratio(x)),
                                bounds=(grid[best - 1], grid[best + 1]),
                                method="bounded", options={"xatol": 1e-10})
        if -found.fun > values[best]:
            return float(-found.fun), float(10.0 ** found.x)
    return float(values[best]), float(10.0 ** grid[best])


def estimated_work_max(study: Study, stiffness) -> np.ndarray:
    """W~_max,est = pi k~ ds~^2 max E''/E0 (module docstring) for k~ values."""
    peak, _ = loss_peak(study)
    return np.pi * np.asarray(stiffness, dtype=float) * study.law.ds**2 * peak


def kept_cases(study: Study, stiffness: Dict[Case, float],
               keys: Optional[Dict[Case, Optional[Hashable]]] = None) -> Set[Case]:
    """The cases to simulate, by the study's [screen] rule
    (:class:`viscorough.study.ScreenSpec`), from k~ of each case (NaN: not
    estimated, always kept). keys: each case's similarity key (None, or no
    keys: its own problem); with rank = "study" a problem is kept or screened
    whole. Ties go to the case first in the study's order."""
    screen = study.screen
    if screen is None:
        return set(study.cases())
    cases = study.cases()
    order = {case: index for index, case in enumerate(cases)}
    unknown = {case for case in cases if not np.isfinite(stiffness.get(case, np.nan))}
    if screen.rank == "point":
        kept = set(unknown)
        for point in range(len(study.points())):
            ranked = _ranked([case for case in cases if case[0] == point
                              and case not in unknown], stiffness, order)
            kept.update(ranked[:math.ceil(screen.keep * study.realizations)])
        return kept
    problems: Dict[Hashable, list] = {}
    for case in cases:
        key = None if keys is None else keys.get(case)
        problems.setdefault(("case", case) if key is None else key, []).append(case)
    # A problem's estimate: its members' (equal, but for one not estimated).
    representative = {key: min(members, key=order.__getitem__)
                      for key, members in problems.items()}
    known = [key for key, members in problems.items()
             if not any(case in unknown for case in members)]
    ranked = sorted(known, key=lambda key: (-stiffness[representative[key]],
                                            order[representative[key]]))
    kept = set()
    for key in ranked[:math.ceil(screen.keep * len(problems))]:
        kept.update(problems[key])
    for key, members in problems.items():
        if any(case in unknown for case in members):
            kept.update(members)
    return kept


def _ranked(cases: Iterable[Case], stiffness: Dict[Case, float],
            order: Dict[Case, int]) -> list:
    """Largest k~ (hence largest estimate) first; ties in the study's order."""
    return sorted(cases, key=lambda case: (-stiffness[case], order[case]))
