#pragma once

#include <pybind11/pybind11.h>

namespace viscorough::python {

void bind_kernel(pybind11::module_& module);
void bind_material(pybind11::module_& module);
void bind_solvers(pybind11::module_& module);
void bind_stepper(pybind11::module_& module);

}  // namespace viscorough::python
