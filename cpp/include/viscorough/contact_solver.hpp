#pragma once

#include <limits>
#include <memory>
#include <stdexcept>
#include <string>

#include <Eigen/Dense>

#include "viscorough/kernel.hpp"
#include "viscorough/cluster_preconditioner.hpp"

namespace viscorough {

/// What the step problem prescribes.
enum class Control {
  separation,  ///< the separation s (mean gap, m) is given; the load follows
  load,        ///< the load per unit length P (N/m) is given; s follows
};

/// Preconditioner of the CG: "cluster" (two-level, exact per contact cluster +
/// coarse cluster levels; the default), "fft" (inverse kernel only) or "none"
/// (plain projected CG, as Polonsky & Keer).
enum class Preconditioner { cluster, fft, none };
Preconditioner parse_preconditioner(const std::string& name);

struct SolverOptions {
  double tol = 1e-10;          ///< on the complementarity residual (see residual())
  int max_iterations = 20000;  ///< iteration cap; reaching it raises ConvergenceError
  Preconditioner preconditioner = Preconditioner::cluster;
};

/// A step problem solved to tolerance.
struct ContactSolution {
  Vector pressure;        ///< p_i >= 0 (Pa)
  Vector gap;             ///< g_i = s - h_i + (compliance G * p)_i >= 0 (m)
  double separation = 0.0;  ///< s (m)
  double load = 0.0;      ///< P = (element measure) sum_i p_i (N/m on a line, N on a surface)
  int iterations = 0;
  double residual = 0.0;  ///< final complementarity residual
  /// The CG solver's iterations by kind (they sum to `iterations`): CG steps
  /// inside a face, projected expansion steps, proportioning steps.
  int cg_steps = 0, expansion_steps = 0, proportioning_steps = 0;
  /// Times the cluster preconditioner stagnated and the solve went on with the
  /// FFT inverse kernel (0 or 1).
  int fallbacks = 0;
  double initial_residual = 0.0;  ///< the residual of the warm start
};

/// Raised when a solve misses its tolerance within the iteration cap.
class ConvergenceError : public std::runtime_error {
 public:
  ConvergenceError(const std::string& what, double residual, int iterations)
      : std::runtime_error(what), residual_(residual), iterations_(iterations) {}
  double residual() const { return residual_; }
  int iterations() const { return iterations_; }

 private:
  double residual_;
  int iterations_;
};

/// @brief Solver of the step problem of DESIGN.md section 4:
///   p >= 0,  g = s - h + c G p >= 0,  p g = 0,
/// h the (effective) heights, c the effective compliance (1/Pa), G the kernel.
class ContactSolver {
 public:
  ContactSolver(const Kernel& kernel, SolverOptions options);
  virtual ~ContactSolver() = default;

  /// Solve with s = `value` (separation) or P = `value` (load). `solution.pressure`
  /// on entry is the warm start (any size-N vector; zeros for a cold start).
  /// The load is per unit length on a line (N/m) and per cell on a surface (N).
  /// Throws ConvergenceError with the residual if the tolerance is not reached.
  virtual void solve(const Vector& heights, double compliance, Control control,
                     double value, ContactSolution& solution) = 0;

  /// Complementarity residual: the rms over all elements of the violations
  /// (g on the contact set, min(g, 0) elsewhere) divided by the gap scale
  /// max(rms(h - mean h), |s|). Zero exactly at the solution.
  static double residual(const Vector& heights, const Vector& pressure,
                         const Vector& gap, double separation);
  /// The same with the gap scale max(rms(h - mean h), |s|) computed already.
  static double residual_scaled(const Vector& pressure, const Vector& gap, double scale);
  static double gap_scale(const Vector& heights, double separation);

  const Kernel& kernel() const { return kernel_; }
  const SolverOptions& options() const { return options_; }

 protected:
  void fail(const char* solver_name, double residual, int iterations) const;

  const Kernel& kernel_;
  SolverOptions options_;
};

/// Constrained conjugate gradient with FFT products, warm-started: the fast
/// default. Separation control: MPRGP (Dostal & Schoeberl 2005), a
/// preconditioned CG on the face {p > 0} with expansion and proportioning
/// steps, preconditioner per SolverOptions (after Vollebregt, J. Comput. Phys.
/// 2014, doi:10.1016/j.jcp.2014.01.028: FFT inverse kernel and a coarse
/// space). Load control: the same MPRGP with the load as a linear constraint
/// (projected preconditioned CG inside a face), the separation its multiplier.
class ConjugateGradientSolver final : public ContactSolver {
 public:
  ConjugateGradientSolver(const Kernel& kernel, SolverOptions options);
  void solve(const Vector& heights, double compliance, Control control, double value,
             ContactSolution& solution) override;

 private:
  /// Which search direction the next MPRGP iteration needs.
  enum class Direction {
    current,    ///< the one just built (nothing to do)
    restart,    ///< the face changed: preconditioned free gradient
    conjugate,  ///< same face: conjugate to the last direction
    /// an expansion step let points leave the face: conjugate to the last
    /// direction on the smaller face (face_independent_preconditioner() only)
    conjugate_on_smaller_face,
  };
  /// Whether the preconditioner is the same operator on every face (the FFT
  /// inverse kernel, or none), so that conjugacy may survive a face change.
  bool face_independent_preconditioner() const;
  // Gamma of MPRGP: proportioning when ||chopped|| > Gamma ||free gradient||
  // (Gamma = 0.5 and 2 measured no better than 1 on the paper's base case; in
  // the first cycle from virgin, N = 4096, 0.3 and 3 took 25.4 and 26.5
  // iterations per step against 25.7, and 0.1 did not converge). In a cold
  // solve (from p = 0) on a line, from the first face with more clusters than
  // the coarse space has levels (the grouped coarse space,
  // ClusterPreconditioner) on, Gamma = 3: fewer proportioning steps, so the
  // face settles by expansion first (paper statistics at 8 points per
  // wavelength: 40, 90, 117, 174 iterations at N = 2^16, 2^18, 2^20, 2^22
  // against 50, 101, 275, 575 with 1). Not for every cold line solve: 31
  // iterations against 25 on the base case at N = 16384. Surfaces go the
  // other way: Gamma = 0.3 (cold solves, H = 0.6, s~ = 0.35: 55 and 77
  // iterations at 256^2 and 512^2 against 60 and 97 with 1, 68 and 103 with
  // 3; 0.1 to 0.5 within 2 of 0.3; the first cycle at 256^2 26.4 against
  // 27.6 per step).
  static constexpr double kProportioningRatio = 1.0;
  static constexpr double kGroupedProportioningRatio = 3.0;
  static constexpr double kSurfaceProportioningRatio = 0.3;
  /// Gamma for the current face (0.3 on a surface; on a line 1, or 3 from the
  /// first face of a cold solve beyond the bound on).
  double proportioning_ratio();
  /// Contact patches of the free set on a line (runs, one that wraps counted once).
  std::size_t patch_count() const;
  bool grouped_face_ = false, cold_start_ = false;

  void solve_separation(const Vector& heights, double compliance, double separation,
                        ContactSolution& solution);
  void solve_load(const Vector& heights, double compliance, double load,
                  ContactSolution& solution);
  /// gap = s - h + c G p, by FFT.
  void exact_gap(const Vector& heights, double compliance, double separation,
                 ContactSolution& solution);
  /// Marks the face {p > 0} in free_, puts the gap there into free_gradient_
  /// and its squared norm into free_norm2; returns the squared norm of the
  /// chopped gradient (g < 0 off the face).
  double split_gradient(const ContactSolution& solution, double& free_norm2);
  /// preconditioned_ = M free_gradient_ on the face, 0 off it. same_face: the
  /// free set is known unchanged, so the preconditioner stands.
  void precondition(bool same_face, double compliance);
  void build_direction(Direction pending, double compliance, double last_curvature);
  /// direction_ = preconditioned_, made conjugate to the last direction if asked.
  void next_direction(bool conjugate, double last_curvature);
  /// direction_ = 0 off the face free_ (after an expansion step); returns the
  /// sum over the face of w_i direction_i, w = *weights (nullptr: w = 1).
  double mask_direction_to_face(const Vector* weights);
  /// response_ = c G direction_; returns direction_' response_.
  double apply_operator(double compliance);
  void proportioning_step(double compliance, double chopped_norm2,
                          ContactSolution& solution);
  /// Load control: pressure scaled to sum target_sum (uniform if it is zero).
  static void scale_to_load(double target_sum, Vector& pressure);
  /// unshifted_gap_ = c G p - h, the gap without s.
  void exact_unshifted_gap(const Vector& heights, double compliance,
                           const Vector& pressure);
  /// Stagnation of a solve: its best residual and the iteration that reached it.
  struct Stagnation {
    double best = std::numeric_limits<double>::infinity();
    int since = 0;
  };
  static constexpr double kStagnationDrop = 0.5;
  static constexpr int kStagnationIterations = 200;
  bool fft_fallback_ = false;
  /// Switches to the FFT preconditioner (returns true, once) when the cluster
  /// preconditioner's best residual has not halved in kStagnationIterations.
  bool fall_back_if_stagnant(Stagnation& stagnation, double residual, int iteration);
  /// Whether the pressure already solves the load-controlled step (with the
  /// face's mean gap as the multiplier); if so, sets the gap, separation,
  /// residual and no iterations. Marks the face {p > 0} in free_.
  bool warm_start_solves_load(const Vector& heights, ContactSolution& solution);
  /// Marks the face {p > 0} in free_, face_weights_ = M 1 there; returns 1'M 1.
  double build_face_weights(double compliance, const Vector& pressure);
  /// The multiplier s = -1'M r / 1'M 1 of the load, r = unshifted_gap_ on the
  /// face; preconditioned_ = M r + s M 1 (sums to zero), gap = r + s. Returns s.
  double load_multiplier(double compliance, double weight_sum,
                         ContactSolution& solution);
  /// Squared norms of the gap on the face free_ (into free_norm2) and of its
  /// chopped part off it (returned).
  double gradient_norms(const ContactSolution& solution, double& free_norm2) const;
  /// The longest step along -direction_ that keeps `pressure` >= 0.
  double feasible_step(const Vector& pressure) const;
  /// The CG step along direction_ if it stays in the face (returns true),
  /// else the projected expansion step (returns false; the gap is stale).
  bool cg_step(double curvature, ContactSolution& solution);

  ClusterPreconditioner cluster_preconditioner_;
  std::vector<double> inverse_coefficients_;  // 1/G_k, k = 0..N/2 (k = 0: 1/G_1)
  std::vector<double> scaled_inverse_;        // inverse_coefficients_ / compliance
  std::vector<char> free_;
  // The gap is updated as g -= step K d; recompute it exactly this often so
  // that round-off cannot build up.
  int exact_gap_interval_ = 32;
  Vector direction_, response_, displacement_, free_gradient_, preconditioned_;
  // Load control: c G p - h (the gap without s), and M 1 on the face.
  Vector unshifted_gap_, face_weights_;
};

/// The paper's appendix: dense Cholesky on the contact set, set updated (drop
/// negative pressures, add interpenetrating points) until it stops changing.
class ActiveSetSolver final : public ContactSolver {
 public:
  ActiveSetSolver(const Kernel& kernel, SolverOptions options);
  void solve(const Vector& heights, double compliance, Control control, double value,
             ContactSolution& solution) override;
};

/// The solver of the step problems.
enum class SolverKind {
  cg,          ///< ConjugateGradientSolver ("cg")
  active_set,  ///< ActiveSetSolver ("active-set")
};
/// "cg" or "active-set".
SolverKind parse_solver(const std::string& name);

std::unique_ptr<ContactSolver> make_solver(SolverKind kind, const Kernel& kernel,
                                           SolverOptions options);

}  // namespace viscorough
