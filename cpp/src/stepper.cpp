#include "viscorough/stepper.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace viscorough {

Start parse_start(const std::string& name) {
  if (name == "virgin") return Start::virgin;
  if (name == "relaxed") return Start::relaxed;
  throw std::invalid_argument("start must be 'virgin' or 'relaxed', got '" + name + "'");
}

Stepper::Stepper(const Vector& heights, double length, const Material& material,
                 StepperOptions options)
    : heights_(heights),
      material_(material),
      options_(std::move(options)),
      kernel_(static_cast<std::size_t>(heights.size()), length, material.poisson_ratio,
              options_.boundary_factor) {
  material_.validate();
  if (!heights_.allFinite()) {
    throw std::invalid_argument("heights must be finite");
  }
  history_ = make_history(options_.history, material_, heights_.size(), options_.scheme);
  solver_ = make_solver(options_.solver, kernel_, options_.solver_options);
  const Eigen::Index n = heights_.size();
  known_part_ = Vector::Zero(n);
  shifted_heights_ = Vector::Zero(n);
  creep_pressure_ = Vector::Zero(n);
  older_pressure_ = Vector::Zero(n);
  solution_.pressure = Vector::Zero(n);
  solution_.gap = Vector::Zero(n);
}

void Stepper::reset(Start start, Control control, double initial_value) {
  const Eigen::Index n = heights_.size();
  solution_.pressure = Vector::Zero(n);
  if (start == Start::relaxed) {
    solver_->solve(heights_, 1.0 / material_.rubbery_modulus, control, initial_value,
                   solution_);
  }
  history_->reset(solution_.pressure);
  older_pressure_ = solution_.pressure;
  last_time_step_ = 0.0;
  steps_taken_ = 0;
}

StepRecord Stepper::step(double time, Control control, double value) {
  if (!std::isfinite(time) || !std::isfinite(value)) {
    throw std::invalid_argument("step: time and control value must be finite");
  }
  if (steps_taken_ > 0 && !(time > last_time_)) {
    std::ostringstream message;
    message << "times must increase strictly: got " << time << " after " << last_time_;
    throw std::invalid_argument(message.str());
  }
  const double time_step = steps_taken_ == 0 ? 0.0 : time - last_time_;
  const double compliance = history_->prepare(time_step, known_part_);
  // Paper Eq. 18: the past shifts the profile, h_eff = h - G * b.
  kernel_.apply(known_part_, shifted_heights_);
  shifted_heights_ = heights_ - shifted_heights_;
  // Warm start: the pressure extrapolated linearly from the last two steps,
  // an O(dt^2) guess instead of the O(dt) of the last pressure alone.
  const Vector last_pressure = solution_.pressure;
  if (steps_taken_ >= 2 && last_time_step_ > 0.0) {
    const double ratio = time_step / last_time_step_;
    solution_.pressure =
        (last_pressure + ratio * (last_pressure - older_pressure_)).cwiseMax(0.0);
  }
  solver_->solve(shifted_heights_, compliance, control, value, solution_);
  older_pressure_ = last_pressure;
  last_time_step_ = time_step;
  history_->commit(solution_.pressure);
  creep_pressure_ = compliance * solution_.pressure + known_part_;
  last_time_ = time;
  ++steps_taken_;

  StepRecord record;
  record.time = time;
  record.mean_gap = solution_.mean_gap;
  record.load = solution_.load;
  const double a = kernel_.element_width();
  record.contact_area = a * static_cast<double>((solution_.pressure.array() > 0.0).count());
  record.iterations = solution_.iterations;
  record.residual = solution_.residual;
  return record;
}

Vector Stepper::displacement() const {
  Vector displacement(heights_.size());
  kernel_.apply(creep_pressure_, displacement);
  return displacement;
}

RunRecord Stepper::run(const std::vector<double>& times, Control control,
                       const std::vector<double>& values,
                       const std::vector<std::size_t>& keep) {
  if (times.size() != values.size()) {
    throw std::invalid_argument("run: times and values must have the same length");
  }
  RunRecord record;
  const std::size_t count = times.size();
  record.time.reserve(count);
  record.mean_gap.reserve(count);
  record.load.reserve(count);
  record.contact_area.reserve(count);
  record.residual.reserve(count);
  record.iterations.reserve(count);
  std::size_t next_keep = 0;
  for (std::size_t k = 0; k < count; ++k) {
    const StepRecord step_record = step(times[k], control, values[k]);
    record.time.push_back(step_record.time);
    record.mean_gap.push_back(step_record.mean_gap);
    record.load.push_back(step_record.load);
    record.contact_area.push_back(step_record.contact_area);
    record.residual.push_back(step_record.residual);
    record.iterations.push_back(step_record.iterations);
    while (next_keep < keep.size() && keep[next_keep] == k) {
      record.field_steps.push_back(k);
      record.pressure.push_back(solution_.pressure);
      record.displacement.push_back(displacement());
      ++next_keep;
    }
  }
  return record;
}

}  // namespace viscorough
