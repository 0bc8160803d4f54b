#include "viscorough/cluster_preconditioner.hpp"

#include <algorithm>
#include <numeric>
#include <stdexcept>

namespace viscorough {

namespace {

Eigen::Index find_root(std::vector<Eigen::Index>& parent, Eigen::Index run) {
  while (parent[run] != run) {
    parent[run] = parent[parent[run]];  // path halving
    run = parent[run];
  }
  return run;
}

// Calls visit(first, offset, count) for the one or two contiguous pieces of a
// run (two where it wraps past the last column; offset counts from the run's
// start), so that no index needs a modulo.
template <typename Visit>
void for_each_piece(const Run& run, Eigen::Index columns, Eigen::Index offset,
                    Visit visit) {
  const Eigen::Index base = run.row * columns;
  const Eigen::Index head = std::min(run.length, columns - run.start);
  visit(base + run.start, offset, head);
  if (head < run.length) visit(base, offset + head, run.length - head);
}

// The same for every run of a cluster, offsets in the cluster's numbering.
template <typename Visit>
void for_each_piece(const Cluster& cluster, Eigen::Index columns, Visit visit) {
  Eigen::Index offset = 0;
  for (const Run& run : cluster.runs) {
    for_each_piece(run, columns, offset, visit);
    offset += run.length;
  }
}

// Groups of consecutive clusters (in the order of find_clusters: along the
// line) with about equal numbers of elements, at most max_groups of them:
// cluster a goes to group floor(elements before a x max_groups / all elements),
// groups left empty by a large cluster are skipped. Returns the group of each
// cluster, numbered from 0; each cluster its own group if there are no more
// than max_groups.
std::vector<Eigen::Index> group_clusters(const std::vector<Cluster>& clusters,
                                         std::size_t max_groups) {
  std::vector<Eigen::Index> group(clusters.size());
  if (clusters.size() <= max_groups) {
    std::iota(group.begin(), group.end(), Eigen::Index(0));
    return group;
  }
  Eigen::Index elements = 0;
  for (const Cluster& cluster : clusters) elements += cluster.size;
  const Eigen::Index groups = static_cast<Eigen::Index>(max_groups);
  Eigen::Index before = 0, last_key = -1, current = -1;
  for (std::size_t a = 0; a < clusters.size(); ++a) {
    const Eigen::Index key = before * groups / elements;
    if (key != last_key) ++current, last_key = key;
    group[a] = current;
    before += clusters[a].size;
  }
  return group;
}

}  // namespace

std::vector<Cluster> find_clusters(const std::vector<char>& mask, const Grid& grid) {
  const Eigen::Index rows = static_cast<Eigen::Index>(grid.rows());
  const Eigen::Index columns = static_cast<Eigen::Index>(grid.columns());
  std::vector<Run> runs;
  std::vector<Eigen::Index> run_of(mask.size(), -1);
  std::vector<Run> row_runs;
  for (Eigen::Index row = 0; row < rows; ++row) {
    const char* line = mask.data() + row * columns;
    row_runs.clear();
    Eigen::Index column = 0;
    while (column < columns) {
      if (!line[column]) {
        ++column;
        continue;
      }
      Eigen::Index end = column;
      while (end < columns && line[end]) ++end;
      row_runs.push_back({row, column, end - column});
      column = end;
    }
    // A run through the last column continues at column 0: one run, not two.
    if (row_runs.size() >= 2 && row_runs.front().start == 0 &&
        row_runs.back().start + row_runs.back().length == columns) {
      row_runs.back().length += row_runs.front().length;
      row_runs.erase(row_runs.begin());
    }
    for (const Run& run : row_runs) {
      const Eigen::Index index = static_cast<Eigen::Index>(runs.size());
      for_each_piece(run, columns, 0, [&](Eigen::Index first, Eigen::Index, Eigen::Index count) {
        std::fill_n(run_of.begin() + first, count, index);
      });
      runs.push_back(run);
    }
  }
  // Runs touching across neighbouring rows (and across the last row to the
  // first) belong to one cluster.
  std::vector<Eigen::Index> parent(runs.size());
  std::iota(parent.begin(), parent.end(), Eigen::Index(0));
  if (rows > 1) {
    for (Eigen::Index row = 0; row < rows; ++row) {
      const Eigen::Index below = ((row + 1) % rows) * columns;
      for (Eigen::Index column = 0; column < columns; ++column) {
        const Eigen::Index here = run_of[row * columns + column];
        const Eigen::Index there = run_of[below + column];
        if (here < 0 || there < 0) continue;
        const Eigen::Index a = find_root(parent, here), b = find_root(parent, there);
        if (a != b) parent[std::max(a, b)] = std::min(a, b);
      }
    }
  }
  std::vector<Cluster> clusters;
  std::vector<Eigen::Index> cluster_of(runs.size(), -1);
  for (std::size_t index = 0; index < runs.size(); ++index) {
    const Eigen::Index root = find_root(parent, static_cast<Eigen::Index>(index));
    if (cluster_of[root] < 0) {
      cluster_of[root] = static_cast<Eigen::Index>(clusters.size());
      clusters.emplace_back();
    }
    Cluster& cluster = clusters[cluster_of[root]];
    cluster.runs.push_back(runs[index]);
    cluster.size += runs[index].length;
  }
  return clusters;
}

ClusterPreconditioner::ClusterPreconditioner(const Kernel& kernel)
    : ClusterPreconditioner(
          kernel, kernel.grid().rank() == 1 ? kLineMaxLocalSize : kSurfaceMaxLocalSize,
          kernel.grid().rank() == 1 ? kLineMaxCoarseSize : kSurfaceMaxCoarseSize) {}

ClusterPreconditioner::ClusterPreconditioner(const Kernel& kernel,
                                             Eigen::Index max_local_size,
                                             std::size_t max_coarse_size,
                                             double max_aggregated_face_change)
    : kernel_(kernel),
      max_local_size_(max_local_size),
      max_coarse_size_(max_coarse_size),
      max_aggregated_face_change_(max_aggregated_face_change),
      rows_(static_cast<Eigen::Index>(kernel.grid().rows())),
      columns_(static_cast<Eigen::Index>(kernel.grid().columns())) {
  const Eigen::Index n = static_cast<Eigen::Index>(kernel.size());
  inverse_coefficients_ = kernel.inverse_coefficients();
  fft_multiplier_ = inverse_coefficients_;
  fft_only_ = max_local_size_ <= 0 && max_coarse_size_ == 0;
  // The FFT inverse kernel alone needs neither the block-sum tables (16 bytes
  // x 4 N: 270 MB at 2048^2), the Toeplitz factor nor the levels' scratch
  // fields (40 bytes x N).
  if (fft_only_) return;
  scratch_in_ = Vector::Zero(n);
  scratch_out_ = Vector::Zero(n);
  local_scratch_ = Vector::Zero(n);
  coarse_response_ = Vector::Zero(n);
  level_field_ = Vector::Zero(n);
  // Block sums of two runs need column differences in (-2 columns, 2 columns):
  // per row offset, tabulate the double prefix sum of the influence
  // coefficients along the columns there, in long double because the block
  // sums are small differences of large prefix values. block_sum() reads D at
  // (difference + 1) in [-2 columns + 2, 2 columns + 1]; the offset and span
  // leave a few entries spare at each end of that range.
  prefix_offset_ = 2 * columns_ + 4;
  const Eigen::Index span = 4 * columns_ + 10;
  const Vector& influence = kernel.influence();
  std::vector<long double> single(static_cast<std::size_t>(span + 1));
  double_prefix_.resize(static_cast<std::size_t>(rows_));
  for (Eigen::Index row = 0; row < rows_; ++row) {
    std::vector<long double>& prefix = double_prefix_[row];
    prefix.assign(static_cast<std::size_t>(span + 1), 0.0L);
    single[0] = 0.0L;
    for (Eigen::Index k = 1; k <= span; ++k) {
      const Eigen::Index d = k - 1 - prefix_offset_;
      const Eigen::Index wrapped = ((d % columns_) + columns_) % columns_;
      single[k] = single[k - 1] + influence[row * columns_ + wrapped];
    }
    for (Eigen::Index k = 1; k <= span; ++k) prefix[k] = prefix[k - 1] + single[k - 1];
  }
  // The matrix of a run of length L is the leading L x L block of one
  // Toeplitz matrix (the kernel along a row), and the Cholesky factor of a
  // leading block is the leading block of the factor: one factor of order
  // max_local_size serves every run, and a face change that only moves runs
  // costs no factorisation at all.
  Eigen::Index order = std::min(std::max<Eigen::Index>(max_local_size_, 0), columns_);
  while (order > 0) {
    IndexList first(static_cast<std::size_t>(order));
    std::iota(first.begin(), first.end(), Eigen::Index(0));
    const Eigen::LLT<Eigen::MatrixXd> factor(kernel.dense(first));
    if (factor.info() == Eigen::Success) {
      toeplitz_lower_ = factor.matrixL();
      break;
    }
    order /= 2;  // not positive definite at this order (round-off): a smaller block
  }
  factor_order_ = order;
}

// sum_{i in to} sum_{j in from} g(row offset, i - j) along the columns, with
// sum_j g(i - j) = C(i - j0 + 1) - C(i - j1 + 1) and
// sum_i C(i + c) = D(i1 + c) - D(i0 + c).
double ClusterPreconditioner::block_sum(const Run& to, const Run& from) const {
  if (double_prefix_.empty()) {
    throw std::logic_error("block_sum: the FFT-only preconditioner has no block-sum tables");
  }
  const Eigen::Index row = ((to.row - from.row) % rows_ + rows_) % rows_;
  const std::vector<long double>& prefix = double_prefix_[row];
  auto D = [&](Eigen::Index k) { return prefix[k + prefix_offset_]; };
  const Eigen::Index row_start = to.start, row_end = to.start + to.length;
  const Eigen::Index col_start = from.start, col_end = from.start + from.length;
  const long double value = D(row_end - col_start + 1) - D(row_start - col_start + 1) -
                            D(row_end - col_end + 1) + D(row_start - col_end + 1);
  return static_cast<double>(value);
}

IndexList ClusterPreconditioner::indices(const Cluster& cluster) const {
  IndexList list(static_cast<std::size_t>(cluster.size));
  for_each_piece(cluster, columns_,
                 [&](Eigen::Index first, Eigen::Index offset, Eigen::Index count) {
                   std::iota(list.begin() + offset, list.begin() + offset + count, first);
                 });
  return list;
}

void ClusterPreconditioner::update(const std::vector<char>& free, double compliance) {
  if (fft_only_) {
    if (compliance == compliance_ && free == fft_free_) return;
    ++rebuilds_;
    fft_free_ = free;
    compliance_ = compliance;
    for (std::size_t k = 0; k < fft_multiplier_.size(); ++k) {
      fft_multiplier_[k] = inverse_coefficients_[k] / compliance;
    }
    return;
  }
  std::vector<Cluster> clusters = find_clusters(free, kernel_.grid());
  if (clusters == clusters_ && compliance == compliance_) return;
  ++rebuilds_;
  // The share of the free set that changed since the last rebuild (1 at the
  // first), for the aggregated coarse space.
  std::size_t changed = 0, free_count = 0;
  previous_free_.resize(free.size(), 0);
  for (std::size_t i = 0; i < free.size(); ++i) {
    changed += (free[i] != 0) != (previous_free_[i] != 0);
    free_count += free[i] != 0;
  }
  previous_free_ = free;
  face_change_ = free_count > 0
                     ? static_cast<double>(changed) / static_cast<double>(free_count)
                     : 1.0;
  clusters_.swap(clusters);
  const bool same_compliance = compliance == compliance_;
  compliance_ = compliance;
  for (std::size_t k = 0; k < fft_multiplier_.size(); ++k) {
    fft_multiplier_[k] = inverse_coefficients_[k] / compliance;
  }
  factor_clusters();
  update_coarse_space(same_compliance);
}

void ClusterPreconditioner::factor_clusters() {
  // Factors of clusters with several runs, kept while the cluster stays as it
  // is (the factor is of [G], so the compliance does not enter it).
  std::map<std::vector<Run>, Eigen::MatrixXd> factors;
  local_solve_.assign(clusters_.size(), LocalSolve::fft);
  own_factor_.assign(clusters_.size(), nullptr);
  any_fft_ = false;
  for (std::size_t a = 0; a < clusters_.size(); ++a) {
    const Cluster& cluster = clusters_[a];
    if (cluster.runs.size() == 1 && cluster.size <= factor_order_) {
      local_solve_[a] = LocalSolve::shared_factor;
      continue;
    }
    if (cluster.runs.size() > 1 && cluster.size <= max_local_size_) {
      auto cached = factor_cache_.find(cluster.runs);
      if (cached != factor_cache_.end()) {
        factors.insert(factor_cache_.extract(cached));
      } else {
        const Eigen::LLT<Eigen::MatrixXd> factor(kernel_.dense(indices(cluster)));
        if (factor.info() == Eigen::Success) factors[cluster.runs] = factor.matrixL();
      }
      if (factors.count(cluster.runs) > 0) {
        local_solve_[a] = LocalSolve::own_factor;
        own_factor_[a] = &factors[cluster.runs];  // map nodes stay put in the swap
        continue;
      }
    }
    any_fft_ = true;
  }
  factor_cache_.swap(factors);
}

void ClusterPreconditioner::update_coarse_space(bool same_compliance) {
  // Coarse space: one indicator per group of clusters, E_AB = c sum_{i in A,
  // j in B} g(i - j); each cluster its own group up to max_coarse_size
  // clusters, beyond that groups of consecutive clusters (group_clusters), so
  // that E stays at most max_coarse_size^2. Entries between groups that did
  // not change are kept, so a face change costs O(changed x runs) block sums.
  // The groups are used only on a face that moved by at most
  // max_aggregated_face_change since the last rebuild: on a face still far
  // from the solution (a cold start, where a proportioning step lets in every
  // interpenetrating point) the balanced step solves the groups' levels
  // exactly as if the whole face carried load, and the projected step then
  // takes the face from 42000 points to 130 and back, then to none and round
  // again (a cold solve at N = 2^16 with groups while above 1024 patches had a
  // residual of 1.9 after 200 iterations; with the gate it takes 50).
  coarse_ok_ = false;
  coarse_supports_.clear();
  if (clusters_.empty() || max_coarse_size_ == 0 ||
      (clusters_.size() > max_coarse_size_ &&
       face_change_ > max_aggregated_face_change_)) {
    coarse_matrix_.resize(0, 0);
    factored_supports_.clear();
    return;
  }
  const std::vector<Eigen::Index> group = group_clusters(clusters_, max_coarse_size_);
  const Eigen::Index count = group.back() + 1;
  coarse_supports_.resize(static_cast<std::size_t>(count));
  for (std::size_t a = 0; a < clusters_.size(); ++a) {
    std::vector<Run>& support = coarse_supports_[static_cast<std::size_t>(group[a])];
    support.insert(support.end(), clusters_[a].runs.begin(), clusters_[a].runs.end());
  }
  // The coarse matrix is refactored at every change of the clusters: the
  // balanced form needs E = Z' K Z of the current clusters (Q K is then a
  // projection). Keeping an older factor while the clusters moved by an eighth
  // of their size, as the additive form did, took the first cycle of the base
  // case from 7.3 to 8.9 iterations per step (N = 4096; N = 16384: 8.5 to
  // 11.4, 376 to 435 ms) and the steady step from 115 to 129 us.
  std::map<std::vector<Run>, Eigen::Index> old_index;
  if (same_compliance &&
      coarse_matrix_.rows() == static_cast<Eigen::Index>(factored_supports_.size())) {
    for (std::size_t a = 0; a < factored_supports_.size(); ++a) {
      old_index[factored_supports_[a]] = static_cast<Eigen::Index>(a);
    }
  }
  std::vector<Eigen::Index> previous_row(static_cast<std::size_t>(count), -1);
  for (Eigen::Index a = 0; a < count; ++a) {
    const auto found = old_index.find(coarse_supports_[a]);
    if (found != old_index.end()) previous_row[a] = found->second;
  }
  Eigen::MatrixXd coarse(count, count);
  for (Eigen::Index b = 0; b < count; ++b) {
    for (Eigen::Index a = 0; a <= b; ++a) {
      double entry;
      if (previous_row[a] >= 0 && previous_row[b] >= 0) {
        entry = coarse_matrix_(previous_row[a], previous_row[b]);
      } else {
        double sum = 0.0;
        for (const Run& to : coarse_supports_[a]) {
          for (const Run& from : coarse_supports_[b]) sum += block_sum(to, from);
        }
        entry = compliance_ * sum;
      }
      coarse(a, b) = coarse(b, a) = entry;
    }
  }
  coarse_matrix_.swap(coarse);
  coarse_.compute(coarse_matrix_);
  coarse_ok_ = coarse_.info() == Eigen::Success;
  factored_supports_ = coarse_supports_;
  coarse_rhs_.resize(count);
}

void ClusterPreconditioner::apply(const Vector& in, Vector& out) {
  const Eigen::Index n = in.size();
  if (fft_only_) {
    out.resize(n);
    kernel_.apply_multiplier(fft_multiplier_, in.data(), out.data());
    for (Eigen::Index i = 0; i < n; ++i) {
      out[i] = fft_free_[i] ? out[i] : 0.0;
    }
    return;
  }
  if (!coarse_ok_) {
    apply_local(in, out);
    return;
  }
  // Balanced: M = Q + (I - Q K) M_loc (I - K Q), Q = Z E^-1 Z' (Mandel's balancing
  // Neumann-Neumann form; Tang, Nabben, Vuik & Erlangga, J. Sci. Comput. 39, 2009,
  // doi:10.1007/s10915-009-9272-6). The local solves see a residual with no
  // coarse part, and the coarse correction is made after them, instead of the
  // additive M_loc + Q, in which the two levels act on the same cluster levels.
  // On the base case (N = 4096, a face of 802 points in 120 clusters) kappa(M K)
  // fell from 20.9 to 1.7, the first cycle from 25.7 to 8.9 iterations per step
  // and a cold solve from 49 to 27; the price is two FFT pairs per application.
  coarse_levels(in, levels_);
  spread_levels(levels_, level_field_);
  kernel_.apply(level_field_, coarse_response_);
  balanced_in_ = in - compliance_ * coarse_response_;
  apply_local(balanced_in_, out);
  kernel_.apply(out, coarse_response_);
  balanced_in_ = in - compliance_ * coarse_response_;
  coarse_levels(balanced_in_, levels_);
  add_levels(levels_, out);
}

void ClusterPreconditioner::coarse_levels(const Vector& in, Vector& levels) {
  for (std::size_t a = 0; a < coarse_supports_.size(); ++a) {
    double sum = 0.0;
    for (const Run& run : coarse_supports_[a]) {
      for_each_piece(run, columns_, 0,
                     [&](Eigen::Index first, Eigen::Index, Eigen::Index count) {
                       sum += in.segment(first, count).sum();
                     });
    }
    coarse_rhs_[static_cast<Eigen::Index>(a)] = sum;
  }
  levels = coarse_.solve(coarse_rhs_);
}

void ClusterPreconditioner::spread_levels(const Vector& levels, Vector& field) {
  field.setZero(kernel_.size());
  add_levels(levels, field);
}

void ClusterPreconditioner::add_levels(const Vector& levels, Vector& out) const {
  for (std::size_t a = 0; a < coarse_supports_.size(); ++a) {
    const double level = levels[static_cast<Eigen::Index>(a)];
    for (const Run& run : coarse_supports_[a]) {
      for_each_piece(run, columns_, 0,
                     [&](Eigen::Index first, Eigen::Index, Eigen::Index count) {
                       out.segment(first, count).array() += level;
                     });
    }
  }
}

void ClusterPreconditioner::apply_local(const Vector& in, Vector& out) {
  const Eigen::Index n = in.size();
  out.setZero(n);
  if (any_fft_) {
    scratch_in_.setZero();
    for (std::size_t a = 0; a < clusters_.size(); ++a) {
      if (local_solve_[a] != LocalSolve::fft) continue;
      for_each_piece(clusters_[a], columns_,
                     [&](Eigen::Index first, Eigen::Index, Eigen::Index count) {
                       scratch_in_.segment(first, count) = in.segment(first, count);
                     });
    }
    kernel_.apply_multiplier(fft_multiplier_, scratch_in_.data(), scratch_out_.data());
    for (std::size_t a = 0; a < clusters_.size(); ++a) {
      if (local_solve_[a] != LocalSolve::fft) continue;
      for_each_piece(clusters_[a], columns_,
                     [&](Eigen::Index first, Eigen::Index, Eigen::Index count) {
                       out.segment(first, count) = scratch_out_.segment(first, count);
                     });
    }
  }
  const double inverse_compliance = 1.0 / compliance_;
  for (std::size_t a = 0; a < clusters_.size(); ++a) {
    if (local_solve_[a] == LocalSolve::fft) continue;
    const Cluster& cluster = clusters_[a];
    auto local = local_scratch_.head(cluster.size);
    for_each_piece(cluster, columns_,
                   [&](Eigen::Index first, Eigen::Index offset, Eigen::Index count) {
                     local.segment(offset, count) = in.segment(first, count);
                   });
    const Eigen::Ref<const Eigen::MatrixXd> factor =
        local_solve_[a] == LocalSolve::shared_factor
            ? Eigen::Ref<const Eigen::MatrixXd>(
                  toeplitz_lower_.topLeftCorner(cluster.size, cluster.size))
            : Eigen::Ref<const Eigen::MatrixXd>(*own_factor_[a]);
    factor.triangularView<Eigen::Lower>().solveInPlace(local);
    factor.transpose().triangularView<Eigen::Upper>().solveInPlace(local);
    for_each_piece(cluster, columns_,
                   [&](Eigen::Index first, Eigen::Index offset, Eigen::Index count) {
                     out.segment(first, count) += inverse_compliance * local.segment(offset, count);
                   });
  }
}

}  // namespace viscorough
