# FindPython first: pybind11 then uses it instead of its deprecated FindPythonInterp.
find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)

pybind11_add_module(_core
  bindings/module.cpp
  bindings/bind_kernel.cpp
  bindings/bind_material.cpp
  bindings/bind_solvers.cpp
  bindings/bind_stepper.cpp)
target_link_libraries(_core PRIVATE viscorough::core viscorough::warnings)
install(TARGETS _core DESTINATION viscorough)
