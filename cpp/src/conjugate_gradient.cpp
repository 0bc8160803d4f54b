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
  free_gradient_ = Vector::Zero(n);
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
    solve_separation(heights, compliance, value, solution);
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
void ConjugateGradientSolver::solve_separation(const Vector& heights, double compliance,
                                               double separation,
                                               ContactSolution& solution) {
  const Eigen::Index n = heights.size();
  for (std::size_t k = 0; k < scaled_inverse_.size(); ++k) {
    scaled_inverse_[k] = inverse_coefficients_[k] / compliance;
  }
  const double scale = gap_scale(heights, separation);
  exact_gap(heights, compliance, separation, solution);
  double free_norm2 = 0.0;
  double chopped_norm2 = split_gradient(solution, free_norm2);
  // The search direction is built only when an iteration needs it: a warm
  // start that already meets the tolerance, and the exact gap that confirms
  // convergence, then cost no preconditioner solve (most steps of a steady
  // cycle take zero or one iteration).
  Direction pending = Direction::restart;
  double last_curvature = 0.0;
  int iteration = 0;
  int since_exact = 0;
  double scaled_residual = 0.0;
  for (;; ++iteration) {
    // residual() from the split gradient: free (p > 0) plus chopped (g < 0).
    scaled_residual = std::sqrt((free_norm2 + chopped_norm2) / static_cast<double>(n));
    if (scale > 0.0) scaled_residual /= scale;
    if (scaled_residual <= options_.tolerance) {
      if (since_exact == 0) break;
      // Converged on an updated gap: confirm on an exact one.
      exact_gap(heights, compliance, separation, solution);
      since_exact = 0;
      chopped_norm2 = split_gradient(solution, free_norm2);
      pending = Direction::restart;
      --iteration;
      continue;
    }
    if (iteration >= options_.max_iterations || !std::isfinite(scaled_residual)) {
      fail("cg", scaled_residual, iteration);
    }
    build_direction(pending, compliance, last_curvature);
    pending = Direction::current;

    bool projected = false;
    if (chopped_norm2 > kProportioningRatio * kProportioningRatio * free_norm2) {
      proportioning_step(compliance, chopped_norm2, solution);
    } else {
      const double curvature = apply_operator(compliance);
      if (!(curvature > 0.0)) fail("cg", scaled_residual, iteration);
      projected = !cg_step(curvature, solution);
      if (!projected) {
        ++since_exact;
        if (since_exact < exact_gap_interval_) {
          chopped_norm2 = split_gradient(solution, free_norm2);
          pending = Direction::conjugate;
          last_curvature = curvature;
          continue;
        }
      }
    }
    // New face: restart CG; after a projection (or long drift) g is recomputed.
    ++since_exact;
    if (projected || since_exact >= exact_gap_interval_) {
      exact_gap(heights, compliance, separation, solution);
      since_exact = 0;
    }
    chopped_norm2 = split_gradient(solution, free_norm2);
    pending = Direction::restart;
  }
  solution.mean_gap = separation;
  solution.iterations = iteration;
  solution.residual = scaled_residual;
}

void ConjugateGradientSolver::exact_gap(const Vector& heights, double compliance,
                                        double separation, ContactSolution& solution) {
  kernel_.apply(solution.pressure, displacement_);
  solution.gap = compliance * displacement_ - heights;
  solution.gap.array() += separation;
}

double ConjugateGradientSolver::split_gradient(const ContactSolution& solution,
                                               double& free_norm2) {
  const Vector& p = solution.pressure;
  const Vector& g = solution.gap;
  double chopped_norm2 = 0.0;
  free_norm2 = 0.0;
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    const bool is_free = p[i] > 0.0;
    free_[i] = is_free;
    free_gradient_[i] = is_free ? g[i] : 0.0;
    if (is_free) {
      free_norm2 += g[i] * g[i];
    } else if (g[i] < 0.0) {
      chopped_norm2 += g[i] * g[i];
    }
  }
  return chopped_norm2;
}

void ConjugateGradientSolver::precondition(bool same_face, double compliance) {
  switch (options_.preconditioner) {
    case Preconditioner::patch:
      if (!same_face) patch_preconditioner_.update(free_, compliance);
      patch_preconditioner_.apply(free_gradient_, preconditioned_);
      break;
    case Preconditioner::fft:
      kernel_.apply_multiplier(scaled_inverse_, free_gradient_.data(),
                               preconditioned_.data());
      break;
    case Preconditioner::none:
      preconditioned_ = free_gradient_;
      break;
  }
  for (Eigen::Index i = 0; i < preconditioned_.size(); ++i) {
    if (!free_[i]) preconditioned_[i] = 0.0;
  }
}

void ConjugateGradientSolver::build_direction(Direction pending, double compliance,
                                              double last_curvature) {
  if (pending == Direction::restart) {
    precondition(false, compliance);
    direction_ = preconditioned_;
  } else if (pending == Direction::conjugate) {
    // The face is unchanged since the last CG step: response_ still holds
    // K d of the previous direction, and the preconditioner stands.
    precondition(true, compliance);
    const double conjugation = preconditioned_.dot(response_) / last_curvature;
    direction_ = preconditioned_ - conjugation * direction_;
  }
}

double ConjugateGradientSolver::apply_operator(double compliance) {
  kernel_.apply(direction_, response_);
  response_ *= compliance;
  return direction_.dot(response_);
}

void ConjugateGradientSolver::proportioning_step(double compliance,
                                                 double chopped_norm2,
                                                 ContactSolution& solution) {
  // Along the chopped gradient, so that interpenetrating points enter.
  const Vector& g = solution.gap;
  for (Eigen::Index i = 0; i < g.size(); ++i) {
    direction_[i] = (!free_[i] && g[i] < 0.0) ? g[i] : 0.0;
  }
  const double step = chopped_norm2 / apply_operator(compliance);
  solution.pressure.noalias() -= step * direction_;
  solution.gap.noalias() -= step * response_;
}

bool ConjugateGradientSolver::cg_step(double curvature, ContactSolution& solution) {
  Vector& p = solution.pressure;
  const double step = solution.gap.dot(direction_) / curvature;
  double feasible_step = std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    if (direction_[i] > 0.0)
      feasible_step = std::min(feasible_step, p[i] / direction_[i]);
  }
  if (step < feasible_step) {
    // Inside the face: every free p stays > 0, so the face and the
    // preconditioner are unchanged, and conjugacy holds.
    p.noalias() -= step * direction_;
    solution.gap.noalias() -= step * response_;
    return true;
  }
  // Expansion: the whole CG step, projected on p >= 0, so that every point the
  // step drives negative leaves the face at once. MPRGP's fixed step 2/||K||
  // along the free gradient instead took 785 iterations for a cold solve of the
  // paper's base case (N = 16384) where this takes 58, and 36 against 30 per
  // warm time step.
  p = (p - step * direction_).cwiseMax(0.0);
  return false;
}

// Polonsky & Keer (1999): the mean gap is the multiplier of sum p = P/a, minus
// the mean of (cGp - h) on the contact set.
void ConjugateGradientSolver::solve_load(const Vector& heights, double compliance,
                                         double load, ContactSolution& solution) {
  const Eigen::Index n = heights.size();
  const double element_width = kernel_.element_width();
  Vector& p = solution.pressure;
  Vector& g = solution.gap;
  const double target_sum = load / element_width;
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
  double scaled_residual = 0.0;
  update_gap();
  for (;; ++iteration) {
    scaled_residual = residual(heights, p, g, s);
    if (scaled_residual <= options_.tolerance) break;
    if (iteration >= options_.max_iterations) fail("cg", scaled_residual, iteration);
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
    if (!(denominator > 0.0)) fail("cg", scaled_residual, iteration);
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
  solution.residual = scaled_residual;
}

}  // namespace viscorough
