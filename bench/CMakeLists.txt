add_executable(viscorough_bench bench_core.cpp)
target_link_libraries(viscorough_bench PRIVATE viscorough::core)
