#!/usr/bin/env bash
# Builds and runs the C++ benchmark and the Python comparison (bench/README.md).
#
#   bash bench/run_benchmarks.sh [--quick]
#
# Writes bench/results/machine.txt, bench_core.txt and compare.txt (with
# --quick: *_quick.txt). The comparison runs in the virtual environment
# build/bench-venv (made on first use: it sees the installed viscorough and adds
# tamaas and ContactMechanics from PyPI); BENCH_PYTHON=... picks another
# interpreter. Full run: 5 to 10 minutes on 2 shared cores; --quick: about 1.
set -euo pipefail
cd "$(dirname "$0")/.."

mode="" suffix=""
if [[ "${1:-}" == "--quick" ]]; then
  mode="--quick" suffix="_quick"
elif [[ $# -gt 0 ]]; then
  echo "usage: bash bench/run_benchmarks.sh [--quick]" >&2
  exit 2
fi
results=bench/results
mkdir -p "$results" build

{
  echo "date: $(date -u '+%Y-%m-%d %H:%M:%S UTC')"
  echo "git: $(git describe --always --dirty 2>/dev/null || echo unknown)"
  lscpu | head -n 20 | grep -v '^Flags:'
} > "$results/machine${suffix}.txt"

cmake -S . -B build/bench -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DVISCOROUGH_WITH_TESTS=OFF -DVISCOROUGH_WITH_BENCH=ON > build/bench-configure.log
cmake --build build/bench --parallel 2 --target viscorough_bench > build/bench-build.log
build/bench/bench/viscorough_bench $mode --benchmark_counters_tabular=true 2>&1 \
  | tee "$results/bench_core${suffix}.txt"

python_bin="${BENCH_PYTHON:-build/bench-venv/bin/python}"
if [[ -z "${BENCH_PYTHON:-}" && ! -x "$python_bin" ]]; then
  python3 -m venv --system-site-packages build/bench-venv
  build/bench-venv/bin/pip install -q "tamaas==2.9.*" "ContactMechanics==1.8.3"
fi
"$python_bin" bench/compare.py $mode | tee "$results/compare${suffix}.txt"
