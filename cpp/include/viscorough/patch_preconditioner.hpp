#pragma once

#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Dense>

#include "viscorough/kernel.hpp"

namespace viscorough {

/// A run of consecutive free elements [start, start + length), possibly
/// wrapping around the period.
struct Patch {
  Eigen::Index start = 0;
  Eigen::Index length = 0;
  bool operator==(const Patch& other) const {
    return start == other.start && length == other.length;
  }
};

/// Runs of consecutive true entries of `mask` on the periodic grid.
std::vector<Patch> find_patches(const std::vector<char>& mask);

/// @brief Two-level additive Schwarz preconditioner for c [G]_FF on a free set
/// F made of contact patches:
///   M r = sum_a R_a' K_aa^-1 R_a r  +  Z E^-1 Z' r,   E = Z' K Z,
/// exact dense (Cholesky) solves on each patch up to `max_local_size` elements,
/// the FFT inverse kernel |q| / (2 (1 - nu^2) c) on longer patches (Vollebregt,
/// J. Comput. Phys. 2014), and a coarse space Z of patch indicators for the
/// long-range coupling of the patches through the kernel (up to
/// `max_coarse_size` patches; beyond, local solves only).
class PatchPreconditioner {
 public:
  // max_local_size: patches longer than this take the FFT inverse kernel. A
  // local solve costs 2 L^2 per iteration and no factorisation (one shared
  // factor). On the paper's study 256 measured best: a case at H = 0.9 took
  // 10.1 s against 13.1 s at 128 and 10.0 s at 512; H = 0.6 equal.
  // max_coarse_size: beyond this many patches there is no coarse space. The
  // coarse matrix costs O(patches^2) block sums to assemble and patches^3 / 3
  // flops to factor: at 1024 patches that is 3.6e8 flops, about the cost of
  // 30 CG iterations at N = 2^20 (about 2^20 / 1024 points per patch with the
  // paper's statistics); more would outweigh the iterations it saves.
  explicit PatchPreconditioner(const Kernel& kernel, Eigen::Index max_local_size = 256,
                               std::size_t max_coarse_size = 1024);

  /// Rebuild for this free set and compliance if either changed.
  void update(const std::vector<char>& free, double compliance);

  /// How many times update() found a new free set or compliance (and so
  /// rebuilt); the CG restarts its directions after every update anyway.
  std::size_t rebuilds() const { return rebuilds_; }

  /// out = M in; `in` is zero outside the free set, so is `out`.
  void apply(const Vector& in, Vector& out);

  std::size_t patch_count() const { return patches_.size(); }

  /// sum of influence g(i - j) over i in [row_start, row_end), j in
  /// [col_start, col_end) (indices may run past N: the grid is periodic).
  double block_sum(Eigen::Index row_start, Eigen::Index row_end, Eigen::Index col_start,
                   Eigen::Index col_end) const;

 private:
  const Kernel& kernel_;
  Eigen::Index max_local_size_;
  std::size_t max_coarse_size_;
  double compliance_ = 0.0;
  std::vector<Patch> patches_;
  // Lower Cholesky factor of [G] on the first factor_order_ points: its
  // leading L x L block factors every patch of length L <= factor_order_.
  Eigen::MatrixXd toeplitz_lower_;
  Eigen::Index factor_order_ = 0;
  Eigen::MatrixXd coarse_matrix_;  // E = Z' K Z, kept to reuse its entries
  Eigen::LLT<Eigen::MatrixXd> coarse_;
  std::vector<Patch> factored_patches_;  // the patches coarse_ was built for
  bool coarse_ok_ = false;
  std::size_t rebuilds_ = 0;
  bool any_long_ = false;
  std::vector<long double> double_prefix_;  // D(k) = sum_{m<k} sum_{l<m} g(l)
  Eigen::Index prefix_offset_ = 0;
  std::vector<double> fft_multiplier_, inverse_coefficients_;
  Vector scratch_in_, scratch_out_, coarse_rhs_, local_scratch_;
};

}  // namespace viscorough
