#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Dense>

namespace viscorough {

using Vector = Eigen::VectorXd;

/// @brief A field kept as the bitmap of its nonzero points and their values in
/// grid order: 1/8 byte per point plus 8 per nonzero, and exact. A contact
/// pressure is zero off the contact set, so the stepper's cycle of pressures
/// (the previous-cycle warm start) costs a fraction of dense fields (issue 12:
/// memory at 2048^2).
class SparseField {
 public:
  SparseField() = default;
  explicit SparseField(const Vector& field);
  /// From its parts (what `mask()` and `values()` give): `mask` holds
  /// ceil(size / 64) words, and as many values as it has bits set.
  SparseField(std::size_t size, std::vector<std::uint64_t> mask,
              std::vector<double> values);

  std::size_t size() const { return size_; }
  std::size_t nonzeros() const { return values_.size(); }
  /// Bytes held (mask and values).
  std::size_t bytes() const;
  Vector dense() const;
  /// out = the field (out is resized to size()).
  void unpack(Vector& out) const;
  const std::vector<std::uint64_t>& mask() const { return mask_; }
  const std::vector<double>& values() const { return values_; }

 private:
  std::size_t size_ = 0;
  std::vector<std::uint64_t> mask_;  // bit i % 64 of word i / 64: point i is nonzero
  std::vector<double> values_;
};

}  // namespace viscorough
