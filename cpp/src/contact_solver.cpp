#include "viscorough/contact_solver.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace viscorough {

ContactSolver::ContactSolver(const Kernel& kernel, SolverOptions options)
    : kernel_(kernel), options_(options) {
  if (!(options.tolerance > 0.0)) {
    throw std::invalid_argument("tol must be > 0");
  }
  if (options.max_iterations < 1) {
    throw std::invalid_argument("max_iterations must be >= 1");
  }
}

double ContactSolver::residual(const Vector& heights, const Vector& pressure,
                               const Vector& gap, double mean_gap) {
  const Eigen::Index n = heights.size();
  double violation = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double g = gap[i];
    if (pressure[i] > 0.0) {
      violation += g * g;
    } else if (g < 0.0) {
      violation += g * g;
    }
  }
  const double height_rms =
      std::sqrt((heights.array() - heights.mean()).square().mean());
  const double scale = std::max(height_rms, std::abs(mean_gap));
  if (!(scale > 0.0)) return std::sqrt(violation / static_cast<double>(n));
  return std::sqrt(violation / static_cast<double>(n)) / scale;
}

void ContactSolver::fail(const char* solver_name, double residual, int iterations) const {
  std::ostringstream message;
  message << solver_name << " contact solve did not converge: residual " << residual
          << " > tol " << options_.tolerance << " after " << iterations
          << " iterations";
  throw ConvergenceError(message.str(), residual, iterations);
}

std::unique_ptr<ContactSolver> make_solver(const std::string& name, const Kernel& kernel,
                                           SolverOptions options) {
  if (name == "cg") return std::make_unique<ConjugateGradientSolver>(kernel, options);
  if (name == "active-set") return std::make_unique<ActiveSetSolver>(kernel, options);
  throw std::invalid_argument("solver must be 'cg' or 'active-set', got '" + name + "'");
}

}  // namespace viscorough
