# The standalone C++ benchmark (bench/README.md). Google Benchmark comes from
# Debian's libbenchmark-dev; without it the benchmark is skipped, not an error.
find_package(benchmark QUIET)
if(NOT benchmark_FOUND)
  message(WARNING "Google Benchmark not found (apt-get install libbenchmark-dev): "
                  "viscorough_bench is not built")
  return()
endif()

add_executable(viscorough_bench bench_core.cpp)
target_link_libraries(viscorough_bench PRIVATE viscorough::core benchmark::benchmark)
target_compile_options(viscorough_bench PRIVATE -Wall -Wextra
  $<$<BOOL:${VISCOROUGH_WARNINGS_AS_ERRORS}>:-Werror>)
message(STATUS "viscorough bench: Google Benchmark ${benchmark_VERSION}")
