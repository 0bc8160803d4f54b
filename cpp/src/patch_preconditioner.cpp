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
  // block_sum() reads D at (difference + 1) in [-2N + 2, 2N + 1]; the offset
  // and span leave a few entries spare at each end of that range.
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
  // On the uniform periodic grid the matrix of a patch of length L is the
  // leading L x L block of one Toeplitz matrix, and the Cholesky factor of a
  // leading block is the leading block of the factor: one factor of order
  // max_local_size serves every patch, and a face change costs no
  // factorisation at all.
  Eigen::Index order = std::min(std::max<Eigen::Index>(max_local_size_, 0), n);
  while (order > 0) {
    IndexList indices(static_cast<std::size_t>(order));
    for (Eigen::Index k = 0; k < order; ++k) indices[k] = k;
    const Eigen::LLT<Eigen::MatrixXd> factor(kernel.dense(indices));
    if (factor.info() == Eigen::Success) {
      toeplitz_lower_ = factor.matrixL();
      break;
    }
    order /= 2;  // not positive definite at this order (round-off): a smaller block
  }
  factor_order_ = order;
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

void PatchPreconditioner::update(const std::vector<char>& free, double compliance) {
  std::vector<Patch> patches = find_patches(free);
  if (patches == patches_ && compliance == compliance_) return;
  ++rebuilds_;
  patches_.swap(patches);
  const bool same_compliance = compliance == compliance_;
  any_long_ = false;
  for (const Patch& patch : patches_) any_long_ = any_long_ || patch.length > factor_order_;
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
  // Where the patches only moved their ends by a few points since the coarse
  // matrix was factored, keep that factor: E_old is still symmetric positive
  // definite, so M stays a valid preconditioner, and refactoring it (count^3/3)
  // at every face change cost more than the iterations it saves.
  if (coarse_ok_ && same_compliance &&
      factored_patches_.size() == patches_.size()) {
    bool close = true;
    for (std::size_t a = 0; a < patches_.size() && close; ++a) {
      const Patch& now = patches_[a];
      const Patch& then = factored_patches_[a];
      // An eighth of the patch (at least 2 points): a small move next to the
      // patch's own size, so E_old stays close to E. Keeping the factor under
      // this rule took a steady step at N = 4096 from 0.258 to 0.238 ms.
      const Eigen::Index slack = std::max<Eigen::Index>(2, then.length / 8);
      close = std::abs(now.start - then.start) <= slack &&
              std::abs(now.length - then.length) <= slack;
    }
    if (close) return;
  }
  coarse_ok_ = false;
  if (count == 0 || static_cast<std::size_t>(count) > max_coarse_size_) {
    coarse_matrix_.resize(0, 0);
    factored_patches_.clear();
    return;
  }
  std::map<std::pair<Eigen::Index, Eigen::Index>, Eigen::Index> old_index;
  if (same_compliance &&
      coarse_matrix_.rows() == static_cast<Eigen::Index>(factored_patches_.size())) {
    for (std::size_t a = 0; a < factored_patches_.size(); ++a) {
      old_index[{factored_patches_[a].start, factored_patches_[a].length}] =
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
  factored_patches_ = patches_;
  coarse_rhs_.resize(count);
}

namespace {

// Calls visit(first, offset, count) for the one or two contiguous runs of a
// patch (two where it wraps past N; offset is the run's place in the patch),
// so that no index needs a modulo.
template <typename Visit>
void for_each_run(const Patch& patch, Eigen::Index n, Visit visit) {
  const Eigen::Index head = std::min(patch.length, n - patch.start);
  visit(patch.start, Eigen::Index(0), head);
  if (head < patch.length) visit(Eigen::Index(0), head, patch.length - head);
}

}  // namespace

void PatchPreconditioner::apply(const Vector& in, Vector& out) {
  const Eigen::Index n = in.size();
  out.setZero(n);
  if (any_long_) {
    scratch_in_.setZero();
    for (const Patch& patch : patches_) {
      if (patch.length <= factor_order_) continue;
      for_each_run(patch, n, [&](Eigen::Index first, Eigen::Index, Eigen::Index count) {
        scratch_in_.segment(first, count) = in.segment(first, count);
      });
    }
    kernel_.apply_multiplier(fft_multiplier_, scratch_in_.data(), scratch_out_.data());
    for (const Patch& patch : patches_) {
      if (patch.length <= factor_order_) continue;
      for_each_run(patch, n, [&](Eigen::Index first, Eigen::Index, Eigen::Index count) {
        out.segment(first, count) = scratch_out_.segment(first, count);
      });
    }
  }
  const double inverse_compliance = 1.0 / compliance_;
  for (const Patch& patch : patches_) {
    if (patch.length > factor_order_) continue;
    auto local = local_scratch_.head(patch.length);
    for_each_run(patch, n, [&](Eigen::Index first, Eigen::Index offset, Eigen::Index count) {
      local.segment(offset, count) = in.segment(first, count);
    });
    const auto factor = toeplitz_lower_.topLeftCorner(patch.length, patch.length);
    factor.triangularView<Eigen::Lower>().solveInPlace(local);
    factor.transpose().triangularView<Eigen::Upper>().solveInPlace(local);
    for_each_run(patch, n, [&](Eigen::Index first, Eigen::Index offset, Eigen::Index count) {
      out.segment(first, count) += inverse_compliance * local.segment(offset, count);
    });
  }
  if (!coarse_ok_) return;
  for (std::size_t a = 0; a < patches_.size(); ++a) {
    double sum = 0.0;
    for_each_run(patches_[a], n, [&](Eigen::Index first, Eigen::Index, Eigen::Index count) {
      sum += in.segment(first, count).sum();
    });
    coarse_rhs_[static_cast<Eigen::Index>(a)] = sum;
  }
  const Vector levels = coarse_.solve(coarse_rhs_);
  for (std::size_t a = 0; a < patches_.size(); ++a) {
    const double level = levels[static_cast<Eigen::Index>(a)];
    for_each_run(patches_[a], n, [&](Eigen::Index first, Eigen::Index, Eigen::Index count) {
      out.segment(first, count).array() += level;
    });
  }
}

}  // namespace viscorough
