#include "viscorough/history.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace viscorough {

Scheme parse_scheme(const std::string& name) {
  if (name == "paper") return Scheme::paper;
  if (name == "linear") return Scheme::linear;
  throw std::invalid_argument("scheme must be 'paper' or 'linear', got '" + name + "'");
}

History::History(const Material& material, Eigen::Index size, Scheme scheme)
    : material_(material), size_(size), scheme_(scheme),
      previous_pressure_(Vector::Zero(size)) {
  material_.validate();
}

double History::increment_weight(double time_step, double tau) const {
  if (scheme_ == Scheme::paper || time_step <= 0.0) return 1.0;
  // (tau/dt)(1 - exp(-dt/tau)): exact integral of a linear ramp against exp.
  const double ratio = time_step / tau;
  return -std::expm1(-ratio) / ratio;
}

Eigen::MatrixXd History::state() const {
  throw std::invalid_argument(
      "the state (internal variables) exists only for history 'recursive'");
}

void History::set_state(const Eigen::MatrixXd&) {
  throw std::invalid_argument(
      "the state (internal variables) exists only for history 'recursive'");
}

RecursiveHistory::RecursiveHistory(const Material& material, Eigen::Index size,
                                   Scheme scheme)
    : History(material, size, scheme),
      internal_(Eigen::MatrixXd::Zero(size, static_cast<Eigen::Index>(material.terms()))),
      decay_(material.terms(), 1.0),
      weight_(material.terms(), 1.0) {}

void RecursiveHistory::reset(const Vector& previous_pressure) {
  internal_.setZero();
  previous_pressure_ = previous_pressure;
}

double RecursiveHistory::prepare(double time_step, Vector& known_part) {
  // q_m^a = d_m q_m^(a-1) + g_m (p^a - p^(a-1));  w = p/E0 - sum_m C_m q_m^a.
  double compliance = 1.0 / material_.E0;
  known_part.setZero(size_);
  for (std::size_t m = 0; m < material_.terms(); ++m) {
    const double tau = material_.times[m];
    const double coefficient = material_.creep_coefficients[m];
    decay_[m] = std::exp(-time_step / tau);
    weight_[m] = increment_weight(time_step, tau);
    compliance -= coefficient * weight_[m];
    const auto column = internal_.col(static_cast<Eigen::Index>(m));
    known_part.noalias() -= coefficient * (decay_[m] * column -
                                           weight_[m] * previous_pressure_);
  }
  return compliance;
}

void RecursiveHistory::commit(const Vector& pressure) {
  for (std::size_t m = 0; m < material_.terms(); ++m) {
    auto column = internal_.col(static_cast<Eigen::Index>(m));
    column = decay_[m] * column + weight_[m] * (pressure - previous_pressure_);
  }
  previous_pressure_ = pressure;
}

Eigen::MatrixXd RecursiveHistory::state() const {
  Eigen::MatrixXd out(size_, internal_.cols() + 1);
  out.leftCols(internal_.cols()) = internal_;
  out.col(internal_.cols()) = previous_pressure_;
  return out;
}

void RecursiveHistory::set_state(const Eigen::MatrixXd& state) {
  if (state.rows() != size_ || state.cols() != internal_.cols() + 1) {
    std::ostringstream message;
    message << "state must be " << size_ << " x " << internal_.cols() + 1
            << " (N x (M + 1)), got " << state.rows() << " x " << state.cols();
    throw std::invalid_argument(message.str());
  }
  if (!state.allFinite()) throw std::invalid_argument("state must be finite");
  internal_ = state.leftCols(internal_.cols());
  previous_pressure_ = state.col(internal_.cols());
}

FullSumHistory::FullSumHistory(const Material& material, Eigen::Index size,
                               Scheme scheme)
    : History(material, size, scheme), ancient_pressure_(Vector::Zero(size)) {}

void FullSumHistory::reset(const Vector& previous_pressure) {
  ancient_pressure_ = previous_pressure;
  previous_pressure_ = previous_pressure;
  increments_.clear();
  step_times_.clear();
  step_sizes_.clear();
}

// Creep weight of the increment of step k seen at time `now`: J(now - t_k) for
// the paper's scheme, its average over step k for the linear one.
double FullSumHistory::step_weight(std::size_t step, double now) const {
  double weight = 1.0 / material_.E0;
  for (std::size_t m = 0; m < material_.terms(); ++m) {
    const double tau = material_.times[m];
    weight -= material_.creep_coefficients[m] * increment_weight(step_sizes_[step], tau) *
              std::exp(-(now - step_times_[step]) / tau);
  }
  return weight;
}

double FullSumHistory::prepare(double time_step, Vector& known_part) {
  pending_step_ = time_step;
  pending_time_ = step_times_.empty() ? 0.0 : step_times_.back() + time_step;
  // The relaxed past contributes J(inf) = 1/E0 per unit pressure.
  known_part = ancient_pressure_ / material_.E0;
  for (std::size_t k = 0; k < increments_.size(); ++k) {
    known_part.noalias() += step_weight(k, pending_time_) * increments_[k];
  }
  double compliance = 1.0 / material_.E0;
  for (std::size_t m = 0; m < material_.terms(); ++m) {
    compliance -= material_.creep_coefficients[m] *
                  increment_weight(time_step, material_.times[m]);
  }
  known_part.noalias() -= compliance * previous_pressure_;
  return compliance;
}

void FullSumHistory::commit(const Vector& pressure) {
  increments_.push_back(pressure - previous_pressure_);
  step_times_.push_back(pending_time_);
  step_sizes_.push_back(pending_step_);
  previous_pressure_ = pressure;
}

HistoryKind parse_history(const std::string& name) {
  if (name == "recursive") return HistoryKind::recursive;
  if (name == "full-sum") return HistoryKind::full_sum;
  throw std::invalid_argument("history must be 'recursive' or 'full-sum', got '" +
                              name + "'");
}

std::unique_ptr<History> make_history(HistoryKind kind, const Material& material,
                                      Eigen::Index size, Scheme scheme) {
  if (kind == HistoryKind::full_sum) {
    return std::make_unique<FullSumHistory>(material, size, scheme);
  }
  return std::make_unique<RecursiveHistory>(material, size, scheme);
}

}  // namespace viscorough
