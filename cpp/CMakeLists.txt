add_library(viscorough_core STATIC
  src/grid.cpp
  src/fft_plan.cpp
  src/kernel.cpp
  src/material.cpp
  src/history.cpp
  src/contact_solver.cpp
  src/conjugate_gradient.cpp
  src/active_set.cpp
  src/cluster_preconditioner.cpp
  src/sparse_field.cpp
  src/stepper.cpp)
add_library(viscorough::core ALIAS viscorough_core)
target_include_directories(viscorough_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(viscorough_core PUBLIC Eigen3::Eigen PkgConfig::FFTW3
  PRIVATE viscorough::warnings)
