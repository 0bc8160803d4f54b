// The two-level cluster preconditioner of the CG on lines and surfaces: its
// building blocks against brute force, and the symmetric positive definiteness
// that CG relies on.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "viscorough/cluster_preconditioner.hpp"
#include "test_support.hpp"

namespace {

using viscorough::Cluster;
using viscorough::ClusterPreconditioner;
using viscorough::Grid;
using viscorough::Kernel;
using ElementRun = viscorough::Run;  // gtest's Test::Run would hide the name
using viscorough::Vector;

TEST(FindClusters, RunsOfFreePointsMergedAcrossThePeriodOnALine) {
  const std::vector<char> mask = {1, 1, 0, 0, 1, 0, 1, 1, 1, 0, 1, 1};
  const std::vector<Cluster> clusters = viscorough::find_clusters(mask, Grid::line(12, 1.0));
  ASSERT_EQ(clusters.size(), 3u);
  EXPECT_EQ(clusters[0].runs, (std::vector<ElementRun>{{0, 4, 1}}));
  EXPECT_EQ(clusters[1].runs, (std::vector<ElementRun>{{0, 6, 3}}));
  // elements 10, 11, 0, 1: one patch through x = 0
  EXPECT_EQ(clusters[2].runs, (std::vector<ElementRun>{{0, 10, 4}}));
  EXPECT_EQ(clusters[2].size, 4);
  EXPECT_TRUE(viscorough::find_clusters(std::vector<char>(8, 0), Grid::line(8, 1.0)).empty());
}

// 4-neighbour connectivity on the torus: across the last row to the first, and
// across the last column to the first; diagonal neighbours are not connected.
TEST(FindClusters, FourNeighbourComponentsWrapAroundBothPeriods) {
  const std::size_t nx = 8, ny = 10;
  std::vector<char> mask(nx * ny, 0);
  auto set = [&](std::size_t i, std::size_t j) { mask[i * ny + j] = 1; };
  set(0, 4), set(7, 4), set(6, 4);   // a column through the row period: one cluster
  set(3, 0), set(3, 9), set(2, 9);   // through the column period: one cluster
  set(5, 6), set(4, 7);              // diagonal neighbours: two clusters
  const auto clusters = viscorough::find_clusters(mask, Grid::surface(nx, ny, 1.0, 1.0));
  ASSERT_EQ(clusters.size(), 4u);
  // Ordered by their first run: row 0; row 2; row 4; row 5.
  EXPECT_EQ(clusters[0].runs, (std::vector<ElementRun>{{0, 4, 1}, {6, 4, 1}, {7, 4, 1}}));
  EXPECT_EQ(clusters[1].runs, (std::vector<ElementRun>{{2, 9, 1}, {3, 9, 2}}));
  EXPECT_EQ(clusters[1].size, 3);
  EXPECT_EQ(clusters[2].runs, (std::vector<ElementRun>{{4, 7, 1}}));
  EXPECT_EQ(clusters[3].runs, (std::vector<ElementRun>{{5, 6, 1}}));
}

// Block sums of the circulant from the double prefix tables, against the naive
// double loop over the influence coefficients (wrapping runs included).
TEST(ClusterPreconditioner, BlockSumsEqualTheNaiveSum) {
  struct Case {
    Grid grid;
    double tolerance;
  };
  // Measured on a line: 3.4e-15 (N = 4096), 1.6e-13 (N = 16384): the prefix
  // values are large and the block sums their small differences, hence long
  // double. On 64 x 256: 2e-15.
  for (const Case& test : {Case{Grid::line(64, 0.04), 1e-11},
                           Case{Grid::line(4096, 0.04), 1e-11},
                           Case{Grid::line(16384, 0.04), 1e-11},
                           Case{Grid::surface(64, 256, 0.04, 0.08), 1e-11}}) {
    const Kernel kernel(test.grid, 0.5);
    const ClusterPreconditioner preconditioner(kernel, 256, 1024);
    const long rows = static_cast<long>(test.grid.rows());
    const long columns = static_cast<long>(test.grid.columns());
    std::mt19937 random(7);
    double worst = 0.0;
    for (int trial = 0; trial < 100; ++trial) {
      const ElementRun to{static_cast<long>(random() % rows), static_cast<long>(random() % columns),
                   1 + static_cast<long>(random() % 60)};
      const ElementRun from{static_cast<long>(random() % rows),
                     static_cast<long>(random() % columns),
                     1 + static_cast<long>(random() % 60)};
      long double naive = 0.0L;
      for (long i = to.start; i < to.start + to.length; ++i) {
        for (long j = from.start; j < from.start + from.length; ++j) {
          const long element_i = to.row * columns + i % columns;
          const long element_j = from.row * columns + j % columns;
          naive += kernel.influence()[kernel.offset(element_i, element_j)];
        }
      }
      const double fast = preconditioner.block_sum(to, from);
      worst = std::max(worst, std::abs(fast - static_cast<double>(naive)) /
                                  std::abs(static_cast<double>(naive)));
    }
    EXPECT_LT(worst, test.tolerance) << "grid of " << test.grid.points() << " points";
  }
}

// The local solve of every cluster (one shared Toeplitz factor for runs, an
// own factor for clusters of several runs) must equal a Cholesky solve of that
// cluster's own dense matrix.
void expect_local_solves_exact(const Kernel& kernel, const std::vector<char>& free,
                               std::size_t expected_clusters) {
  const double compliance = 3e-7;
  ClusterPreconditioner preconditioner(kernel, 128, /*max_coarse_size=*/0);
  preconditioner.update(free, compliance);
  ASSERT_EQ(preconditioner.rebuilds(), 1u);
  ASSERT_EQ(preconditioner.cluster_count(), expected_clusters);
  std::mt19937 random(5);
  std::normal_distribution<double> normal;
  const std::size_t n = kernel.size();
  Vector in = Vector::Zero(n), out(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (free[i]) in[i] = normal(random);
  }
  preconditioner.apply(in, out);
  const Eigen::Index columns = static_cast<Eigen::Index>(kernel.grid().columns());
  for (const Cluster& cluster : preconditioner.clusters()) {
    viscorough::IndexList indices;
    for (const ElementRun& run : cluster.runs) {
      for (Eigen::Index k = 0; k < run.length; ++k) {
        indices.push_back(run.row * columns + (run.start + k) % columns);
      }
    }
    Vector local(static_cast<Eigen::Index>(indices.size()));
    for (std::size_t k = 0; k < indices.size(); ++k) local[k] = in[indices[k]];
    const Vector expected = (compliance * kernel.dense(indices)).llt().solve(local);
    for (std::size_t k = 0; k < indices.size(); ++k) {
      // Measured agreement ~1e-15 relative: the same arithmetic, in another order.
      EXPECT_NEAR(out[indices[k]], expected[k], 1e-11 * expected.cwiseAbs().maxCoeff())
          << "cluster of " << cluster.size << " elements";
    }
  }
}

TEST(ClusterPreconditioner, LocalSolvesEqualEachPatchsOwnDenseSolveOnALine) {
  const std::size_t n = 2048;
  std::vector<char> free(n, 0);
  const std::vector<ElementRun> patches = {{0, 2040, 20}, {0, 30, 1},  {0, 40, 2},  {0, 60, 37},
                                    {0, 200, 127}, {0, 400, 128}, {0, 700, 64}, {0, 900, 5}};
  for (const ElementRun& patch : patches) {
    for (Eigen::Index k = 0; k < patch.length; ++k) free[(patch.start + k) % n] = 1;
  }
  expect_local_solves_exact(Kernel(n, 0.02, 0.5), free, patches.size());
}

TEST(ClusterPreconditioner, LocalSolvesEqualEachClustersOwnDenseSolveOnASurface) {
  const std::size_t nx = 32, ny = 48;
  std::vector<char> free(nx * ny, 0);
  auto block = [&](std::size_t i0, std::size_t j0, std::size_t di, std::size_t dj) {
    for (std::size_t i = 0; i < di; ++i) {
      for (std::size_t j = 0; j < dj; ++j) free[((i0 + i) % nx) * ny + (j0 + j) % ny] = 1;
    }
  };
  block(30, 45, 5, 6);  // across both periods: one cluster of 30
  block(10, 10, 1, 7);  // one run
  block(12, 20, 4, 3);  // a small block
  block(20, 5, 9, 9);   // 81 elements
  expect_local_solves_exact(Kernel(Grid::surface(nx, ny, 0.02, 0.03), 0.5), free, 4);
}

// CG needs M symmetric positive definite on the free set, zero outside it.
void expect_symmetric_positive_definite(
    const Grid& grid, std::size_t long_start,
    std::size_t max_coarse = ClusterPreconditioner::kLineMaxCoarseSize) {
  const Kernel kernel(grid, 0.5);
  const std::size_t n = grid.points();
  for (Eigen::Index max_local : {Eigen::Index(4), Eigen::Index(128)}) {
    // max_local = 4 sends the larger clusters to the FFT branch.
    ClusterPreconditioner preconditioner(kernel, max_local, max_coarse,
                                         /*max_aggregated_face_change=*/1.0);
    std::mt19937 random(11);
    std::vector<char> free(n, 0);
    for (std::size_t i = 0; i < n; ++i) free[i] = (random() % 3 == 0) ? 1 : 0;
    for (std::size_t i = long_start; i < long_start + 40; ++i) free[i] = 1;  // a long run
    preconditioner.update(free, 1e-6);
    ASSERT_EQ(preconditioner.rebuilds(), 1u);
    // One vector a cluster, or at most max_coarse groups (fewer where a long
    // cluster fills more than its share of contact points).
    if (preconditioner.cluster_count() <= max_coarse) {
      EXPECT_EQ(preconditioner.coarse_size(), preconditioner.cluster_count());
    } else {
      EXPECT_LE(preconditioner.coarse_size(), max_coarse);
      EXPECT_GT(preconditioner.coarse_size(), max_coarse / 2);
    }
    preconditioner.update(free, 1e-6);
    EXPECT_EQ(preconditioner.rebuilds(), 1u);  // unchanged: no rebuild
    std::normal_distribution<double> normal;
    Vector x(n), y(n), mx(n), my(n);
    for (int trial = 0; trial < 6; ++trial) {
      if (trial == 3) {
        // The long run grows by one point at each end: the coarse factor of
        // the old clusters may be kept; M must stay SPD.
        free[long_start - 1] = free[long_start + 40] = 1;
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

TEST(ClusterPreconditioner, IsSymmetricPositiveDefiniteOnTheFreeSetOfALine) {
  expect_symmetric_positive_definite(Grid::line(1024, 0.01), 100);
  // About 230 clusters in 16 groups: the aggregated coarse space.
  expect_symmetric_positive_definite(Grid::line(1024, 0.01), 100, 16);
}

// A third of a 32 x 40 surface free at random: clusters of every shape, many
// wrapping across the periods.
TEST(ClusterPreconditioner, IsSymmetricPositiveDefiniteOnTheFreeSetOfASurface) {
  const Grid grid = Grid::surface(32, 40, 0.01, 0.0125);
  expect_symmetric_positive_definite(grid, 5 * 40);
  const Kernel kernel(grid, 0.5);
  ClusterPreconditioner preconditioner(kernel, 256, 1024);  // the levels, by argument
  std::mt19937 random(11);
  std::vector<char> free(grid.points(), 0);
  for (std::size_t i = 0; i < free.size(); ++i) free[i] = (random() % 3 == 0) ? 1 : 0;
  preconditioner.update(free, 1e-6);
  bool wraps = false;
  for (const Cluster& cluster : preconditioner.clusters()) {
    for (const ElementRun& run : cluster.runs) wraps = wraps || run.start + run.length > 40;
    wraps = wraps || (cluster.runs.front().row == 0 && cluster.runs.back().row == 31);
  }
  EXPECT_TRUE(wraps);  // the test covers clusters across the periods
  EXPECT_TRUE(preconditioner.has_coarse_space());
}

}  // namespace

// Many patches on a line: `count` runs of 1 to 12 points at random places
// (neighbours may touch and merge).
std::vector<char> many_patches(std::size_t n, std::size_t count, unsigned seed) {
  std::mt19937 random(seed);
  std::vector<char> free(n, 0);
  for (std::size_t patch = 0; patch < count; ++patch) {
    const std::size_t start = random() % n, length = 1 + random() % 12;
    for (std::size_t k = 0; k < length; ++k) free[(start + k) % n] = 1;
  }
  return free;
}

// out = K in on the free set, K = c [G]_FF.
void apply_free(const Kernel& kernel, const std::vector<char>& free, double compliance,
                const Vector& in, Vector& out) {
  kernel.apply(in, out);
  for (Eigen::Index i = 0; i < out.size(); ++i) out[i] = free[i] ? compliance * out[i] : 0.0;
}

// A line of n points and period `length` with `patches` random patches, and the
// preconditioner for them with its coarse space forced into `groups` groups
// (the face-change gate open).
struct GroupedLine {
  GroupedLine(std::size_t n, double length, std::size_t patches, unsigned seed,
              std::size_t groups)
      : kernel(n, length, 0.5),
        free(many_patches(n, patches, seed)),
        preconditioner(kernel, 256, groups, /*max_aggregated_face_change=*/1.0) {
    preconditioner.update(free, compliance);
    EXPECT_EQ(preconditioner.coarse_size(), groups);
  }
  const double compliance = 2e-7;
  const Kernel kernel;
  const std::vector<char> free;
  ClusterPreconditioner preconditioner;
};

// The balanced form makes the coarse residual vanish: Z' K M r = Z' r for
// every r, if and only if E = Z' K Z. This checks the group coarse matrix
// assembled from block sums against the kernel applied by FFT.
TEST(ClusterPreconditioner, AggregatedCoarseSpaceBalancesTheCoarseResidual) {
  const std::size_t n = 8192;
  GroupedLine line(n, 0.08, 300, 3, 20);
  auto& [compliance, kernel, free, preconditioner] = line;
  ASSERT_GT(preconditioner.cluster_count(), 200u);
  ASSERT_TRUE(preconditioner.has_coarse_space());
  std::mt19937 random(9);
  std::normal_distribution<double> normal;
  Vector r = Vector::Zero(n), mr(n), kmr(n);
  for (std::size_t i = 0; i < n; ++i) r[i] = free[i] ? normal(random) : 0.0;
  preconditioner.apply(r, mr);
  apply_free(kernel, free, compliance, mr, kmr);
  const Eigen::Index columns = static_cast<Eigen::Index>(n);
  double worst = 0.0;
  std::size_t covered = 0;
  for (const std::vector<ElementRun>& support : preconditioner.coarse_supports()) {
    double sum_r = 0.0, sum_kmr = 0.0, scale = 0.0;
    for (const ElementRun& run : support) {
      for (Eigen::Index k = 0; k < run.length; ++k) {
        const Eigen::Index i = (run.start + k) % columns;
        sum_r += r[i], sum_kmr += kmr[i], scale += std::abs(r[i]);
        ++covered;
      }
    }
    worst = std::max(worst, std::abs(sum_kmr - sum_r) / scale);
  }
  EXPECT_EQ(covered, static_cast<std::size_t>(std::count(free.begin(), free.end(), 1)));
  viscorough_test::report("coarse residual defect", worst);
  EXPECT_LT(worst, 1e-9);
}

// Preconditioned CG for K x = b on the free set; returns the iterations to a
// relative residual `tol`.
int preconditioned_cg(const Kernel& kernel, const std::vector<char>& free,
                      double compliance, ClusterPreconditioner& preconditioner,
                      const Vector& b, double tol, Vector& x) {
  const Eigen::Index n = b.size();
  x = Vector::Zero(n);
  Vector r = b, z(n), d(n), kd(n);
  preconditioner.apply(r, z);
  d = z;
  double rz = r.dot(z);
  for (int iteration = 1; iteration <= 2000; ++iteration) {
    apply_free(kernel, free, compliance, d, kd);
    const double step = rz / d.dot(kd);
    x += step * d;
    r -= step * kd;
    if (r.norm() <= tol * b.norm()) return iteration;
    preconditioner.apply(r, z);
    const double next_rz = r.dot(z);
    d = z + (next_rz / rz) * d;
    rz = next_rz;
  }
  return -1;
}

// A right-hand side on the free set: the gap of a rigid punch, 1 on F.
Vector free_ones(const std::vector<char>& free) {
  Vector b(static_cast<Eigen::Index>(free.size()));
  for (std::size_t i = 0; i < free.size(); ++i) b[i] = free[i] ? 1.0 : 0.0;
  return b;
}

// With the groups' coarse space the CG converges to the dense Cholesky
// solution of c [G]_FF x = b.
TEST(ClusterPreconditioner, AggregatedCoarseSpaceSolvesLikeTheDenseReference) {
  const std::size_t n = 2048;
  GroupedLine line(n, 0.02, 120, 4, 12);
  auto& [compliance, kernel, free, preconditioner] = line;
  ASSERT_GT(preconditioner.cluster_count(), 60u);
  viscorough::IndexList indices;
  for (std::size_t i = 0; i < n; ++i) {
    if (free[i]) indices.push_back(static_cast<Eigen::Index>(i));
  }
  const Vector b = free_ones(free);
  const Vector dense = (compliance * kernel.dense(indices))
                           .llt()
                           .solve(Vector::Ones(static_cast<Eigen::Index>(indices.size())));
  Vector x;
  ASSERT_GT(preconditioned_cg(kernel, free, compliance, preconditioner, b, 1e-12, x), 0);
  double worst = 0.0;
  for (std::size_t k = 0; k < indices.size(); ++k) {
    worst = std::max(worst, std::abs(x[indices[k]] - dense[k]));
  }
  worst /= dense.cwiseAbs().maxCoeff();
  viscorough_test::report("aggregated PCG against dense", worst);
  EXPECT_LT(worst, 1e-8);
  for (std::size_t i = 0; i < n; ++i) {
    if (!free[i]) {
      EXPECT_EQ(x[i], 0.0);
    }
  }
}

// The groups lower the iterations against the local solves alone, on a line
// with a few hundred patches. Measured to 1e-10: 86 iterations with local
// solves alone, 42 with 32 groups, 11 with one level per patch; the bound
// 3/4 leaves room for a change of seed.
TEST(ClusterPreconditioner, AggregatedCoarseSpaceLowersTheIterations) {
  const std::size_t n = 16384;
  const double compliance = 2e-7;
  const Kernel kernel(n, 0.16, 0.5);
  const std::vector<char> free = many_patches(n, 600, 8);
  const Vector b = free_ones(free);
  auto iterations = [&](std::size_t max_coarse) {
    ClusterPreconditioner preconditioner(kernel, 256, max_coarse, 1.0);
    preconditioner.update(free, compliance);
    Vector x;
    return preconditioned_cg(kernel, free, compliance, preconditioner, b, 1e-10, x);
  };
  const int local = iterations(0), groups = iterations(32), full = iterations(1024);
  viscorough_test::report("PCG iterations, local solves alone", local);
  viscorough_test::report("PCG iterations, 32 groups", groups);
  viscorough_test::report("PCG iterations, one level per patch", full);
  ASSERT_GT(local, 0);
  ASSERT_GT(groups, 0);
  ASSERT_GT(full, 0);
  EXPECT_LT(4 * groups, 3 * local);
  EXPECT_LT(full, groups);
}
