#include <algorithm>
#include <cmath>
#include <limits>

#include "viscorough/contact_solver.hpp"

namespace viscorough {

ConjugateGradientSolver::ConjugateGradientSolver(const Kernel& kernel,
                                                 SolverOptions options)
    : ContactSolver(kernel, options), patch_preconditioner_(kernel) {
  const Eigen::Index n = static_cast<Eigen::Index>(kernel.size());
  direction_ = Vector::Zero(n);
  response_ = Vector::Zero(n);
  displacement_ = Vector::Zero(n);
  residual_ = Vector::Zero(n);
  preconditioned_ = Vector::Zero(n);
  free_.assign(static_cast<std::size_t>(n), 0);
  inverse_coefficients_ = kernel.inverse_coefficients();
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

// Minimise 1/2 p'Kp - (h - s)'p over p >= 0, K = c G; the gradient is the gap
// g. MPRGP (Dostal & Schoeberl, Comput. Optim. Appl. 30, 2005,
// doi:10.1007/s10589-005-4559-3): preconditioned CG inside the face {p > 0};
// a step that would leave the face is taken whole and projected (expansion);
// proportioning steps let interpenetrating points in when their chopped
// gradient dominates. CG and proportioning steps keep p feasible, so the gap
// is updated as g -= step K d with no extra FFT; after a projection it is
// recomputed.
void ConjugateGradientSolver::solve_mean_gap(const Vector& heights, double compliance,
                                             double mean_gap,
                                             ContactSolution& solution) {
  const Eigen::Index n = heights.size();
  Vector& p = solution.pressure;
  Vector& g = solution.gap;
  for (std::size_t k = 0; k < scaled_inverse_.size(); ++k) {
    scaled_inverse_[k] = inverse_coefficients_[k] / compliance;
  }
  // Gamma of MPRGP: proportioning when ||chopped|| > Gamma ||free gradient||
  // (Gamma = 0.5 and 2 measured no better than 1 on the paper's base case).
  const double proportioning_ratio = 1.0;

  auto exact_gap = [&]() {
    kernel_.apply(p, displacement_);
    g = compliance * displacement_ - heights;
    g.array() += mean_gap;
  };
  // Free gradient (on p > 0) into residual_, chopped gradient norm returned.
  auto split_gradient = [&](double& free_norm2) {
    double chopped_norm2 = 0.0;
    free_norm2 = 0.0;
    for (Eigen::Index i = 0; i < n; ++i) {
      const bool is_free = p[i] > 0.0;
      free_[i] = is_free;
      residual_[i] = is_free ? g[i] : 0.0;
      if (is_free) {
        free_norm2 += g[i] * g[i];
      } else if (g[i] < 0.0) {
        chopped_norm2 += g[i] * g[i];
      }
    }
    return chopped_norm2;
  };
  // same_face: the free set is known unchanged, the preconditioner stands.
  auto precondition = [&](bool same_face) {
    switch (options_.preconditioner) {
      case Preconditioner::patch:
        if (!same_face) patch_preconditioner_.update(free_, compliance);
        patch_preconditioner_.apply(residual_, preconditioned_);
        break;
      case Preconditioner::fft:
        kernel_.apply_multiplier(scaled_inverse_, residual_.data(),
                                 preconditioned_.data());
        break;
      case Preconditioner::none:
        preconditioned_ = residual_;
        break;
    }
    for (Eigen::Index i = 0; i < n; ++i) {
      if (!free_[i]) preconditioned_[i] = 0.0;
    }
  };

  const double scale = gap_scale(heights, mean_gap);
  exact_gap();
  double free_norm2 = 0.0;
  double chopped_norm2 = split_gradient(free_norm2);
  // The search direction is built only when an iteration needs it: a warm
  // start that already meets the tolerance, and the exact gap that confirms
  // convergence, then cost no preconditioner solve (most steps of a steady
  // cycle take zero or one iteration).
  enum class Direction { current, restart, conjugate };
  Direction pending = Direction::restart;
  double last_curvature = 0.0;
  int iteration = 0;
  int since_exact = 0;
  double res = 0.0;
  for (;; ++iteration) {
    // residual() from the split gradient: free (p > 0) plus chopped (g < 0).
    res = std::sqrt((free_norm2 + chopped_norm2) / static_cast<double>(n));
    if (scale > 0.0) res /= scale;
    if (res <= options_.tolerance) {
      if (since_exact == 0) break;
      // Converged on an updated gap: confirm on an exact one.
      exact_gap();
      since_exact = 0;
      chopped_norm2 = split_gradient(free_norm2);
      pending = Direction::restart;
      --iteration;
      continue;
    }
    if (iteration >= options_.max_iterations || !std::isfinite(res)) {
      fail("cg", res, iteration);
    }
    if (pending == Direction::restart) {
      precondition(false);
      direction_ = preconditioned_;
    } else if (pending == Direction::conjugate) {
      // The face is unchanged since the last CG step: response_ still holds
      // K d of the previous direction, and the preconditioner stands.
      precondition(true);
      const double conjugation = preconditioned_.dot(response_) / last_curvature;
      direction_ = preconditioned_ - conjugation * direction_;
    }
    pending = Direction::current;

    bool projected = false;
    if (chopped_norm2 > proportioning_ratio * proportioning_ratio * free_norm2) {
      // Proportioning: along the chopped gradient, so interpenetrating points enter.
      for (Eigen::Index i = 0; i < n; ++i) {
        direction_[i] = (!free_[i] && g[i] < 0.0) ? g[i] : 0.0;
      }
      kernel_.apply(direction_, response_);
      response_ *= compliance;
      const double step = chopped_norm2 / direction_.dot(response_);
      p.noalias() -= step * direction_;
      g.noalias() -= step * response_;
    } else {
      kernel_.apply(direction_, response_);
      response_ *= compliance;
      const double curvature = direction_.dot(response_);
      if (!(curvature > 0.0)) fail("cg", res, iteration);
      const double cg_step = g.dot(direction_) / curvature;
      double feasible_step = std::numeric_limits<double>::infinity();
      for (Eigen::Index i = 0; i < n; ++i) {
        if (direction_[i] > 0.0) {
          feasible_step = std::min(feasible_step, p[i] / direction_[i]);
        }
      }
      if (cg_step < feasible_step) {
        // Conjugate gradient step inside the face: every free p stays > 0, so
        // the face and the preconditioner are unchanged, conjugacy holds.
        p.noalias() -= cg_step * direction_;
        g.noalias() -= cg_step * response_;
        ++since_exact;
        if (since_exact < exact_gap_interval_) {
          chopped_norm2 = split_gradient(free_norm2);
          pending = Direction::conjugate;
          last_curvature = curvature;
          continue;
        }
      } else {
        // Expansion: the whole CG step, projected on p >= 0, so that every
        // point the step drives negative leaves the face at once. MPRGP's
        // fixed step 2/||K|| along the free gradient instead took 785
        // iterations for a cold solve of the paper's base case (N = 16384)
        // where this takes 58, and 36 against 30 per warm time step.
        p = (p - cg_step * direction_).cwiseMax(0.0);
        projected = true;
      }
    }
    // New face: restart CG; after a projection (or long drift) g is recomputed.
    ++since_exact;
    if (projected || since_exact >= exact_gap_interval_) {
      exact_gap();
      since_exact = 0;
    }
    chopped_norm2 = split_gradient(free_norm2);
    pending = Direction::restart;
  }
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
