#pragma once

#include <memory>
#include <string>
#include <vector>

#include "viscorough/contact_solver.hpp"
#include "viscorough/history.hpp"
#include "viscorough/kernel.hpp"
#include "viscorough/material.hpp"

namespace viscorough {

/// Initial state of the body before the first step.
enum class Start {
  virgin,   ///< unloaded; the first step is a jump (paper)
  relaxed,  ///< long hold at the first step's control: the elastic E0 solution
};
Start parse_start(const std::string& name);

struct StepperOptions {
  Scheme scheme = Scheme::linear;
  std::string solver = "cg";             ///< "cg" or "active-set"
  std::string history = "recursive";     ///< "recursive" or "full-sum"
  SolverOptions solver_options;
  std::vector<double> boundary_factor;   ///< S(q_k), k = 0..N/2; empty: half-plane
};

/// Observables of one step (SI units).
struct StepRecord {
  double time = 0.0;
  double mean_gap = 0.0;      ///< s (m)
  double load = 0.0;          ///< P (N/m)
  double contact_area = 0.0;  ///< A = a #{p > 0} (m)
  int iterations = 0;
  double residual = 0.0;
};

/// Everything recorded by Stepper::run.
struct RunRecord {
  std::vector<double> time, mean_gap, load, contact_area, residual;
  std::vector<int> iterations;
  std::vector<std::size_t> field_steps;  ///< run-local indices of the kept fields
  std::vector<Vector> pressure, displacement;
};

/// @brief Time stepper of the viscoelastic contact (DESIGN.md section 3): at each
/// step, history -> shifted elastic problem (paper Eq. 18) -> contact solve.
class Stepper {
 public:
  /// @param heights profile samples h(x_i), x_i = i a (m, zero mean)
  /// @param length period lambda (m)
  Stepper(const Vector& heights, double length, const Material& material,
          StepperOptions options);

  /// Put the body in its initial state; the next step is the first.
  /// `initial_value`: s(0) or P(0) for the relaxed start (ignored for virgin).
  void reset(Start start, Control control, double initial_value);

  /// Advance to `time` with s or P prescribed there. Times must increase.
  StepRecord step(double time, Control control, double value);

  /// Steps over `times` with `values` of the control; keeps p and u at the
  /// run-local step indices `keep` (ascending).
  RunRecord run(const std::vector<double>& times, Control control,
                const std::vector<double>& values, const std::vector<std::size_t>& keep);

  const Vector& pressure() const { return solution_.pressure; }
  /// u = G * w (m, zero mean, positive into the solid) at the last step.
  Vector displacement() const;
  const Vector& gap() const { return solution_.gap; }
  const Kernel& kernel() const { return kernel_; }
  std::size_t steps_taken() const { return steps_taken_; }

 private:
  Vector heights_;
  Material material_;
  StepperOptions options_;
  Kernel kernel_;
  std::unique_ptr<History> history_;
  std::unique_ptr<ContactSolver> solver_;
  ContactSolution solution_;
  Vector known_part_, shifted_heights_, creep_pressure_, older_pressure_;
  double last_time_ = 0.0, last_time_step_ = 0.0;
  std::size_t steps_taken_ = 0;
};

}  // namespace viscorough
