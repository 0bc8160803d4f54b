#include <algorithm>
#include <cmath>
#include <limits>

#include "viscorough/contact_solver.hpp"

namespace viscorough {

namespace {
// Partial sums per pass over the grid (split_gradient): independent chains the
// CPU overlaps, in a fixed order, so every run gives the same bits.
constexpr int kLanes = 4;
}  // namespace

ConjugateGradientSolver::ConjugateGradientSolver(const Kernel& kernel,
                                                 SolverOptions options)
    : ContactSolver(kernel, options), cluster_preconditioner_(kernel) {
  const Eigen::Index n = static_cast<Eigen::Index>(kernel.size());
  direction_ = Vector::Zero(n);
  response_ = Vector::Zero(n);
  displacement_ = Vector::Zero(n);
  free_gradient_ = Vector::Zero(n);
  preconditioned_ = Vector::Zero(n);
  unshifted_gap_ = Vector::Zero(n);
  face_weights_ = Vector::Zero(n);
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
  solution.cg_steps = solution.expansion_steps = solution.proportioning_steps = 0;
  solution.initial_residual = 0.0;
  if (control == Control::load) {
    solve_load(heights, compliance, value, solution);
  } else {
    solve_separation(heights, compliance, value, solution);
  }
  solution.load = kernel_.element_measure() * solution.pressure.sum();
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
  cold_start_ = !(solution.pressure.array() != 0.0).any();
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
  fft_fallback_ = false;
  grouped_face_ = false;
  Stagnation stagnation;
  for (;; ++iteration) {
    // residual() from the split gradient: free (p > 0) plus chopped (g < 0).
    scaled_residual = std::sqrt((free_norm2 + chopped_norm2) / static_cast<double>(n));
    if (scale > 0.0) scaled_residual /= scale;
    if (iteration == 0 && since_exact == 0) solution.initial_residual = scaled_residual;
    if (fall_back_if_stagnant(stagnation, scaled_residual, iteration)) {
      pending = Direction::restart;
      ++solution.fallbacks;
    }
    if (scaled_residual <= options_.tol) {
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
    bool projected = false;
    const double gamma = proportioning_ratio();
    if (chopped_norm2 > gamma * gamma * free_norm2) {
      proportioning_step(compliance, chopped_norm2, solution);
      ++solution.proportioning_steps;
    } else {
      // Built only now: a proportioning step does not need it.
      build_direction(pending, compliance, last_curvature);
      pending = Direction::current;
      const double curvature = apply_operator(compliance);
      if (!(curvature > 0.0)) fail("cg", scaled_residual, iteration);
      projected = !cg_step(curvature, solution);
      ++(projected ? solution.expansion_steps : solution.cg_steps);
      last_curvature = curvature;
      if (!projected) {
        ++since_exact;
        if (since_exact < exact_gap_interval_) {
          chopped_norm2 = split_gradient(solution, free_norm2);
          pending = Direction::conjugate;
          continue;
        }
      }
    }
    // New face: restart CG, except after points left it in an expansion step
    // (below); after a projection (or long drift) g is recomputed.
    ++since_exact;
    if (projected || since_exact >= exact_gap_interval_) {
      exact_gap(heights, compliance, separation, solution);
      since_exact = 0;
    }
    chopped_norm2 = split_gradient(solution, free_norm2);
    // Points that leave the face in an expansion step need not cost the
    // conjugate directions, as in Polonsky & Keer's iteration (Wear 231, 1999),
    // which restarts only when points enter; only where the preconditioner is
    // the same on the new face. Measured (compare.py's surfaces, H = 0.6,
    // s~ = 0.35, tol 1e-10): cold solves 55 -> 45 iterations at 256^2, 65 ->
    // 44 and 89 -> 56 on the finest grid at 512^2 and 1024^2 with the paper's
    // statistics (546 -> 366 ms, 5.05 -> 2.96 s), 37 -> 38 at 128^2; lines with
    // the FFT preconditioner 531 -> 234 at N = 2^16. Keeping them through a
    // proportioning step (points enter) too took 52 at 256^2.
    pending = projected && face_independent_preconditioner()
                  ? Direction::conjugate_on_smaller_face
                  : Direction::restart;
  }
  solution.separation = separation;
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
  // Without branches (the free set is a scattered pattern the branch
  // predictor cannot learn: a third of a surface's points), with four partial
  // sums so that the sums are not one chain of dependent additions, and on
  // restrict pointers: the char stores of free_ may otherwise alias anything.
  const Eigen::Index n = p.size();
  const double* __restrict pressure = p.data();
  const double* __restrict gap = g.data();
  char* __restrict is_free = free_.data();
  double* __restrict free_gradient = free_gradient_.data();
  double free_sums[kLanes] = {}, chopped_sums[kLanes] = {};
  auto visit = [&](Eigen::Index i, int lane) {
    const double in_face = pressure[i] > 0.0 ? 1.0 : 0.0;
    is_free[i] = static_cast<char>(in_face);
    const double free_part = in_face * gap[i];
    const double chopped_part = (1.0 - in_face) * std::min(gap[i], 0.0);
    free_gradient[i] = free_part;
    free_sums[lane] += free_part * free_part;
    chopped_sums[lane] += chopped_part * chopped_part;
  };
  Eigen::Index i = 0;
  for (; i + kLanes <= n; i += kLanes) {
    for (int lane = 0; lane < kLanes; ++lane) visit(i + lane, lane);
  }
  for (; i < n; ++i) visit(i, 0);
  free_norm2 = (free_sums[0] + free_sums[1]) + (free_sums[2] + free_sums[3]);
  const double chopped_norm2 =
      (chopped_sums[0] + chopped_sums[1]) + (chopped_sums[2] + chopped_sums[3]);
  return chopped_norm2;
}

void ConjugateGradientSolver::precondition(bool same_face, double compliance) {
  Preconditioner kind = fft_fallback_ ? Preconditioner::fft : options_.preconditioner;
  // With neither level (a surface's default) the cluster preconditioner is the
  // FFT inverse kernel: the same numbers here, without its copy of the face
  // and second mask.
  if (kind == Preconditioner::cluster && cluster_preconditioner_.fft_only()) {
    kind = Preconditioner::fft;
  }
  switch (kind) {
    case Preconditioner::cluster:
      if (!same_face) cluster_preconditioner_.update(free_, compliance);
      cluster_preconditioner_.apply(free_gradient_, preconditioned_);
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
    preconditioned_[i] = free_[i] ? preconditioned_[i] : 0.0;
  }
}

void ConjugateGradientSolver::build_direction(Direction pending, double compliance,
                                              double last_curvature) {
  if (pending == Direction::restart) {
    precondition(false, compliance);
    next_direction(false, last_curvature);
  } else if (pending == Direction::conjugate) {
    precondition(true, compliance);
    next_direction(true, last_curvature);
  } else if (pending == Direction::conjugate_on_smaller_face) {
    precondition(false, compliance);
    next_direction(true, last_curvature);
    // A direction that no longer descends (g'd <= 0) restarts.
    const double descent = mask_direction_to_face(&free_gradient_);
    if (!(descent > 0.0)) direction_ = preconditioned_;
  }
}

bool ConjugateGradientSolver::face_independent_preconditioner() const {
  switch (fft_fallback_ ? Preconditioner::fft : options_.preconditioner) {
    case Preconditioner::cluster:
      return cluster_preconditioner_.fft_only();
    case Preconditioner::fft:
    case Preconditioner::none:
      return true;
  }
  return false;
}

double ConjugateGradientSolver::mask_direction_to_face(const Vector* weights) {
  // The last direction still moves the points that left the face: not any more.
  double sum = 0.0;
  for (Eigen::Index i = 0; i < direction_.size(); ++i) {
    direction_[i] = free_[i] ? direction_[i] : 0.0;
    sum += (weights != nullptr ? (*weights)[i] : 1.0) * direction_[i];
  }
  return sum;
}

void ConjugateGradientSolver::next_direction(bool conjugate, double last_curvature) {
  if (!conjugate) {
    direction_ = preconditioned_;
    return;
  }
  // The face is unchanged since the last CG step: response_ still holds K d of
  // the previous direction, and the preconditioner stands.
  const double conjugation = preconditioned_.dot(response_) / last_curvature;
  direction_ = preconditioned_ - conjugation * direction_;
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

double ConjugateGradientSolver::feasible_step(const Vector& pressure) const {
  // min over d_i > 0 of p_i / d_i, dividing only where the quotient beats the
  // minimum so far (p_i < longest d_i; rare after the first few): a division
  // per point took a tenth of a surface solve. With longest = infinity,
  // d_i <= 0 gives nan or -infinity there, and the test is false.
  const Eigen::Index n = pressure.size();
  const double* __restrict p = pressure.data();
  const double* __restrict d = direction_.data();
  double longest = std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < n; ++i) {
    if ((d[i] > 0.0) & (p[i] < longest * d[i])) longest = p[i] / d[i];
  }
  return longest;
}

bool ConjugateGradientSolver::cg_step(double curvature, ContactSolution& solution) {
  Vector& p = solution.pressure;
  const double step = solution.gap.dot(direction_) / curvature;
  if (step < feasible_step(p)) {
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

// Load control: the same MPRGP on the affine set {p >= 0, a sum p = P}. The
// separation s is the multiplier of the load constraint. Inside a face the
// preconditioned gradient is projected onto zero-sum directions in the
// preconditioner's metric, z = M r - (1'M r / 1'M 1) M 1 (projected
// preconditioned CG; Gould, Hribar & Nocedal, SIAM J. Sci. Comput. 23, 2001),
// which also gives s = -1'M r / 1'M 1; CG steps then keep the load exactly.
// An expansion or proportioning step changes the load and is followed by a
// rescaling of p to it, as in Polonsky & Keer's iteration (Wear 231, 1999).
void ConjugateGradientSolver::solve_load(const Vector& heights, double compliance,
                                         double load, ContactSolution& solution) {
  const Eigen::Index n = heights.size();
  Vector& p = solution.pressure;
  Vector& g = solution.gap;
  if (!(load > 0.0)) {
    // No load: no contact; the body just touches at the highest point.
    p.setZero();
    g = -heights;
    const double separation = -g.minCoeff();
    g.array() += separation;
    solution.separation = separation;
    solution.iterations = 0;
    solution.residual = 0.0;
    return;
  }
  const double target_sum = load / kernel_.element_measure();
  for (std::size_t k = 0; k < scaled_inverse_.size(); ++k) {
    scaled_inverse_[k] = inverse_coefficients_[k] / compliance;
  }
  cold_start_ = !(p.array() != 0.0).any();
  scale_to_load(target_sum, p);
  exact_unshifted_gap(heights, compliance, p);
  if (warm_start_solves_load(heights, solution)) {
    p *= target_sum / p.sum();
    return;
  }
  double weight_sum = 0.0;  // 1'M 1 on the face
  bool new_face = true;
  Direction pending = Direction::restart;
  double last_curvature = 0.0, separation = 0.0, scaled_residual = 0.0;
  int iteration = 0;
  int since_exact = 0;
  fft_fallback_ = false;
  grouped_face_ = false;
  Stagnation stagnation;
  for (;; ++iteration) {
    if (new_face) weight_sum = build_face_weights(compliance, p);
    new_face = false;
    separation = load_multiplier(compliance, weight_sum, solution);
    double free_norm2 = 0.0;
    const double chopped_norm2 = gradient_norms(solution, free_norm2);
    scaled_residual = std::sqrt((free_norm2 + chopped_norm2) / static_cast<double>(n));
    const double scale = gap_scale(heights, separation);
    if (scale > 0.0) scaled_residual /= scale;
    // With the multiplier the iterations use (the warm-start check's Euclidean
    // one gave what it was compared with).
    if (iteration == 0 && since_exact == 0) solution.initial_residual = scaled_residual;
    if (fall_back_if_stagnant(stagnation, scaled_residual, iteration)) {
      // The face weights M 1 belong to the preconditioner: rebuild them.
      new_face = true;
      pending = Direction::restart;
      ++solution.fallbacks;
      --iteration;
      continue;
    }
    if (scaled_residual <= options_.tol) {
      if (since_exact == 0) break;
      exact_unshifted_gap(heights, compliance, p);  // converged on an update: confirm
      since_exact = 0;
      pending = Direction::restart;
      --iteration;
      continue;
    }
    if (iteration >= options_.max_iterations || !std::isfinite(scaled_residual)) {
      fail("cg", scaled_residual, iteration);
    }
    bool projected = false, expanded = false;
    const double gamma = proportioning_ratio();
    if (chopped_norm2 > gamma * gamma * free_norm2) {
      // Interpenetrating points enter; the load grows, and is scaled back below.
      proportioning_step(compliance, chopped_norm2, solution);
      ++solution.proportioning_steps;
      projected = true;
    } else {
      // load_multiplier() left the projected preconditioned gradient.
      next_direction(pending != Direction::restart, last_curvature);
      if (pending == Direction::conjugate_on_smaller_face) {
        // As in solve_separation, then back to a zero-sum direction in the
        // preconditioner's metric (the load stays).
        const double total = mask_direction_to_face(nullptr);
        direction_.noalias() -= (total / weight_sum) * face_weights_;
        if (!(g.dot(direction_) > 0.0)) direction_ = preconditioned_;
      }
      const double curvature = apply_operator(compliance);
      if (!(curvature > 0.0)) fail("cg", scaled_residual, iteration);
      const double step = g.dot(direction_) / curvature;
      if (step < feasible_step(p)) {
        // Inside the face; a zero-sum direction keeps the load.
        ++solution.cg_steps;
        p.noalias() -= step * direction_;
        unshifted_gap_.noalias() -= step * response_;
        ++since_exact;
        if (since_exact < exact_gap_interval_) {
          pending = Direction::conjugate;
          last_curvature = curvature;
          continue;
        }
      } else {
        p = (p - step * direction_).cwiseMax(0.0);
        ++solution.expansion_steps;
        projected = expanded = true;
        last_curvature = curvature;
      }
    }
    ++since_exact;
    if (projected) {
      scale_to_load(target_sum, p);
      new_face = true;
    }
    if (projected || since_exact >= exact_gap_interval_) {
      exact_unshifted_gap(heights, compliance, p);
      since_exact = 0;
    }
    // As in solve_separation: measured, cold solves 51 -> 40 iterations at
    // 256^2 (116 -> 97 ms), 72 -> 48 at 512^2 with the paper's statistics
    // (967 -> 675 ms), 35 -> 30 at 128^2.
    pending = expanded && face_independent_preconditioner()
                  ? Direction::conjugate_on_smaller_face
                  : Direction::restart;
  }
  // Round-off of many zero-sum steps: the load as prescribed, to the last bit.
  p *= target_sum / p.sum();
  solution.separation = separation;
  solution.iterations = iteration;
  solution.residual = scaled_residual;
}

double ConjugateGradientSolver::proportioning_ratio() {
  if (kernel_.grid().shape.size() == 2) return kSurfaceProportioningRatio;
  // Sticky within a solve: switching back when the face drops below the bound
  // took 723 iterations at 2^16 (804 patches), against 40 staying at 3. Cold
  // solves only: the warm steps of a cycle at 2^20 took 286 iterations with 3
  // against 274 with 1 (bench/large_grid.py).
  grouped_face_ = grouped_face_ ||
                  (cold_start_ && options_.preconditioner == Preconditioner::cluster &&
                   !fft_fallback_ && kernel_.grid().shape.size() == 1 &&
                   patch_count() > ClusterPreconditioner::kLineMaxCoarseSize);
  return grouped_face_ ? kGroupedProportioningRatio : kProportioningRatio;
}

std::size_t ConjugateGradientSolver::patch_count() const {
  // The patches of the current face on a line, counted here: the cluster
  // preconditioner's count is of the face it was last built on, which lags
  // after a proportioning step (no direction built).
  const std::size_t n = free_.size();
  std::size_t patches = 0;
  for (std::size_t i = 0; i < n; ++i) {
    patches += free_[i] && !free_[i == 0 ? n - 1 : i - 1];
  }
  return patches == 0 && n > 0 && free_[0] ? 1 : patches;
}

// The cluster preconditioner's balanced coarse correction can cycle on a face
// far from the solution (a state set far from the run's, with the previous-
// cycle warm start: measured, a residual stuck near 2 for 20000 iterations
// where the FFT preconditioner converged; test_preconditioners.py). Normal
// solves never stall so long (the cold solves of bench/many_patches.py and the
// first cycle at N = 4096 take the same iterations with this rule: 50, 101,
// 275; 6.5 per step). A solve whose best residual has not
// fallen by kStagnationDrop within kStagnationIterations iterations goes on with
// the FFT inverse kernel, which has no coarse level and cannot cycle.
bool ConjugateGradientSolver::fall_back_if_stagnant(Stagnation& stagnation,
                                                     double residual, int iteration) {
  if (fft_fallback_ || options_.preconditioner != Preconditioner::cluster) return false;
  if (residual < kStagnationDrop * stagnation.best) {
    stagnation.best = residual;
    stagnation.since = iteration;
    return false;
  }
  if (iteration - stagnation.since < kStagnationIterations) return false;
  fft_fallback_ = true;
  return true;
}

// A warm start that already solves the step (most steps of a steady cycle) is
// recognised with the Euclidean multiplier, s = -mean of c G p - h on the face,
// before the face's weights M 1 and the M-metric multiplier cost two
// preconditioner applications (with the balanced preconditioner, four FFT
// pairs: a steady load-controlled step took three times a separation-
// controlled one, issue 15). Any s for which the KKT residual is below tol
// makes the pressure a solution; the M-metric one is needed only to iterate.
bool ConjugateGradientSolver::warm_start_solves_load(const Vector& heights,
                                                     ContactSolution& solution) {
  const Vector& p = solution.pressure;
  double face_sum = 0.0;
  Eigen::Index face_size = 0;
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    free_[i] = p[i] > 0.0;
    if (free_[i]) {
      face_sum += unshifted_gap_[i];
      ++face_size;
    }
  }
  if (face_size == 0) return false;
  const double separation = -face_sum / static_cast<double>(face_size);
  solution.gap = unshifted_gap_.array() + separation;
  double free_norm2 = 0.0;
  const double chopped_norm2 = gradient_norms(solution, free_norm2);
  double scaled_residual =
      std::sqrt((free_norm2 + chopped_norm2) / static_cast<double>(p.size()));
  const double scale = gap_scale(heights, separation);
  if (scale > 0.0) scaled_residual /= scale;
  solution.initial_residual = scaled_residual;
  if (!(scaled_residual <= options_.tol)) return false;
  solution.separation = separation;
  solution.iterations = 0;
  solution.residual = scaled_residual;
  return true;
}

void ConjugateGradientSolver::scale_to_load(double target_sum, Vector& pressure) {
  const double sum = pressure.sum();
  if (sum > 0.0) {
    pressure *= target_sum / sum;
  } else {
    pressure.setConstant(target_sum / static_cast<double>(pressure.size()));  // cold
  }
}

void ConjugateGradientSolver::exact_unshifted_gap(const Vector& heights,
                                                  double compliance,
                                                  const Vector& pressure) {
  kernel_.apply(pressure, displacement_);
  unshifted_gap_ = compliance * displacement_ - heights;
}

double ConjugateGradientSolver::build_face_weights(double compliance,
                                                   const Vector& pressure) {
  for (Eigen::Index i = 0; i < pressure.size(); ++i) {
    free_[i] = pressure[i] > 0.0;
    free_gradient_[i] = free_[i] ? 1.0 : 0.0;
  }
  precondition(false, compliance);
  face_weights_ = preconditioned_;
  return face_weights_.sum();
}

double ConjugateGradientSolver::load_multiplier(double compliance, double weight_sum,
                                                ContactSolution& solution) {
  for (Eigen::Index i = 0; i < unshifted_gap_.size(); ++i) {
    free_gradient_[i] = free_[i] ? unshifted_gap_[i] : 0.0;
  }
  precondition(true, compliance);
  const double separation = -preconditioned_.sum() / weight_sum;
  preconditioned_.noalias() += separation * face_weights_;
  solution.gap = unshifted_gap_.array() + separation;
  return separation;
}

double ConjugateGradientSolver::gradient_norms(const ContactSolution& solution,
                                               double& free_norm2) const {
  const Vector& g = solution.gap;
  double chopped_norm2 = 0.0;
  free_norm2 = 0.0;
  for (Eigen::Index i = 0; i < g.size(); ++i) {
    if (free_[i]) {
      free_norm2 += g[i] * g[i];
    } else if (g[i] < 0.0) {
      chopped_norm2 += g[i] * g[i];
    }
  }
  return chopped_norm2;
}

}  // namespace viscorough
