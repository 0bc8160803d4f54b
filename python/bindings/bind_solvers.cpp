#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "bindings.hpp"
#include "viscorough/contact_solver.hpp"

namespace py = pybind11;

namespace viscorough::python {

void bind_solvers(py::module_& module) {
  // ConvergenceError carries the residual; the Python side re-raises it as
  // viscorough.ConvergenceError with .residual and .iterations.
  static PyObject* error_type =
      py::exception<ConvergenceError>(module, "ConvergenceError", PyExc_RuntimeError)
          .inc_ref()
          .ptr();
  py::register_exception_translator([](std::exception_ptr pointer) {
    try {
      if (pointer) std::rethrow_exception(pointer);
    } catch (const ConvergenceError& error) {
      py::object instance = py::handle(error_type)(error.what());
      instance.attr("residual") = error.residual();
      instance.attr("iterations") = error.iterations();
      PyErr_SetObject(error_type, instance.ptr());
    }
  });

  py::enum_<Control>(module, "Control")
      .value("separation", Control::separation)
      .value("load", Control::load);

  py::class_<SolverOptions>(module, "SolverOptions")
      .def(py::init(
               [](double tol, int max_iterations, const std::string& preconditioner) {
                 return SolverOptions{tol, max_iterations,
                                      parse_preconditioner(preconditioner)};
               }),
           // The C++ defaults, not restated (Python passes options.Options' own).
           py::arg("tol") = SolverOptions{}.tol,
           py::arg("max_iterations") = SolverOptions{}.max_iterations,
           py::arg("preconditioner") = "cluster")
      .def_readwrite("tol", &SolverOptions::tol)
      .def_readwrite("max_iterations", &SolverOptions::max_iterations);

  // The solution of one step problem, as solve_contact returns it.
  // Fields as fresh (writable) arrays; the scalars as they are.
  py::class_<ContactSolution>(module, "ContactSolution")
      .def_property_readonly(
          "pressure", [](const ContactSolution& solution) { return solution.pressure; })
      .def_property_readonly("gap",
                             [](const ContactSolution& solution) { return solution.gap; })
      .def_readonly("separation", &ContactSolution::separation)
      .def_readonly("load", &ContactSolution::load)
      .def_readonly("iterations", &ContactSolution::iterations)
      .def_readonly("residual", &ContactSolution::residual)
      .def_readonly("fallbacks", &ContactSolution::fallbacks)
      .def_readonly("initial_residual", &ContactSolution::initial_residual)
      .def_readonly("cg_steps", &ContactSolution::cg_steps)
      .def_readonly("expansion_steps", &ContactSolution::expansion_steps)
      .def_readonly("proportioning_steps", &ContactSolution::proportioning_steps);

  // One-shot elastic solve: p >= 0, g = s - h + c G p >= 0, p g = 0.
  module.def(
      "solve_contact",
      [](const Vector& heights, const std::vector<std::size_t>& shape,
         const std::vector<double>& lengths, double nu, double compliance,
         Control control, double value, const std::string& solver_name,
         const SolverOptions& options, const Vector& initial_pressure,
         const std::vector<double>& boundary_factor) {
        Kernel kernel(make_grid(shape, lengths), nu, boundary_factor);
        if (static_cast<std::size_t>(heights.size()) != kernel.size()) {
          throw py::value_error("solve_contact: heights must have one value per element");
        }
        auto solver = make_solver(parse_solver(solver_name), kernel, options);
        ContactSolution solution;
        solution.pressure = initial_pressure.size() == heights.size()
                                ? initial_pressure
                                : Vector::Zero(heights.size());
        {
          py::gil_scoped_release release;
          solver->solve(heights, compliance, control, value, solution);
        }
        return solution;
      },
      py::arg("heights"), py::arg("shape"), py::arg("lengths"), py::arg("nu"),
      py::arg("compliance"),
      py::arg("control"), py::arg("value"), py::arg("solver"), py::arg("options"),
      py::arg("initial_pressure") = Vector(),
      py::arg("boundary_factor") = std::vector<double>{});
}

}  // namespace viscorough::python
