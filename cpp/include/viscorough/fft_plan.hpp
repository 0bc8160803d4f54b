#pragma once

#include <complex>
#include <cstddef>

#include <fftw3.h>

namespace viscorough {

/// @brief A real-to-complex / complex-to-real FFTW plan pair for one grid size.
///
/// The plans are made once per object (FFTW_ESTIMATE unless the environment
/// variable VISCOROUGH_FFTW_PLANNER says "measure" or "patient"; FFTW keeps the
/// wisdom in the process, so later plans of a size are instant) and executed on
/// the plan's own aligned buffers, so no allocation happens while solving.
/// Not thread-safe: give each thread its own FftPlan.
class FftPlan {
 public:
  /// @param size number of real samples N (>= 2)
  explicit FftPlan(std::size_t size);
  ~FftPlan();
  FftPlan(const FftPlan&) = delete;
  FftPlan& operator=(const FftPlan&) = delete;

  std::size_t size() const { return size_; }
  /// Number of complex modes, N/2 + 1.
  std::size_t modes() const { return size_ / 2 + 1; }

  double* real_buffer() { return real_; }
  std::complex<double>* spectrum_buffer() {
    return reinterpret_cast<std::complex<double>*>(spectrum_);
  }

  /// real_buffer() -> spectrum_buffer(), unnormalised.
  void forward();
  /// spectrum_buffer() -> real_buffer(), unnormalised (multiply by 1/N yourself).
  void backward();

 private:
  std::size_t size_;
  double* real_;
  fftw_complex* spectrum_;
  fftw_plan forward_plan_;
  fftw_plan backward_plan_;
};

}  // namespace viscorough
