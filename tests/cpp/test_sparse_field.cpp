#include "viscorough/sparse_field.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <stdexcept>
#include <vector>

using viscorough::SparseField;
using viscorough::Vector;

namespace {
// A pressure-like field: zero at about 70 % of the points, the rest any sign
// (the field need not be a pressure) and magnitudes over 40 decades.
Vector mostly_zero(Eigen::Index size, unsigned seed) {
  std::mt19937 generator(seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  Vector field = Vector::Zero(size);
  for (Eigen::Index i = 0; i < size; ++i) {
    if (uniform(generator) < 0.3) {
      field[i] = (uniform(generator) - 0.5) * std::pow(10.0, 40.0 * uniform(generator) - 20.0);
    }
  }
  return field;
}
}  // namespace

// Packing keeps every value bit for bit, for sizes on and off a word's 64 bits.
TEST(SparseField, RoundTripIsExact) {
  for (Eigen::Index size : {1, 63, 64, 65, 1000, 4096}) {
    const Vector field = mostly_zero(size, static_cast<unsigned>(size));
    const SparseField sparse(field);
    EXPECT_EQ(sparse.size(), static_cast<std::size_t>(size));
    EXPECT_EQ(sparse.nonzeros(), static_cast<std::size_t>((field.array() != 0.0).count()));
    EXPECT_EQ(sparse.dense(), field) << "size " << size;
    // 1/8 byte per point (whole words) plus 8 per nonzero.
    EXPECT_EQ(sparse.bytes(), 8 * ((static_cast<std::size_t>(size) + 63) / 64) +
                                  8 * sparse.nonzeros());
    // Rebuilt from its parts, it is the same field.
    const SparseField rebuilt(sparse.size(), sparse.mask(), sparse.values());
    EXPECT_EQ(rebuilt.dense(), field);
  }
}

TEST(SparseField, AllZeroAndAllNonzero) {
  const SparseField zeros(Vector::Zero(130));
  EXPECT_EQ(zeros.nonzeros(), 0u);
  EXPECT_EQ(zeros.dense(), Vector::Zero(130));
  const Vector full = Vector::LinSpaced(130, 1.0, 2.0);
  EXPECT_EQ(SparseField(full).dense(), full);
}

TEST(SparseField, UnpackOverwritesWhateverWasThere) {
  const Vector field = mostly_zero(300, 5u);
  Vector out = Vector::Constant(17, 3.0);
  SparseField(field).unpack(out);
  EXPECT_EQ(out, field);
}

TEST(SparseField, InconsistentPartsAreRefused) {
  const SparseField sparse(mostly_zero(100, 3u));
  std::vector<double> one_less = sparse.values();
  one_less.pop_back();
  EXPECT_THROW(SparseField(100, sparse.mask(), one_less), std::invalid_argument);
  EXPECT_THROW(SparseField(200, sparse.mask(), sparse.values()), std::invalid_argument);
  std::vector<std::uint64_t> beyond = sparse.mask();
  beyond.back() |= std::uint64_t{1} << 63;  // point 127 of a field of 100
  std::vector<double> values = sparse.values();
  values.push_back(1.0);
  EXPECT_THROW(SparseField(100, beyond, values), std::invalid_argument);
}
