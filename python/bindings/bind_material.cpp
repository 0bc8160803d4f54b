#include <pybind11/stl.h>

#include "bindings.hpp"
#include "viscorough/material.hpp"

namespace py = pybind11;

namespace viscorough::python {

void bind_material(py::module_& module) {
  py::class_<Material>(module, "Material")
      .def(py::init([](double E0, std::vector<double> creep_coefficients,
                       std::vector<double> times, double nu) {
             Material material{E0, std::move(creep_coefficients), std::move(times), nu};
             material.validate();
             return material;
           }),
           py::arg("E0"), py::arg("creep_coefficients"), py::arg("times"),
           py::arg("nu"))
      .def_readonly("E0", &Material::E0)
      .def_readonly("creep_coefficients", &Material::creep_coefficients)
      .def_readonly("times", &Material::times)
      .def_readonly("nu", &Material::nu)
      .def("creep", &Material::creep, py::arg("time"))
      .def_property_readonly("E_inf", &Material::E_inf);
}

}  // namespace viscorough::python
