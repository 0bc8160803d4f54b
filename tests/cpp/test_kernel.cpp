// Kernel (paper Eq. 7, DESIGN.md section 2) against its closed form, a naive
// circulant product, an inverse DFT done by hand, and the continuum half-plane.

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

#include "test_support.hpp"
#include "viscorough/kernel.hpp"

namespace {

using viscorough::IndexList;
using viscorough::Kernel;
using viscorough_test::report;
using viscorough_test::worst_of;
using Vector = Eigen::VectorXd;

constexpr double kPoisson = 0.3;

// DESIGN.md section 2: G_k = 2 (1 - nu^2) / |q_k| sinc(q_k a / 2), G_0 = 0.
double closed_form_coefficient(std::size_t k, std::size_t size, double length,
                               double nu) {
  if (k == 0) return 0.0;
  const double q = 2.0 * M_PI * static_cast<double>(k) / length;
  const double half_angle = 0.5 * q * length / static_cast<double>(size);
  return 2.0 * (1.0 - nu * nu) / q * std::sin(half_angle) / half_angle;
}

Vector random_vector(Eigen::Index size, unsigned seed) {
  std::mt19937 generator(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  Vector v(size);
  for (Eigen::Index i = 0; i < size; ++i) v[i] = normal(generator);
  return v;
}

TEST(Kernel, CoefficientsMatchClosedForm) {
  for (std::size_t size : {8, 65, 1024}) {
    const double length = 2.5;
    const Kernel kernel(size, length, kPoisson);
    const auto& coefficients = kernel.coefficients();
    ASSERT_EQ(coefficients.size(), size / 2 + 1);
    EXPECT_EQ(coefficients[0], 0.0) << "G_0 must vanish (no rigid translation)";
    double worst = 0.0;
    for (std::size_t k = 1; k < coefficients.size(); ++k) {
      const double expected = closed_form_coefficient(k, size, length, kPoisson);
      worst = worst_of(worst, std::abs(coefficients[k] / expected - 1.0));
    }
    report("coefficient relative error N=" + std::to_string(size), worst);
    // Measured: 1.1e-16 / 3.3e-16 / 2.2e-16 for N = 8/65/1024 (a few roundings).
    EXPECT_LT(worst, 1e-14) << "N = " << size;
  }
}

TEST(Kernel, BoundaryFactorMultipliesEachMode) {
  const std::size_t size = 64;
  std::vector<double> factor(size / 2 + 1);
  for (std::size_t k = 0; k < factor.size(); ++k) factor[k] = 1.0 + 0.1 * k;
  const Kernel layered(size, 1.0, kPoisson, factor);
  const Kernel half_plane(size, 1.0, kPoisson);
  EXPECT_EQ(layered.coefficients()[0], 0.0);
  double worst = 0.0;
  for (std::size_t k = 1; k < factor.size(); ++k) {
    worst = worst_of(worst, std::abs(layered.coefficients()[k] /
                                         (factor[k] * half_plane.coefficients()[k]) -
                                     1.0));
  }
  report("boundary factor relative error", worst);
  // Measured: relative difference 2.2e-16 (a rounding or two).
  EXPECT_LT(worst, 1e-14);
}

// A sampled cosine (or sine) of mode k is an eigenvector of the circulant, with
// the eigenvalue G_k; that is what "Fourier coefficient" means here.
TEST(Kernel, SingleModeIsScaledByItsCoefficient) {
  for (std::size_t size : {64, 1024}) {
    const double length = 0.7;
    const Kernel kernel(size, length, kPoisson);
    const Eigen::Index n = static_cast<Eigen::Index>(size);
    double worst = 0.0;
    for (std::size_t k = 1; k <= size / 2; ++k) {
      const double expected = closed_form_coefficient(k, size, length, kPoisson);
      for (int phase = 0; phase < 2; ++phase) {
        if (phase == 1 && k == size / 2) continue;  // the Nyquist sine samples to 0
        Vector mode(n), out(n);
        for (Eigen::Index i = 0; i < n; ++i) {
          // Reduce k i mod N first: cos of a large argument loses digits.
          const double angle =
              2.0 * M_PI *
              static_cast<double>((k * static_cast<std::size_t>(i)) % size) /
              static_cast<double>(size);
          mode[i] = phase == 0 ? std::cos(angle) : std::sin(angle);
        }
        kernel.apply(mode, out);
        // Error relative to the largest coefficient, G_1.
        worst = worst_of(worst, (out - expected * mode).cwiseAbs().maxCoeff() /
                                    kernel.coefficients()[1]);
      }
    }
    report("single-mode error / G_1, N=" + std::to_string(size), worst);
    // Measured: 6.8e-16 (N = 64), 5.5e-16 (N = 1024): FFT round-off.
    EXPECT_LT(worst, 1e-14) << "N = " << size;
  }
}

// The influence coefficients are the inverse DFT of G_k, evaluated here term by
// term in long double, independently of FFTW.
TEST(Kernel, InfluenceIsInverseDftOfCoefficients) {
  for (std::size_t size : {64, 255}) {
    const double length = 3.0;
    const Kernel kernel(size, length, kPoisson);
    const Vector& influence = kernel.influence();
    ASSERT_EQ(influence.size(), static_cast<Eigen::Index>(size));
    double worst = 0.0;
    for (std::size_t j = 0; j < size; ++j) {
      long double sum = 0.0L;
      // Modes k and N - k carry the same real coefficient: 2 cos, except k = N/2.
      for (std::size_t k = 1; k <= size / 2; ++k) {
        const long double weight = (2 * k == size) ? 1.0L : 2.0L;
        sum += weight * closed_form_coefficient(k, size, length, kPoisson) *
               std::cos(2.0L * static_cast<long double>(M_PI) * k * j / size);
      }
      const double expected = static_cast<double>(sum / size);
      worst = worst_of(worst, std::abs(influence[j] - expected) / influence[0]);
    }
    report("influence error / g_0, N=" + std::to_string(size), worst);
    // Measured: 1.1e-15 / 3.4e-15 for N = 64/255 (the FFT's O(log N) rounding
    // against an O(N) sum).
    EXPECT_LT(worst, 1e-14) << "N = " << size;
  }
}

TEST(Kernel, ApplyEqualsNaiveCirculantProduct) {
  for (std::size_t size : {64, 256}) {
    const Kernel kernel(size, 1.0, kPoisson);
    const Eigen::Index n = static_cast<Eigen::Index>(size);
    const Vector pressure = random_vector(n, 7u + static_cast<unsigned>(size));
    const Vector& g = kernel.influence();
    Vector naive = Vector::Zero(n);
    for (Eigen::Index i = 0; i < n; ++i) {
      for (Eigen::Index j = 0; j < n; ++j) {
        naive[i] += g[((i - j) % n + n) % n] * pressure[j];
      }
    }
    Vector fast(n);
    kernel.apply(pressure, fast);
    const double error = viscorough_test::relative_max_difference(fast, naive);
    report("apply vs O(N^2) sum, N=" + std::to_string(size), error);
    // Measured: 4.3e-16 (N = 64), 8.4e-16 (N = 256); round-off of the O(N) sum.
    EXPECT_LT(error, 1e-13) << "N = " << size;
  }
}

TEST(Kernel, ApplyMayWorkInPlace) {
  const Kernel kernel(128, 1.0, kPoisson);
  const Vector pressure = random_vector(128, 3u);
  Vector separate(128);
  kernel.apply(pressure, separate);
  Vector in_place = pressure;
  kernel.apply(in_place.data(), in_place.data());
  EXPECT_EQ((in_place - separate).cwiseAbs().maxCoeff(), 0.0);
}

// apply() reads and writes the caller's arrays directly where they have the
// FFT plan's alignment, and copies through the plan's buffers where not: the
// same plan either way, so the same numbers to the last bit, and the input is
// left as it was (r2c out of place preserves it).
TEST(Kernel, ApplyGivesTheSameBitsAtAnyAlignment) {
  for (const std::vector<std::size_t>& shape :
       {std::vector<std::size_t>{96}, std::vector<std::size_t>{24, 20}}) {
    const viscorough::Grid grid{shape, std::vector<double>(shape.size(), 1.0)};
    const Kernel kernel(grid, kPoisson);
    const Eigen::Index n = static_cast<Eigen::Index>(kernel.size());
    const Vector pressure = random_vector(n, 5u);
    Vector input = pressure, aligned(n);
    kernel.apply(input, aligned);
    EXPECT_EQ((input - pressure).cwiseAbs().maxCoeff(), 0.0) << "input changed";
    // One double past an aligned allocation: off the plan's alignment.
    std::vector<double> storage(static_cast<std::size_t>(2 * n + 2));
    double* in = storage.data() + 1;
    double* out = in + n + 1;
    std::copy(pressure.data(), pressure.data() + n, in);
    kernel.apply(in, out);
    const Eigen::Map<const Vector> shifted(out, n);
    EXPECT_EQ((shifted - aligned).cwiseAbs().maxCoeff(), 0.0) << "rank " << shape.size();
  }
}

TEST(Kernel, DenseIsApplyRestrictedToIndices) {
  const std::size_t size = 128;
  const Eigen::Index n = static_cast<Eigen::Index>(size);
  const Kernel kernel(size, 2.0, kPoisson);
  // An unsorted index set, wrapping around the period.
  const IndexList indices = {5, 127, 0, 64, 63, 1, 100, 126, 30};
  const Eigen::MatrixXd matrix = kernel.dense(indices);
  ASSERT_EQ(matrix.rows(), static_cast<Eigen::Index>(indices.size()));
  ASSERT_EQ(matrix.cols(), static_cast<Eigen::Index>(indices.size()));
  const Vector restricted =
      random_vector(static_cast<Eigen::Index>(indices.size()), 11u);
  Vector embedded = Vector::Zero(n), full(n);
  for (std::size_t c = 0; c < indices.size(); ++c) embedded[indices[c]] = restricted[c];
  kernel.apply(embedded, full);
  Vector expected(static_cast<Eigen::Index>(indices.size()));
  for (std::size_t r = 0; r < indices.size(); ++r) expected[r] = full[indices[r]];
  const double error =
      viscorough_test::relative_max_difference(matrix * restricted, expected);
  report("dense vs apply restricted", error);
  // Measured: 2.5e-16.
  EXPECT_LT(error, 1e-13);
  // [G] is symmetric (g_j = g_{N-j}) and, off the full set, positive definite.
  EXPECT_LT((matrix - matrix.transpose()).cwiseAbs().maxCoeff(), 1e-15 * matrix(0, 0));
  EXPECT_EQ(Eigen::LLT<Eigen::MatrixXd>(matrix).info(), Eigen::Success);
}

TEST(Kernel, OperatorIsSymmetricWithZeroMeanOutput) {
  const std::size_t size = 256;
  const Eigen::Index n = static_cast<Eigen::Index>(size);
  const Kernel kernel(size, 1.0, kPoisson);
  const Vector& g = kernel.influence();
  double worst_even = 0.0;
  for (Eigen::Index j = 1; j < n; ++j) {
    worst_even = worst_of(worst_even, std::abs(g[j] - g[n - j]) / g[0]);
  }
  report("influence asymmetry / g_0", worst_even);
  // Measured: 1.5e-16 (round-off of a real even spectrum).
  EXPECT_LT(worst_even, 1e-14);

  const Vector x = random_vector(n, 21u), y = random_vector(n, 22u);
  Vector gx(n), gy(n);
  kernel.apply(x, gx);
  kernel.apply(y, gy);
  const double asymmetry =
      std::abs(y.dot(gx) - x.dot(gy)) / (g[0] * x.norm() * y.norm());
  const double mean = std::abs(gx.mean()) / (g[0] * x.norm());
  report("|y.Gx - x.Gy| / (g_0 |x| |y|)", asymmetry);
  report("|mean(Gx)| / (g_0 |x|)", mean);
  // Measured: 9.4e-17 and 3.0e-18 (round-off).
  EXPECT_LT(asymmetry, 1e-14);
  EXPECT_LT(mean, 1e-14) << "G_0 = 0: zero mean";
  EXPECT_GT(x.dot(gx), 0.0) << "positive on non-constant vectors";

  // A constant pressure is a rigid translation, which G_0 = 0 removes.
  Vector constant = Vector::Constant(n, 3.0), response(n);
  kernel.apply(constant, response);
  const double translation = response.cwiseAbs().maxCoeff() / (3.0 * g[0]);
  report("response to a constant / g_0", translation);
  // Measured: exactly 0 (FFTW returns exact zeros beside the mean mode here).
  EXPECT_LT(translation, 1e-14);

  // An even input (p_i = p_{N-i}) gives an even output.
  Vector even(n);
  for (Eigen::Index i = 0; i < n; ++i) even[i] = x[i] + x[(n - i) % n];
  Vector even_response(n);
  kernel.apply(even, even_response);
  double worst_output = 0.0;
  for (Eigen::Index i = 1; i < n; ++i) {
    worst_output =
        worst_of(worst_output, std::abs(even_response[i] - even_response[n - i]));
  }
  worst_output /= even_response.cwiseAbs().maxCoeff();
  report("odd part of the response to an even input", worst_output);
  // Measured: 5.2e-16 relative to max |Gp|.
  EXPECT_LT(worst_output, 1e-14);
}

// Continuum half-plane (plane strain): p0 cos(q x) gives a displacement amplitude
// 2 (1 - nu^2) p0 / (E |q|). On the grid, the element average costs the factor
// sinc(q a / 2) = 1 - (q a)^2 / 24 + ..., so the error falls as N^-2.
TEST(Kernel, CosinePressureTendsToContinuumHalfPlane) {
  const double length = 2.0, modulus = 5.0e6, amplitude = 1.0e4;
  const int mode = 4;
  const double q = 2.0 * M_PI * mode / length;
  const double continuum =
      2.0 * (1.0 - kPoisson * kPoisson) * amplitude / (modulus * q);
  std::vector<double> errors;
  for (std::size_t size : {64, 256, 1024}) {
    const Kernel kernel(size, length, kPoisson);
    const Eigen::Index n = static_cast<Eigen::Index>(size);
    Vector pressure(n), displacement(n);
    const double a = kernel.element_measure();
    for (Eigen::Index i = 0; i < n; ++i) pressure[i] = amplitude * std::cos(q * i * a);
    kernel.apply(pressure, displacement);
    displacement /= modulus;  // u = G * (p / E)
    // Amplitude by projection on the mode: (2/N) sum u_i cos(q x_i).
    double projected = 0.0;
    for (Eigen::Index i = 0; i < n; ++i)
      projected += displacement[i] * std::cos(q * i * a);
    projected *= 2.0 / static_cast<double>(n);
    errors.push_back(std::abs(projected / continuum - 1.0));
    report("continuum amplitude error N=" + std::to_string(size), errors.back());
  }
  // Measured: 6.4e-3 / 4.0e-4 / 2.5e-5 at N = 64/256/1024, i.e. (pi k/N)^2 / 6.
  EXPECT_LT(errors[2], 3e-5);
  for (std::size_t i = 1; i < errors.size(); ++i) {
    const double ratio = errors[i - 1] / errors[i];  // 16 for second order
    report("continuum error ratio (x4 in N)", ratio);
    EXPECT_GT(ratio, 15.0);
    EXPECT_LT(ratio, 17.0);
  }
}

// --- surfaces (DESIGN.md section 10) ------------------------------------------

using viscorough::Grid;

// G(q) = 2 (1 - nu^2) / |q| sinc(q_x a / 2) sinc(q_y b / 2), the modes in
// FFTW's r2c order: row k (signed), column l = 0..ny/2.
TEST(Kernel, SurfaceCoefficientsMatchClosedForm) {
  const std::size_t nx = 12, ny = 10;
  const double length_x = 2.0, length_y = 3.0;
  const Kernel kernel(Grid::surface(nx, ny, length_x, length_y), kPoisson);
  ASSERT_EQ(kernel.coefficients().size(), nx * (ny / 2 + 1));
  const std::vector<double> magnitudes = kernel.wavenumbers();
  double worst = 0.0;
  for (std::size_t row = 0; row < nx; ++row) {
    for (std::size_t column = 0; column <= ny / 2; ++column) {
      const std::size_t mode = row * (ny / 2 + 1) + column;
      const double k = row <= nx / 2 ? double(row) : double(row) - double(nx);
      const double qx = 2.0 * M_PI * k / length_x, qy = 2.0 * M_PI * column / length_y;
      const double q = std::hypot(qx, qy);
      EXPECT_NEAR(magnitudes[mode], q, 1e-14 * (q + 1.0));
      if (mode == 0) {
        EXPECT_EQ(kernel.coefficients()[0], 0.0);
        continue;
      }
      auto sinc = [](double x) { return x == 0.0 ? 1.0 : std::sin(x) / x; };
      const double expected = 2.0 * (1.0 - kPoisson * kPoisson) / q *
                              sinc(0.5 * qx * length_x / nx) *
                              sinc(0.5 * qy * length_y / ny);
      worst = worst_of(worst, std::abs(kernel.coefficients()[mode] / expected - 1.0));
    }
  }
  report("surface coefficient relative error", worst);
  EXPECT_LT(worst, 1e-14);  // measured 2.2e-16
  // The longest wave (along the longer period, y) stands in for the mean.
  const std::vector<double> inverse = kernel.inverse_coefficients();
  EXPECT_EQ(inverse[0], inverse[1]);
}

// The mean mode's stand-in in the inverse kernel is the longest wave: against
// a search over every |q| (the first smallest in r2c order), for both
// orientations of a rectangle, periods one ulp apart, a square and a line.
TEST(Kernel, InverseMeanModeIsTheLongestWave) {
  const double just_above = std::nextafter(1.0, 2.0);
  for (const Grid& grid :
       {Grid::surface(12, 10, 2.0, 3.0), Grid::surface(12, 10, 3.0, 2.0),
        Grid::surface(8, 16, 1.0, just_above), Grid::surface(8, 16, just_above, 1.0),
        Grid::surface(8, 8, 1.0, 1.0), Grid::line(64, 1.0)}) {
    const Kernel kernel(grid, kPoisson);
    const std::vector<double> magnitudes = kernel.wavenumbers();
    std::size_t longest = 1;
    for (std::size_t mode = 1; mode < magnitudes.size(); ++mode) {
      if (magnitudes[mode] < magnitudes[longest]) longest = mode;
    }
    EXPECT_EQ(kernel.inverse_coefficients()[0], 1.0 / kernel.coefficients()[longest]);
  }
}

// The influence coefficients by a hand-written inverse DFT of the closed form,
// and the FFT product against the naive doubly periodic convolution with them.
TEST(Kernel, SurfaceApplyEqualsNaiveConvolution) {
  const std::size_t nx = 8, ny = 12;
  const Kernel kernel(Grid::surface(nx, ny, 1.0, 0.7), kPoisson);
  const Vector& g = kernel.influence();
  const std::vector<double>& coefficients = kernel.coefficients();
  double worst_influence = 0.0;
  for (std::size_t dx = 0; dx < nx; ++dx) {
    for (std::size_t dy = 0; dy < ny; ++dy) {
      // g(dx, dy) = 1/(nx ny) sum over all modes of G(q) e^{2 pi i (k dx/nx + l dy/ny)}
      double sum = 0.0;
      for (std::size_t k = 0; k < nx; ++k) {
        for (std::size_t l = 0; l < ny; ++l) {
          const std::size_t mirrored_l = l <= ny / 2 ? l : ny - l;
          const std::size_t mirrored_k = l <= ny / 2 ? k : (nx - k) % nx;
          const double value = coefficients[mirrored_k * (ny / 2 + 1) + mirrored_l];
          sum += value * std::cos(2.0 * M_PI * (double(k * dx) / nx + double(l * dy) / ny));
        }
      }
      sum /= double(nx * ny);
      worst_influence = worst_of(worst_influence, std::abs(g[dx * ny + dy] - sum));
    }
  }
  EXPECT_LT(worst_influence, 1e-14 * g.cwiseAbs().maxCoeff());  // measured ~1e-17
  const Vector p = random_vector(nx * ny, 3);
  Vector fast(nx * ny);
  kernel.apply(p, fast);
  IndexList all(nx * ny);
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<Eigen::Index>(i);
  const Vector naive = kernel.dense(all) * p;
  EXPECT_LT((fast - naive).cwiseAbs().maxCoeff(), 1e-13 * naive.cwiseAbs().maxCoeff());
}

// A pressure constant along y on an nx x ny surface gives the 1D answer of the
// line of nx elements (the y sinc is 1 at q_y = 0): the extruded-profile truth.
TEST(Kernel, ExtrudedFieldsGiveTheLineAnswer) {
  const std::size_t nx = 64, ny = 16;
  const double length = 0.3;
  const Kernel line(nx, length, kPoisson);
  const Vector p = random_vector(nx, 9);
  Vector u_line(nx);
  line.apply(p, u_line);
  for (const bool along_y : {false, true}) {
    // along_y: the profile varies along y (the columns), constant along x.
    const Grid grid = along_y ? Grid::surface(ny, nx, 0.05, length)
                              : Grid::surface(nx, ny, length, 0.05);
    const Kernel surface(grid, kPoisson);
    Vector field(nx * ny), u(nx * ny);
    for (std::size_t i = 0; i < nx; ++i) {
      for (std::size_t j = 0; j < ny; ++j) field[along_y ? j * nx + i : i * ny + j] = p[i];
    }
    surface.apply(field, u);
    double worst = 0.0;
    for (std::size_t i = 0; i < nx; ++i) {
      for (std::size_t j = 0; j < ny; ++j) {
        worst = worst_of(worst, std::abs(u[along_y ? j * nx + i : i * ny + j] - u_line[i]));
      }
    }
    EXPECT_LT(worst, 1e-14 * u_line.cwiseAbs().maxCoeff()) << "along y: " << along_y;
  }
}

TEST(Kernel, InvalidSurfacesThrow) {
  EXPECT_THROW(Kernel(Grid::surface(7, 8, 1.0, 1.0), kPoisson), std::invalid_argument);
  EXPECT_THROW(Kernel(Grid::surface(8, 7, 1.0, 1.0), kPoisson), std::invalid_argument);
  EXPECT_THROW(Kernel(Grid::surface(8, 8, 1.0, 0.0), kPoisson), std::invalid_argument);
  EXPECT_THROW(Kernel(Grid::surface(8, 8, -1.0, 1.0), kPoisson), std::invalid_argument);
  EXPECT_THROW(Kernel(Grid{{8, 8, 8}, {1.0, 1.0, 1.0}}, kPoisson), std::invalid_argument);
  EXPECT_THROW(Kernel(Grid{{8, 8}, {1.0}}, kPoisson), std::invalid_argument);
  // One boundary factor per mode: 8 x (8/2 + 1) = 40.
  EXPECT_THROW(Kernel(Grid::surface(8, 8, 1.0, 1.0), kPoisson, std::vector<double>(5, 1.0)),
               std::invalid_argument);
  EXPECT_NO_THROW(
      Kernel(Grid::surface(8, 8, 1.0, 1.0), kPoisson, std::vector<double>(40, 1.0)));
}

TEST(Kernel, InvalidArgumentsThrow) {
  EXPECT_THROW(Kernel(4, 1.0, kPoisson), std::invalid_argument);
  EXPECT_THROW(Kernel(64, 0.0, kPoisson), std::invalid_argument);
  EXPECT_THROW(Kernel(64, -1.0, kPoisson), std::invalid_argument);
  EXPECT_THROW(Kernel(64, std::nan(""), kPoisson), std::invalid_argument);
  EXPECT_THROW(Kernel(64, 1.0, 0.6), std::invalid_argument);
  EXPECT_THROW(Kernel(64, 1.0, -1.0), std::invalid_argument);
  EXPECT_THROW(Kernel(64, 1.0, kPoisson, std::vector<double>(10, 1.0)),
               std::invalid_argument);
  EXPECT_NO_THROW(Kernel(64, 1.0, 0.5));
}

}  // namespace
