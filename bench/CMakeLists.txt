# The standalone C++ benchmark (bench/README.md). Google Benchmark comes from
# Debian's libbenchmark-dev; without it the benchmark is skipped, not an error.
find_package(benchmark QUIET)
if(NOT benchmark_FOUND)
  message(WARNING "Google Benchmark not found (apt-get install libbenchmark-dev): "
                  "viscorough_bench is not built")
  return()
endif()

add_executable(viscorough_bench bench_core.cpp)
target_link_libraries(viscorough_bench PRIVATE viscorough::core viscorough::warnings
  benchmark::benchmark)
message(STATUS "viscorough bench: Google Benchmark ${benchmark_VERSION}")
