// The two-level patch preconditioner of the CG: its building blocks against
// brute force, and the symmetric positive definiteness that CG relies on.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "viscorough/patch_preconditioner.hpp"

namespace {

using viscorough::Kernel;
using viscorough::Patch;
using viscorough::PatchPreconditioner;
using viscorough::Vector;

TEST(FindPatches, RunsOfFreePointsMergedAcrossThePeriod) {
  const std::vector<char> mask = {1, 1, 0, 0, 1, 0, 1, 1, 1, 0, 1, 1};
  const std::vector<Patch> patches = viscorough::find_patches(mask);
  ASSERT_EQ(patches.size(), 3u);
  EXPECT_EQ(patches[0], (Patch{4, 1}));
  EXPECT_EQ(patches[1], (Patch{6, 3}));
  // elements 10, 11, 0, 1: one patch through x = 0
  EXPECT_EQ(patches[2], (Patch{10, 4}));
  EXPECT_TRUE(viscorough::find_patches(std::vector<char>(8, 0)).empty());
}

// Block sums of the circulant from the double prefix table, against the naive
// double loop over the influence coefficients (wrapping blocks included).
TEST(PatchPreconditioner, BlockSumsEqualTheNaiveSum) {
  for (std::size_t n : {64u, 4096u, 16384u}) {
    const Kernel kernel(n, 0.04, 0.5);
    const PatchPreconditioner preconditioner(kernel);
    std::mt19937 random(7);
    double worst = 0.0;
    for (int trial = 0; trial < 100; ++trial) {
      const long row = static_cast<long>(random() % n);
      const long col = static_cast<long>(random() % n);
      const long rows = 1 + static_cast<long>(random() % 60);
      const long cols = 1 + static_cast<long>(random() % 60);
      long double naive = 0.0L;
      for (long i = row; i < row + rows; ++i) {
        for (long j = col; j < col + cols; ++j) {
          const long n_signed = static_cast<long>(n);
          naive += kernel.influence()[((i - j) % n_signed + n_signed) % n_signed];
        }
      }
      const double fast = preconditioner.block_sum(row, row + rows, col, col + cols);
      worst = std::max(worst, std::abs(fast - static_cast<double>(naive)) /
                                  std::abs(static_cast<double>(naive)));
    }
    // Measured: 3.4e-15 (N = 4096), 1.6e-13 (N = 16384): the prefix values are
    // large and the block sums their small differences, hence long double.
    EXPECT_LT(worst, 1e-11) << "N = " << n;
  }
}

// Every patch shares the leading blocks of one Toeplitz factor; each local
// solve must equal a Cholesky solve of that patch's own dense matrix, for
// patches of every length up to the factor's order and one across x = 0.
TEST(PatchPreconditioner, LocalSolvesEqualEachPatchsOwnDenseSolve) {
  const std::size_t n = 2048;
  const Kernel kernel(n, 0.02, 0.5);
  const double compliance = 3e-7;
  PatchPreconditioner preconditioner(kernel, 128, /*max_coarse_size=*/0);
  std::vector<char> free(n, 0);
  std::vector<Patch> patches = {{2040, 20}, {30, 1}, {40, 2}, {60, 37}, {200, 127},
                                {400, 128}, {700, 64}, {900, 5}};
  for (const Patch& patch : patches) {
    for (Eigen::Index k = 0; k < patch.length; ++k) free[(patch.start + k) % n] = 1;
  }
  preconditioner.update(free, compliance);
  ASSERT_EQ(preconditioner.rebuilds(), 1u);
  ASSERT_EQ(preconditioner.patch_count(), patches.size());
  std::mt19937 random(5);
  std::normal_distribution<double> normal;
  Vector in = Vector::Zero(n), out(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (free[i]) in[i] = normal(random);
  }
  preconditioner.apply(in, out);
  for (const Patch& patch : patches) {
    viscorough::IndexList indices(static_cast<std::size_t>(patch.length));
    Vector local(patch.length);
    for (Eigen::Index k = 0; k < patch.length; ++k) {
      indices[k] = (patch.start + k) % static_cast<Eigen::Index>(n);
      local[k] = in[indices[k]];
    }
    const Vector expected = (compliance * kernel.dense(indices)).llt().solve(local);
    for (Eigen::Index k = 0; k < patch.length; ++k) {
      // Measured agreement ~1e-15 relative: the same arithmetic, in another order.
      EXPECT_NEAR(out[indices[k]], expected[k], 1e-11 * expected.cwiseAbs().maxCoeff())
          << "patch at " << patch.start << " of length " << patch.length;
    }
  }
}

// CG needs M symmetric positive definite on the free set, zero outside it.
TEST(PatchPreconditioner, IsSymmetricPositiveDefiniteOnTheFreeSet) {
  const std::size_t n = 1024;
  const Kernel kernel(n, 0.01, 0.5);
  for (Eigen::Index max_local : {Eigen::Index(4), Eigen::Index(128)}) {
    // max_local = 4 sends the longer patches to the FFT branch.
    PatchPreconditioner preconditioner(kernel, max_local);
    std::mt19937 random(11);
    std::vector<char> free(n, 0);
    for (std::size_t i = 0; i < n; ++i) free[i] = (random() % 3 == 0) ? 1 : 0;
    for (std::size_t i = 100; i < 140; ++i) free[i] = 1;  // one long patch
    preconditioner.update(free, 1e-6);
    ASSERT_EQ(preconditioner.rebuilds(), 1u);
    preconditioner.update(free, 1e-6);
    EXPECT_EQ(preconditioner.rebuilds(), 1u);  // unchanged: no rebuild
    std::normal_distribution<double> normal;
    Vector x(n), y(n), mx(n), my(n);
    for (int trial = 0; trial < 6; ++trial) {
      if (trial == 3) {
        // The long patch grows by one point at each end: the same patches,
        // so the coarse factor of the old ends is kept; M must stay SPD.
        free[99] = free[140] = 1;
        preconditioner.update(free, 1e-6);
        ASSERT_EQ(preconditioner.rebuilds(), 2u);
      }
      for (std::size_t i = 0; i < n; ++i) {
        x[i] = free[i] ? normal(random) : 0.0;
        y[i] = free[i] ? normal(random) : 0.0;
      }
      preconditioner.apply(x, mx);
      preconditioner.apply(y, my);
      for (std::size_t i = 0; i < n; ++i) {
        if (!free[i]) {
          EXPECT_EQ(mx[i], 0.0);
        }
      }
      // Measured symmetry defect ~1e-16 relative (exact local solves and the
      // coarse term are symmetric; the FFT multiplier is real and even).
      EXPECT_NEAR(y.dot(mx), x.dot(my), 1e-10 * std::abs(x.dot(mx)) + 1e-300);
      EXPECT_GT(x.dot(mx), 0.0);
    }
  }
}

}  // namespace
