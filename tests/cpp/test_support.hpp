#pragma once

// Shared by the C++ tests: profiles, the Westergaard solution, and a way to see
// the measured errors behind each tolerance (VISCOROUGH_TEST_VERBOSE=1 prints
// them; they are also recorded as gtest properties in the XML report).

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>

namespace viscorough_test {

using Vector = Eigen::VectorXd;

/// Record (and, when VISCOROUGH_TEST_VERBOSE is set, print) a measured error, so
/// that a tolerance can be re-justified after the core changes.
inline void report(const std::string& name, double value) {
  ::testing::Test::RecordProperty(name, std::to_string(value));
  if (std::getenv("VISCOROUGH_TEST_VERBOSE") != nullptr) {
    std::printf("  measured %-48s %.3e\n", name.c_str(), value);
  }
}

/// h_i = amplitude cos(2 pi i / N): Westergaard's profile sampled at x_i = i a.
inline Vector sinusoid(Eigen::Index size, double amplitude) {
  Vector heights(size);
  for (Eigen::Index i = 0; i < size; ++i) {
    heights[i] = amplitude * std::cos(2.0 * M_PI * static_cast<double>(i) /
                                      static_cast<double>(size));
  }
  return heights;
}

/// Sum of cosines k = k_min..k_max with amplitudes k^-(H + 1/2) and seeded
/// uniform phases (DESIGN.md section 6), scaled to unit rms.
inline Vector rough_profile(Eigen::Index size, unsigned seed, int k_min, int k_max,
                            double hurst) {
  std::mt19937 generator(seed);
  std::uniform_real_distribution<double> phase(-M_PI, M_PI);
  Vector heights = Vector::Zero(size);
  for (int k = k_min; k <= k_max; ++k) {
    const double amplitude = std::pow(static_cast<double>(k), -(hurst + 0.5));
    const double phi = phase(generator);
    for (Eigen::Index i = 0; i < size; ++i) {
      heights[i] += amplitude * std::cos(2.0 * M_PI * k * static_cast<double>(i) /
                                             static_cast<double>(size) +
                                         phi);
    }
  }
  return heights / std::sqrt(heights.squaredNorm() / static_cast<double>(size));
}

/// Westergaard: mean gap over amplitude, s/Delta = 1 - P + P ln P, for the load
/// fraction P = mean pressure / p*, p* = pi E* Delta / lambda.
inline double westergaard_gap(double load_fraction) {
  return 1.0 - load_fraction + load_fraction * std::log(load_fraction);
}

/// Inverse of westergaard_gap by bisection (the gap decreases monotonically
/// from 1 at P = 0 to 0 at P = 1), to machine precision.
inline double westergaard_load_fraction(double gap_over_amplitude) {
  double low = 0.0, high = 1.0;
  for (int i = 0; i < 200; ++i) {
    const double middle = 0.5 * (low + high);
    if (westergaard_gap(middle) > gap_over_amplitude) {
      low = middle;
    } else {
      high = middle;
    }
  }
  return 0.5 * (low + high);
}

/// The larger of two errors, NaN winning: std::max(worst, NaN) would keep `worst`
/// and hide a solver that returned NaN.
inline double worst_of(double worst, double error) {
  return (std::isnan(error) || error > worst) ? error : worst;
}

/// max_i |a_i - b_i| / max_i |b_i| (NaN if either holds a NaN).
inline double relative_max_difference(const Vector& a, const Vector& b) {
  if (!a.allFinite() || !b.allFinite()) return std::nan("");
  return (a - b).cwiseAbs().maxCoeff() / b.cwiseAbs().maxCoeff();
}

}  // namespace viscorough_test
