#include "viscorough/fft_plan.hpp"

#include <cstdlib>
#include <mutex>
#include <stdexcept>
#include <string>

namespace viscorough {

namespace {
// The FFTW planner is not thread-safe; execution on distinct plans is.
std::mutex& planner_mutex() {
  static std::mutex mutex;
  return mutex;
}

// FFTW_ESTIMATE by default: the same plan, hence the same round-off, in every
// process, so a study gives identical numbers on a pool, a cluster or in a
// rerun. VISCOROUGH_FFTW_PLANNER=measure times candidate plans instead
// (faster transforms, plan choice and so last digits may differ per process).
unsigned planner_flags() {
  const char* choice = std::getenv("VISCOROUGH_FFTW_PLANNER");
  if (choice == nullptr || std::string(choice).empty() ||
      std::string(choice) == "estimate") {
    return FFTW_ESTIMATE;
  }
  if (std::string(choice) == "measure") return FFTW_MEASURE;
  if (std::string(choice) == "patient") return FFTW_PATIENT;
  throw std::invalid_argument(
      "VISCOROUGH_FFTW_PLANNER must be 'estimate', 'measure' or 'patient', got '" +
      std::string(choice) + "'");
}
}  // namespace

FftPlan::FftPlan(std::size_t size) : size_(size) {
  if (size < 2) {
    throw std::invalid_argument("FftPlan: size must be >= 2, got " +
                                std::to_string(size));
  }
  std::lock_guard<std::mutex> lock(planner_mutex());
  real_ = fftw_alloc_real(size_);
  spectrum_ = fftw_alloc_complex(modes());
  if (real_ == nullptr || spectrum_ == nullptr) {
    throw std::bad_alloc();
  }
  // Planning may overwrite the buffers; they hold nothing yet.
  const unsigned flags = planner_flags();
  forward_plan_ =
      fftw_plan_dft_r2c_1d(static_cast<int>(size_), real_, spectrum_, flags);
  backward_plan_ =
      fftw_plan_dft_c2r_1d(static_cast<int>(size_), spectrum_, real_, flags);
  if (forward_plan_ == nullptr || backward_plan_ == nullptr) {
    throw std::runtime_error("FftPlan: FFTW could not make a plan");
  }
}

FftPlan::~FftPlan() {
  std::lock_guard<std::mutex> lock(planner_mutex());
  fftw_destroy_plan(forward_plan_);
  fftw_destroy_plan(backward_plan_);
  fftw_free(real_);
  fftw_free(spectrum_);
}

void FftPlan::forward() { fftw_execute(forward_plan_); }

// c2r destroys its input; callers always refill the spectrum first.
void FftPlan::backward() { fftw_execute(backward_plan_); }

}  // namespace viscorough
