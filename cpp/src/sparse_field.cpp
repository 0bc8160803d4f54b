#include "viscorough/sparse_field.hpp"

#include <stdexcept>
#include <string>

namespace viscorough {

namespace {
constexpr std::size_t kWordBits = 64;

std::size_t words_for(std::size_t size) { return (size + kWordBits - 1) / kWordBits; }

std::size_t count_bits(std::uint64_t word) {
  return static_cast<std::size_t>(__builtin_popcountll(word));
}
}  // namespace

SparseField::SparseField(const Vector& field)
    : size_(static_cast<std::size_t>(field.size())), mask_(words_for(size_), 0) {
  std::size_t nonzeros = 0;
  for (std::size_t i = 0; i < size_; ++i) nonzeros += field[static_cast<Eigen::Index>(i)] != 0.0;
  values_.reserve(nonzeros);
  for (std::size_t i = 0; i < size_; ++i) {
    const double value = field[static_cast<Eigen::Index>(i)];
    if (value != 0.0) {
      mask_[i / kWordBits] |= std::uint64_t{1} << (i % kWordBits);
      values_.push_back(value);
    }
  }
}

SparseField::SparseField(std::size_t size, std::vector<std::uint64_t> mask,
                         std::vector<double> values)
    : size_(size), mask_(std::move(mask)), values_(std::move(values)) {
  if (mask_.size() != words_for(size_)) {
    throw std::invalid_argument("SparseField: mask needs ceil(size / 64) = " +
                                std::to_string(words_for(size_)) + " words, got " +
                                std::to_string(mask_.size()));
  }
  std::size_t bits = 0;
  for (std::uint64_t word : mask_) bits += count_bits(word);
  if (bits != values_.size()) {
    throw std::invalid_argument("SparseField: the mask has " + std::to_string(bits) +
                                " bits set but there are " +
                                std::to_string(values_.size()) + " values");
  }
  const std::size_t tail = size_ % kWordBits;
  if (tail != 0 && (mask_.back() >> tail) != 0) {
    throw std::invalid_argument("SparseField: the mask has bits beyond size");
  }
}

std::size_t SparseField::bytes() const {
  return mask_.size() * sizeof(std::uint64_t) + values_.size() * sizeof(double);
}

Vector SparseField::dense() const {
  Vector out;
  unpack(out);
  return out;
}

void SparseField::unpack(Vector& out) const {
  out.setZero(static_cast<Eigen::Index>(size_));
  std::size_t next = 0;
  for (std::size_t w = 0; w < mask_.size(); ++w) {
    std::uint64_t word = mask_[w];
    while (word != 0) {
      const std::size_t bit = static_cast<std::size_t>(__builtin_ctzll(word));
      out[static_cast<Eigen::Index>(w * kWordBits + bit)] = values_[next++];
      word &= word - 1;
    }
  }
}

}  // namespace viscorough
