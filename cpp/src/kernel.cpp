#include "viscorough/kernel.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace viscorough {

namespace {
// Signed wavenumber index of FFT bin `bin` of a dimension of `n` points.
double signed_index(std::size_t bin, std::size_t n) {
  return bin <= n / 2 ? static_cast<double>(bin)
                      : static_cast<double>(bin) - static_cast<double>(n);
}

// Calls visit(mode, q_components, row, column) for every r2c mode of the grid,
// in order (a line is one row); row by row, with no division or modulo a mode.
template <typename Visit>
void for_each_mode(const Grid& grid, Visit visit) {
  const std::size_t half = grid.columns() / 2 + 1;
  double q[2] = {0.0, 0.0};
  std::size_t mode = 0;
  for (std::size_t row = 0; row < grid.rows(); ++row) {
    if (grid.rank() == 2) {
      q[0] = 2.0 * M_PI * signed_index(row, grid.shape[0]) / grid.lengths[0];
    }
    for (std::size_t column = 0; column < half; ++column, ++mode) {
      q[grid.rank() - 1] =
          2.0 * M_PI * static_cast<double>(column) / grid.lengths[grid.rank() - 1];
      visit(mode, q, row, column);
    }
  }
}

// sinc(q_d a_d / 2) along dimension d, indexed like the modes' row (d = 0 of
// a surface) or column (the last dimension): a sine per index instead of one
// per mode and dimension. 1 at q_d = 0.
std::vector<double> sinc_table(const Grid& grid, std::size_t dimension,
                               std::size_t count) {
  std::vector<double> table(count);
  for (std::size_t index = 0; index < count; ++index) {
    const double wavenumber =
        2.0 * M_PI *
        (dimension + 1 < grid.rank() ? signed_index(index, grid.shape[dimension])
                                     : static_cast<double>(index)) /
        grid.lengths[dimension];
    const double half_angle = 0.5 * wavenumber * grid.spacing(dimension);
    table[index] = half_angle != 0.0 ? std::sin(half_angle) / half_angle : 1.0;
  }
  return table;
}

double norm(const Grid& grid, const double* q) {
  double q2 = 0.0;
  for (std::size_t d = 0; d < grid.rank(); ++d) q2 += q[d] * q[d];
  return std::sqrt(q2);  // exactly |q| on a line
}
}  // namespace

Kernel::Kernel(Grid grid, double nu, std::vector<double> boundary_factor)
    : grid_(std::move(grid)), nu_(nu) {
  grid_.validate();
  if (!(nu > -1.0 && nu <= 0.5)) {
    throw std::invalid_argument("Kernel: nu must lie in (-1, 0.5]");
  }
  const std::size_t modes = grid_.modes();
  if (!boundary_factor.empty() && boundary_factor.size() != modes) {
    std::ostringstream message;
    message << "Kernel: boundary_factor must have one value per mode (" << modes
            << "), got " << boundary_factor.size();
    throw std::invalid_argument(message.str());
  }
  plan_ = std::make_unique<FftPlan>(grid_.shape);

  coefficients_.assign(modes, 0.0);
  const std::size_t last = grid_.rank() - 1;
  const std::vector<double> column_sinc =
      sinc_table(grid_, last, grid_.columns() / 2 + 1);
  const std::vector<double> row_sinc =
      grid_.rank() == 2 ? sinc_table(grid_, 0, grid_.rows()) : std::vector<double>{1.0};
  for_each_mode(grid_, [&](std::size_t mode, const double* q, std::size_t row,
                           std::size_t column) {
    if (mode == 0) return;
    const double magnitude = norm(grid_, q);
    const double sinc = row_sinc[row] * column_sinc[column];
    const double factor = boundary_factor.empty() ? 1.0 : boundary_factor[mode];
    coefficients_[mode] = 2.0 * (1.0 - nu * nu) * factor / magnitude * sinc;
  });
}

const Vector& Kernel::influence() const {
  if (influence_.size() == 0) {
    // Unit pressure on element 0 gives the first column of the circulant
    // matrix; on first use only (the FFT preconditioner of a surface never
    // needs it: an FFT pair saved per solve).
    influence_ = Vector::Zero(static_cast<Eigen::Index>(size()));
    influence_[0] = 1.0;
    apply(influence_.data(), influence_.data());
  }
  return influence_;
}

std::vector<double> Kernel::wavenumbers() const {
  std::vector<double> magnitudes(grid_.modes());
  for_each_mode(grid_, [&](std::size_t mode, const double* q, std::size_t,
                           std::size_t) { magnitudes[mode] = norm(grid_, q); });
  return magnitudes;
}

std::vector<double> Kernel::inverse_coefficients() const {
  std::vector<double> inverse(coefficients_.size());
  for (std::size_t mode = 1; mode < coefficients_.size(); ++mode) {
    inverse[mode] = 1.0 / coefficients_[mode];
  }
  // The longest wave, |q| = 2 pi / L along an axis: column 1, or row 1 of a
  // surface if that |q| is smaller (the first smallest in r2c order).
  std::size_t longest = 1;
  if (grid_.rank() == 2 &&
      2.0 * M_PI * 1.0 / grid_.lengths[0] < 2.0 * M_PI * 1.0 / grid_.lengths[1]) {
    longest = grid_.columns() / 2 + 1;
  }
  inverse[0] = inverse[longest];
  return inverse;
}

void Kernel::apply(const double* in, double* out) const {
  apply_multiplier(coefficients_, in, out);
}

void Kernel::apply_multiplier(const std::vector<double>& multiplier, const double* in,
                              double* out) const {
  std::complex<double>* spectrum = plan_->spectrum_buffer();
  plan_->forward(in);
  const double normalisation = 1.0 / static_cast<double>(size());
  const std::size_t modes = plan_->modes();
  for (std::size_t k = 0; k < modes; ++k) {
    spectrum[k] *= multiplier[k] * normalisation;
  }
  plan_->backward(out);
}

Eigen::Index Kernel::offset(Eigen::Index to, Eigen::Index from) const {
  const Eigen::Index columns = static_cast<Eigen::Index>(grid_.columns());
  const Eigen::Index rows = static_cast<Eigen::Index>(grid_.rows());
  Eigen::Index row = (to / columns - from / columns) % rows;
  Eigen::Index column = (to % columns - from % columns) % columns;
  if (row < 0) row += rows;
  if (column < 0) column += columns;
  return row * columns + column;
}

Eigen::MatrixXd Kernel::dense(const IndexList& indices) const {
  const Eigen::Index count = static_cast<Eigen::Index>(indices.size());
  Eigen::MatrixXd matrix(count, count);
  const Vector& influence = this->influence();
  for (Eigen::Index col = 0; col < count; ++col) {
    for (Eigen::Index row = 0; row < count; ++row) {
      matrix(row, col) = influence[offset(indices[row], indices[col])];
    }
  }
  return matrix;
}

}  // namespace viscorough
