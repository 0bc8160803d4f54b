#include "viscorough/material.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace viscorough {

void Material::validate() const {
  auto fail = [](const std::string& text) { throw std::invalid_argument(text); };
  if (!(rubbery_modulus > 0.0) || !std::isfinite(rubbery_modulus)) {
    fail("Material: E0 (rubbery_modulus) must be finite and > 0");
  }
  if (creep_coefficients.size() != relaxation_times.size()) {
    fail("Material: creep_coefficients and times must have the same length");
  }
  double total = 0.0;
  for (std::size_t m = 0; m < terms(); ++m) {
    if (!(creep_coefficients[m] >= 0.0) || !std::isfinite(creep_coefficients[m])) {
      fail("Material: creep_coefficients must be finite and >= 0");
    }
    if (!(relaxation_times[m] > 0.0) || !std::isfinite(relaxation_times[m])) {
      fail("Material: times (relaxation times) must be finite and > 0");
    }
    total += creep_coefficients[m];
  }
  if (!(total < 1.0 / rubbery_modulus)) {
    std::ostringstream message;
    message << "Material: sum of creep_coefficients must be < 1/E0 = "
            << 1.0 / rubbery_modulus << " so that E_inf is finite, got " << total;
    fail(message.str());
  }
  if (!(poisson_ratio > -1.0 && poisson_ratio <= 0.5)) {
    fail("Material: nu (poisson_ratio) must lie in (-1, 0.5]");
  }
}

double Material::creep(double time) const {
  double value = 1.0 / rubbery_modulus;
  for (std::size_t m = 0; m < terms(); ++m) {
    value -= creep_coefficients[m] * std::exp(-time / relaxation_times[m]);
  }
  return value;
}

double Material::glassy_modulus() const { return 1.0 / creep(0.0); }

Material standard_linear_solid(double rubbery_modulus, double glassy_modulus,
                               double relaxation_time, double poisson_ratio) {
  if (!(rubbery_modulus > 0.0)) {
    throw std::invalid_argument("standard_linear_solid: E0 must be > 0");
  }
  if (!(glassy_modulus >= rubbery_modulus) || !std::isfinite(glassy_modulus)) {
    throw std::invalid_argument("standard_linear_solid: E_inf must be finite and >= E0");
  }
  Material material;
  material.rubbery_modulus = rubbery_modulus;
  material.poisson_ratio = poisson_ratio;
  const double coefficient = 1.0 / rubbery_modulus - 1.0 / glassy_modulus;
  if (coefficient > 0.0) {
    material.creep_coefficients = {coefficient};
    material.relaxation_times = {relaxation_time};
  }
  material.validate();
  return material;
}

}  // namespace viscorough
