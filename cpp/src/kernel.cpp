#include "viscorough/kernel.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace viscorough {

Kernel::Kernel(std::size_t size, double length, double nu,
               std::vector<double> boundary_factor)
    : size_(size), length_(length), nu_(nu) {
  if (size < 8) {
    std::ostringstream message;
    message << "Kernel: size (number of points) must be >= 8, got " << size;
    throw std::invalid_argument(message.str());
  }
  if (!(length > 0.0) || !std::isfinite(length)) {
    throw std::invalid_argument("Kernel: length must be finite and > 0");
  }
  if (!(nu > -1.0 && nu <= 0.5)) {
    throw std::invalid_argument("Kernel: nu must lie in (-1, 0.5]");
  }
  const std::size_t modes = size / 2 + 1;
  if (!boundary_factor.empty() && boundary_factor.size() != modes) {
    throw std::invalid_argument("Kernel: boundary_factor must have N/2 + 1 values");
  }
  plan_ = std::make_unique<FftPlan>(size);

  const double a = element_width();
  coefficients_.assign(modes, 0.0);
  for (std::size_t k = 1; k < modes; ++k) {
    const double q = 2.0 * M_PI * static_cast<double>(k) / length;
    const double half_angle = 0.5 * q * a;
    const double sinc = std::sin(half_angle) / half_angle;
    const double factor = boundary_factor.empty() ? 1.0 : boundary_factor[k];
    coefficients_[k] = 2.0 * (1.0 - nu * nu) * factor / q * sinc;
  }

  // Unit pressure on element 0 gives the first column of the circulant matrix.
  influence_ = Vector::Zero(static_cast<Eigen::Index>(size));
  influence_[0] = 1.0;
  apply(influence_.data(), influence_.data());
}

std::vector<double> Kernel::inverse_coefficients() const {
  std::vector<double> inverse(coefficients_.size());
  for (std::size_t k = 1; k < coefficients_.size(); ++k) {
    inverse[k] = 1.0 / coefficients_[k];
  }
  inverse[0] = inverse[1];
  return inverse;
}

void Kernel::apply(const double* in, double* out) const {
  apply_multiplier(coefficients_, in, out);
}

void Kernel::apply_multiplier(const std::vector<double>& multiplier, const double* in,
                              double* out) const {
  double* real = plan_->real_buffer();
  std::complex<double>* spectrum = plan_->spectrum_buffer();
  std::copy(in, in + size_, real);
  plan_->forward();
  const double normalisation = 1.0 / static_cast<double>(size_);
  const std::size_t modes = plan_->modes();
  for (std::size_t k = 0; k < modes; ++k) {
    spectrum[k] *= multiplier[k] * normalisation;
  }
  plan_->backward();
  std::copy(real, real + size_, out);
}

Eigen::MatrixXd Kernel::dense(const IndexList& indices) const {
  const Eigen::Index count = static_cast<Eigen::Index>(indices.size());
  const Eigen::Index n = static_cast<Eigen::Index>(size_);
  Eigen::MatrixXd matrix(count, count);
  for (Eigen::Index col = 0; col < count; ++col) {
    for (Eigen::Index row = 0; row < count; ++row) {
      Eigen::Index offset = (indices[row] - indices[col]) % n;
      if (offset < 0) offset += n;
      matrix(row, col) = influence_[offset];
    }
  }
  return matrix;
}

}  // namespace viscorough
