#include <algorithm>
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
  residual_ = Vector::Zero(n);
  preconditioned_ = Vector::Zero(n);
  free_.assign(static_cast<std::size_t>(n), 0);
  previous_free_.assign(static_cast<std::size_t>(n), 0);
  const auto& coefficients = kernel.coefficients();
  inverse_coefficients_.resize(coefficients.size());
  for (std::size_t k = 1; k < coefficients.size(); ++k) {
    inverse_coefficients_[k] = 1.0 / coefficients[k];
  }
  // The kernel has no mean mode; on a partial contact set the mean pressure
  // still acts, and the longest wave is its closest stand-in.
  inverse_coefficients_[0] = inverse_coefficients_[1];
  scaled_inverse_ = inverse_coefficients_;
}

void ConjugateGradientSolver::solve(const Vector& heights, double compliance,
                                    Control control, double value,
                                    ContactSolution& solution) {
  const Eigen::Index n = heights.size();
  if (solution.pressure.size() != n) solution.pressure = Vector::Zero(n);
  solution.gap.resize(n);
  solution.pressure = solution.pressure.cwiseMax(0.0);
  if (control == Control::load) {
    solve_load(heights, compliance, value, solution);
  } else {
    solve_mean_gap(heights, compliance, value, solution);
  }
  solution.load = kernel_.element_width() * solution.pressure.sum();
}

// Minimise 1/2 c p'Gp + (s - h)'p over p >= 0; the gradient is the gap g.
// Free variables: p > 0, or p = 0 with g < 0 (moving them lowers the energy).
void ConjugateGradientSolver::solve_mean_gap(const Vector& heights, double compliance,
                                             double mean_gap,
                                             ContactSolution& solution) {
  const Eigen::Index n = heights.size();
  Vector& p = solution.pressure;
  Vector& g = solution.gap;
  for (std::size_t k = 0; k < scaled_inverse_.size(); ++k) {
    scaled_inverse_[k] = inverse_coefficients_[k] / compliance;
  }
  auto update_gap = [&]() {
    kernel_.apply(p, displacement_);
    g = compliance * displacement_ - heights;
    g.array() += mean_gap;
  };

  update_gap();
  double previous_product = 1.0;
  bool have_direction = false;
  int iteration = 0;
  double res = 0.0;
  for (;; ++iteration) {
    res = residual(heights, p, g, mean_gap);
    if (res <= options_.tolerance) break;
    if (iteration >= options_.max_iterations) fail("cg", res, iteration);

    bool entered = false;
    bool any_free = false;
    for (Eigen::Index i = 0; i < n; ++i) {
      const bool is_free = p[i] > 0.0 || g[i] < 0.0;
      free_[i] = is_free;
      any_free = any_free || is_free;
      entered = entered || (is_free && !previous_free_[i]);
      residual_[i] = is_free ? g[i] : 0.0;
    }
    if (!any_free) break;  // no contact and no interpenetration: p = 0 solves it
    kernel_.apply_multiplier(scaled_inverse_, residual_.data(), preconditioned_.data());
    double product = 0.0;
    for (Eigen::Index i = 0; i < n; ++i) {
      if (!free_[i]) preconditioned_[i] = 0.0;
      product += residual_[i] * preconditioned_[i];
    }
    // Restart conjugacy when the free set grows (Polonsky & Keer's rule).
    const double beta = (have_direction && !entered) ? product / previous_product : 0.0;
    for (Eigen::Index i = 0; i < n; ++i) {
      direction_[i] = free_[i] ? preconditioned_[i] + beta * direction_[i] : 0.0;
    }
    previous_product = product;
    have_direction = true;

    kernel_.apply(direction_, response_);
    response_ *= compliance;
    const double curvature = direction_.dot(response_);
    const double slope = g.dot(direction_);
    if (!(curvature > 0.0)) fail("cg", res, iteration);
    const double step = slope / curvature;
    // g changes by -step * K t, except where the projection clipped p at zero;
    // those few corrections use columns of the kernel instead of another FFT.
    clipped_.clear();
    for (Eigen::Index i = 0; i < n; ++i) {
      if (!free_[i]) continue;
      const double trial = p[i] - step * direction_[i];
      if (trial < 0.0) {
        clipped_.push_back(i);
        clip_amounts_.push_back(-trial);
        p[i] = 0.0;
      } else {
        p[i] = trial;
      }
    }
    std::swap(free_, previous_free_);
    if (clipped_.size() > max_direct_corrections_ ||
        iteration % exact_gap_interval_ == exact_gap_interval_ - 1) {
      update_gap();
    } else {
      g.noalias() -= step * response_;
      const Vector& influence = kernel_.influence();
      for (std::size_t c = 0; c < clipped_.size(); ++c) {
        const Eigen::Index j = clipped_[c];
        const double amount = compliance * clip_amounts_[c];
        // column j of the circulant: g_i += amount * influence[(i - j) mod N]
        g.segment(j, n - j).noalias() += amount * influence.head(n - j);
        g.head(j).noalias() += amount * influence.tail(j);
      }
    }
    clip_amounts_.clear();
    // Converging on an updated gap must be confirmed on an exact one.
    if (residual(heights, p, g, mean_gap) <= options_.tolerance) update_gap();
  }
  std::fill(previous_free_.begin(), previous_free_.end(), 0);
  solution.mean_gap = mean_gap;
  solution.iterations = iteration;
  solution.residual = res;
}

// Polonsky & Keer (1999): the mean gap is the multiplier of sum p = P/a, minus
// the mean of (cGp - h) on the contact set.
void ConjugateGradientSolver::solve_load(const Vector& heights, double compliance,
                                         double load, ContactSolution& solution) {
  const Eigen::Index n = heights.size();
  const double a = kernel_.element_width();
  Vector& p = solution.pressure;
  Vector& g = solution.gap;
  const double target_sum = load / a;
  const double sum = p.sum();
  if (sum > 0.0) {
    p *= target_sum / sum;
  } else {
    p.setConstant(target_sum / static_cast<double>(n));
  }
  double s = 0.0;
  auto update_gap = [&]() {
    kernel_.apply(p, displacement_);
    g = compliance * displacement_ - heights;
    double contact_sum = 0.0;
    Eigen::Index count = 0;
    for (Eigen::Index i = 0; i < n; ++i) {
      if (p[i] > 0.0) {
        contact_sum += g[i];
        ++count;
      }
    }
    s = count > 0 ? -contact_sum / static_cast<double>(count) : -g.minCoeff();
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
    if (iteration >= options_.max_iterations) fail("cg", res, iteration);
    double norm = 0.0;
    for (Eigen::Index i = 0; i < n; ++i) {
      if (p[i] > 0.0) norm += g[i] * g[i];
    }
    const double beta = conjugate ? norm / previous_norm : 0.0;
    for (Eigen::Index i = 0; i < n; ++i) {
      direction_[i] = p[i] > 0.0 ? g[i] + beta * direction_[i] : 0.0;
    }
    previous_norm = norm;

    kernel_.apply(direction_, response_);
    response_ *= compliance;
    double response_sum = 0.0;
    Eigen::Index count = 0;
    for (Eigen::Index i = 0; i < n; ++i) {
      if (direction_[i] != 0.0) {
        response_sum += response_[i];
        ++count;
      }
    }
    if (count > 0) response_.array() -= response_sum / static_cast<double>(count);
    double numerator = 0.0, denominator = 0.0;
    for (Eigen::Index i = 0; i < n; ++i) {
      if (direction_[i] != 0.0) {
        numerator += g[i] * direction_[i];
        denominator += response_[i] * direction_[i];
      }
    }
    if (!(denominator > 0.0)) fail("cg", res, iteration);
    const double step = numerator / denominator;

    bool entered = false;
    for (Eigen::Index i = 0; i < n; ++i) {
      if (direction_[i] != 0.0) {
        p[i] = std::max(p[i] - step * direction_[i], 0.0);
      } else if (p[i] <= 0.0 && g[i] < 0.0) {
        // Interpenetrating points enter; conjugacy restarts.
        p[i] = -step * g[i];
        entered = true;
      }
    }
    conjugate = !entered;
    const double new_sum = p.sum();
    if (new_sum > 0.0) p *= target_sum / new_sum;
    update_gap();
  }
  solution.mean_gap = s;
  solution.iterations = iteration;
  solution.residual = res;
}

}  // namespace viscorough
