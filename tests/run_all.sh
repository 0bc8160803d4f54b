#!/usr/bin/env bash
# The test command of the README: C++ unit tests under ctest, then pytest.
# Fails on any failure, and on zero tests collected (pytest exit code 5).
set -euo pipefail
cd "$(dirname "$0")/.."

cmake -S . -B build/ctest -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DVISCOROUGH_WARNINGS_AS_ERRORS=ON > build-ctest.log 2>&1 || { cat build-ctest.log; exit 1; }
cmake --build build/ctest --parallel 2 >> build-ctest.log 2>&1 || { cat build-ctest.log; exit 1; }
rm -f build-ctest.log
ctest --test-dir build/ctest --output-on-failure --no-tests=error

set +e
python3 -m pytest "$@"
status=$?
set -e
if [ "$status" -eq 5 ]; then
  echo "pytest collected no tests: failing" >&2
  exit 1
fi
exit "$status"
