#include "viscorough/patch_preconditioner.hpp"

#include <algorithm>
#include <map>

namespace viscorough {

std::vector<Patch> find_patches(const std::vector<char>& mask) {
  const Eigen::Index n = static_cast<Eigen::Index>(mask.size());
  std::vector<Patch> patches;
  Eigen::Index i = 0;
  while (i < n) {
    if (!mask[i]) {
      ++i;
      continue;
    }
    Eigen::Index j = i;
    while (j < n && mask[j]) ++j;
    patches.push_back({i, j - i});
    i = j;
  }
  // A patch through x = 0 is one patch, not two.
  if (patches.size() >= 2 && patches.front().start == 0 &&
      patches.back().start + patches.back().length == n) {
    patches.back().length += patches.front().length;
    patches.erase(patches.begin());
  }
  return patches;
}

PatchPreconditioner::PatchPreconditioner(const Kernel& kernel,
                                         Eigen::Index max_local_size,
                                         std::size_t max_coarse_size)
    : kernel_(kernel),
      max_local_size_(max_local_size),
      max_coarse_size_(max_coarse_size) {
  const Eigen::Index n = static_cast<Eigen::Index>(kernel.size());
  // Block sums of the circulant need differences in (-2N, 2N): tabulate the
  // double prefix sum of the influence coefficients there, in long double
  // because the block sums are small differences of large prefix values.
  prefix_offset_ = 2 * n + 4;
  const Eigen::Index span = 4 * n + 10;
  std::vector<long double> single(static_cast<std::size_t>(span + 1), 0.0L);
  double_prefix_.assign(static_cast<std::size_t>(span + 1), 0.0L);
  const Vector& influence = kernel.influence();
  for (Eigen::Index k = 1; k <= span; ++k) {
    const Eigen::Index d = k - 1 - prefix_offset_;
    const Eigen::Index wrapped = ((d % n) + n) % n;
    single[k] = single[k - 1] + influence[wrapped];
  }
  for (Eigen::Index k = 1; k <= span; ++k) {
    double_prefix_[k] = double_prefix_[k - 1] + single[k - 1];
  }
  inverse_coefficients_ = kernel.inverse_coefficients();
  fft_multiplier_ = inverse_coefficients_;
  scratch_in_ = Vector::Zero(n);
  scratch_out_ = Vector::Zero(n);
  local_scratch_ = Vector::Zero(n);
}

// sum_{i in [row_start,row_end)} sum_{j in [col_start,col_end)} g(i - j), with
// sum_j g(i - j) = C(i - j0 + 1) - C(i - j1 + 1) and sum_i C(i + c) = D(i1 + c) - D(i0 + c).
double PatchPreconditioner::block_sum(Eigen::Index row_start, Eigen::Index row_end,
                                      Eigen::Index col_start, Eigen::Index col_end) const {
  auto D = [&](Eigen::Index k) { return double_prefix_[k + prefix_offset_]; };
  const long double value = D(row_end - col_start + 1) - D(row_start - col_start + 1) -
                            D(row_end - col_end + 1) + D(row_start - col_end + 1);
  return static_cast<double>(value);
}

bool PatchPreconditioner::update(const std::vector<char>& free, double compliance) {
  std::vector<Patch> patches = find_patches(free);
  if (patches == patches_ && compliance == compliance_) return false;
  std::vector<Patch> old_patches;
  old_patches.swap(patches_);
  patches_.swap(patches);
  const std::vector<bool> old_exact = local_exact_;
  const Eigen::Index n = static_cast<Eigen::Index>(kernel_.size());

  // Reuse the factors of patches that did not change (most of them, from one
  // face or time step to the next); the compliance scales every factor.
  const bool same_compliance = compliance == compliance_;
  std::map<std::pair<Eigen::Index, Eigen::Index>, std::size_t> previous;
  if (same_compliance) {
    for (std::size_t a = 0; a < old_patches.size(); ++a) {
      if (old_exact[a]) previous[{old_patches[a].start, old_patches[a].length}] = a;
    }
  }
  std::vector<Eigen::LLT<Eigen::MatrixXd>> old_local;
  old_local.swap(local_);
  local_.resize(patches_.size());
  local_exact_.assign(patches_.size(), false);
  any_long_ = false;
  for (std::size_t a = 0; a < patches_.size(); ++a) {
    const Patch& patch = patches_[a];
    if (patch.length > max_local_size_) {
      any_long_ = true;
      continue;
    }
    const auto found = previous.find({patch.start, patch.length});
    if (found != previous.end()) {
      local_[a] = std::move(old_local[found->second]);
      local_exact_[a] = true;
      continue;
    }
    IndexList indices(static_cast<std::size_t>(patch.length));
    for (Eigen::Index k = 0; k < patch.length; ++k) indices[k] = (patch.start + k) % n;
    local_[a].compute(compliance * kernel_.dense(indices));
    local_exact_[a] = local_[a].info() == Eigen::Success;
    any_long_ = any_long_ || !local_exact_[a];
  }
  compliance_ = compliance;
  for (std::size_t k = 0; k < fft_multiplier_.size(); ++k) {
    fft_multiplier_[k] = inverse_coefficients_[k] / compliance;
  }

  // Coarse space: one indicator per patch, E_ab = c sum_{i in a, j in b} g(i - j).
  // Entries between patches that did not change are kept, so a face change
  // costs O(changed x patches) block sums. Past max_coarse_size patches the
  // O(patches^2) assembly and O(patches^3) factorisation would outweigh the
  // iterations saved: no coarse space then.
  const Eigen::Index count = static_cast<Eigen::Index>(patches_.size());
  coarse_ok_ = false;
  if (count == 0 || static_cast<std::size_t>(count) > max_coarse_size_) {
    coarse_matrix_.resize(0, 0);
    return true;
  }
  std::map<std::pair<Eigen::Index, Eigen::Index>, Eigen::Index> old_index;
  if (same_compliance && coarse_matrix_.rows() == static_cast<Eigen::Index>(old_patches.size())) {
    for (std::size_t a = 0; a < old_patches.size(); ++a) {
      old_index[{old_patches[a].start, old_patches[a].length}] =
          static_cast<Eigen::Index>(a);
    }
  }
  std::vector<Eigen::Index> previous_row(static_cast<std::size_t>(count), -1);
  for (Eigen::Index a = 0; a < count; ++a) {
    const auto found = old_index.find({patches_[a].start, patches_[a].length});
    if (found != old_index.end()) previous_row[a] = found->second;
  }
  Eigen::MatrixXd coarse(count, count);
  for (Eigen::Index b = 0; b < count; ++b) {
    for (Eigen::Index a = 0; a <= b; ++a) {
      double entry;
      if (previous_row[a] >= 0 && previous_row[b] >= 0) {
        entry = coarse_matrix_(previous_row[a], previous_row[b]);
      } else {
        const Patch& row = patches_[a];
        const Patch& col = patches_[b];
        entry = compliance * block_sum(row.start, row.start + row.length, col.start,
                                       col.start + col.length);
      }
      coarse(a, b) = coarse(b, a) = entry;
    }
  }
  coarse_matrix_.swap(coarse);
  coarse_.compute(coarse_matrix_);
  coarse_ok_ = coarse_.info() == Eigen::Success;
  coarse_rhs_.resize(count);
  return true;
}

void PatchPreconditioner::apply(const Vector& in, Vector& out) {
  const Eigen::Index n = in.size();
  out.setZero(n);
  if (any_long_) {
    scratch_in_.setZero();
    for (std::size_t a = 0; a < patches_.size(); ++a) {
      if (local_exact_[a]) continue;
      const Patch& patch = patches_[a];
      for (Eigen::Index k = 0; k < patch.length; ++k) {
        const Eigen::Index i = (patch.start + k) % n;
        scratch_in_[i] = in[i];
      }
    }
    kernel_.apply_multiplier(fft_multiplier_, scratch_in_.data(), scratch_out_.data());
    for (std::size_t a = 0; a < patches_.size(); ++a) {
      if (local_exact_[a]) continue;
      const Patch& patch = patches_[a];
      for (Eigen::Index k = 0; k < patch.length; ++k) {
        const Eigen::Index i = (patch.start + k) % n;
        out[i] = scratch_out_[i];
      }
    }
  }
  for (std::size_t a = 0; a < patches_.size(); ++a) {
    if (!local_exact_[a]) continue;
    const Patch& patch = patches_[a];
    auto local = local_scratch_.head(patch.length);
    for (Eigen::Index k = 0; k < patch.length; ++k) local[k] = in[(patch.start + k) % n];
    local_[a].solveInPlace(local);
    for (Eigen::Index k = 0; k < patch.length; ++k) out[(patch.start + k) % n] += local[k];
  }
  if (!coarse_ok_) return;
  for (std::size_t a = 0; a < patches_.size(); ++a) {
    const Patch& patch = patches_[a];
    double sum = 0.0;
    for (Eigen::Index k = 0; k < patch.length; ++k) sum += in[(patch.start + k) % n];
    coarse_rhs_[static_cast<Eigen::Index>(a)] = sum;
  }
  const Vector levels = coarse_.solve(coarse_rhs_);
  for (std::size_t a = 0; a < patches_.size(); ++a) {
    const Patch& patch = patches_[a];
    const double level = levels[static_cast<Eigen::Index>(a)];
    for (Eigen::Index k = 0; k < patch.length; ++k) out[(patch.start + k) % n] += level;
  }
}

}  // namespace viscorough
