"""The results store: layout, resume bookkeeping, refusal, locking, exports.

These tests write made-up case results (no solver): what is checked is the
storage, against the values written.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import viscorough
import xarray as xr
from viscorough.execution import CaseResult
from viscorough.store import (
    STATUS_DONE,
    STATUS_FAILED,
    ResultStore,
    StoreBusyError,
    StoreMismatchError,
    export_csv,
    export_netcdf,
    open_results,
    parameter_groups,
    study_of,
)
from viscorough.study import Study

TINY = Path(__file__).parent / "data" / "tiny_study.toml"


@pytest.fixture
def study() -> Study:
    return Study.from_toml(TINY)


def fake_case(study: Study, point: int, realization: int) -> CaseResult:
    """Distinct, recognisable numbers for each case."""
    tag = 10 * point + realization + 1
    n = len(study.omega)
    return CaseResult(
        point=point, realization=realization, seed=study.seed_of(realization),
        work=tag + np.arange(n) / 10, cycles=np.full(n, 3 + point),
        work_max=tag + 0.5, omega_max=6.0 + point, peak_at_edge=realization == 1,
        search_converged=True, search_omega=np.array([1.0, 2.0, 3.0]),
        search_work=np.array([0.1, 0.2, 0.15]) * tag, solver_calls=9 + point,
        wall_time=0.25 * tag, cpu_time=0.2 * tag, wavelength=1e-2 * tag,
        stiffness=40.0 + tag,
    )


def test_layout_units_and_inputs(tmp_path, study):
    store = ResultStore.open(tmp_path / "r.zarr", study)
    assert store.pending() == study.cases()
    ds = store.dataset()
    assert dict(ds.sizes) == {"point": 3, "realization": 2, "omega": 3,
                              "evaluation": study.search.max_evaluations + 3,
                              "case_variable": 13}
    assert ds["checksum"].attrs["variables"].split()[:2] == ["work", "cycles"]
    assert ds["work"].dims == ("point", "realization", "omega")
    assert ds["work_max"].dims == ("point", "realization")
    assert ds["h_rms"].attrs["units"] == "m" and ds["wavelength"].attrs["units"] == "m"
    assert ds["work"].attrs["units"] == "1" and "W/(E0 h_rms^2)" in \
        ds["work"].attrs["long_name"]
    np.testing.assert_array_equal(ds["h_rms"], [4.5e-6, 20e-6, 4.5e-6])
    np.testing.assert_array_equal(ds["seed"], [7, 8])
    np.testing.assert_array_equal(ds["omega"], study.omega)
    assert np.all(np.isnan(ds["work"])) and np.all(ds["status"] == 0)
    attrs = ds.attrs
    assert attrs["viscorough_version"] == viscorough.__version__
    assert attrs["study_fingerprint"] == study.fingerprint()
    assert study_of(ds) == study
    # Every input is also a plain attribute.
    assert attrs["input_solver_steps_per_cycle"] == 16
    assert attrs["input_material_E_inf"] == 1e7
    assert attrs["input_search_enabled"] == 1
    assert list(attrs["input_grid_hurst"]) == [0.6, 0.8]
    assert (tmp_path / "r.zarr" / ".zmetadata").is_file()  # consolidated (format 2)


def test_cases_are_written_and_resumed(tmp_path, study):
    path = tmp_path / "r.zarr"
    store = ResultStore.open(path, study)
    for case in [(0, 0), (1, 1), (2, 0)]:
        store.write(fake_case(study, *case))
    store.write_failure(0, 1)
    again = ResultStore.open(path, study)  # a new run on the same store
    assert again.pending() == [(0, 1), (1, 0), (2, 1)]  # failed cases are retried
    ds = open_results(path)
    assert ds["status"].values.tolist() == [[1, -1], [0, 1], [1, 0]]
    expected = fake_case(study, 1, 1)
    case = ds.isel(point=1, realization=1)
    np.testing.assert_array_equal(case["work"], expected.work)
    np.testing.assert_array_equal(case["cycles"], expected.cycles)
    assert float(case["work_max"]) == expected.work_max
    assert int(case["peak_at_edge"]) == 1 and int(case["search_converged"]) == 1
    assert int(case["solver_calls"]) == expected.solver_calls
    np.testing.assert_array_equal(case["search_omega"][:3], [1.0, 2.0, 3.0])
    assert np.all(np.isnan(case["search_omega"][3:]))
    assert np.all(np.isnan(ds["work"].isel(point=1, realization=0)))


def test_changed_study_is_refused(tmp_path, study):
    path = tmp_path / "r.zarr"
    ResultStore.open(path, study).write(fake_case(study, 0, 0))
    changed = study.replace(**{"solver.steps_per_cycle": 32, "law.ds": 0.03})
    with pytest.raises(StoreMismatchError) as caught:
        ResultStore.open(path, changed)
    message = str(caught.value)
    assert "different study" in message
    assert "solver.steps_per_cycle: 16 -> 32" in message
    assert "law.ds: 0.035 -> 0.03" in message
    # A new label is not a change; overwrite starts afresh.
    assert ResultStore.open(path, study.replace(name="renamed")).pending() == \
        study.cases()[1:]
    fresh = ResultStore.open(path, changed, overwrite=True)
    assert fresh.pending() == changed.cases()
    # A folder that is no store is refused too.
    (tmp_path / "other").mkdir()
    with pytest.raises(StoreMismatchError, match="not a viscorough results store"):
        ResultStore.open(tmp_path / "other", study)


def test_lock(tmp_path, study):
    """A second writer is refused while the first holds the store (an flock, here
    from a second open file in the same process); a lock file that no one holds,
    as a killed run leaves it, is taken over."""
    path = tmp_path / "r.zarr"
    store = ResultStore.open(path, study)
    lock = path / "viscorough.lock"
    with store.lock():
        assert lock.read_text().split()[0] == str(os.getpid())
        with pytest.raises(StoreBusyError, match=f"in use by process {os.getpid()}"):
            with ResultStore.open(path, study).lock():
                pass
    assert not lock.exists()
    lock.write_text("999999999 elsewhere\n")  # left behind by a process now gone
    with store.lock():
        assert lock.read_text().split()[0] == str(os.getpid())
    assert not lock.exists()


def test_partial_files_are_cleaned(tmp_path, study):
    path = tmp_path / "r.zarr"
    ResultStore.open(path, study)
    partial = path / "work" / "0.0.0.deadbeef.partial"
    partial.write_bytes(b"cut short")
    with ResultStore.open(path, study).lock():  # only by the run that holds the store
        assert not partial.exists()


def filled(tmp_path, study) -> xr.Dataset:
    store = ResultStore.open(tmp_path / "r.zarr", study)
    for case in study.cases()[:-1]:
        store.write(fake_case(study, *case))
    return open_results(tmp_path / "r.zarr")


def test_netcdf_round_trip(tmp_path, study):
    ds = filled(tmp_path, study)
    path = export_netcdf(ds, tmp_path / "r.nc")
    with xr.open_dataset(path, engine="netcdf4") as back:
        xr.testing.assert_identical(back.load(), ds)
    # From the store path as well.
    export_netcdf(tmp_path / "r.zarr", tmp_path / "again.nc")
    with xr.open_dataset(tmp_path / "again.nc", engine="netcdf4") as back:
        xr.testing.assert_identical(back.load(), ds)


def test_csv_round_trip(tmp_path, study):
    ds = filled(tmp_path, study)
    path = export_csv(ds, tmp_path / "r.csv")
    table = pd.read_csv(path, index_col=["point", "realization", "omega"])
    assert len(table) == 3 * 2 * 3
    back = table.to_xarray()
    for name in ("work", "cycles", "work_max", "omega_max", "status", "solver_calls",
                 "wavelength", "h_rms", "m2", "hurst", "seed"):
        expected = ds[name].broadcast_like(ds["work"])
        np.testing.assert_allclose(back[name].transpose(*expected.dims), expected,
                                   rtol=1e-15, err_msg=name)


def test_parameter_groups(tmp_path, study):
    ds = filled(tmp_path, study)  # the last case (2, 1) is not done
    groups = parameter_groups(ds)
    assert set(groups) == {"h_rms", "hurst"}
    np.testing.assert_array_equal(groups["h_rms"][4.5e-6], [1.5, 2.5])  # base point
    np.testing.assert_array_equal(groups["h_rms"][20e-6], [11.5, 12.5])
    np.testing.assert_array_equal(groups["hurst"][0.6], [1.5, 2.5])  # base again
    assert groups["hurst"][0.8][0] == 21.5 and np.isnan(groups["hurst"][0.8][1])
    assert ds["status"].values[2, 1] == 0 and STATUS_DONE == 1 and STATUS_FAILED == -1
