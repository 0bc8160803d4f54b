#pragma once

#include <cstddef>
#include <memory>
#include <utility>
#include <vector>

#include <Eigen/Dense>

#include "viscorough/fft_plan.hpp"
#include "viscorough/grid.hpp"

namespace viscorough {

using Vector = Eigen::VectorXd;
using IndexList = std::vector<Eigen::Index>;

/// @brief Periodic surface compliance of uniform-pressure elements on a line
/// (paper Eq. 7, DESIGN.md section 2) or a rectangle (section 10).
///
/// Mode q = (2 pi k / Lx, 2 pi l / Ly) (one component on a line) has the
/// Fourier coefficient
///   G(q) = 2 (1 - nu^2) S(|q|) / |q| * prod_d sinc(q_d a_d / 2),   G(0) = 0,
/// a_d the element size along d (Johnson, Contact Mechanics, for the half-space
/// Green's function in Fourier space). G(0) = 0 removes the rigid translation,
/// so displacements have zero mean and the separation is the mean gap.
/// Displacement (m) per unit of (pressure x compliance): u = G * (p / E) for an
/// elastic solid. Modes are in FFTW's r2c order (Grid::modes() of them).
class Kernel {
 public:
  /// @param grid the periodic grid (validated)
  /// @param nu nu in (-1, 0.5]
  /// @param boundary_factor S(|q|) per mode, in the order of wavenumbers();
  ///        empty means the half-space, S = 1
  Kernel(Grid grid, double nu, std::vector<double> boundary_factor = {});
  /// A line of `size` elements over the period `length`.
  Kernel(std::size_t size, double length, double nu,
         std::vector<double> boundary_factor = {})
      : Kernel(Grid::line(size, length), nu, std::move(boundary_factor)) {}

  const Grid& grid() const { return grid_; }
  /// Number of elements (N, or nx ny).
  std::size_t size() const { return grid_.points(); }
  /// Length (1D, m) or area (2D, m^2) of one element.
  double element_measure() const { return grid_.element_measure(); }
  double nu() const { return nu_; }
  /// G(q) per mode.
  const std::vector<double>& coefficients() const { return coefficients_; }
  /// |q| (1/m) per mode, in the order of coefficients().
  std::vector<double> wavenumbers() const;

  /// 1/G(q) per mode, the multiplier of the FFT preconditioner. G(0) = 0 has
  /// no inverse; on a partial contact set the mean pressure still acts, and
  /// the longest wave of the grid is its closest stand-in.
  std::vector<double> inverse_coefficients() const;

  /// out = G * in (periodic convolution by FFT). in and out may alias.
  void apply(const double* in, double* out) const;
  void apply(const Vector& in, Vector& out) const { apply(in.data(), out.data()); }

  /// out = IFFT(multiplier(q) * FFT(in)) for any real even multiplier given
  /// per mode.
  void apply_multiplier(const std::vector<double>& multiplier, const double* in,
                        double* out) const;

  /// Real-space influence coefficients g: (G * p)_i = sum_j g_{offset(i, j)} p_j,
  /// offset(i, j) the element index of (row_i - row_j, column_i - column_j)
  /// modulo the periods. Computed on first use (one FFT pair); like apply(),
  /// not for concurrent use of one Kernel.
  const Vector& influence() const;
  /// Element index of the offset between elements `to` and `from`, as
  /// influence() is indexed.
  Eigen::Index offset(Eigen::Index to, Eigen::Index from) const;

  /// Dense [G_lambda] restricted to rows and columns `indices` (paper Eq. 18).
  Eigen::MatrixXd dense(const IndexList& indices) const;

 private:
  Grid grid_;
  double nu_;
  std::vector<double> coefficients_;
  mutable Vector influence_;  // empty until influence() is first called
  std::unique_ptr<FftPlan> plan_;
};

}  // namespace viscorough
