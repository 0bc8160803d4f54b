"""Dask scaling (issue 4, target 5): one small study (tests/python/data/
tiny_study.toml at 4 realizations, 1024-point profiles: 12 cases) on a
LocalCluster of 1 and of 2 single-threaded worker processes; efficiency =
T1 / (2 T2). The cluster start-up is outside the timing.

    python3 bench/dask_efficiency.py
"""

import pathlib
import shutil
import tempfile
import time

from dask.distributed import Client, LocalCluster

from viscorough.execution import run_study
from viscorough.study import Study

TINY = pathlib.Path(__file__).resolve().parents[1] / "tests/python/data/tiny_study.toml"


def main() -> None:
    text = (
        TINY.read_text()
        .replace("realizations = 2", "realizations = 4")
        .replace("scales = 16", "scales = 32")
        .replace("points_per_min_wavelength = 4", "points_per_min_wavelength = 8")
    )
    folder = pathlib.Path(tempfile.mkdtemp())
    try:
        (folder / "study.toml").write_text(text)
        study = Study.from_toml(folder / "study.toml")
        seconds = {}
        for workers in (1, 2):
            with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                              dashboard_address=None) as cluster, Client(cluster) as client:
                started = time.perf_counter()
                run_study(study, folder / f"workers{workers}.zarr", client=client,
                          progress=False)
                seconds[workers] = time.perf_counter() - started
            print(f"{workers} worker(s): {seconds[workers]:.1f} s", flush=True)
        print(f"efficiency of 2 workers against 1: {seconds[1] / (2 * seconds[2]):.2f}")
    finally:
        shutil.rmtree(folder)


if __name__ == "__main__":
    main()
