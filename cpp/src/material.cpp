#include "viscorough/material.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace viscorough {

void Material::validate() const {
  auto fail = [](const std::string& text) { throw std::invalid_argument(text); };
  if (!(E0 > 0.0) || !std::isfinite(E0)) {
    fail("Material: E0 must be finite and > 0");
  }
  if (creep_coefficients.size() != times.size()) {
    fail("Material: creep_coefficients and times must have the same length");
  }
  double total = 0.0;
  for (std::size_t m = 0; m < terms(); ++m) {
    if (!(creep_coefficients[m] >= 0.0) || !std::isfinite(creep_coefficients[m])) {
      fail("Material: creep_coefficients must be finite and >= 0");
    }
    if (!(times[m] > 0.0) || !std::isfinite(times[m])) {
      fail("Material: times (the creep times tau_m) must be finite and > 0");
    }
    total += creep_coefficients[m];
  }
  if (!(total < 1.0 / E0)) {
    std::ostringstream message;
    message << "Material: sum of creep_coefficients must be < 1/E0 = " << 1.0 / E0
            << " so that E_inf is finite, got " << total;
    fail(message.str());
  }
  if (!(nu > -1.0 && nu <= 0.5)) {
    fail("Material: nu must lie in (-1, 0.5]");
  }
}

double Material::creep(double time) const {
  double value = 1.0 / E0;
  for (std::size_t m = 0; m < terms(); ++m) {
    value -= creep_coefficients[m] * std::exp(-time / times[m]);
  }
  return value;
}

double Material::E_inf() const { return 1.0 / creep(0.0); }

Material standard_linear_solid(double E0, double E_inf, double tau, double nu) {
  if (!(E0 > 0.0)) {
    throw std::invalid_argument("standard_linear_solid: E0 must be > 0");
  }
  if (!(E_inf >= E0) || !std::isfinite(E_inf)) {
    throw std::invalid_argument("standard_linear_solid: E_inf must be finite and >= E0");
  }
  Material material;
  material.E0 = E0;
  material.nu = nu;
  const double coefficient = 1.0 / E0 - 1.0 / E_inf;
  if (coefficient > 0.0) {
    material.creep_coefficients = {coefficient};
    material.times = {tau};
  }
  material.validate();
  return material;
}

}  // namespace viscorough
