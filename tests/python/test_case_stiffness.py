"""The contact stiffness k~ stored with each case (issue 16; store format 3).

Truths: an independent viscorough.linear_response call on the case's own
geometry (the same function, called here rather than by run_case, on a
profile and a surface); the exact similarity h_rms x 4 (at fixed m2 the
profile's heights and period both scale by 4, so k~ = -(1/E) dP/ds, being
dimensionless, is unchanged to round-off); and the checksums, which must
catch a changed k~.
"""

from __future__ import annotations

import functools
import json
import shutil
import warnings
from pathlib import Path

import numpy as np
import pytest
import viscorough as vr
import viscorough.store as store_module
from viscorough.execution import run_case, run_study
from viscorough.store import STATUS_DONE, ResultStore, StoreDamagedError, \
    StoreWarning, open_results
from viscorough.store_layout import _empty_dataset
from viscorough.study import (GridSpec, ProfileSpec, SearchSpec, SolverSpec, Study,
                              SurfaceSpec)

SOLVER = SolverSpec(steps_per_cycle=16, steady_tol=1e-3, tol=1e-10)
NO_SEARCH = SearchSpec(enabled=False)


@pytest.fixture(scope="module")
def study() -> Study:
    """256-point profiles at two H and two h_rms (x 4: a similarity), two
    realizations: 6 cases, 4 problems."""
    return Study(
        profile=ProfileSpec(h_rms=4.5e-6, m2=4.5e-4, hurst=0.6, rolloff=4, scales=8,
                            points_per_min_wavelength=8),
        omega=(6.8,), realizations=2, seed=5,
        grid=GridSpec(h_rms=(4.5e-6, 18e-6), hurst=(0.6, 0.9)),
        search=NO_SEARCH, solver=SOLVER, name="stiffness",
    )


@pytest.fixture(scope="module")
def finished(study, tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("stiffness") / "r.zarr"
    run_study(study, path, serial=True, progress=False)
    return path


def independent_stiffness(study: Study, point: int, realization: int) -> float:
    geometry = study.make_geometry(point, realization)
    h_rms = geometry.h_rms
    return vr.linear_response(geometry, study.material.build(),
                              separation=study.law.s0 * h_rms,
                              amplitude=study.law.ds * h_rms,
                              tol=study.solver.tol).stiffness


def test_stored_stiffness_is_linear_responses(study, finished):
    ds = open_results(finished)
    assert ds["stiffness"].dims == ("point", "realization")
    assert ds.attrs["store_format"] == 3
    assert np.all(ds["status"] == STATUS_DONE)
    for point, realization in study.cases():
        stored = float(ds["stiffness"][point, realization])
        # The same solve, hence the same number (the copies of h_rms x 4 too:
        # their k~ is the similar case's, equal to round-off, below).
        assert stored == pytest.approx(independent_stiffness(study, point,
                                                             realization), rel=1e-9)
        assert stored > 0
    # H changes the problem: k~ with it (issue 16 measured 62 to 41).
    hurst = ds["hurst"].values
    assert not np.allclose(ds["stiffness"][hurst == 0.6][0],
                           ds["stiffness"][hurst == 0.9][0], rtol=1e-3)


def test_stiffness_is_similarity_invariant(study):
    """h_rms x 4 at fixed m2 scales heights and period by 4: the same k~ to
    round-off (measured bit for bit here), so a copy may carry the source's k~."""
    points = study.points()
    base = points.index(study.base_point())
    scaled = next(i for i, p in enumerate(points) if p.h_rms == 18e-6)
    assert study.similarity_key(base, 1) == study.similarity_key(scaled, 1)
    one, four = (independent_stiffness(study, point, 1) for point in (base, scaled))
    assert study.make_geometry(scaled, 1).h_rms == pytest.approx(
        4 * study.make_geometry(base, 1).h_rms, rel=1e-14)
    assert four == pytest.approx(one, rel=1e-11)


def test_copies_carry_the_stiffness(study, finished):
    ds = open_results(finished)
    points = study.points()
    scaled = next(i for i, p in enumerate(points) if p.h_rms == 18e-6)
    assert np.all(ds["solver_calls"][scaled] == 0)  # copies, not computed
    np.testing.assert_array_equal(ds["stiffness"][scaled], ds["stiffness"][0])


def test_surface_case_stores_linear_responses_stiffness():
    study = Study(
        surface=SurfaceSpec(h_rms=4.5e-6, m2=4.5e-4, hurst=0.7, rolloff=2, scales=4,
                            points_per_min_wavelength=4),
        omega=(6.8,), search=NO_SEARCH, solver=SOLVER, name="surface-stiffness")
    case = run_case(study, 0, 0)
    assert case.stiffness == pytest.approx(independent_stiffness(study, 0, 0),
                                           rel=1e-9)
    assert case.stiffness > 0


# ----------------------------------------------------------------------------
# Integrity and older stores


def test_tampered_stiffness_is_damage(finished, tmp_path, study):
    path = tmp_path / "r.zarr"
    shutil.copytree(finished, path)
    group = store_module.zarr.open_group(str(path), mode="r+",
                                         **store_module._FORMAT_2)
    group["stiffness"][1, 0] = float(group["stiffness"][1, 0]) * (1 + 1e-12)
    with pytest.raises(StoreDamagedError, match="point 1, realization 0: "
                       "stiffness/1.0 does not match its checksum"):
        open_results(path)
    # A run recomputes the case, and the store reads again.
    with pytest.warns(StoreWarning, match="1 finished case"):
        run_study(study, path, serial=True, progress=False)
    np.testing.assert_array_equal(open_results(path)["stiffness"],
                                  open_results(finished)["stiffness"])


def test_non_finite_stiffness_is_damage(finished, tmp_path):
    """Whatever its checksum says, a finished case needs a number for k~."""
    path = tmp_path / "r.zarr"
    shutil.copytree(finished, path)
    (path / "stiffness" / "0.1").unlink()  # reads as the fill value, NaN
    with pytest.raises(StoreDamagedError, match="point 0, realization 1: "
                       "stiffness/0.1 is missing"):
        open_results(path)


@pytest.fixture
def format_2_store(study, tmp_path, monkeypatch) -> Path:
    """A store as viscorough wrote it in format 2 (no stiffness), half done."""
    path = tmp_path / "old.zarr"
    with monkeypatch.context() as patch:
        patch.setattr(store_module, "_empty_dataset",
                      functools.partial(_empty_dataset, store_format=2))
        store = ResultStore.open(path, study)
    with pytest.warns(StoreWarning, match="store format 2"), store.lock():
        for case in study.cases()[:3]:
            store.write(run_case(study, *case))
    return path


def test_format_2_store_is_read_and_resumed(format_2_store, study, finished):
    metadata = json.loads((format_2_store / ".zmetadata").read_text())["metadata"]
    assert metadata[".zattrs"]["store_format"] == 2
    assert "stiffness/.zarray" not in metadata
    assert "stiffness" not in metadata["checksum/.zattrs"]["variables"].split()
    with pytest.warns(StoreWarning, match="store format 2: it has no contact "
                      "stiffness"):
        ds = open_results(format_2_store)
    assert np.all(np.isnan(ds["stiffness"]))
    assert "store format 2" in ds["stiffness"].attrs["comment"]
    # A resumed run computes the rest, stored without k~ (the metadata stay).
    with pytest.warns(StoreWarning, match="store format 2"):
        run_study(study, format_2_store, serial=True, progress=False)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", StoreWarning)
        ds = open_results(format_2_store)
    expected = open_results(finished)
    assert np.all(ds["status"] == STATUS_DONE)
    np.testing.assert_array_equal(ds["work"], expected["work"])
    assert np.all(np.isnan(ds["stiffness"]))
    store = ResultStore.open(format_2_store, study)
    assert np.isnan(store.read(0, 0)["stiffness"])
    assert store.read(0, 0)["work"] == pytest.approx(expected["work"][0, 0].values)
