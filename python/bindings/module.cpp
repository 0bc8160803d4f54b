// viscorough._core: one bind_* call per core header, nothing else.
#include "bindings.hpp"

PYBIND11_MODULE(_core, module) {
  module.doc() = "viscorough C++ core (kernel, material, history, solvers, stepper)";
  viscorough::python::bind_kernel(module);
  viscorough::python::bind_material(module);
  viscorough::python::bind_solvers(module);
  viscorough::python::bind_stepper(module);
}
