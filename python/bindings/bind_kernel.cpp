#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "bindings.hpp"
#include "viscorough/kernel.hpp"

namespace py = pybind11;

namespace viscorough::python {

void bind_kernel(py::module_& module) {
  py::class_<Kernel>(module, "Kernel")
      .def(py::init<std::size_t, double, double, std::vector<double>>(),
           py::arg("size"), py::arg("length"), py::arg("nu"),
           py::arg("boundary_factor") = std::vector<double>{})
      .def_property_readonly("size", &Kernel::size)
      .def_property_readonly("length", &Kernel::length)
      .def_property_readonly("element_width", &Kernel::element_width)
      .def_property_readonly("coefficients", &Kernel::coefficients)
      .def_property_readonly("influence", &Kernel::influence)
      .def(
          "apply",
          [](const Kernel& kernel, const Vector& values) {
            if (static_cast<std::size_t>(values.size()) != kernel.size()) {
              throw py::value_error("apply: values must have length N");
            }
            Vector out(values.size());
            kernel.apply(values, out);
            return out;
          },
          py::arg("values"))
      .def("dense", &Kernel::dense, py::arg("indices"));
}

}  // namespace viscorough::python
