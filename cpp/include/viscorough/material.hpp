#pragma once

#include <vector>

namespace viscorough {

/// @brief Linear viscoelastic solid with a Prony creep function (paper Eq. 2):
///   J(t) = 1/E0 - sum_m C_m exp(-t / tau_m),   J(0) = 1/E_inf.
/// No terms (M = 0) is the elastic solid of modulus E0. Units: Pa, 1/Pa, s.
/// Field names are the symbols of DESIGN.md, as in the Python API.
struct Material {
  double E0 = 1.0;                         ///< E0 (Pa), the relaxed (rubbery) modulus
  std::vector<double> creep_coefficients;  ///< C_m (1/Pa), >= 0
  std::vector<double> times;               ///< tau_m (s), > 0: the creep times
  double nu = 0.5;                         ///< Poisson ratio nu in (-1, 0.5]

  /// Throws std::invalid_argument naming the offending parameter.
  void validate() const;
  std::size_t terms() const { return creep_coefficients.size(); }
  /// J(t) for t >= 0 (1/Pa).
  double creep(double time) const;
  /// E_inf = 1 / J(0) (Pa), the glassy (instantaneous) modulus.
  double E_inf() const;
};

/// The paper's one-relaxation-time solid: C_1 = 1/E0 - 1/E_inf, tau_1 = tau.
Material standard_linear_solid(double E0, double E_inf, double tau, double nu);

}  // namespace viscorough
