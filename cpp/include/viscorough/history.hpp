#pragma once

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "viscorough/material.hpp"

namespace viscorough {

using Vector = Eigen::VectorXd;

/// How the pressure is taken to vary inside a time step.
enum class Scheme {
  paper,   ///< increments act at the step times (paper Eq. 14), first order
  linear,  ///< pressure piecewise linear in time, exponentials exact, second order
};
Scheme parse_scheme(const std::string& name);

/// @brief The hereditary integral of paper Eq. 4 on the time grid.
///
/// At each step the surface "creep-weighted pressure" w (u = G * w) is split as
///   w = effective_compliance * p + b,
/// b known from the past (paper Eqs. 15-17), so each step is an elastic contact
/// problem. Use: prepare(dt) -> solve for p -> commit(p).
class History {
 public:
  History(const Material& material, Eigen::Index size, Scheme scheme);
  virtual ~History() = default;

  /// Forget everything: the body has carried `previous_pressure` for ever
  /// (zeros: the virgin body). The next step's increment starts from it.
  virtual void reset(const Vector& previous_pressure) = 0;
  /// Set up the step that ends `time_step` after the last one (0: a jump).
  /// Returns the effective compliance (1/Pa) and writes b (Pa/Pa * Pa = m/m).
  virtual double prepare(double time_step, Vector& known_part) = 0;
  /// Accept the pressure of the prepared step.
  virtual void commit(const Vector& pressure) = 0;
  /// Whether state()/set_state() are available (the recursion only).
  virtual bool has_state() const { return false; }
  /// Everything the future depends on, N x (M + 1): the internal variables
  /// q_1..q_M, then the last committed pressure (all Pa).
  virtual Eigen::MatrixXd state() const;
  /// Replace the state (same layout), e.g. extrapolated to the periodic steady state.
  virtual void set_state(const Eigen::MatrixXd& state);

  const Vector& previous_pressure() const { return previous_pressure_; }
  const Material& material() const { return material_; }
  Scheme scheme() const { return scheme_; }

 protected:
  /// gamma_m: weight of this step's increment in the internal variable m.
  double increment_weight(double time_step, double tau) const;

  Material material_;
  Eigen::Index size_;
  Scheme scheme_;
  Vector previous_pressure_;
};

/// Internal-variable recursion (DESIGN.md section 3): O(N M) per step whatever
/// the number of steps; one array of N values per Prony term.
class RecursiveHistory final : public History {
 public:
  RecursiveHistory(const Material& material, Eigen::Index size, Scheme scheme);
  void reset(const Vector& previous_pressure) override;
  double prepare(double time_step, Vector& known_part) override;
  void commit(const Vector& pressure) override;
  bool has_state() const override { return true; }
  Eigen::MatrixXd state() const override;
  void set_state(const Eigen::MatrixXd& state) override;
  const Eigen::MatrixXd& internal_variables() const { return internal_; }

 private:
  Eigen::MatrixXd internal_;  // N x M
  std::vector<double> decay_, weight_;
};

/// The literal sum of paper Eq. 14 over every past increment: O(steps) per step.
/// Kept as the reference the recursion is tested against, and as the baseline.
class FullSumHistory final : public History {
 public:
  FullSumHistory(const Material& material, Eigen::Index size, Scheme scheme);
  void reset(const Vector& previous_pressure) override;
  double prepare(double time_step, Vector& known_part) override;
  void commit(const Vector& pressure) override;

 private:
  double step_weight(std::size_t step, double now) const;

  Vector ancient_pressure_;  // carried "for ever" before the first step
  std::vector<Vector> increments_;
  std::vector<double> step_times_, step_sizes_;
  double pending_time_ = 0.0, pending_step_ = 0.0;
};

/// How the hereditary integral is evaluated.
enum class HistoryKind {
  recursive,  ///< RecursiveHistory ("recursive")
  full_sum,   ///< FullSumHistory ("full-sum")
};
/// "recursive" or "full-sum".
HistoryKind parse_history(const std::string& name);

std::unique_ptr<History> make_history(HistoryKind kind, const Material& material,
                                      Eigen::Index size, Scheme scheme);

}  // namespace viscorough
