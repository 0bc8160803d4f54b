// History (paper Eqs. 14-17, DESIGN.md section 3): the recursion against the full
// sum, both against Eq. 14 evaluated here in long double, and both against closed
// forms of the hereditary integral w(t) = int J(t - t') dp(t').
//
// Protocol of one step: c = prepare(dt, b); w = c p + b; commit(p).

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "test_support.hpp"
#include "viscorough/history.hpp"
#include "viscorough/material.hpp"

namespace {

using viscorough::FullSumHistory;
using viscorough::History;
using viscorough::Material;
using viscorough::RecursiveHistory;
using viscorough::Scheme;
using viscorough_test::report;
using viscorough_test::worst_of;
using Vector = Eigen::VectorXd;

constexpr Eigen::Index kSize = 6;

// M = 0 (elastic, E0 = 2 MPa), M = 1 (the paper's solid), M = 3 (three decades).
Material material_with_terms(int terms) {
  if (terms == 1) return viscorough::standard_linear_solid(1.0e6, 1.0e7, 0.1, 0.5);
  Material material;
  material.E0 = terms == 0 ? 2.0e6 : 1.0e6;
  if (terms == 3) {
    material.creep_coefficients = {2.0e-7, 3.0e-7, 4.0e-7};
    material.times = {0.01, 0.1, 1.0};
  }
  material.validate();
  return material;
}

// J(t) = 1/E0 - sum C_m exp(-t / tau_m), written out from DESIGN.md section 1.
long double creep(const Material& m, long double t) {
  long double value = 1.0L / m.E0;
  for (std::size_t i = 0; i < m.terms(); ++i) {
    value -= m.creep_coefficients[i] * std::exp(-t / m.times[i]);
  }
  return value;
}

// Weight of the increment of the step (t_k - dt_k, t_k] seen at time `now`, from
// Eq. 14: J(now - t_k) when it acts at t_k (paper scheme, or a jump), the mean of
// J(now - t') over the step when p ramps linearly inside it (linear scheme).
long double increment_weight(const Material& m, Scheme scheme, long double now,
                             long double step_time, long double step_size) {
  if (scheme == Scheme::paper || step_size == 0.0L) return creep(m, now - step_time);
  long double value = 1.0L / m.E0;
  for (std::size_t i = 0; i < m.terms(); ++i) {
    const long double tau = m.times[i];
    // (1/dt) int_{t_k - dt}^{t_k} exp(-(now - t')/tau) dt'
    value -= m.creep_coefficients[i] * tau / step_size *
             (std::exp(-(now - step_time) / tau) -
              std::exp(-(now - step_time + step_size) / tau));
  }
  return value;
}

// One step on a history: returns w = c p + b.
Vector advance(History& history, double time_step, const Vector& pressure,
               double* compliance = nullptr, Vector* known_part = nullptr) {
  Vector b(pressure.size());
  const double c = history.prepare(time_step, b);
  history.commit(pressure);
  if (compliance != nullptr) *compliance = c;
  if (known_part != nullptr) *known_part = b;
  return c * pressure + b;
}

std::string scheme_name(Scheme scheme) {
  return scheme == Scheme::paper ? "paper" : "linear";
}

struct HistoryCase {
  int terms;
  Scheme scheme;
  bool relaxed_start;
};

class HistoryAgreement : public ::testing::TestWithParam<HistoryCase> {};

// Random pressures, time steps spread over four decades around the relaxation
// times, and jumps (dt = 0) at the first step and in the middle.
TEST_P(HistoryAgreement, RecursionEqualsFullSumAndEquation14) {
  const HistoryCase& param = GetParam();
  const Material material = material_with_terms(param.terms);
  std::mt19937 generator(1234u + static_cast<unsigned>(param.terms));
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  auto random_pressure = [&]() {
    Vector p(kSize);
    for (Eigen::Index i = 0; i < kSize; ++i) p[i] = 1.0e5 * unit(generator);
    return p;
  };

  RecursiveHistory recursive(material, kSize, param.scheme);
  FullSumHistory full_sum(material, kSize, param.scheme);
  // Some unrelated past first, so that reset() must really forget it.
  for (int k = 0; k < 5; ++k) {
    const Vector p = random_pressure();
    advance(recursive, 0.05, p);
    advance(full_sum, 0.05, p);
  }
  const Vector ancient = param.relaxed_start ? random_pressure() : Vector::Zero(kSize);
  recursive.reset(ancient);
  full_sum.reset(ancient);
  EXPECT_EQ(recursive.previous_pressure(), ancient);

  const int steps = 80;
  std::vector<long double> times, sizes;
  std::vector<Vector> increments;
  Vector previous = ancient;
  long double now = 0.0L;
  double worst_pair = 0.0, worst_literal = 0.0, worst_compliance = 0.0;
  for (int k = 0; k < steps; ++k) {
    const double dt =
        (k == 0 || k == steps / 2) ? 0.0 : 1.0e-3 * std::pow(1.0e4, unit(generator));
    now += dt;
    const Vector p = random_pressure();
    double c_recursive = 0.0, c_full = 0.0;
    const Vector w_recursive = advance(recursive, dt, p, &c_recursive);
    const Vector w_full = advance(full_sum, dt, p, &c_full);

    times.push_back(now);
    sizes.push_back(dt);
    increments.push_back(p - previous);
    previous = p;
    // Eq. 14 literally: the ancient pressure has relaxed (weight 1/E0).
    Vector w_literal(kSize);
    for (Eigen::Index i = 0; i < kSize; ++i) {
      long double sum = ancient[i] / static_cast<long double>(material.E0);
      for (std::size_t j = 0; j < increments.size(); ++j) {
        sum += increment_weight(material, param.scheme, now, times[j], sizes[j]) *
               increments[j][i];
      }
      w_literal[i] = static_cast<double>(sum);
    }
    // Errors relative to the size of w, max p / E0.
    const double scale = 1.0e5 / material.E0;
    worst_pair =
        worst_of(worst_pair, (w_recursive - w_full).cwiseAbs().maxCoeff() / scale);
    worst_literal = worst_of(worst_literal,
                             (w_recursive - w_literal).cwiseAbs().maxCoeff() / scale);
    worst_literal =
        worst_of(worst_literal, (w_full - w_literal).cwiseAbs().maxCoeff() / scale);
    worst_compliance = worst_of(worst_compliance, std::abs(c_recursive / c_full - 1.0));
  }
  const std::string label = "M=" + std::to_string(param.terms) + " " +
                            scheme_name(param.scheme) +
                            (param.relaxed_start ? " relaxed" : " virgin");
  report("recursive vs full sum, " + label, worst_pair);
  report("history vs Eq. 14 in long double, " + label, worst_literal);
  report("compliance recursive vs full sum, " + label, worst_compliance);
  // Measured over the 12 cases: recursive vs full sum <= 9.3e-14, either vs the
  // long-double Eq. 14 <= 9.3e-14, compliances identical (0); M = 0 gives 6.9e-16.
  // The full sum adds 80 terms of size ~ max p / E0 with exp(-(t - t_k)/tau) at
  // t ~ 200 tau_min, the recursion multiplies 80 rounded decays: some 500 ulps.
  EXPECT_LT(worst_pair, 1e-12) << label;
  EXPECT_LT(worst_literal, 1e-12) << label;
  EXPECT_LT(worst_compliance, 1e-14) << label;
}

INSTANTIATE_TEST_SUITE_P(
    PronyTermsSchemesAndStarts, HistoryAgreement,
    ::testing::Values(
        HistoryCase{0, Scheme::paper, false}, HistoryCase{0, Scheme::linear, false},
        HistoryCase{0, Scheme::paper, true}, HistoryCase{0, Scheme::linear, true},
        HistoryCase{1, Scheme::paper, false}, HistoryCase{1, Scheme::linear, false},
        HistoryCase{1, Scheme::paper, true}, HistoryCase{1, Scheme::linear, true},
        HistoryCase{3, Scheme::paper, false}, HistoryCase{3, Scheme::linear, false},
        HistoryCase{3, Scheme::paper, true}, HistoryCase{3, Scheme::linear, true}),
    [](const ::testing::TestParamInfo<HistoryCase>& info) {
      return "M" + std::to_string(info.param.terms) + "_" +
             scheme_name(info.param.scheme) +
             (info.param.relaxed_start ? "_relaxed" : "_virgin");
    });

std::vector<std::unique_ptr<History>> both_histories(const Material& material,
                                                     Scheme scheme) {
  std::vector<std::unique_ptr<History>> histories;
  histories.push_back(viscorough::make_history(viscorough::HistoryKind::recursive,
                                               material, kSize, scheme));
  histories.push_back(viscorough::make_history(viscorough::HistoryKind::full_sum,
                                               material, kSize, scheme));
  return histories;
}

// M = 0: w = p / E0 whatever the past, so c = 1/E0 and b = 0 at every step.
TEST(History, ElasticMaterialHasComplianceOneOverE0AndNoMemory) {
  const Material material = material_with_terms(0);
  for (Scheme scheme : {Scheme::paper, Scheme::linear}) {
    for (auto& history : both_histories(material, scheme)) {
      history->reset(Vector::Constant(kSize, 3.0e4));
      double worst = 0.0;
      for (int k = 0; k < 20; ++k) {
        Vector b(kSize);
        const double c = history->prepare(k == 0 ? 0.0 : 0.01 * (k + 1), b);
        EXPECT_EQ(c, 1.0 / material.E0);
        worst = worst_of(worst, b.cwiseAbs().maxCoeff() * material.E0 / 1.0e5);
        history->commit(Vector::LinSpaced(kSize, 0.0, 1.0e5) * (1.0 + 0.1 * k));
      }
      report("M=0: |b| E0 / max p, " + scheme_name(scheme), worst);
      // Measured: 0 (recursion) and 1.4e-15 (full sum: the increments cancel).
      EXPECT_LT(worst, 1e-14);
    }
  }
}

// int_0^T J(t) dt by composite Simpson on the geometric panels [T 2^-(j+1), T 2^-j]
// (j = 0..39) and [0, T 2^-40], 1600 intervals each, so that every panel is fine
// against each tau_m it can see. With 400 intervals the worst case (T = 5 tau_min)
// was off by 9.1e-14; Simpson's h^4 makes that 3.6e-16 at 1600.
long double integrated_creep(const Material& m, long double end) {
  const int intervals = 1600;
  auto simpson = [&](long double from, long double to) {
    long double sum = 0.0L;
    const long double h = (to - from) / intervals;
    for (int j = 0; j <= intervals; ++j) {
      const int weight = (j == 0 || j == intervals) ? 1 : (j % 2 ? 4 : 2);
      sum += weight * creep(m, from + j * h);
    }
    return sum * h / 3.0L;
  };
  long double total = 0.0L, upper = end;
  for (int j = 0; j < 40; ++j) {
    total += simpson(upper / 2.0L, upper);
    upper /= 2.0L;
  }
  return total + simpson(0.0L, upper);
}

// A jump (dt = 0) meets the glassy compliance J(0) = 1/E_inf in both schemes; the
// paper's scheme uses it at every step (gamma = 1). In the linear scheme the
// step's own increment is a ramp, so c = (1/dt) int_0^dt J(t) dt, the mean of J.
TEST(History, EffectiveComplianceOfAStep) {
  const Material material = material_with_terms(3);
  const double glassy_compliance = 1.0 / 1.0e6 - 9.0e-7;  // 1/E_inf = 1/E0 - sum C
  double worst = 0.0;
  for (double dt : {0.0, 1.0e-3, 0.05, 2.0, 1.0e3}) {
    for (Scheme scheme : {Scheme::paper, Scheme::linear}) {
      const double expected =
          (scheme == Scheme::linear && dt > 0.0)
              ? static_cast<double>(integrated_creep(material, dt) / dt)
              : glassy_compliance;
      for (auto& history : both_histories(material, scheme)) {
        Vector b(kSize);
        const double c = history->prepare(dt, b);
        worst = worst_of(worst, std::abs(c / expected - 1.0));
        EXPECT_NEAR(c, expected, 1e-13 * expected)
            << scheme_name(scheme) << " dt = " << dt;
      }
    }
  }
  report("effective compliance vs J(0) or the quadrature of J", worst);
  // Measured: 1.0e-15 relative (quadrature and rounding).
}

// Virgin body, p jumps to p0 at t = 0 and is held: w(t) = p0 J(t) exactly in
// both schemes (a single increment), and w -> p0 / E0 (creep to the relaxed
// compliance) once t >> tau_max.
TEST(History, HeldPressureCreepsToRelaxedCompliance) {
  const Material material = material_with_terms(3);
  const Vector p0 = Vector::LinSpaced(kSize, 1.0e4, 6.0e4);
  for (Scheme scheme : {Scheme::paper, Scheme::linear}) {
    for (auto& history : both_histories(material, scheme)) {
      history->reset(Vector::Zero(kSize));
      double t = 0.0, worst = 0.0;
      Vector w = advance(*history, 0.0, p0);
      for (int k = 1; k <= 60; ++k) {
        const double dt = 1.0e-3 * std::pow(1.2, k);  // 1.2 ms ... 56 s; t = 338 s
        t += dt;
        w = advance(*history, dt, p0);
        const double expected_ratio = static_cast<double>(creep(material, t));
        worst = worst_of(worst, (w - expected_ratio * p0).cwiseAbs().maxCoeff() /
                                    (expected_ratio * p0.maxCoeff()));
      }
      ASSERT_GT(t, 40.0 * material.times.back());
      const double relaxed_error =
          (w * material.E0 - p0).cwiseAbs().maxCoeff() / p0.maxCoeff();
      report("held pressure vs p0 J(t), " + scheme_name(scheme), worst);
      report("held pressure vs p0 / E0 at t > 40 tau, " + scheme_name(scheme),
             relaxed_error);
      // Measured: <= 1.1e-15 against p0 J(t); 1.2e-16 against p0 / E0 at the end,
      // where J(t) E0 - 1 = 0.4 exp(-338) is far below round-off.
      EXPECT_LT(worst, 1e-13);
      EXPECT_LT(relaxed_error, 1e-13);
    }
  }
}

// Relaxed start (reset with p0): holding p0 keeps w = p0 / E0; a later jump to p1
// at t1 adds (p1 - p0) J(t - t1).
TEST(History, RelaxedStartStaysRelaxedThenCreepsAfterAJump) {
  const Material material = material_with_terms(1);
  const Vector p0 = Vector::LinSpaced(kSize, 2.0e4, 7.0e4);
  const Vector p1 = Vector::LinSpaced(kSize, 9.0e4, 1.0e4);
  for (Scheme scheme : {Scheme::paper, Scheme::linear}) {
    for (auto& history : both_histories(material, scheme)) {
      history->reset(p0);
      double worst = 0.0;
      for (int k = 0; k < 10; ++k) {
        const Vector w = advance(*history, k == 0 ? 0.0 : 0.03, p0);
        worst = worst_of(worst,
                         (w * material.E0 - p0).cwiseAbs().maxCoeff() / p0.maxCoeff());
      }
      double since_jump = 0.0;
      for (int k = 0; k < 20; ++k) {
        const double dt = k == 0 ? 0.0 : 0.02;
        since_jump += dt;
        const Vector w = advance(*history, dt, p1);
        const Vector expected =
            p0 / material.E0 +
            static_cast<double>(creep(material, since_jump)) * (p1 - p0);
        worst = worst_of(worst, (w - expected).cwiseAbs().maxCoeff() /
                                    expected.cwiseAbs().maxCoeff());
      }
      report("relaxed start then jump, " + scheme_name(scheme), worst);
      // Measured: <= 4.5e-16.
      EXPECT_LT(worst, 1e-13);
    }
  }
}

// The linear scheme integrates a piecewise-linear pressure exactly: for the
// ramp p = r t (from a virgin body, non-uniform steps),
//   w(t) = r int_0^t J(t') dt' = r [t / E0 - sum C_m tau_m (1 - exp(-t/tau_m))].
TEST(History, LinearSchemeIsExactForARamp) {
  const Material material = material_with_terms(3);
  const double rate = 1.0e5;
  for (auto& history : both_histories(material, Scheme::linear)) {
    history->reset(Vector::Zero(kSize));
    double t = 0.0, worst = 0.0;
    advance(*history, 0.0, Vector::Zero(kSize));
    for (int k = 1; k <= 50; ++k) {
      const double dt = 0.002 * (1 + k % 7) * (1 + k / 10);
      t += dt;
      const Vector w = advance(*history, dt, Vector::Constant(kSize, rate * t));
      long double expected = t / material.E0;
      for (std::size_t m = 0; m < material.terms(); ++m) {
        const double tau = material.times[m];
        expected -= material.creep_coefficients[m] * tau * -std::expm1(-t / tau);
      }
      expected *= rate;
      worst = worst_of(
          worst, (w.array() / static_cast<double>(expected) - 1.0).abs().maxCoeff());
    }
    report("linear scheme on a ramp", worst);
    // Measured: <= 6.7e-16 (round-off).
    EXPECT_LT(worst, 1e-12);
  }
}

// Order in dt (DESIGN.md section 8): p = p0 sin(w t) from a virgin body, exact
//   w(T) = p0 [sin(wT)/E0 - sum C w (a cos wT + w sin wT - a e^{-aT}) / (a^2 + w^2)],
// a = 1/tau. The error at T should halve (paper) or quarter (linear) with dt.
TEST(History, ConvergenceOrderOfBothSchemes) {
  const Material material = material_with_terms(1);
  const double omega = 2.0 * M_PI / 0.3, end = 0.45, p0 = 1.0e5;
  double exact = std::sin(omega * end) / material.E0;
  for (std::size_t m = 0; m < material.terms(); ++m) {
    const double a = 1.0 / material.times[m];
    exact -= material.creep_coefficients[m] * omega *
             (a * std::cos(omega * end) + omega * std::sin(omega * end) -
              a * std::exp(-a * end)) /
             (a * a + omega * omega);
  }
  exact *= p0;
  for (Scheme scheme : {Scheme::paper, Scheme::linear}) {
    std::vector<double> errors;
    for (int steps : {40, 80, 160, 320}) {
      RecursiveHistory history(material, 1, scheme);
      history.reset(Vector::Zero(1));
      const double dt = end / steps;
      Vector w = advance(history, 0.0, Vector::Zero(1));
      for (int k = 1; k <= steps; ++k) {
        w = advance(history, dt, Vector::Constant(1, p0 * std::sin(omega * k * dt)));
      }
      errors.push_back(std::abs(w[0] / exact - 1.0));
    }
    for (std::size_t i = 1; i < errors.size(); ++i) {
      const double ratio = errors[i - 1] / errors[i];
      report("error ratio on halving dt, " + scheme_name(scheme), ratio);
      // Measured ratios: paper 1.93/1.97/1.98, linear 4.005/4.001/4.000
      // (errors at 320 steps: 7.0e-3 and 7.2e-5).
      if (scheme == Scheme::paper) {
        EXPECT_NEAR(ratio, 2.0, 0.25) << "first order";
      } else {
        EXPECT_NEAR(ratio, 4.0, 0.4) << "second order";
      }
    }
    report("error at 320 steps, " + scheme_name(scheme), errors.back());
  }
}

TEST(History, FactoryAndSchemeNames) {
  const Material material = material_with_terms(1);
  EXPECT_NE(dynamic_cast<RecursiveHistory*>(
                viscorough::make_history(viscorough::HistoryKind::recursive, material,
                                         kSize, Scheme::paper)
                    .get()),
            nullptr);
  EXPECT_NE(dynamic_cast<FullSumHistory*>(
                viscorough::make_history(viscorough::HistoryKind::full_sum, material,
                                         kSize, Scheme::paper)
                    .get()),
            nullptr);
  EXPECT_THROW(viscorough::parse_history("prony"), std::invalid_argument);
  EXPECT_EQ(viscorough::parse_scheme("paper"), Scheme::paper);
  EXPECT_EQ(viscorough::parse_scheme("linear"), Scheme::linear);
  EXPECT_THROW(viscorough::parse_scheme("implicit"), std::invalid_argument);
  Material bad = material;
  bad.creep_coefficients = {2.0e-6};  // sum C >= 1/E0: no finite E_inf
  EXPECT_THROW(RecursiveHistory(bad, kSize, Scheme::paper), std::invalid_argument);
}

}  // namespace
