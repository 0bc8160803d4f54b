"""What -march=native buys over the portable default build (issue 9).

Builds the core twice in one run, the default (compiler baseline, runs on any
x86-64-v2 CPU) and VISCOROUGH_NATIVE=ON, each with the C++ benchmark and the
Python module, then times both builds alternately in the same run:

* the C++ benchmark (bench_core.cpp, --quick), median CPU time per benchmark;
* one case of the paper's study (Study.paper(), point 0, realization 0: the
  Omega list to steady state plus the W~_max search), CPU time of run_case,
  in a fresh process per run, best of `--repeats`.

Prints native/portable ratios (< 1: native is faster) and writes them to
bench/results/native_gain.txt.

    python bench/native_gain.py [--repeats 3] [--skip-case]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BUILDS = {"portable": "OFF", "native": "ON"}
# The benchmarks whose ratio is reported: the kernels a study spends its time in.
CPP_BENCHMARKS = ("fft_pair", "cold_solve_cg", "warm_step", "warm_step_extrapolated",
                  "history_recursive", "cold_solve_active_set", "base_case_steady")

CASE_SCRIPT = """
import json, sys, time
import viscorough._core
from viscorough.execution import run_case
from viscorough.study import Study
study = Study.paper(realizations=1)
cpu = time.process_time()
case = run_case(study, 0, 0)
print(json.dumps({"cpu": time.process_time() - cpu, "work_max": case.work_max,
                  "core": viscorough._core.__file__}))
"""


def build(name: str, native: str, work: Path) -> Path:
    import pybind11

    folder = ROOT / "build" / f"gain-{name}"
    subprocess.run(
        ["cmake", "-S", str(ROOT), "-B", str(folder), "-G", "Ninja",
         "-DCMAKE_BUILD_TYPE=Release", f"-DVISCOROUGH_NATIVE={native}",
         "-DVISCOROUGH_WITH_PYTHON=ON", "-DVISCOROUGH_WITH_TESTS=OFF",
         "-DVISCOROUGH_WITH_BENCH=ON", f"-Dpybind11_DIR={pybind11.get_cmake_dir()}",
         f"-DPython_EXECUTABLE={sys.executable}"],
        check=True, stdout=subprocess.DEVNULL)
    subprocess.run(["cmake", "--build", str(folder), "--parallel", "2"], check=True,
                   stdout=subprocess.DEVNULL)
    # A copy of the installed package with this build's compiled module.
    import viscorough

    package = work / name / "viscorough"
    shutil.copytree(Path(viscorough.__file__).parent, package)
    for old in package.glob("_core*.so"):
        old.unlink()
    shutil.copy2(next((folder / "python").glob("_core*.so")), package)
    return folder


def cpp_medians(folder: Path, out: Path) -> dict:
    subprocess.run([str(folder / "bench" / "viscorough_bench"), "--quick",
                    f"--benchmark_out={out}", "--benchmark_out_format=json"],
                   check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    rows = json.loads(out.read_text())["benchmarks"]
    return {row["run_name"]: row["cpu_time"] for row in rows
            if row.get("aggregate_name") == "median"}


def case_cpu(package_root: Path) -> dict:
    env = dict(os.environ, PYTHONPATH=str(package_root))
    out = subprocess.run([sys.executable, "-c", CASE_SCRIPT], check=True,
                         capture_output=True, text=True, cwd=package_root, env=env)
    record = json.loads(out.stdout.strip().splitlines()[-1])
    if not record["core"].startswith(str(package_root)):
        raise RuntimeError(f"the case ran {record['core']}, not the build under test")
    return record


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--skip-case", action="store_true")
    args = parser.parse_args()
    lines = []

    def say(text: str) -> None:
        print(text, flush=True)
        lines.append(text)

    with tempfile.TemporaryDirectory() as scratch:
        work = Path(scratch)
        folders = {name: build(name, native, work) for name, native in BUILDS.items()}
        say("native / portable, CPU time, measured alternately in one run "
            "(< 1: native faster)")
        cpp = {name: [] for name in BUILDS}
        for repeat in range(args.repeats):
            for name, folder in folders.items():
                cpp[name].append(cpp_medians(folder, work / f"{name}-{repeat}.json"))
        say("\nC++ benchmark (bench_core --quick), median over runs of each median:")
        ratios = []
        for key in cpp["portable"][0]:
            if not key.split("/")[0] in CPP_BENCHMARKS:
                continue
            portable = statistics.median(run[key] for run in cpp["portable"])
            native = statistics.median(run[key] for run in cpp["native"])
            ratios.append(native / portable)
            say(f"  {key:<58s} {native / portable:6.3f}")
        say(f"  geometric mean {statistics.geometric_mean(ratios):.3f}")
        if not args.skip_case:
            cases = {name: [] for name in BUILDS}
            for _ in range(args.repeats):
                for name in BUILDS:
                    cases[name].append(case_cpu(work / name))
            best = {name: min(run["cpu"] for run in runs) for name, runs in cases.items()}
            works = {name: runs[0]["work_max"] for name, runs in cases.items()}
            say("\nOne case of the paper's study (point 0, realization 0), "
                f"best of {args.repeats} CPU times:")
            say(f"  portable {best['portable']:.2f} s, native {best['native']:.2f} s: "
                f"ratio {best['native'] / best['portable']:.3f}")
            say(f"  W~_max portable {works['portable']:.8f}, native "
                f"{works['native']:.8f} (relative difference "
                f"{abs(works['native'] / works['portable'] - 1):.1e})")
    results = ROOT / "bench" / "results" / "native_gain.txt"
    results.write_text("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
