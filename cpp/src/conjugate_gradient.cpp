#include <cmath>

#include "viscorough/contact_solver.hpp"

namespace viscorough {

ConjugateGradientSolver::ConjugateGradientSolver(const Kernel& kernel,
                                                 SolverOptions options)
    : ContactSolver(kernel, options) {
  const Eigen::Index n = static_cast<Eigen::Index>(kernel.size());
  direction_ = Vector::Zero(n);
  response_ = Vector::Zero(n);
  displacement_ = Vector::Zero(n);
  previous_ = Vector::Zero(n);
}

// Projected conjugate gradient on min 1/2 c p'Gp + (s - h)'p over p >= 0, whose
// gradient is the gap. Under load control the mean gap is the Lagrange multiplier
// of sum p = P/a and is taken as minus the mean of (cGp - h) on the contact set,
// as in Polonsky & Keer (1999).
void ConjugateGradientSolver::solve(const Vector& heights, double compliance,
                                    Control control, double value,
                                    ContactSolution& solution) {
  const Eigen::Index n = heights.size();
  const double a = kernel_.element_width();
  Vector& p = solution.pressure;
  Vector& g = solution.gap;
  if (p.size() != n) p = Vector::Zero(n);
  g.resize(n);
  p = p.cwiseMax(0.0);

  const bool load_control = control == Control::load;
  const double target_sum = load_control ? value / a : 0.0;
  if (load_control) {
    const double sum = p.sum();
    if (sum > 0.0) {
      p *= target_sum / sum;
    } else {
      p.setConstant(target_sum / static_cast<double>(n));
    }
  }
  double s = load_control ? 0.0 : value;

  // gap = c G p - h + s; under load control s comes from the contact set.
  auto update_gap = [&]() {
    kernel_.apply(p, displacement_);
    g = compliance * displacement_ - heights;
    if (load_control) {
      double sum = 0.0;
      Eigen::Index count = 0;
      for (Eigen::Index i = 0; i < n; ++i) {
        if (p[i] > 0.0) {
          sum += g[i];
          ++count;
        }
      }
      s = count > 0 ? -sum / static_cast<double>(count) : -g.minCoeff();
    }
    g.array() += s;
  };

  direction_.setZero();
  double previous_norm = 1.0;
  bool conjugate = false;
  int iteration = 0;
  double res = 0.0;
  update_gap();
  for (;; ++iteration) {
    res = residual(heights, p, g, s);
    if (res <= options_.tolerance) break;
    if (iteration >= options_.max_iterations) {
      fail("cg", res, iteration);
    }
    // Search on the contact set; from no contact, on the interpenetrating points.
    const bool any_contact = (p.array() > 0.0).any();
    double norm = 0.0;
    for (Eigen::Index i = 0; i < n; ++i) {
      const bool searched = any_contact ? p[i] > 0.0 : g[i] < 0.0;
      if (searched) norm += g[i] * g[i];
    }
    const double beta = conjugate ? norm / previous_norm : 0.0;
    for (Eigen::Index i = 0; i < n; ++i) {
      const bool searched = any_contact ? p[i] > 0.0 : g[i] < 0.0;
      direction_[i] = searched ? g[i] + beta * direction_[i] : 0.0;
    }
    previous_norm = norm;

    kernel_.apply(direction_, response_);
    response_ *= compliance;
    if (load_control) {
      double sum = 0.0;
      Eigen::Index count = 0;
      for (Eigen::Index i = 0; i < n; ++i) {
        if (direction_[i] != 0.0) {
          sum += response_[i];
          ++count;
        }
      }
      if (count > 0) response_.array() -= sum / static_cast<double>(count);
    }
    double numerator = 0.0, denominator = 0.0;
    for (Eigen::Index i = 0; i < n; ++i) {
      if (direction_[i] != 0.0) {
        numerator += g[i] * direction_[i];
        denominator += response_[i] * direction_[i];
      }
    }
    if (!(denominator > 0.0)) {
      fail("cg", res, iteration);
    }
    const double step = numerator / denominator;

    bool entered = false;
    for (Eigen::Index i = 0; i < n; ++i) {
      if (direction_[i] != 0.0) {
        p[i] = std::max(p[i] - step * direction_[i], 0.0);
      } else if (p[i] <= 0.0 && g[i] < 0.0) {
        // Polonsky-Keer: interpenetrating points enter, conjugacy restarts.
        p[i] = -step * g[i];
        entered = true;
      }
    }
    conjugate = !entered;
    if (load_control) {
      const double sum = p.sum();
      if (sum > 0.0) p *= target_sum / sum;
    }
    update_gap();
  }

  solution.mean_gap = s;
  solution.load = a * p.sum();
  solution.iterations = iteration;
  solution.residual = res;
}

}  // namespace viscorough
