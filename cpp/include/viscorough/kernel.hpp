#pragma once

#include <cstddef>
#include <memory>
#include <vector>

#include <Eigen/Dense>

#include "viscorough/fft_plan.hpp"

namespace viscorough {

using Vector = Eigen::VectorXd;
using IndexList = std::vector<Eigen::Index>;

/// @brief Periodic surface compliance of paper Eq. 7 on N uniform elements.
///
/// Mode k (q_k = 2 pi k / length, 0 < |k| <= N/2) has the Fourier coefficient
///   G_k = 2 (1 - nu^2) S(q_k) / |q_k| * sinc(q_k a / 2),   G_0 = 0,
/// with a = length / N. G_0 = 0 removes the rigid translation, so displacements
/// have zero mean and the separation is the mean gap. Displacement (m) per unit
/// of (pressure x compliance), i.e. u = G * (p / E) for an elastic solid.
class Kernel {
 public:
  /// @param size number of elements N (>= 8)
  /// @param length period lambda (m, > 0)
  /// @param nu nu in (-1, 0.5]
  /// @param boundary_factor S(q_k) for k = 0..N/2; empty means the half-plane, S = 1
  Kernel(std::size_t size, double length, double nu,
         std::vector<double> boundary_factor = {});

  std::size_t size() const { return size_; }
  double length() const { return length_; }
  double element_width() const { return length_ / static_cast<double>(size_); }
  double nu() const { return nu_; }
  /// G_k for k = 0..N/2.
  const std::vector<double>& coefficients() const { return coefficients_; }

  /// 1/G_k for k = 0..N/2, the multiplier of the FFT preconditioner. G_0 = 0
  /// has no inverse; on a partial contact set the mean pressure still acts,
  /// and the longest wave, 1/G_1, is its closest stand-in.
  std::vector<double> inverse_coefficients() const;

  /// out = G * in (periodic convolution by FFT). in and out may alias.
  void apply(const double* in, double* out) const;
  void apply(const Vector& in, Vector& out) const { apply(in.data(), out.data()); }

  /// out = IFFT(multiplier_k * FFT(in)) for any real even multiplier (k = 0..N/2).
  void apply_multiplier(const std::vector<double>& multiplier, const double* in,
                        double* out) const;

  /// Real-space influence coefficients g_j: (G * p)_i = sum_j g_{(i-j) mod N} p_j.
  const Vector& influence() const { return influence_; }

  /// Dense [G_lambda] restricted to rows and columns `indices` (paper Eq. 18).
  Eigen::MatrixXd dense(const IndexList& indices) const;

 private:
  std::size_t size_;
  double length_;
  double nu_;
  std::vector<double> coefficients_;
  Vector influence_;
  std::unique_ptr<FftPlan> plan_;
};

}  // namespace viscorough
