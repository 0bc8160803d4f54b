// Standalone benchmark of the viscorough core (issues 4 and 12, "Benchmarks").
//
// Times, at N in {4096, 16384, 65536} (--quick: 4096 and 16384, fewer
// repetitions): an FFT pair (Kernel::apply), one CG iteration, a cold elastic
// solve, a warm viscoelastic step inside a steady-state cycle, the history
// update at step 10 and at step 10^4 (and the full sum of paper Eq. 14 for
// contrast), the dense active-set solve (N <= 4096) and the paper's base case
// to steady state; on n x n surfaces, n in {256, 512, 1024} (--quick: 256 and
// 512), an FFT pair, one CG iteration and a cold elastic solve (DESIGN.md
// section 10). Google Benchmark reports medians over repetitions; a
// summary table with iterations per step and the derived ratios
// follows. Any --benchmark_* flag is passed on (e.g. --benchmark_filter=fft).
// Times are process CPU times (the code is single-threaded and the machine may
// be shared); Google Benchmark's table shows the wall time beside them.
//
// The problem is the paper's base case (DESIGN.md section 7): E0 = 1e6 Pa,
// E_inf = 1e7 Pa, tau = 0.1 s, nu = 0.5; s~(t~) = 0.35 - 0.035 sin(6.8 t~);
// a self-affine profile with h_rms = 4.5 um, m2 = 4.5e-4, H = 0.6, N0 = 4 and
// 128 scales (section 6), sampled on N points. Surfaces: the same h_rms, m2 (of
// the full gradient) and H, N0 = 4, 8 points per shortest wavelength, so the
// band |k| = 4 .. n/8 widens with the grid (section 10).

#include <benchmark/benchmark.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <complex>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "viscorough/contact_solver.hpp"
#include "viscorough/fft_plan.hpp"
#include "viscorough/history.hpp"
#include "viscorough/kernel.hpp"
#include "viscorough/material.hpp"
#include "viscorough/stepper.hpp"

namespace {

using viscorough::Control;
using viscorough::Vector;

// ---- The paper's base case ---------------------------------------------------
constexpr double kRubberyModulus = 1e6;  // E0 (Pa)
constexpr double kGlassyModulus = 1e7;   // E_inf (Pa)
constexpr double kRelaxationTime = 0.1;  // tau (s)
constexpr double kPoissonRatio = 0.5;
constexpr double kHeightRms = 4.5e-6;      // h_rms (m)
constexpr double kSlopeVariance = 4.5e-4;  // m2
constexpr double kHurst = 0.6;
constexpr int kRolloff = 4;              // N0: longest wavelength lambda / N0
constexpr int kScales = 128;             // shortest wavelength lambda / (N0 * 128)
constexpr double kMeanGap = 0.35;        // s~0
constexpr double kGapAmplitude = 0.035;  // Delta s~ = 0.1 s~0
constexpr double kOmega = 6.8;           // Omega = omega tau
constexpr int kStepsPerCycle = 64;
constexpr double kTolerance = 1e-10;
// The base case to steady state: 32 steps per cycle and steady_tol 1e-3 keep W~
// within 0.3 % of its converged value (Delta t study in bench/README.md).
constexpr int kSteadyStepsPerCycle = 32;
constexpr double kSteadyTolerance = 1e-3;
constexpr int kMaxCycles = 50;
constexpr std::uint64_t kSeed = 1;
// Surfaces: 8 points per shortest wavelength, as self_affine_surface's default.
constexpr std::size_t kSurfacePointsPerMinWavelength = 8;

constexpr double kPi = 3.14159265358979323846;

struct RoughProfile {
  Vector heights;  // h(x_i), x_i = i a (m), zero mean
  double length;   // lambda (m)
};

// splitmix64 (Steele, Lea & Flood 2014): tiny, and the same stream is easy to
// reproduce in bench/compare.py, so both programs solve the same profile.
double next_uniform(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  z ^= z >> 31;
  return static_cast<double>(z >> 11) * 0x1.0p-53;  // [0, 1)
}

// DESIGN.md section 6 (paper Eqs. 8-11): h(x) = sum_{k=N0}^{N0 N} A_k cos(k q x
// + phi_k), A_k = c k^-(H + 1/2), phi_k uniform in [-pi, pi); c from
// h_rms^2 = sum A_k^2 / 2 and q = 2 pi / lambda from m2 = sum A_k^2 (k q)^2 / 2.
// Synthesised by one inverse real FFT (X_k = A_k e^{i phi_k} / 2).
RoughProfile self_affine_profile(std::size_t points) {
  const int lowest = kRolloff, highest = kRolloff * kScales;
  double power_sum = 0.0, slope_sum = 0.0;
  for (int k = lowest; k <= highest; ++k) {
    power_sum += std::pow(k, -(2.0 * kHurst + 1.0));
    slope_sum += std::pow(k, 1.0 - 2.0 * kHurst);
  }
  const double scale = std::sqrt(2.0 * kHeightRms * kHeightRms / power_sum);
  const double wavenumber =
      std::sqrt(2.0 * kSlopeVariance / (scale * scale * slope_sum));

  viscorough::FftPlan plan(points);
  std::complex<double>* spectrum = plan.spectrum_buffer();
  std::fill(spectrum, spectrum + plan.modes(), std::complex<double>(0.0, 0.0));
  std::uint64_t state = kSeed;
  for (int k = lowest; k <= highest; ++k) {
    const double phase = -kPi + 2.0 * kPi * next_uniform(state);
    spectrum[k] = std::polar(0.5 * scale * std::pow(k, -(kHurst + 0.5)), phase);
  }
  plan.backward();
  RoughProfile profile{Vector(static_cast<Eigen::Index>(points)),
                       2.0 * kPi / wavenumber};
  std::copy(plan.real_buffer(), plan.real_buffer() + points, profile.heights.data());
  profile.heights.array() -= profile.heights.mean();
  return profile;
}

// One generated grid per size, made on first use and kept.
template <typename Rough, typename Make>
const Rough& cached(std::map<std::size_t, Rough>& cache, std::size_t size, Make make) {
  auto found = cache.find(size);
  if (found == cache.end()) found = cache.emplace(size, make(size)).first;
  return found->second;
}

const RoughProfile& profile_for(std::size_t points) {
  static std::map<std::size_t, RoughProfile> cache;
  return cached(cache, points, self_affine_profile);
}

struct RoughSurface {
  Vector heights;    // h(x_i, y_j) at (i a, j a), entry i n + j (C order), zero mean
  double length;     // lambda (m): the cell is lambda x lambda
  std::size_t side;  // n
  viscorough::Grid grid() const {
    return viscorough::Grid::surface(side, side, length, length);
  }
};

// DESIGN.md section 10, as python/viscorough/self_affine_surface.py with
// deterministic amplitudes: over one wavevector k of each pair (k, -k) with
// N0 <= |k| <= n / 8 (integers, times 2 pi / lambda), h = sum 2 |h_k| cos(q k . x +
// phi_k), |h_k| = h_rms sqrt(|k|^-2(H+1) / (2 S0)), S0 = sum |k|^-2(H+1), so that
// the rms is h_rms; m2 = <|grad h|^2> = h_rms^2 q^2 S2 / S0 with S2 = sum |k|^-2H
// fixes q = 2 pi / lambda. Phases uniform in [-pi, pi) from the splitmix64
// stream in Python's order (k_y outer, k_x inner): the Python surface has
// numpy's phases, so the two differ in their phases only. Synthesised by one
// inverse real 2D FFT.
RoughSurface self_affine_surface(std::size_t side) {
  const int lowest = kRolloff;
  const int highest = static_cast<int>(side / kSurfacePointsPerMinWavelength);
  struct Mode {
    int kx, ky;
    double magnitude;  // |k|
  };
  std::vector<Mode> modes;
  double power_sum = 0.0, slope_sum = 0.0;
  for (int ky = 0; ky <= highest; ++ky) {
    for (int kx = -highest; kx <= highest; ++kx) {
      const int squared = kx * kx + ky * ky;  // integers: the band's edges are exact
      if (squared < lowest * lowest || squared > highest * highest) continue;
      if (ky == 0 && kx <= 0) continue;  // the other member of a pair on the axis
      const double magnitude = std::sqrt(static_cast<double>(squared));
      modes.push_back({kx, ky, magnitude});
      power_sum += std::pow(magnitude, -2.0 * (kHurst + 1.0));
      slope_sum += std::pow(magnitude, -2.0 * kHurst);
    }
  }
  const double length =
      2.0 * kPi * kHeightRms * std::sqrt(slope_sum / (kSlopeVariance * power_sum));

  viscorough::FftPlan plan(std::vector<std::size_t>{side, side});
  std::complex<double>* spectrum = plan.spectrum_buffer();
  std::fill(spectrum, spectrum + plan.modes(), std::complex<double>(0.0, 0.0));
  const std::size_t columns = side / 2 + 1;
  // FFT row of k_x (|k_x| <= n / 8, so one period brings it into [0, n)).
  const auto row = [side](int k) {
    return static_cast<std::size_t>(k < 0 ? k + static_cast<int>(side) : k);
  };
  std::uint64_t state = kSeed;
  for (const Mode& mode : modes) {
    const double phase = -kPi + 2.0 * kPi * next_uniform(state);
    const std::complex<double> value = std::polar(
        kHeightRms * std::sqrt(std::pow(mode.magnitude, -2.0 * (kHurst + 1.0)) /
                               (2.0 * power_sum)),
        phase);
    const auto ky = static_cast<std::size_t>(mode.ky);
    spectrum[row(mode.kx) * columns + ky] = value;
    // Column k_y = 0 holds both k_x and -k_x: the c2r implies no conjugate there.
    if (mode.ky == 0) spectrum[row(-mode.kx) * columns] = std::conj(value);
  }
  plan.backward();
  RoughSurface surface{Vector(static_cast<Eigen::Index>(side * side)), length, side};
  std::copy(plan.real_buffer(), plan.real_buffer() + side * side,
            surface.heights.data());
  surface.heights.array() -= surface.heights.mean();
  return surface;
}

const RoughSurface& surface_for(std::size_t side) {
  static std::map<std::size_t, RoughSurface> cache;
  return cached(cache, side, self_affine_surface);
}

viscorough::Material base_material() {
  return viscorough::standard_linear_solid(kRubberyModulus, kGlassyModulus,
                                           kRelaxationTime, kPoissonRatio);
}

// A solid of `terms` Prony terms with the base solid's E0 and E_inf: creep
// times log-spaced over the four decades up to tau, equal coefficients (issue
// 14's many-terms benchmark; terms = 1 is the base solid). The slowest time is
// the base solid's, so the cycles reach their steady state as fast.
viscorough::Material many_terms_material(int terms) {
  if (terms == 1) return base_material();
  viscorough::Material material = base_material();
  const double total = 1.0 / kRubberyModulus - 1.0 / kGlassyModulus;
  material.creep_coefficients.assign(static_cast<std::size_t>(terms), total / terms);
  material.times.resize(static_cast<std::size_t>(terms));
  for (int m = 0; m < terms; ++m) {
    material.times[m] = kRelaxationTime * std::pow(10.0, -4.0 + 4.0 * m / (terms - 1));
  }
  return material;
}

double cycle_period() { return 2.0 * kPi * kRelaxationTime / kOmega; }

// The many-terms rows: the paper's grid, M = 1, 10 and 40 (issue 14).
constexpr std::size_t kManyTermsPoints = 16384;
constexpr int kManyTerms[] = {1, 10, 40};

// Paper Eq. 12 in SI units: s(t) = h_rms (s~0 - Delta s~ sin(Omega t / tau)).
double prescribed_gap(double time) {
  return kHeightRms *
         (kMeanGap - kGapAmplitude * std::sin(kOmega * time / kRelaxationTime));
}

// ds/dt of paper Eq. 12 (m/s).
double prescribed_gap_rate(double time) {
  return -kHeightRms * kGapAmplitude * (kOmega / kRelaxationTime) *
         std::cos(kOmega * time / kRelaxationTime);
}

// The base case stepped cycle after cycle from the virgin (or relaxed) body;
// keeps the work W = -integral of P ds/dt dt of the cycle (trapezoid rule in
// time with the exact rate, as Result.dissipated_work()).
class CycleRunner {
 public:
  /// previous_cycle_warm_start: simulate()'s default on a periodic grid.
  CycleRunner(std::size_t points, int steps_per_cycle,
              viscorough::StepperOptions options, bool previous_cycle_warm_start = true,
              viscorough::Start start = viscorough::Start::virgin,
              const viscorough::Material& material = base_material())
      : stepper_(profile_for(points).heights, profile_for(points).length, material,
                 with_period(std::move(options),
                             previous_cycle_warm_start ? steps_per_cycle : 0)),
        steps_per_cycle_(steps_per_cycle),
        time_step_(cycle_period() / steps_per_cycle) {
    stepper_.reset(start, Control::separation, prescribed_gap(0.0));
    const viscorough::StepRecord first =
        stepper_.step(0.0, Control::separation, prescribed_gap(0.0));
    previous_power_ = -first.load * prescribed_gap_rate(0.0);
  }

  viscorough::StepRecord advance() {
    ++step_index_;
    const double time = time_step_ * static_cast<double>(step_index_);
    const viscorough::StepRecord record =
        stepper_.step(time, Control::separation, prescribed_gap(time));
    const double power = -record.load * prescribed_gap_rate(time);
    work_ += 0.5 * (power + previous_power_) * time_step_;
    previous_power_ = power;
    iterations_ += record.iterations;
    return record;
  }

  // Runs one cycle; returns its W (J/m).
  double run_cycle() {
    begin_cycle();
    for (int k = 0; k < steps_per_cycle_; ++k) advance();
    return work_;
  }

  void begin_cycle() {
    work_ = 0.0;
    iterations_ = 0;
  }
  double work() const { return work_; }
  long cycle_iterations() const { return iterations_; }
  int steps_per_cycle() const { return steps_per_cycle_; }

 private:
  static viscorough::StepperOptions with_period(viscorough::StepperOptions options,
                                                std::size_t period) {
    options.warm_start_period = period;
    return options;
  }

  viscorough::Stepper stepper_;
  int steps_per_cycle_;
  double time_step_;
  std::size_t step_index_ = 0;
  double previous_power_ = 0.0, work_ = 0.0;
  long iterations_ = 0;
};

// simulate()'s stopping rule (python/viscorough/simulate.py, _steady): the last
// change of W below tol, and so the geometric tail change r / (1 - r).
// Times the steps of one cycle of `runner` (each benchmark iteration one
// step), with the CG iterations per step as a counter.
void time_steps(benchmark::State& state, CycleRunner& runner) {
  runner.begin_cycle();
  for (auto _ : state) {
    benchmark::DoNotOptimize(runner.advance());
  }
  state.counters["iters/step"] =
      benchmark::Counter(static_cast<double>(runner.cycle_iterations()),
                         benchmark::Counter::kAvgIterations);
}

bool steady(const std::vector<double>& works, double tolerance) {
  const std::size_t k = works.size();
  if (k < 2) return false;
  const double change = std::abs(works[k - 1] - works[k - 2]);
  if (change == 0.0) return true;
  if (change > tolerance * std::abs(works[k - 1])) return false;
  if (k < 3 || works[k - 2] == works[k - 3]) return true;
  const double ratio = change / std::abs(works[k - 2] - works[k - 3]);
  if (ratio >= 1.0) return false;
  return change * ratio / (1.0 - ratio) <= tolerance * std::abs(works[k - 1]);
}

viscorough::StepperOptions default_options() {
  viscorough::StepperOptions options;  // the library's defaults (cg, recursive, linear)
  options.solver_options.tol = kTolerance;
  return options;
}

// ---- Benchmarks -------------------------------------------------------------

// On a line (the profile's) or a surface.
void fft_pair_on(benchmark::State& state, const viscorough::Grid& grid) {
  const viscorough::Kernel kernel(grid, kPoissonRatio);
  Vector in = Vector::Random(static_cast<Eigen::Index>(grid.points()));
  Vector out(in.size());
  for (auto _ : state) {
    kernel.apply(in, out);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
}

void fft_pair(benchmark::State& state, std::size_t points) {
  fft_pair_on(state, viscorough::Grid::line(points, profile_for(points).length));
}

void fft_pair_surface(benchmark::State& state, std::size_t side) {
  fft_pair_on(state, surface_for(side).grid());
}

// Cold elastic solve at s = s~0 h_rms with E = E0. Counters: CG iterations, the
// time of one iteration (solve time / iterations) and the load P (N/m on a
// line, N per cell on a surface).
void cold_solve_on(benchmark::State& state, const Vector& heights,
                   const viscorough::Grid& grid, const char* solver_name) {
  const viscorough::Kernel kernel(grid, kPoissonRatio);
  viscorough::SolverOptions options;
  options.tol = kTolerance;
  auto solver =
      viscorough::make_solver(viscorough::parse_solver(solver_name), kernel, options);
  viscorough::ContactSolution solution;
  double iterations = 0.0;
  for (auto _ : state) {
    solution.pressure = Vector::Zero(heights.size());
    solver->solve(heights, 1.0 / kRubberyModulus, Control::separation,
                  kMeanGap * kHeightRms, solution);
    iterations += solution.iterations;
  }
  state.counters["iters"] =
      benchmark::Counter(iterations, benchmark::Counter::kAvgIterations);
  state.counters["s/iter"] = benchmark::Counter(
      iterations, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters[grid.rank() == 1 ? "load_N/m" : "load_N"] = solution.load;
}

void cold_solve(benchmark::State& state, std::size_t points, const char* solver_name) {
  const RoughProfile& profile = profile_for(points);
  cold_solve_on(state, profile.heights, viscorough::Grid::line(points, profile.length),
                solver_name);
}

void cold_solve_surface(benchmark::State& state, std::size_t side) {
  const RoughSurface& surface = surface_for(side);
  cold_solve_on(state, surface.heights, surface.grid(), "cg");
}

// One benchmark iteration = one step; each repetition times the next cycle of
// a run from the virgin body. previous_cycle (the default warm start): warmed
// up until W has settled to 1e-8 (a steady cycle, as the paper's results);
// extrapolated: after `warm_cycles` cycles (its cost does not depend on it).
void warm_step(benchmark::State& state, std::size_t points, int warm_cycles,
               bool previous_cycle) {
  static std::map<std::pair<std::size_t, bool>, std::unique_ptr<CycleRunner>> runners;
  auto& runner = runners[{points, previous_cycle}];
  if (!runner) {
    runner = std::make_unique<CycleRunner>(points, kStepsPerCycle, default_options(),
                                           previous_cycle);
    std::vector<double> works;
    for (int c = 0; c < (previous_cycle ? kMaxCycles : warm_cycles); ++c) {
      works.push_back(runner->run_cycle());
      if (previous_cycle && steady(works, 1e-8)) break;
    }
  }
  time_steps(state, *runner);
  state.counters["W~"] = runner->work() / (kRubberyModulus * kHeightRms * kHeightRms);
}

// A step of a steady cycle (previous-cycle warm start) on a solid of `terms`
// Prony terms: the history is O(N M) per step, the solve does not see M.
void warm_step_terms(benchmark::State& state, std::size_t points, int terms) {
  static std::map<std::pair<std::size_t, int>, std::unique_ptr<CycleRunner>> runners;
  auto& runner = runners[{points, terms}];
  if (!runner) {
    runner = std::make_unique<CycleRunner>(points, kStepsPerCycle, default_options(),
                                           true, viscorough::Start::virgin,
                                           many_terms_material(terms));
    std::vector<double> works;
    for (int c = 0; c < kMaxCycles; ++c) {
      works.push_back(runner->run_cycle());
      if (steady(works, 1e-8)) break;
    }
  }
  time_steps(state, *runner);
}

// The history update alone (prepare + commit) on a solid of `terms` terms.
void history_terms(benchmark::State& state, std::size_t points, int terms) {
  const viscorough::Material material = many_terms_material(terms);
  const Eigen::Index n = static_cast<Eigen::Index>(points);
  auto history = viscorough::make_history(viscorough::HistoryKind::recursive, material,
                                          n, viscorough::Scheme::linear);
  const double time_step = cycle_period() / kStepsPerCycle;
  const Vector first = (Vector::Random(n).array() + 1.0) * kRubberyModulus * 1e-2;
  const Vector second = 1.1 * first;
  Vector known_part(n);
  history->reset(Vector::Zero(n));
  int step = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(history->prepare(step == 0 ? 0.0 : time_step, known_part));
    history->commit(step % 2 == 0 ? first : second);
    benchmark::ClobberMemory();
    ++step;
  }
}

// prepare + commit per step, timed from step `start_step` on (steps start_step ..
// start_step + iterations - 1: 200 for the recursion, whose cost must not
// depend on the step, 1 for the full sum, whose cost grows with it).
void history_update(benchmark::State& state, std::size_t points, const char* kind,
                    int start_step) {
  const viscorough::Material material = base_material();
  const Eigen::Index n = static_cast<Eigen::Index>(points);
  auto history = viscorough::make_history(viscorough::parse_history(kind), material, n,
                                          viscorough::Scheme::linear);
  const double time_step = cycle_period() / kStepsPerCycle;
  // Two pressure fields to alternate between, so that every increment is nonzero.
  const Vector first = (Vector::Random(n).array() + 1.0) * kRubberyModulus * 1e-2;
  const Vector second = 1.1 * first;
  Vector known_part(n);
  history->reset(Vector::Zero(n));
  for (int step = 0; step < start_step; ++step) {
    history->prepare(step == 0 ? 0.0 : time_step, known_part);
    history->commit(step % 2 == 0 ? first : second);
  }
  int step = start_step;
  for (auto _ : state) {
    benchmark::DoNotOptimize(history->prepare(time_step, known_part));
    history->commit(step % 2 == 0 ? first : second);
    benchmark::ClobberMemory();
    ++step;
  }
}

// From the relaxed body, cycle after cycle until simulate()'s steady rule holds
// at kSteadyTolerance: what vr.simulate(..., start="relaxed", cycles=None) does.
void base_case_to_steady_state(benchmark::State& state, std::size_t points,
                               int steps_per_cycle) {
  double cycles = 0.0, iterations = 0.0, steps = 0.0, work = 0.0;
  for (auto _ : state) {
    CycleRunner runner(points, steps_per_cycle, default_options(), true,
                       viscorough::Start::relaxed);
    std::vector<double> works;
    double iteration_count = 0.0;
    while (static_cast<int>(works.size()) < kMaxCycles) {
      works.push_back(runner.run_cycle());
      iteration_count += static_cast<double>(runner.cycle_iterations());
      if (steady(works, kSteadyTolerance)) break;
    }
    const double cycle = static_cast<double>(works.size());
    cycles += cycle;
    iterations += iteration_count;
    steps += cycle * steps_per_cycle;
    work = works.back();
  }
  state.counters["cycles"] =
      benchmark::Counter(cycles, benchmark::Counter::kAvgIterations);
  state.counters["iters/step"] = iterations / std::max(steps, 1.0);
  state.counters["W~"] = work / (kRubberyModulus * kHeightRms * kHeightRms);
}

// ---- Summary ----------------------------------------------------------------

// Passes everything on to the console and keeps the medians (or the single
// run) for the summary table printed at the end.
class SummaryReporter : public benchmark::ConsoleReporter {
 public:
  // Colour only on a terminal, so that the results files stay plain text.
  SummaryReporter()
      : ConsoleReporter(isatty(fileno(stdout)) ? OO_ColorTabular : OO_Tabular) {}

  struct Entry {
    double seconds;       // median CPU time per benchmark iteration
    double wall_seconds;  // median wall time
    std::map<std::string, double> counters;
  };

  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& run : runs) {
      if (run.error_occurred) continue;
      const bool median =
          run.run_type == Run::RT_Aggregate && run.aggregate_name == "median";
      const bool single = run.run_type == Run::RT_Iteration && run.repetitions <= 1;
      if (!median && !single) continue;
      Entry entry;
      entry.seconds = run.GetAdjustedCPUTime() / multiplier(run.time_unit);
      entry.wall_seconds = run.GetAdjustedRealTime() / multiplier(run.time_unit);
      for (const auto& [name, counter] : run.counters)
        entry.counters[name] = counter.value;
      entries_[run.run_name.function_name] = entry;
    }
  }

  const Entry* find(const std::string& name) const {
    auto found = entries_.find(name);
    return found == entries_.end() ? nullptr : &found->second;
  }

 private:
  static double multiplier(benchmark::TimeUnit unit) {
    switch (unit) {
      case benchmark::kNanosecond:
        return 1e9;
      case benchmark::kMicrosecond:
        return 1e6;
      case benchmark::kMillisecond:
        return 1e3;
      case benchmark::kSecond:
        return 1.0;
    }
    return 1.0;
  }
  std::map<std::string, Entry> entries_;
};

std::string format_time(double seconds) {
  char text[32];
  if (seconds >= 1.0) {
    std::snprintf(text, sizeof text, "%.3g s", seconds);
  } else if (seconds >= 1e-3) {
    std::snprintf(text, sizeof text, "%.3g ms", seconds * 1e3);
  } else {
    std::snprintf(text, sizeof text, "%.3g us", seconds * 1e6);
  }
  return text;
}

void print_summary(const SummaryReporter& reporter,
                   const std::vector<std::size_t>& sizes,
                   const std::vector<std::size_t>& surface_sides) {
  std::printf(
      "\nSummary (medians of CPU time; iterations are CG iterations unless noted)\n");
  std::printf("%-44s %8s %12s %12s %12s\n", "case", "N", "cpu", "wall", "iters");
  auto row = [&](const std::string& label, std::size_t points, const std::string& name,
                 const char* counter) {
    const SummaryReporter::Entry* entry = reporter.find(name);
    if (!entry) return;
    char iterations[32] = "";
    if (counter) {
      auto found = entry->counters.find(counter);
      if (found != entry->counters.end()) {
        std::snprintf(iterations, sizeof iterations, "%.1f", found->second);
      }
    }
    std::printf("%-44s %8zu %12s %12s %12s\n", label.c_str(), points,
                format_time(entry->seconds).c_str(),
                format_time(entry->wall_seconds).c_str(), iterations);
  };
  for (std::size_t points : sizes) {
    const std::string n = "/" + std::to_string(points);
    row("FFT pair (Kernel::apply)", points, "fft_pair" + n, nullptr);
    if (const SummaryReporter::Entry* solve = reporter.find("cold_solve_cg" + n)) {
      std::printf("%-44s %8zu %12s\n", "one CG iteration (cold solve / iterations)",
                  points, format_time(solve->counters.at("s/iter")).c_str());
    }
    row("cold elastic solve, CG, tol 1e-10", points, "cold_solve_cg" + n, "iters");
    row("warm viscoelastic step (steady cycle)", points, "warm_step" + n, "iters/step");
    row("  with the extrapolated warm start", points, "warm_step_extrapolated" + n,
        "iters/step");
    row("history update, recursive, steps 10+", points,
        "history_recursive" + n + "/step:10", nullptr);
    row("history update, recursive, steps 1e4+", points,
        "history_recursive" + n + "/step:10000", nullptr);
    for (int step : {10, 100, 1000}) {
      row("history update, full sum, step " + std::to_string(step), points,
          "history_full_sum" + n + "/step:" + std::to_string(step), nullptr);
    }
    row("cold elastic solve, active set (dense)", points, "cold_solve_active_set" + n,
        "iters");
    row("base case to steady state (relaxed, 32/cycle)", points, "base_case_steady" + n,
        "iters/step");
    if (const SummaryReporter::Entry* steady = reporter.find("base_case_steady" + n)) {
      std::printf("%-44s %8zu %12.0f   W~ = %.6g\n", "  cycles to steady state", points,
                  steady->counters.at("cycles"), steady->counters.at("W~"));
    }
  }
  std::printf("\nMany Prony terms (E0, E_inf of the base solid; times over the 4 decades "
              "up to tau)\n");
  std::printf("%-44s %8s %12s %12s %12s\n", "case", "N", "cpu", "wall", "iters");
  for (int terms : kManyTerms) {
    const std::string suffix = "/" + std::to_string(kManyTermsPoints) + "/terms:" +
                               std::to_string(terms);
    row("history update, M = " + std::to_string(terms), kManyTermsPoints,
        "history_terms" + suffix, nullptr);
    row("warm viscoelastic step (steady), M = " + std::to_string(terms),
        kManyTermsPoints, "warm_step_terms" + suffix, "iters/step");
  }
  std::printf(
      "\nSurfaces: n x n elements, the paper's statistics at 8 points per shortest "
      "wavelength (|k| = 4..n/8)\n");
  std::printf("%-44s %9s %12s %12s %12s\n", "case", "n x n", "cpu", "wall", "iters");
  for (std::size_t side : surface_sides) {
    const std::string n = "/" + std::to_string(side);
    const std::string grid = std::to_string(side) + "x" + std::to_string(side);
    auto surface_row = [&](const char* label, const std::string& name,
                           const char* counter) {
      const SummaryReporter::Entry* entry = reporter.find(name);
      if (!entry) return;
      char iterations[32] = "";
      if (counter) {
        std::snprintf(iterations, sizeof iterations, "%.1f",
                      entry->counters.at(counter));
      }
      std::printf("%-44s %9s %12s %12s %12s\n", label, grid.c_str(),
                  format_time(entry->seconds).c_str(),
                  format_time(entry->wall_seconds).c_str(), iterations);
    };
    surface_row("FFT pair (Kernel::apply)", "fft_pair_surface" + n, nullptr);
    if (const SummaryReporter::Entry* solve = reporter.find("cold_solve_surface" + n)) {
      std::printf("%-44s %9s %12s\n", "one CG iteration (cold solve / iterations)",
                  grid.c_str(), format_time(solve->counters.at("s/iter")).c_str());
    }
    surface_row("cold elastic solve, CG, tol 1e-10", "cold_solve_surface" + n, "iters");
  }

  std::printf("\nRatios measured in this run\n");
  for (std::size_t points : sizes) {
    const std::string n = "/" + std::to_string(points);
    const auto* early = reporter.find("history_recursive" + n + "/step:10");
    const auto* late = reporter.find("history_recursive" + n + "/step:10000");
    if (early && late) {
      std::printf(
          "  N=%-6zu history update step 1e4 / step 10 (target <= 1.10): %.3f\n",
          points, late->seconds / early->seconds);
    }
    const auto* fft = reporter.find("fft_pair" + n);
    const auto* step = reporter.find("warm_step" + n);
    if (fft && step) {
      std::printf("  N=%-6zu warm viscoelastic step / FFT pair: %.1f\n", points,
                  step->seconds / fft->seconds);
    }
    const auto* cg = reporter.find("cold_solve_cg" + n);
    const auto* dense = reporter.find("cold_solve_active_set" + n);
    if (cg && dense) {
      std::printf("  N=%-6zu cold solve: active set / CG: %.1f\n", points,
                  dense->seconds / cg->seconds);
    }
  }
  for (const char* kind : {"history_terms", "warm_step_terms"}) {
    const std::string base = std::string(kind) + "/" + std::to_string(kManyTermsPoints);
    const auto* one = reporter.find(base + "/terms:1");
    if (!one) continue;
    for (int terms : {10, 40}) {
      if (const auto* many = reporter.find(base + "/terms:" + std::to_string(terms))) {
        std::printf("  N=%-6zu %s, M = %d / M = 1: %.2f\n", kManyTermsPoints,
                    std::strcmp(kind, "history_terms") == 0 ? "history update"
                                                            : "steady step",
                    terms, many->seconds / one->seconds);
      }
    }
  }
  const SummaryReporter::Entry* smallest = nullptr;
  std::size_t smallest_side = 0;
  for (std::size_t side : surface_sides) {
    const std::string n = "/" + std::to_string(side);
    const auto* fft = reporter.find("fft_pair_surface" + n);
    const auto* solve = reporter.find("cold_solve_surface" + n);
    if (!fft || !solve) continue;
    std::printf("  %4zux%-4zu one CG iteration / FFT pair: %.1f\n", side, side,
                solve->counters.at("s/iter") / fft->seconds);
    if (!smallest) {
      smallest = solve;
      smallest_side = side;
    } else {
      std::printf("  %4zux%-4zu cold-solve iterations / those at %zux%zu: %.2f\n", side,
                  side, smallest_side, smallest_side,
                  solve->counters.at("iters") / smallest->counters.at("iters"));
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  bool quick = false;
  std::vector<char*> arguments;
  for (int i = 0; i < argc; ++i) {
    if (std::strcmp(argv[i], "--quick") == 0) {
      quick = true;
    } else {
      arguments.push_back(argv[i]);
    }
  }
  int count = static_cast<int>(arguments.size());
  benchmark::Initialize(&count, arguments.data());
  if (benchmark::ReportUnrecognizedArguments(count, arguments.data())) return 1;

  const std::vector<std::size_t> sizes =
      quick ? std::vector<std::size_t>{4096, 16384}
            : std::vector<std::size_t>{4096, 16384, 65536};
  const std::vector<std::size_t> surface_sides =
      quick ? std::vector<std::size_t>{256, 512}
            : std::vector<std::size_t>{256, 512, 1024};
  const int repetitions = quick ? 3 : 5;
  const int warm_cycles = 2;
  const double min_time = quick ? 0.05 : 0.2;

  auto configure = [&](benchmark::internal::Benchmark* bench, benchmark::TimeUnit unit,
                       int reps) {
    bench->Unit(unit)->Repetitions(reps)->ReportAggregatesOnly(true);
    return bench;
  };
  for (std::size_t points : sizes) {
    const std::string n = "/" + std::to_string(points);
    configure(benchmark::RegisterBenchmark(("fft_pair" + n).c_str(), fft_pair, points),
              benchmark::kMicrosecond, repetitions)
        ->MinTime(min_time);
    // A cold solve at N = 65536 takes up to a minute: one repetition there.
    configure(benchmark::RegisterBenchmark(("cold_solve_cg" + n).c_str(), cold_solve,
                                           points, "cg"),
              benchmark::kMillisecond, points >= 65536 ? 1 : repetitions)
        ->Iterations(1);
    configure(benchmark::RegisterBenchmark(("warm_step" + n).c_str(), warm_step, points,
                                           warm_cycles, true),
              benchmark::kMillisecond, quick ? 2 : 3)
        ->Iterations(kStepsPerCycle);
    configure(benchmark::RegisterBenchmark(("warm_step_extrapolated" + n).c_str(),
                                           warm_step, points, warm_cycles, false),
              benchmark::kMillisecond, quick ? 2 : 3)
        ->Iterations(kStepsPerCycle);
    for (int step : {10, 10000}) {
      configure(benchmark::RegisterBenchmark(
                    ("history_recursive" + n + "/step:" + std::to_string(step)).c_str(),
                    history_update, points, "recursive", step),
                benchmark::kMicrosecond, 9)
          ->Iterations(1000);  // a median of 9 x 1000 updates: one noisy burst on
                               // a shared machine moved a median of 5 x 200 by 20 %
    }
    if (points <= 4096) {
      for (int step : {10, 100, 1000}) {
        configure(
            benchmark::RegisterBenchmark(
                ("history_full_sum" + n + "/step:" + std::to_string(step)).c_str(),
                history_update, points, "full-sum", step),
            benchmark::kMicrosecond, repetitions)
            ->Iterations(1);
      }
      configure(benchmark::RegisterBenchmark(("cold_solve_active_set" + n).c_str(),
                                             cold_solve, points, "active-set"),
                benchmark::kMillisecond, quick ? 1 : 3)
          ->Iterations(1);
    }
    // The paper's grid is N = 16384; 65536 would take minutes here.
    if (points <= (quick ? 4096u : 16384u)) {
      configure(benchmark::RegisterBenchmark(("base_case_steady" + n).c_str(),
                                             base_case_to_steady_state, points,
                                             kSteadyStepsPerCycle),
                benchmark::kMillisecond, 1)
          ->Iterations(1);
    }
  }

  for (std::size_t side : surface_sides) {
    const std::string n = "/" + std::to_string(side);
    configure(benchmark::RegisterBenchmark(("fft_pair_surface" + n).c_str(),
                                           fft_pair_surface, side),
              benchmark::kMillisecond, repetitions)
        ->MinTime(min_time);
    // A cold solve takes about 0.1 s, 1 s and 8 s at 256^2, 512^2 and 1024^2.
    const int solve_repetitions = side >= 1024 ? 1 : (side >= 512 ? 3 : repetitions);
    configure(benchmark::RegisterBenchmark(("cold_solve_surface" + n).c_str(),
                                           cold_solve_surface, side),
              benchmark::kMillisecond, solve_repetitions)
        ->Iterations(1);
  }

  for (int terms : kManyTerms) {
    const std::string suffix = "/" + std::to_string(kManyTermsPoints) + "/terms:" +
                               std::to_string(terms);
    configure(benchmark::RegisterBenchmark(("history_terms" + suffix).c_str(),
                                           history_terms, kManyTermsPoints, terms),
              benchmark::kMicrosecond, repetitions)
        ->Iterations(200);
    configure(benchmark::RegisterBenchmark(("warm_step_terms" + suffix).c_str(),
                                           warm_step_terms, kManyTermsPoints, terms),
              benchmark::kMillisecond, quick ? 2 : 3)
        ->Iterations(kStepsPerCycle);
  }

  SummaryReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  print_summary(reporter, sizes, surface_sides);
  benchmark::Shutdown();
  return 0;
}
