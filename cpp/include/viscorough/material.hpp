#pragma once

#include <vector>

namespace viscorough {

/// @brief Linear viscoelastic solid with a Prony creep function (paper Eq. 2):
///   J(t) = 1/E0 - sum_m C_m exp(-t / tau_m),   J(0) = 1/E_inf.
/// No terms (M = 0) is the elastic solid of modulus E0. Units: Pa, 1/Pa, s.
struct Material {
  double rubbery_modulus = 1.0;              ///< E0 (Pa), the relaxed modulus
  std::vector<double> creep_coefficients;    ///< C_m (1/Pa), >= 0
  std::vector<double> relaxation_times;      ///< tau_m (s), > 0
  double poisson_ratio = 0.5;                ///< nu in (-1, 0.5]

  /// Throws std::invalid_argument naming the offending parameter.
  void validate() const;
  std::size_t terms() const { return creep_coefficients.size(); }
  /// J(t) for t >= 0 (1/Pa).
  double creep(double time) const;
  /// E_inf = 1 / J(0) (Pa), the glassy (instantaneous) modulus.
  double glassy_modulus() const;
};

/// The paper's one-relaxation-time solid: C_1 = 1/E0 - 1/E_inf, tau_1 = tau.
Material standard_linear_solid(double rubbery_modulus, double glassy_modulus,
                               double relaxation_time, double poisson_ratio);

}  // namespace viscorough
