find_package(GTest REQUIRED)

add_executable(viscorough_tests
  test_kernel.cpp
  test_history.cpp
  test_solvers.cpp
  test_stepper.cpp
  test_cluster_preconditioner.cpp
  test_sparse_field.cpp)
target_link_libraries(viscorough_tests PRIVATE viscorough::core viscorough::warnings
  GTest::gtest_main)
include(GoogleTest)
gtest_discover_tests(viscorough_tests)
