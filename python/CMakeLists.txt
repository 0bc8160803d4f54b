find_package(pybind11 CONFIG REQUIRED)

pybind11_add_module(_core
  bindings/module.cpp
  bindings/bind_kernel.cpp
  bindings/bind_material.cpp
  bindings/bind_solvers.cpp
  bindings/bind_stepper.cpp)
target_link_libraries(_core PRIVATE viscorough::core)
target_compile_options(_core PRIVATE -Wall -Wextra
  $<$<BOOL:${VISCOROUGH_WARNINGS_AS_ERRORS}>:-Werror>)
install(TARGETS _core DESTINATION viscorough)
