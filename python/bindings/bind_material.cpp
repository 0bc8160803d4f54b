#include <pybind11/stl.h>

#include "bindings.hpp"
#include "viscorough/material.hpp"

namespace py = pybind11;

namespace viscorough::python {

void bind_material(py::module_& module) {
  py::class_<Material>(module, "Material")
      .def(py::init([](double rubbery_modulus, std::vector<double> creep_coefficients,
                       std::vector<double> relaxation_times, double poisson_ratio) {
             Material material{rubbery_modulus, std::move(creep_coefficients),
                               std::move(relaxation_times), poisson_ratio};
             material.validate();
             return material;
           }),
           py::arg("rubbery_modulus"), py::arg("creep_coefficients"),
           py::arg("relaxation_times"), py::arg("poisson_ratio"))
      .def_readonly("rubbery_modulus", &Material::rubbery_modulus)
      .def_readonly("creep_coefficients", &Material::creep_coefficients)
      .def_readonly("relaxation_times", &Material::relaxation_times)
      .def_readonly("poisson_ratio", &Material::poisson_ratio)
      .def("creep", &Material::creep, py::arg("time"))
      .def_property_readonly("glassy_modulus", &Material::glassy_modulus);
}

}  // namespace viscorough::python
